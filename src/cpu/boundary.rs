//! Boundary conditions and sources on the CPU (docs/physics.md, "Boundary conditions and
//! sources"); the formulas are `physics::boundary`'s.

use crate::physics::boundary::{convection_power, flux_power, radiation_power, source_power};
use crate::scene::{BoundaryKind, Material};
use crate::setup::{ParticleSet, State};

/// Holds the set at `value`; returns the energy this put in, `sum m c (T_new - T_old)`, and
/// its gross `sum |m c (T_new - T_old)|`.
pub fn prescribe(
    state: &mut State,
    materials: &[Material],
    set: &ParticleSet,
    value: f64,
) -> (f64, f64) {
    let mut e = 0.0;
    let mut gross = 0.0;
    for &i in &set.indices {
        let i = i as usize;
        let mc = state.mass[i] * materials[state.material[i] as usize].specific_heat;
        let de = mc * (value - state.temperature[i]);
        e += de;
        gross += de.abs();
        state.temperature[i] = value;
    }
    (e, gross)
}

/// Adds a power condition (flux, convection, radiation, source) at time `t` to `power` for
/// the particles no temperature condition holds; returns the total power it added and the
/// sum of its magnitudes per particle.
pub fn add_power(
    kind: &BoundaryKind,
    t: f64,
    state: &State,
    set: &ParticleSet,
    held: &[bool],
    power: &mut [f64],
) -> (f64, f64) {
    let mut total = 0.0;
    let mut gross = 0.0;
    for (k, &i) in set.indices.iter().enumerate() {
        let i = i as usize;
        if held[i] {
            continue;
        }
        let area = set.area[k];
        let ti = state.temperature[i];
        let p = match kind {
            BoundaryKind::Flux { q } => flux_power(q.eval(t), area),
            BoundaryKind::Convection { h, t_inf } => convection_power(*h, t_inf.eval(t), ti, area),
            BoundaryKind::Radiation {
                emissivity,
                t_inf,
                t_abs,
                stefan_boltzmann,
            } => radiation_power(
                *emissivity,
                *stefan_boltzmann,
                t_inf.eval(t),
                ti,
                *t_abs,
                area,
            ),
            BoundaryKind::Source { power } => source_power(power.eval(t), state.volume(i)),
            BoundaryKind::Temperature { .. } | BoundaryKind::LoadCurve { .. } => 0.0,
        };
        power[i] += p;
        total += p;
        gross += p.abs();
    }
    (total, gross)
}
