//! `integrate`: forward Euler on the temperatures of the particles no condition holds,
//! `T_i += dt P_i / (m_i c_i)` (eq 12's explicit step). CPU twin `cpu::integrate`, GPU twin
//! `gpu::integrate` + `shaders/integrate.wgsl`.

pub mod cpu;
pub mod gpu;

use super::{Decisions, Effect, When};
use crate::scene::ValidScene;

pub const NAME: &str = "integrate";

pub static INTEGRATE: Effect = Effect {
    name: NAME,
    computes: "T_i += dt P_i / (m_i c_i) on the particles no condition holds",
    reads: &["temperature", "power", "mass", "specific heat", "held"],
    writes: &["temperature"],
    // `calor check` compares the temperatures after N steps (4x the heat power's bound).
    tolerance: Some(|s| 4.0 * crate::effects::heat::power_tolerance(s)),
    rule,
    cpu: cpu::build,
    gpu: Some(gpu::build),
};

fn rule(scene: &ValidScene, _d: &Decisions) -> Vec<(When, String)> {
    // Without conduction only power conditions change a free particle's temperature.
    if !scene.conduction && scene.boundaries.iter().all(|b| b.kind.is_prescribed()) {
        return vec![];
    }
    vec![(
        When::EveryStep,
        "forward Euler on the particles no condition holds".into(),
    )]
}
