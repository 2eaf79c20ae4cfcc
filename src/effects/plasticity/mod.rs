//! `plasticity` (issue 9; contract s3 "Plasticity"; PHYSICS.md "Plasticity (J2) and
//! Johnson–Cook", "Plastic work to heat"): after `integrate_motion` has made the elastic
//! Jaumann update `S* = S_n + dt dS/dt`, the J2 radial return of each particle of a plastic
//! material (`physics::plasticity::radial_return`: bilinear isotropic hardening or
//! Johnson–Cook, softening read from the particle's own temperature `T_{n+1}`) brings `S*`
//! back onto the yield surface and adds `d ep` to the effective plastic strain
//! `plastic_strain`; `plastic_strain_rate = d ep / dt`.
//!
//! Plastic work to heat (seed eq 13, `c dT/dt += fwork eqheat S : ep_rate / rho`) as part of
//! the same pass, operator-split after the heat passes: `T += fwork eqheat sigma_y d ep /
//! (rho c)` (`physics::plasticity::plastic_heating`) on the particles of a plastic material
//! with a specific heat (the scene has a thermal field for them) that no temperature
//! condition holds. Books: `plastic_work = sum V sigma_y d ep` over the steps and the heat
//! `sum m c dT` it gave, equal to `fwork eqheat` times the work on the heated particles to
//! round-off. Conduction still runs only when `heat.conduction` asks for it.
//!
//! The WGSL twin (`gpu.rs`, `shaders/plasticity.wgsl`) mirrors the return in f32 (the
//! Johnson–Cook solve with an f32 stopping rule and iteration cap), keeps `ep` as a two-float
//! and adds the heat to the two-float temperature.
//!
//! f32 tolerance the twin meets, 1e-5 of the largest `|S|` (and of the largest `d ep`):
//! a local formula, no neighbour sum; the von Mises norm and the scale `sigma_y / J` are a
//! dozen f32 roundings (6e-8 each), and the Johnson–Cook solve stops at the f32 residual,
//! whose slope `3G + d sigma_y / d ep` turns it into a relative `d ep` error of the same order.

pub mod cpu;
pub mod gpu;

use super::{Decisions, Effect, When};
use crate::physics::plasticity::Hardening;
use crate::scene::ValidScene;

/// The pass's name (`--explain`, `--profile`, `calor check`), written once.
pub const NAME: &str = "plasticity";

pub static PLASTICITY: Effect = Effect {
    name: NAME,
    computes: "J2 radial return onto sigma_y(ep, ep_rate, T); ep += d ep; T += fwork eqheat sigma_y d ep / (rho c)",
    reads: &[
        "stress",
        "plastic_strain",
        "temperature",
        "density",
        "mass",
        "material",
    ],
    writes: &[
        "stress",
        "plastic_strain",
        "plastic_strain_rate",
        "temperature",
    ],
    tolerance: Some(|_| 1e-5),
    rule,
    cpu: cpu::build,
    gpu: Some(gpu::build),
};

fn rule(scene: &ValidScene, _d: &Decisions) -> Vec<(When, String)> {
    if !scene.plastic() {
        return vec![];
    }
    let laws: Vec<String> = scene
        .materials
        .iter()
        .filter_map(|m| {
            let law = match m.plasticity? {
                Hardening::Bilinear { .. } => "bilinear",
                Hardening::JohnsonCook(_) => "Johnson-Cook",
            };
            Some(format!("{} {law}", m.name))
        })
        .collect();
    let heated = scene.plastic_heating();
    let heat = if heated.is_empty() {
        if scene.fwork * scene.eqheat == 0.0 {
            "heat.fwork * heat.eqheat = 0: plastic work does not heat".to_string()
        } else {
            "no plastic material has a specific heat: plastic work is booked, not heated".into()
        }
    } else {
        format!(
            "plastic work heats {} (fwork {} x eqheat {}){}",
            heated.join(", "),
            scene.fwork,
            scene.eqheat,
            if scene.conduction {
                ""
            } else {
                "; adiabatic: heat.conduction = false"
            }
        )
    };
    vec![(
        When::EveryStep,
        format!(
            "plastic materials ({}): radial return after the elastic update; {heat}",
            laws.join(", ")
        ),
    )]
}
