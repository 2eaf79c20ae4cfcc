//! The f64 twin of `thermal_expansion`, per particle.

use rayon::prelude::*;

use crate::effects::motion_fields::{MotionFields, MotionMaterial};
use crate::physics::mechanics::{sym_from6, thermal_expansion_work};
use crate::setup::State;

/// Brings `fields.theta` up to the current temperatures; returns the step's
/// `work_thermal_expansion` (`physics::mechanics::thermal_expansion_work` at the step's
/// densities and stresses and the new thermal strains).
pub fn thermal_expansion(
    state: &State,
    fields: &mut MotionFields,
    materials: &[MotionMaterial],
) -> f64 {
    let mut dtheta = vec![0.0; state.len()];
    fields
        .theta
        .par_iter_mut()
        .zip(fields.expansion_temperature.par_iter_mut())
        .zip(dtheta.par_iter_mut())
        .enumerate()
        .for_each(|(i, ((theta, t_e), d))| {
            if let Some(exp) = &materials[state.material[i] as usize].expansion {
                let t = state.temperature[i];
                *d = exp.log_stretch(*t_e, t);
                *theta += *d;
                *t_e = t;
            }
        });
    let f = &*fields;
    let work: Vec<f64> = (0..state.len())
        .into_par_iter()
        .map(|i| {
            if dtheta[i] == 0.0 {
                return 0.0;
            }
            let el = &materials[state.material[i] as usize].elastic;
            thermal_expansion_work(
                f.rest_volume(state, i),
                dtheta[i],
                sym_from6(f.stress[i]),
                f.pressure(state, materials, i),
                el.bulk,
                el.shear,
            )
        })
        .collect();
    work.iter().sum()
}

use crate::cpu::world::{CpuPass, CpuWorld, StepInfo};
use crate::effects::When;
use crate::scene::ValidScene;

struct Pass;

impl CpuPass for Pass {
    fn step(&mut self, w: &mut CpuWorld, _s: &StepInfo) -> Option<usize> {
        if let Some(m) = w.motion.as_mut() {
            m.thermal_expansion(&w.state);
        }
        None
    }
}

pub fn build(_scene: &ValidScene, _when: When) -> Box<dyn CpuPass> {
    Box::new(Pass)
}
