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

fn rule(scene: &ValidScene, _d: &Decisions) -> Vec<(When, String)> {
    if scene.moves() {
        return vec![
            (When::Setup, "cells and neighbour lists of the initial positions".into()),
            (
                When::EveryStep,
                "particles move: cells (over where the particles are) and lists rebuilt from the current positions".into(),
            ),
        ];
    }
    vec![(
        When::Setup,
        "particles never move (conduction only): cells and neighbour lists are built once".into(),
    )]
}
