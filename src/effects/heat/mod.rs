//! Conduction, seed eq 11 (docs/physics.md): `conductances` (the pair weights, stored once
//! when `heat.form` says so) and `heat_exchange` (`P_i = sum_j g_ij (T_j - T_i)`). CPU twin
//! `cpu::heat`, GPU twin `gpu::heat` + `shaders/heat.wgsl`.

pub mod cpu;
pub mod gpu;

use super::{Decisions, Effect, When, EPS32};
use crate::scene::ValidScene;
use crate::setup::State;

pub const CONDUCTANCES_NAME: &str = "conductances";
pub const HEAT_EXCHANGE_NAME: &str = "heat_exchange";

pub static CONDUCTANCES: Effect = Effect {
    name: CONDUCTANCES_NAME,
    computes: "pair conductances g_ij of eq 11, stored once (heat.form = \"precomputed\")",
    reads: &["position", "h", "volume", "conductivity", "mirror planes"],
    writes: &["pair conductances"],
    tolerance: Some(power_tolerance),
    rule: conductances_rule,
    cpu: cpu::conductances,
    // Built on the device while the backend builds its buffers.
    gpu: None,
};

pub static HEAT_EXCHANGE: Effect = Effect {
    name: HEAT_EXCHANGE_NAME,
    computes: "P_i = m_i c_i dT_i/dt = sum_j g_ij (T_j - T_i) (eq 11)",
    reads: &[
        "temperature",
        "pair conductances or position, h, volume, conductivity",
    ],
    writes: &["power", "heat books of held sets"],
    tolerance: Some(power_tolerance),
    rule: exchange_rule,
    cpu: cpu::exchange,
    gpu: Some(gpu::exchange),
};

fn conductances_rule(scene: &ValidScene, d: &Decisions) -> Vec<(When, String)> {
    if d.precomputed && scene.conduction {
        vec![(When::Setup, d.precomputed_why.clone())]
    } else {
        vec![]
    }
}

fn exchange_rule(scene: &ValidScene, d: &Decisions) -> Vec<(When, String)> {
    if !scene.conduction {
        return vec![];
    }
    vec![(
        When::EveryStep,
        format!(
            "eq 11 ({} Laplacian), {} kernel, h = {} dx, {} mean conductivity, eta = {} h; {}",
            scene.laplacian.name(),
            scene.kernel.name(),
            scene.h_over_dx,
            scene.conductivity_mean.name(),
            scene.eta_over_h,
            if d.precomputed {
                "from the stored pair weights"
            } else {
                d.precomputed_why.as_str()
            }
        ),
    )]
}

/// Relative error f32 positions put into a pair's r^2: coordinates are stored relative to
/// the grid origin, so each carries up to `EPS32 * extent` absolute error, and
/// `r^2 = |x_i - x_j|^2` over the smallest spacing magnifies that by `2 extent / dx`.
pub fn position_error(state: &State) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in &state.position {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let dx = state.spacing.iter().cloned().fold(f64::INFINITY, f64::min);
    let extent = (0..3).map(|a| hi[a] - lo[a]).fold(0.0, f64::max);
    if state.is_empty() || extent <= 0.0 {
        return 0.0;
    }
    2.0 * EPS32 * extent / dx
}

/// Tolerance of the heat exchange power relative to `max_i sum_j |g_ij (T_j - T_i)|`: the
/// pair conductance in f32 carries the position error above (through r^2 and F(r), at most
/// twice) plus about 20 rounded operations (kernel, mean, volumes: 32 EPS32 with margin),
/// and the f32 sum over up to ~100 neighbours adds 100 EPS32 of the summed magnitudes.
pub fn power_tolerance(state: &State) -> f64 {
    4.0 * position_error(state) + 132.0 * EPS32
}
