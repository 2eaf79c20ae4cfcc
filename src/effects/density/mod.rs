//! `density`: the rest density `m / rho = dx^3`, or summation `rho = sum m W` (CPU
//! `cpu::density`, GPU `gpu::density`), set once for particles that never move.

pub mod cpu;

use super::{Decisions, Effect, When};
use crate::scene::{DensityMode, ValidScene};

pub const NAME: &str = "density";

pub static DENSITY: Effect = Effect {
    name: NAME,
    computes: "rho = sum_j m_j W_ij (summation), or the rest density",
    reads: &["position", "h", "mass"],
    writes: &["density"],
    // Of max rho. Rest densities are f32 roundings (EPS32); a summation adds the f32 kernel
    // (~16 EPS32) and a sum of <= ~100 positive terms (100 EPS32 relative).
    tolerance: Some(|_| 128.0 * super::EPS32),
    rule,
    cpu: cpu::build,
    // Summed on the device while the backend builds its buffers.
    gpu: None,
};

fn rule(scene: &ValidScene, _d: &Decisions) -> Vec<(When, String)> {
    vec![(
        When::Setup,
        match scene.density {
            DensityMode::Rest => {
                "sph.density = \"rest\": m/rho stays the particle volume dx^3 (docs/physics.md), set once"
                    .into()
            }
            DensityMode::Summation => {
                "sph.density = \"summation\": rho = sum m W, once, since particles do not move".into()
            }
        },
    )]
}
