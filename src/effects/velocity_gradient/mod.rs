//! `velocity_gradient` (contract "Passes" 4; run after `integrate_velocity`, on the new
//! velocities at the step's starting positions: `integrate_motion/mod.rs`): the velocity
//! gradient of every particle and, for continuity density, its density rate.
//!
//! - `L_i = sum_j V_j (v_j - v_i) (x) grad_i W_ij`, `V_j = m_j / rho_j`
//!   (`physics::mechanics::velocity_gradient_pair`), times `M_i^-1`,
//!   `M_i = sum_j V_j (x_j - x_i) (x) grad_i W_ij` (`correction_moment_pair`) when
//!   `gradient = "corrected"`; a particle whose `|det M_i|` is below
//!   `CORRECTION_DET_FRACTION` of the full lattice's keeps the plain `L_i`. `M_i^-1` is the
//!   field `correction`, which `force` stores at the same positions earlier in the step
//!   (`cpu::gradient_correction`), so the force and the gradient use the same bits.
//! - Continuity: `drho_dt_i = sum_j m_j v_ij . grad_i W_ij` (seed eq 6,
//!   `continuity_pair`) with the standard gradient, `-rho_i tr(L_i)` with the corrected one
//!   (exact for a uniform expansion). Summation density has no rate (zero).
//!
//! Pair smoothing length `(h_i + h_j) / 2`, as in the heat operator.
//!
//! f32 tolerance 1e-3: a pair's `x_ij` loses `eps_f32 |x| / |x_ij|` of its bits (1.2e-7
//! times up to ~100 spacings across a 1e6-particle body, 1.2e-5), the sum of ~60 terms
//! cancels about one digit for a near-uniform field, and the corrected form multiplies by
//! `M^-1` (diagonal about 0.5-0.8 on a face or corner, so its inverse at most doubles the
//! error): ~5e-4, rounded up. The conformance test measures it.

pub mod cpu;
pub mod gpu;

use super::{Decisions, Effect, When};
use crate::scene::ValidScene;

/// The pass's name (`--explain`, `--profile`, `calor check`), written once.
pub const NAME: &str = "velocity_gradient";

pub static VELOCITY_GRADIENT: Effect = Effect {
    name: NAME,
    computes: "L_i = sum_j V_j (v_j - v_i) (x) grad W_ij (times M_i^-1 when corrected) and drho/dt",
    reads: &["position", "velocity", "mass", "density", "h", "correction"],
    writes: &["velocity_gradient", "drho_dt"],
    tolerance: Some(|_| 1e-3),
    rule: velocity_gradient_rule,
    cpu: cpu::build,
    gpu: Some(gpu::build),
};

fn velocity_gradient_rule(scene: &ValidScene, _d: &Decisions) -> Vec<(When, String)> {
    match &scene.mechanics {
        Some(_) => vec![(
            When::EveryStep,
            format!(
                "[mechanics]: gradient = \"{}\" of the new velocities at the step's positions",
                match scene.mechanics.as_ref().map(|m| m.gradient) {
                    Some(crate::scene::VelocityGradient::Standard) => "standard",
                    _ => "corrected",
                }
            ),
        )],
        None => vec![],
    }
}
