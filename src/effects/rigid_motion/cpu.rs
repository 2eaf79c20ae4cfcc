//! The f64 twin of `rigid_motion`.

use glam::DVec3;
use rayon::prelude::*;

use crate::effects::motion_fields::MotionFields;
use crate::physics::mechanics::rigid_map;
use crate::setup::State;

/// A rigid motion (contract `[motion]`): translation, angular velocity about `center`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rigid {
    pub velocity: [f64; 3],
    pub angular_velocity: [f64; 3],
    pub center: [f64; 3],
}

/// Positions and velocities at time `t`.
pub fn rigid_motion(state: &mut State, fields: &mut MotionFields, motion: &Rigid, t: f64) {
    let (c, v, w) = (
        DVec3::from_array(motion.center),
        DVec3::from_array(motion.velocity),
        DVec3::from_array(motion.angular_velocity),
    );
    state
        .position
        .par_iter_mut()
        .zip(fields.velocity.par_iter_mut())
        .zip(&fields.reference)
        .for_each(|((x, vel), x0)| {
            let (p, u) = rigid_map(DVec3::from_array(*x0), c, v, w, t);
            *x = p.to_array();
            *vel = u.to_array();
        });
}
