//! `rigid_wall` (issue 9; LS-DYNA `*RIGIDWALL_PLANAR`): after `integrate_velocity`'s kick
//! (and its velocity conditions), before `velocity_gradient`, every particle whose drift
//! would cross a `[[wall]]` plane gets the normal velocity that lands it on the plane, with
//! Coulomb friction on the tangential part (`physics::wall::RigidWall::contact`), so that no
//! particle ends a step behind a wall and the rates and the drift see the same velocity.
//! Walls apply in scene order. (XSPH's position correction is not constrained: with
//! `mechanics.xsph > 0` a contact particle may drift behind by that correction.)
//!
//! Books: `wall_impulse = sum m (v_after - v_before)` (the momentum the walls gave the body)
//! and `wall_work = sum m (v_after - v_before) . (v_after + v_n) / 2` (their work on it, at
//! the step's mean velocity, as for the velocity conditions), accumulated over the steps; `mechanical_energy_error` counts
//! `wall_work` with the other works.
//!
//! The WGSL twin (`gpu.rs`, `shaders/rigid_wall.wgsl`) applies the same map in f32, with
//! two-float books per particle.
//!
//! f32 tolerance the twin meets, 1e-6 of the field scale: a local map per particle (one
//! dot product, one projection, one scale), a few f32 roundings of `|x|` and `|v|` — the
//! rounding of the distance `d` to the plane enters the velocity as `eps32 |x| / dt`
//! (`tests/conformance_wall.rs` bounds it so: `1e-6 |v|max + 8 eps32 L / dt`).

pub mod cpu;
pub mod gpu;

use super::{Decisions, Effect, When};
use crate::scene::ValidScene;

/// The pass's name (`--explain`, `--profile`, `calor check`), written once.
pub const NAME: &str = "rigid_wall";

pub static RIGID_WALL: Effect = Effect {
    name: NAME,
    computes: "a drift that would cross a wall lands on it: v_n <- -d/dt, Coulomb friction on v_t",
    reads: &["position", "velocity", "acceleration", "mass"],
    writes: &["velocity"],
    tolerance: Some(|_| 1e-6),
    rule,
    cpu: cpu::build,
    gpu: Some(gpu::build),
};

fn rule(scene: &ValidScene, _d: &Decisions) -> Vec<(When, String)> {
    if scene.walls.is_empty() || scene.mechanics.is_none() {
        return vec![];
    }
    let walls: Vec<String> = scene
        .walls
        .iter()
        .map(|w| {
            if w.friction > 0.0 {
                format!("{} (friction {})", w.name, w.friction)
            } else {
                format!("{} (frictionless)", w.name)
            }
        })
        .collect();
    vec![(
        When::EveryStep,
        format!(
            "[[wall]] {}: no particle ends a step behind a wall",
            walls.join(", ")
        ),
    )]
}
