//! The f64 twin of `rigid_wall`, per particle.

use glam::DVec3;

use crate::cpu::world::{CpuPass, CpuWorld, StepInfo};
use crate::effects::When;
use crate::physics::wall::RigidWall;
use crate::scene::ValidScene;
use crate::setup::State;

/// A scene's walls and their books.
#[derive(Clone, Debug, PartialEq)]
pub struct CpuWalls {
    pub walls: Vec<RigidWall>,
    /// `sum over steps and contacts of 1/2 m (|v_after|^2 - |v_before|^2)`.
    pub wall_work: f64,
    /// `sum over steps and contacts of m (v_after - v_before)`.
    pub wall_impulse: [f64; 3],
}

impl CpuWalls {
    /// `None` unless the scene has a wall under `[mechanics]`.
    pub fn of(scene: &ValidScene) -> Option<CpuWalls> {
        (!scene.walls.is_empty() && scene.mechanics.is_some()).then(|| CpuWalls {
            walls: scene.walls.clone(),
            wall_work: 0.0,
            wall_impulse: [0.0; 3],
        })
    }

    /// One step's contacts: the kick's velocities in, constrained out (positions `x_n`).
    ///
    /// The work of a contact impulse `m (v_after - v_before)` is booked at the step's mean
    /// velocity `(v_after + v_n) / 2`, `v_n = v_before - dt a_n` the velocity before the kick
    /// (as `work_velocity_conditions` is): that is what symplectic Euler's kinetic energy
    /// change attributes to it.
    pub fn step(
        &mut self,
        state: &State,
        velocity: &mut [[f64; 3]],
        acceleration: &[[f64; 3]],
        dt: f64,
    ) {
        let mut impulse = DVec3::from_array(self.wall_impulse);
        // Scene order: the books do not depend on the thread count.
        for i in 0..state.len() {
            // Walls in scene order, each on the velocity the previous one left; booked once
            // from the velocity before every wall (as rigid_wall.wgsl), so a particle in a
            // corner books the work its total change does, not a sum over partial kicks.
            let mut v = velocity[i];
            for w in &self.walls {
                if let Some(nv) = w.contact(state.position[i], v, dt) {
                    v = nv;
                }
            }
            if v == velocity[i] {
                continue;
            }
            let (before, after) = (DVec3::from_array(velocity[i]), DVec3::from_array(v));
            let m = state.mass[i];
            impulse += m * (after - before);
            let old = before - dt * DVec3::from_array(acceleration[i]);
            self.wall_work += m * (after - before).dot(0.5 * (after + old));
            velocity[i] = v;
        }
        self.wall_impulse = impulse.to_array();
    }
}

struct Pass;

impl CpuPass for Pass {
    fn step(&mut self, w: &mut CpuWorld, s: &StepInfo) -> Option<usize> {
        if let (Some(walls), Some(m)) = (w.walls.as_mut(), w.motion.as_mut()) {
            walls.step(
                &w.state,
                &mut m.fields.velocity,
                &m.fields.acceleration,
                s.dt,
            );
        }
        None
    }
}

pub fn build(_scene: &ValidScene, _when: When) -> Box<dyn CpuPass> {
    Box::new(Pass)
}
