//! The f64 twin of `stress_rate`, per particle.

use rayon::prelude::*;

use crate::effects::motion_fields::{MotionFields, MotionMaterial};
use crate::physics::mechanics::{
    jaumann_stress_rate, mat_from_rows, strain_rate_and_spin, sym_from6, sym_to6,
};
use crate::setup::State;

/// Writes `fields.ds_dt` from `fields.velocity_gradient` and `fields.stress`.
pub fn stress_rate(state: &State, fields: &mut MotionFields, materials: &[MotionMaterial]) {
    let (l, s) = (&fields.velocity_gradient, &fields.stress);
    fields
        .ds_dt
        .par_iter_mut()
        .enumerate()
        .for_each(|(i, out)| {
            let shear = materials[state.material[i] as usize].elastic.shear;
            let (eps_dot, omega) = strain_rate_and_spin(mat_from_rows(l[i]));
            *out = sym_to6(jaumann_stress_rate(sym_from6(s[i]), eps_dot, omega, shear));
        });
}

use crate::cpu::world::{CpuPass, CpuWorld, StepInfo};
use crate::effects::When;
use crate::scene::ValidScene;

struct Pass;

impl CpuPass for Pass {
    fn step(&mut self, w: &mut CpuWorld, _s: &StepInfo) -> Option<usize> {
        if let Some(m) = w.motion.as_mut() {
            m.stress_rate(&w.state);
        }
        None
    }
}

pub fn build(_scene: &ValidScene, _when: When) -> Box<dyn CpuPass> {
    Box::new(Pass)
}
