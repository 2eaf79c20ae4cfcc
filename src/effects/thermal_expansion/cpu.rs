//! The f64 twin of `thermal_expansion`, per particle.

use rayon::prelude::*;

use crate::effects::motion_fields::{MotionFields, MotionMaterial};
use crate::setup::State;

/// Brings `fields.theta` up to the current temperatures.
pub fn thermal_expansion(state: &State, fields: &mut MotionFields, materials: &[MotionMaterial]) {
    fields
        .theta
        .par_iter_mut()
        .zip(fields.expansion_temperature.par_iter_mut())
        .enumerate()
        .for_each(|(i, (theta, t_e))| {
            if let Some(exp) = &materials[state.material[i] as usize].expansion {
                let t = state.temperature[i];
                *theta += exp.log_stretch(*t_e, t);
                *t_e = t;
            }
        });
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
