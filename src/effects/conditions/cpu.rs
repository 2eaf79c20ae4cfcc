//! The CPU twins of the thermal conditions (the formulas are `cpu::boundary`'s).

use super::POWER;
use crate::cpu::boundary;
use crate::cpu::world::{CpuPass, CpuWorld, StepInfo};
use crate::effects::When;
use crate::scene::{BoundaryKind, ValidScene};

/// Adds the power of every condition the `K`-th power effect applies.
struct Power<const K: usize>;

impl<const K: usize> CpuPass for Power<K> {
    fn step(&mut self, w: &mut CpuWorld, s: &StepInfo) -> Option<usize> {
        let c = &mut w.conditions;
        for (b, kind) in c.kinds.iter().enumerate() {
            if POWER[K](kind) {
                let (p, gross) = boundary::add_power(
                    kind,
                    s.t,
                    &w.state,
                    &c.sets[b],
                    &c.held,
                    &mut w.thermal.power,
                );
                c.gained[b] += s.dt * p;
                c.gained_gross[b] += s.dt * gross;
            }
        }
        None
    }
}

pub fn power_pass<const K: usize>(_scene: &ValidScene, _when: When) -> Box<dyn CpuPass> {
    Box::new(Power::<K>)
}

/// Holds every prescribed set at its value at time `t`, booking the energy it takes.
pub fn prescribe(w: &mut CpuWorld, t: f64) {
    let c = &mut w.conditions;
    for (b, kind) in c.kinds.iter().enumerate() {
        if let BoundaryKind::Temperature { temperature } | BoundaryKind::LoadCurve { temperature } =
            kind
        {
            let (e, gross) =
                boundary::prescribe(&mut w.state, &w.materials, &c.sets[b], temperature.eval(t));
            c.energy_in[b] += e;
            c.gross[b] += gross;
        }
    }
}

struct Prescribed;

impl CpuPass for Prescribed {
    // The initial hold is part of the initial state, not heat put in.
    fn setup(&mut self, w: &mut CpuWorld) {
        prescribe(w, 0.0);
        let c = &mut w.conditions;
        c.energy_in.iter_mut().for_each(|e| *e = 0.0);
        c.gross.iter_mut().for_each(|e| *e = 0.0);
    }

    // Books into energy_in and gross directly: it runs after the integration, so the step
    // is good by then.
    fn step(&mut self, w: &mut CpuWorld, s: &StepInfo) -> Option<usize> {
        prescribe(w, s.t + s.dt);
        None
    }
}

pub fn prescribed(_scene: &ValidScene, _when: When) -> Box<dyn CpuPass> {
    Box::new(Prescribed)
}
