//! The f64 twin of `rigid_motion`: the rigid map of `scene::RigidMotion` (its formula,
//! `x(t) = c + R(w t) (x0 - c) + v t`, lives there once).

use rayon::prelude::*;

use crate::effects::motion_fields::MotionFields;
use crate::scene::RigidMotion;
use crate::setup::State;

/// Positions and velocities at time `t`.
pub fn rigid_motion(state: &mut State, fields: &mut MotionFields, motion: &RigidMotion, t: f64) {
    state
        .position
        .par_iter_mut()
        .zip(fields.velocity.par_iter_mut())
        .zip(&fields.reference)
        .for_each(|((x, vel), x0)| {
            *x = motion.position(*x0, t);
            *vel = motion.velocity_at(*x0, t);
        });
}

use crate::cpu::world::{CpuPass, CpuWorld, StepInfo};
use crate::effects::When;
use crate::scene::ValidScene;

struct Pass;

impl CpuPass for Pass {
    fn step(&mut self, w: &mut CpuWorld, s: &StepInfo) -> Option<usize> {
        let m = w.motion.as_mut()?;
        let r = m.rigid_motion(&mut w.state, s.t + s.dt);
        crate::cpu::motion::failed(w, r)
    }
}

pub fn build(_scene: &ValidScene, _when: When) -> Box<dyn CpuPass> {
    Box::new(Pass)
}
