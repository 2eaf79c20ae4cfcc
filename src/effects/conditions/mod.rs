//! Thermal conditions (docs/physics.md, "Boundary conditions and sources"; the formulas are
//! `physics::boundary`'s): `prescribed_temperature` holds sets at `T(t)`; `flux_boundary`,
//! `convection_boundary`, `radiation_boundary` and `volumetric_source` add power. CPU twin
//! `cpu::boundary`, GPU twin `gpu::boundary` + `shaders/boundary.wgsl`.

pub mod cpu;
pub mod gpu;

use super::{Decisions, Effect, When, EPS32};
use crate::scene::{BoundaryKind, ValidScene};

/// The conditions of `scene` a pass applies, as `--explain` lists them.
fn users(scene: &ValidScene, applies: fn(&BoundaryKind) -> bool) -> Vec<String> {
    scene
        .boundaries
        .iter()
        .filter(|b| applies(&b.kind))
        .map(|b| format!("{} ({})", b.key, b.name))
        .collect()
}

fn every_step_if_used(
    scene: &ValidScene,
    applies: fn(&BoundaryKind) -> bool,
) -> Vec<(When, String)> {
    let u = users(scene, applies);
    if u.is_empty() {
        vec![]
    } else {
        vec![(When::EveryStep, u.join(", "))]
    }
}

pub fn is_flux(k: &BoundaryKind) -> bool {
    matches!(k, BoundaryKind::Flux { .. })
}
pub fn is_convection(k: &BoundaryKind) -> bool {
    matches!(k, BoundaryKind::Convection { .. })
}
pub fn is_radiation(k: &BoundaryKind) -> bool {
    matches!(k, BoundaryKind::Radiation { .. })
}
pub fn is_source(k: &BoundaryKind) -> bool {
    matches!(k, BoundaryKind::Source { .. })
}
pub fn is_prescribed(k: &BoundaryKind) -> bool {
    k.is_prescribed()
}

/// The every-step pass that applies a power condition (none for prescribed ones).
pub fn applying(kind: &BoundaryKind) -> Option<&'static Effect> {
    [&FLUX, &CONVECTION, &RADIATION, &SOURCE]
        .into_iter()
        .zip([is_flux, is_convection, is_radiation, is_source])
        .find(|(_, applies)| applies(kind))
        .map(|(e, _)| e)
}

// Tolerances, of the condition's scale in `calor check`: flux and source are one or two f32
// products of f32-rounded inputs (4 EPS32 of max |P|, doubled); convection and radiation
// difference the ambient and particle temperature, so their scale is the magnitude of the
// terms before cancelling (`h max|T| A`, `eps sigma max|T + T_abs|^4 A`), and the factored
// fourth powers add about 8 roundings.

pub static FLUX: Effect = Effect {
    name: "flux_boundary",
    computes: "m c dT/dt += q(t) A_i on the set (*BOUNDARY_FLUX)",
    reads: &["area shares"],
    writes: &["power", "heat books"],
    tolerance: Some(|_| 8.0 * EPS32),
    rule: |s, _: &Decisions| every_step_if_used(s, is_flux),
    cpu: cpu::power_pass::<0>,
    gpu: Some(gpu::power_pass::<0>),
};

pub static CONVECTION: Effect = Effect {
    name: "convection_boundary",
    computes: "m c dT/dt += h_c (T_inf(t) - T_i) A_i on the set",
    reads: &["temperature", "area shares"],
    writes: &["power", "heat books"],
    tolerance: Some(|_| 16.0 * EPS32),
    rule: |s, _: &Decisions| every_step_if_used(s, is_convection),
    cpu: cpu::power_pass::<1>,
    gpu: Some(gpu::power_pass::<1>),
};

pub static RADIATION: Effect = Effect {
    name: "radiation_boundary",
    computes: "m c dT/dt += eps sigma ((T_inf + T_abs)^4 - (T_i + T_abs)^4) A_i on the set",
    reads: &["temperature", "area shares"],
    writes: &["power", "heat books"],
    tolerance: Some(|_| 64.0 * EPS32),
    rule: |s, _: &Decisions| every_step_if_used(s, is_radiation),
    cpu: cpu::power_pass::<2>,
    gpu: Some(gpu::power_pass::<2>),
};

pub static SOURCE: Effect = Effect {
    name: "volumetric_source",
    computes: "m c dT/dt += Q(t) V_i on the set",
    reads: &["volume"],
    writes: &["power", "heat books"],
    tolerance: Some(|_| 8.0 * EPS32),
    rule: |s, _: &Decisions| every_step_if_used(s, is_source),
    cpu: cpu::power_pass::<3>,
    gpu: Some(gpu::power_pass::<3>),
};

/// The power effects in the order of `power_pass`'s index.
pub const POWER: [fn(&BoundaryKind) -> bool; 4] = [is_flux, is_convection, is_radiation, is_source];

pub static PRESCRIBED_TEMPERATURE: Effect = Effect {
    name: "prescribed_temperature",
    computes:
        "hold sets at T(t) (*BOUNDARY_TEMPERATURE, *LOAD_THERMAL_LOAD_CURVE), booking the heat",
    reads: &["temperature"],
    writes: &["temperature", "heat books"],
    // A prescribed value is one f32 rounding (two-float: exact to ~1e-14).
    tolerance: Some(|_| 2.0 * EPS32),
    rule: prescribed_rule,
    cpu: cpu::prescribed,
    gpu: Some(gpu::prescribed),
};

fn prescribed_rule(scene: &ValidScene, _d: &Decisions) -> Vec<(When, String)> {
    let u = users(scene, is_prescribed);
    if u.is_empty() {
        return vec![];
    }
    vec![
        (When::Setup, format!("hold at T(0): {}", u.join(", "))),
        (
            When::EveryStep,
            format!("hold at T(t + dt): {}", u.join(", ")),
        ),
    ]
}
