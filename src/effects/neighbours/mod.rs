//! `neighbours`: the cell sort and the neighbour lists (CPU `cpu::neighbours`, GPU
//! `gpu::cell_sort`). Particles that never move are sorted once, before the first step.

pub mod cpu;
pub mod gpu;

use super::{Decisions, Effect, When};
use crate::scene::ValidScene;

/// The pass's name.
pub const NAME: &str = "neighbours";

pub static NEIGHBOURS: Effect = Effect {
    name: NAME,
    computes: "cell-list sort and the neighbours within 2h of each particle",
    reads: &["position", "h"],
    writes: &["cell order", "neighbour lists"],
    // The order and the lists are integers: CPU and GPU agree exactly (tests/conformance.rs).
    tolerance: Some(|_| 0.0),
    rule,
    cpu: cpu::build,
    // Static particles: the GPU sorts once while it builds its buffers (`GpuBackend::new`);
    // moving ones re-sort every step with this twin.
    gpu: Some(gpu::build),
};

/// The neighbour lists' skin in units of the smallest particle spacing:
/// `mechanics.neighbour_skin` (rigid `[motion]`: its default); 0 when nothing moves.
pub fn skin_in_dx(scene: &ValidScene) -> f64 {
    if !scene.moves() {
        return 0.0;
    }
    scene
        .mechanics
        .as_ref()
        .map_or(crate::scene::mechanics::DEFAULT_NEIGHBOUR_SKIN, |m| {
            m.neighbour_skin
        })
}

fn rule(scene: &ValidScene, _d: &Decisions) -> Vec<(When, String)> {
    if scene.moves() {
        let every = if skin_in_dx(scene) > 0.0 {
            format!(
                "particles move: lists within the support taken every step from candidates within support + a skin of {} dx; the candidates rebuilt (cell sort over where the particles are) when a particle has moved more than half the skin",
                skin_in_dx(scene)
            )
        } else {
            "particles move: cells (over where the particles are) and lists rebuilt from the current positions (neighbour_skin = 0)".into()
        };
        return vec![
            (
                When::Setup,
                "cells and neighbour lists of the initial positions".into(),
            ),
            (When::EveryStep, every),
        ];
    }
    vec![(
        When::Setup,
        "particles never move (conduction only): cells and neighbour lists are built once".into(),
    )]
}
