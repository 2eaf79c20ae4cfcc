//! `thermal_expansion` (contract "Passes" 3; LS-DYNA's `*MAT_ADD_THERMAL_EXPANSION`,
//! PHYSICS.md "Thermo-mechanical coupling"): after the heat passes produced `T_{n+1}`,
//! `theta += MULT integral_{T_e}^{T_{n+1}} alpha dT` (exact for the piecewise-linear curve:
//! `ThermalExpansion::log_stretch`) and `T_e = T_{n+1}`. Particles of a material without
//! `expansion` keep `theta = 0`. The pressure then reads `rho_T = rho0 exp(-3 theta)`.
//!
//! f32 tolerance 1e-6 of `max |theta|`: `theta` accumulates one small increment per step;
//! with a constant alpha the sum telescopes to `MULT alpha (T - T0)` whatever the steps, and
//! the f32 increments round to 6e-8 each; over 1e4 steps of a ramp random-walk rounding
//! stays near 6e-6 of a single increment's share, below 1e-6 of the total.

pub mod cpu;
pub mod gpu;

use super::{Decisions, Effect, When};
use crate::scene::ValidScene;

/// The pass's name (`--explain`, `--profile`, `calor check`), written once.
pub const NAME: &str = "thermal_expansion";

pub static THERMAL_EXPANSION: Effect = Effect {
    name: NAME,
    computes: "theta += MULT integral alpha dT from the last temperature to the new one",
    reads: &["temperature", "expansion_temperature", "material"],
    writes: &["theta", "expansion_temperature"],
    tolerance: Some(|_| 1e-6),
    rule: thermal_expansion_rule,
    cpu: cpu::build,
    gpu: Some(gpu::build),
};

fn thermal_expansion_rule(scene: &ValidScene, _d: &Decisions) -> Vec<(When, String)> {
    let expands: Vec<&str> = scene
        .materials
        .iter()
        .filter(|m| m.expansion.is_some())
        .map(|m| m.name.as_str())
        .collect();
    if scene.mechanics.is_none() || expands.is_empty() {
        return vec![];
    }
    vec![(
        When::EveryStep,
        format!(
            "materials with expansion ({}): thermal log strain up to the new temperatures",
            expands.join(", ")
        ),
    )]
}
