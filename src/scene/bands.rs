//! `[[reference]]`: published bands a run's results are judged against. Each names one number
//! of `summary.json` by its dotted path (`cylinders.0.length`, `kinetic_energy`,
//! `boundaries.0.heat_rate`); the path is checked against the summary this scene's run will
//! write (`output::summary::quantity_paths`), so a misspelt quantity stops before anything runs.

use super::schema::ReferenceSpec;
use super::valid::{Checker, ValidScene};
use crate::error::Result;

/// One checked `[[reference]]`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ReferenceBand {
    /// `reference.<k>`, for messages.
    pub key: String,
    /// Dotted path into `summary.json`.
    pub quantity: String,
    pub min: f64,
    pub max: f64,
    pub source: String,
}

/// Check every `[[reference]]` of `scene` (its other keys already checked).
pub(super) fn validate(
    ck: &Checker,
    specs: &[ReferenceSpec],
    scene: &ValidScene,
) -> Result<Vec<ReferenceBand>> {
    if specs.is_empty() {
        return Ok(Vec::new());
    }
    let paths = crate::output::summary::quantity_paths(scene);
    let mut bands = Vec::with_capacity(specs.len());
    for (k, r) in specs.iter().enumerate() {
        let base = format!("reference.{k}");
        let quantity = r.quantity.trim();
        if !paths.iter().any(|p| p == quantity) {
            return Err(ck.err(
                &format!("{base}.quantity"),
                format!(
                    "{:?} is not a number in this scene's summary.json; the paths that exist: {}",
                    r.quantity,
                    paths.join(", ")
                ),
            ));
        }
        let min = ck.finite(&format!("{base}.min"), r.min)?;
        let max = ck.finite(&format!("{base}.max"), r.max)?;
        if max < min {
            return Err(ck.err(
                &format!("{base}.max"),
                format!("{max} is below min = {min}: allowed max >= min (the band is [min, max])"),
            ));
        }
        if r.source.trim().is_empty() {
            return Err(ck.err(
                &format!("{base}.source"),
                "is empty: say where the band comes from (free text, e.g. an author and year)",
            ));
        }
        bands.push(ReferenceBand {
            key: base,
            quantity: quantity.to_string(),
            min,
            max,
            source: r.source.trim().to_string(),
        });
    }
    Ok(bands)
}
