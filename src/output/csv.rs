//! `final.csv` (one row per particle), `probes.csv` and `energy.csv` (one row per output time).

use std::path::Path;

use super::write_atomic;
use crate::error::Result;
use crate::setup::State;
use crate::snapshot::Snapshot;

/// Header `id,x,y,z,temperature,material,dx`; `id` is the particle's index in scene order and
/// `x,y,z` where the snapshot has it. A scene whose particles move adds
/// `vx,vy,vz,ux,uy,uz,density,pressure,von_mises` (velocity, displacement `x - x0`, density,
/// pressure positive in compression, von Mises stress of the deviator); a scene with a
/// plastic material then adds [`PLASTIC_COLUMNS`] (effective plastic strain and its rate).
pub fn write_particles(path: &Path, state: &State, snap: &Snapshot) -> Result<()> {
    write_atomic(path, |w| {
        write!(w, "id,x,y,z,temperature,material,dx")?;
        if snap.motion.is_some() {
            write!(w, ",{}", MOTION_COLUMNS.join(","))?;
        }
        if snap.motion.as_ref().is_some_and(|m| m.plastic.is_some()) {
            write!(w, ",{}", PLASTIC_COLUMNS.join(","))?;
        }
        writeln!(w)?;
        for (i, (p, t)) in snap.position.iter().zip(&snap.temperature).enumerate() {
            write!(
                w,
                "{i},{},{},{},{},{},{}",
                p[0], p[1], p[2], t, state.material[i], state.spacing[i]
            )?;
            if let Some(m) = &snap.motion {
                let (v, u) = (m.velocity[i], m.displacement[i]);
                write!(
                    w,
                    ",{},{},{},{},{},{},{},{},{}",
                    v[0], v[1], v[2], u[0], u[1], u[2], m.density[i], m.pressure[i], m.von_mises[i]
                )?;
                if let Some(p) = &m.plastic {
                    write!(w, ",{},{}", p.plastic_strain[i], p.plastic_strain_rate[i])?;
                }
            }
            writeln!(w)?;
        }
        Ok(())
    })
}

/// The columns `final.csv` adds after `dx` for a scene whose particles move.
pub const MOTION_COLUMNS: [&str; 9] = [
    "vx",
    "vy",
    "vz",
    "ux",
    "uy",
    "uz",
    "density",
    "pressure",
    "von_mises",
];

/// The columns `final.csv` adds after [`MOTION_COLUMNS`] for a scene with a plastic material.
pub const PLASTIC_COLUMNS: [&str; 2] = ["plastic_strain", "plastic_strain_rate"];

/// The plastic books' `energy.csv` columns, after [`MECHANICAL_COLUMNS`].
pub const PLASTIC_BOOK_COLUMNS: [&str; 2] = ["plastic_work", "plastic_heat"];

/// The rigid walls' `energy.csv` columns, after the plastic ones (or the mechanical ones).
pub const WALL_BOOK_COLUMNS: [&str; 4] = [
    "wall_work",
    "wall_impulse_x",
    "wall_impulse_y",
    "wall_impulse_z",
];

/// Header `time,<probe name>,...`.
pub fn write_probes(path: &Path, names: &[String], rows: &[(f64, Vec<f64>)]) -> Result<()> {
    write_table(path, names, rows)
}

/// `energy.csv`: header `time,thermal_energy,<cond>_heat_in,<cond>_heat_rate,...`, `<cond>`
/// each condition's `energy_column` (`bc0_temperature`); with `mechanical` (a scene whose
/// particles move) then [`MECHANICAL_COLUMNS`], and with `plastic` (a plastic material) then
/// [`PLASTIC_BOOK_COLUMNS`], and with `walls` (a scene with `[[wall]]`) then
/// [`WALL_BOOK_COLUMNS`]. One row at t = 0 and one per output time.
pub fn write_energy(
    path: &Path,
    conditions: &[String],
    mechanical: bool,
    plastic: bool,
    walls: bool,
    rows: &[(f64, Vec<f64>)],
) -> Result<()> {
    let mut names = vec!["thermal_energy".to_string()];
    for c in conditions {
        names.push(format!("{c}_heat_in"));
        names.push(format!("{c}_heat_rate"));
    }
    if mechanical {
        names.extend(MECHANICAL_COLUMNS.iter().map(|c| c.to_string()));
    }
    if plastic {
        names.extend(PLASTIC_BOOK_COLUMNS.iter().map(|c| c.to_string()));
    }
    if walls {
        names.extend(WALL_BOOK_COLUMNS.iter().map(|c| c.to_string()));
    }
    write_table(path, &names, rows)
}

/// The mechanical books' `energy.csv` columns, after the thermal ones.
pub const MECHANICAL_COLUMNS: [&str; 7] = [
    "kinetic_energy",
    "strain_energy",
    "viscous_dissipation",
    "work_gravity",
    "work_velocity_conditions",
    "work_thermal_expansion",
    "mechanical_energy_error",
];

/// Header `time,<names>`, one row per entry.
fn write_table(path: &Path, names: &[String], rows: &[(f64, Vec<f64>)]) -> Result<()> {
    write_atomic(path, |w| {
        write!(w, "time")?;
        for n in names {
            write!(w, ",{n}")?;
        }
        writeln!(w)?;
        for (t, values) in rows {
            write!(w, "{t}")?;
            for v in values {
                write!(w, ",{v}")?;
            }
            writeln!(w)?;
        }
        Ok(())
    })
}

/// A parsed particle CSV (as `final.csv` writes it): positions and temperatures.
#[derive(Clone, Debug, Default)]
pub struct ParticleTable {
    pub position: Vec<[f64; 3]>,
    pub temperature: Vec<f64>,
    pub spacing: Vec<f64>,
    /// The motion fields, when the file has them (a scene whose particles move).
    pub motion: Option<crate::snapshot::Motion>,
}

impl ParticleTable {
    /// The values an image of `field` draws (vectors by magnitude); `None` when the file
    /// lacks the field.
    pub fn field(&self, field: crate::snapshot::FieldName) -> Option<Vec<f64>> {
        match field {
            crate::snapshot::FieldName::Temperature => Some(self.temperature.clone()),
            _ => self.motion.as_ref()?.scalar(field).map(|v| v.into_owned()),
        }
    }
}

/// Read a `final.csv`: needs the columns `x,y,z,temperature`; `dx` is optional.
pub fn read_particles(path: &Path) -> crate::error::Result<ParticleTable> {
    use crate::error::Error;
    let bad = |message: String| Error::Input {
        file: path.display().to_string(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or_else(|| bad("empty file".into()))?
        .split(',')
        .map(str::trim)
        .collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let (x, y, z, t) = match (col("x"), col("y"), col("z"), col("temperature")) {
        (Some(x), Some(y), Some(z), Some(t)) => (x, y, z, t),
        _ => return Err(bad("needs the columns x, y, z and temperature".into())),
    };
    let dx = col("dx");
    let motion: Option<Vec<usize>> = MOTION_COLUMNS.iter().map(|c| col(c)).collect();
    let plastic: Option<Vec<usize>> = PLASTIC_COLUMNS.iter().map(|c| col(c)).collect();
    let mut p = crate::snapshot::Plastic::default();
    let mut table = ParticleTable::default();
    let mut m = crate::snapshot::Motion::default();
    for (n, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        let num = |c: usize| -> crate::error::Result<f64> {
            let v: f64 = f
                .get(c)
                .and_then(|s| s.trim().parse().ok())
                .ok_or_else(|| {
                    bad(format!(
                        "line {}: column {} is not a number",
                        n + 2,
                        header[c]
                    ))
                })?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(bad(format!(
                    "line {}: column {} is not finite",
                    n + 2,
                    header[c]
                )))
            }
        };
        table.position.push([num(x)?, num(y)?, num(z)?]);
        table.temperature.push(num(t)?);
        table.spacing.push(match dx {
            Some(c) => num(c)?,
            None => 0.0,
        });
        if let Some(c) = &motion {
            let v: Vec<f64> = c
                .iter()
                .map(|&k| num(k))
                .collect::<crate::error::Result<_>>()?;
            m.velocity.push([v[0], v[1], v[2]]);
            m.displacement.push([v[3], v[4], v[5]]);
            m.density.push(v[6]);
            m.pressure.push(v[7]);
            m.von_mises.push(v[8]);
        }
        if let Some(c) = &plastic {
            p.plastic_strain.push(num(c[0])?);
            p.plastic_strain_rate.push(num(c[1])?);
        }
    }
    if plastic.is_some() {
        m.plastic = Some(p);
    }
    if motion.is_some() {
        table.motion = Some(m);
    }
    if table.position.is_empty() {
        return Err(bad("holds no particle".into()));
    }
    Ok(table)
}
