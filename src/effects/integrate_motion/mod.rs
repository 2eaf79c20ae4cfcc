//! `integrate_velocity` and `integrate_motion`: symplectic Euler, kick then drift.
//!
//! The contract's order (all rates from state n, then `v`, `x`, `rho`, `S` together) is
//! forward Euler for the pair (v; rho, S): an undamped elastic body gains energy by
//! `(omega dt)^2` per step and its shortest modes blow up within ~100 steps at `c_cfl = 0.3`
//! (measured on a free cube: energy 1.87 to 2.2 in 20 steps, NaN by step 285). So a step is
//! `force` (state n) -> `integrate_velocity`: `v_{n+1} = v_n + dt a_n`, then the velocity
//! conditions in scene order (a fixed axis set to 0, a prescribed axis to
//! `curve(t + dt)`), booking the work of gravity and of the conditions (contract "Energy
//! books") -> `velocity_gradient` and `stress_rate` of `v_{n+1}` at `x_n` ->
//! `integrate_motion`: `x += dt (v_{n+1} + xsph correction)`, the XSPH correction
//! `epsilon_x sum_j (m_j / rho_ij) (v_j - v_i) W_ij` of the new velocities
//! (`physics::mechanics::xsph_pair`; zero on constrained axes, so a fixed axis never moves
//! and a prescribed one moves exactly with its curve), `rho += dt drho_dt` (continuity),
//! `S += dt ds_dt`. Stable up to `omega dt < 2`; energy error first order in dt and bounded.
//!
//! f32 tolerance 1e-6: one multiply-add per component from the same rates; positions are
//! kept in f32 whose rounding is 6e-8 of `|x|`, and `|x|` may be a few times the body's
//! scale (the field's scale here): 1e-6 covers the last bits of `x + dt v` over a step.

pub mod cpu;
pub mod gpu;

use super::{Decisions, Effect, When};
use crate::scene::ValidScene;

/// The passes' names (`--explain`, `--profile`, `calor check`), written once.
pub const VELOCITY_NAME: &str = "integrate_velocity";
pub const NAME: &str = "integrate_motion";

pub static INTEGRATE_VELOCITY: Effect = Effect {
    name: VELOCITY_NAME,
    computes: "v += dt a, then the velocity conditions at t + dt",
    reads: &["acceleration", "velocity", "mass"],
    writes: &["velocity"],
    tolerance: Some(|_| 1e-6),
    rule: integrate_velocity_rule,
    cpu: cpu::build_velocity,
    gpu: Some(gpu::build_velocity),
};

fn integrate_velocity_rule(scene: &ValidScene, _d: &Decisions) -> Vec<(When, String)> {
    match &scene.mechanics {
        Some(_) => vec![(
            When::EveryStep,
            "[mechanics]: symplectic Euler's kick, v_{n+1} = v_n + dt a_n; [[velocity]] conditions"
                .into(),
        )],
        None => vec![],
    }
}

pub static INTEGRATE_MOTION: Effect = Effect {
    name: NAME,
    computes: "x += dt (v + XSPH), rho += dt drho/dt, S += dt dS/dt; the domain check",
    reads: &[
        "velocity", "drho_dt", "ds_dt", "position", "mass", "density", "h",
    ],
    writes: &["position", "density", "stress"],
    tolerance: Some(|_| 1e-6),
    rule: integrate_motion_rule,
    cpu: cpu::build,
    gpu: Some(gpu::build),
};

fn integrate_motion_rule(scene: &ValidScene, _d: &Decisions) -> Vec<(When, String)> {
    match &scene.mechanics {
        Some(_) => vec![(
            When::EveryStep,
            "[mechanics]: symplectic Euler's drift with the new velocities".into(),
        )],
        None => vec![],
    }
}
