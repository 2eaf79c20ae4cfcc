//! `stress_rate` (contract "Passes" 5): the Hooke + Jaumann deviatoric stress rate
//! `ds_dt = 2G (eps_dot - tr(eps_dot)/3 I) + Omega S - S Omega`, `eps_dot = sym(L)`,
//! `Omega = skew(L)` (`physics::mechanics::jaumann_stress_rate`, PHYSICS.md "Elastic
//! solid"). Thermal strain is isotropic, so it has no deviator and enters only through the
//! pressure (`rho_T`): nothing to take off here.
//!
//! f32 tolerance 1e-5: a local formula (no neighbour sum), a few products and sums of f32
//! values per component: about 10 roundings of 6e-8 each, relative to the largest rate;
//! 1e-5 leaves room for the spin terms cancelling one another in a rotating stressed body.

pub mod cpu;
pub mod gpu;

use super::{Decisions, Effect, When};
use crate::scene::ValidScene;

/// The pass's name (`--explain`, `--profile`, `calor check`), written once.
pub const NAME: &str = "stress_rate";

pub static STRESS_RATE: Effect = Effect {
    name: NAME,
    computes: "dS/dt = 2G dev(eps_dot) + Omega S - S Omega (Hooke, Jaumann)",
    reads: &["velocity_gradient", "stress", "material"],
    writes: &["ds_dt"],
    tolerance: Some(|_| 1e-5),
    rule: stress_rate_rule,
    cpu: cpu::build,
    gpu: Some(gpu::build),
};

fn stress_rate_rule(scene: &ValidScene, _d: &Decisions) -> Vec<(When, String)> {
    match &scene.mechanics {
        Some(_) => vec![(
            When::EveryStep,
            "[mechanics]: Hooke's law with the Jaumann rate".into(),
        )],
        None => vec![],
    }
}
