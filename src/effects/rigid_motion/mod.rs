//! `rigid_motion` (a `[motion] kind = "rigid"` scene): every particle follows the rigid map
//! of its reference position, `x(t + dt) = c + R(w (t + dt)) (x0 - c) + v (t + dt)`, with the
//! velocity `v + w x (x - c - v t)` (`scene::RigidMotion::position`, `velocity_at`). Nothing deforms:
//! the density, masses and conductances of a pair stay what they were, only the pair's
//! orientation turns, so conduction in the moving body is the static body's (to round-off).
//!
//! f32 tolerance 1e-6 of the largest `|x|`: a rotation matrix from f32 sin/cos (a few ulp)
//! times `x0 - c`, plus `v t`; positions are stored in f32.

pub mod cpu;
pub mod gpu;

use super::{Decisions, Effect, When};
use crate::scene::ValidScene;

/// The pass's name (`--explain`, `--profile`, `calor check`), written once.
pub const NAME: &str = "rigid_motion";

pub static RIGID_MOTION: Effect = Effect {
    name: NAME,
    computes: "positions and velocities of the rigid map x(t) = c + R(w t)(x0 - c) + v t",
    reads: &["reference"],
    writes: &["position", "velocity"],
    tolerance: Some(|_| 1e-6),
    rule: rigid_motion_rule,
    cpu: cpu::build,
    gpu: Some(gpu::build),
};

fn rigid_motion_rule(scene: &ValidScene, _d: &Decisions) -> Vec<(When, String)> {
    match &scene.rigid_motion {
        Some(_) => vec![(
            When::EveryStep,
            "[motion] kind = \"rigid\": every particle to its rigid map at t + dt".into(),
        )],
        None => vec![],
    }
}
