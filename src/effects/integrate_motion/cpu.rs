//! The f64 twin of `integrate_motion`.

use glam::DVec3;
use rayon::prelude::*;

use crate::cpu::Neighbours;
use crate::effects::motion_fields::{MotionDensity, MotionFields, MotionParams};
use crate::physics::kernel::pair_h;
use crate::physics::mechanics::xsph_pair;
use crate::scene::VelocityKind;
use crate::setup::State;

/// The velocity conditions of a scene, each with its particles (stable ids, scene order).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VelocityConditions {
    pub rules: Vec<(Vec<u32>, VelocityKind)>,
    /// Which axes of each particle some condition sets (no XSPH there).
    pub constrained: Vec<[bool; 3]>,
    /// The particles with a constrained axis, ascending.
    pub particles: Vec<u32>,
}

impl VelocityConditions {
    pub fn new(n: usize, rules: Vec<(Vec<u32>, VelocityKind)>) -> VelocityConditions {
        let mut constrained = vec![[false; 3]; n];
        for (set, kind) in &rules {
            for &i in set {
                let c = &mut constrained[i as usize];
                match kind {
                    VelocityKind::Fixed { axes } => {
                        (0..3).for_each(|a| c[a] |= axes[a]);
                    }
                    VelocityKind::Prescribed { axis, .. } => c[*axis] = true,
                }
            }
        }
        let particles = (0..n as u32)
            .filter(|&i| constrained[i as usize].iter().any(|&c| c))
            .collect();
        VelocityConditions {
            rules,
            constrained,
            particles,
        }
    }

    /// Sets the constrained components of `velocity` to their values at time `t`.
    pub fn apply(&self, t: f64, velocity: &mut [[f64; 3]]) {
        for (set, kind) in &self.rules {
            match kind {
                VelocityKind::Fixed { axes } => {
                    for &i in set {
                        for a in (0..3).filter(|&a| axes[a]) {
                            velocity[i as usize][a] = 0.0;
                        }
                    }
                }
                VelocityKind::Prescribed { axis, velocity: v } => {
                    let v = v.eval(t);
                    for &i in set {
                        velocity[i as usize][*axis] = v;
                    }
                }
            }
        }
    }
}

/// Work done on the body in one step (contract "Energy books").
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MotionWork {
    /// `dt sum_i m_i g . (v_n + v_{n+1}) / 2`.
    pub gravity: f64,
    /// `sum over constrained particles of m (v_{n+1} - v_free) . (v_{n+1} + v_n) / 2`.
    pub conditions: f64,
}

/// The kick of a step of size `dt` ending at `t_next` (`integrate_velocity`):
/// `v_{n+1} = v_n + dt a_n`, then the velocity conditions at `t_next`; returns the work of
/// gravity and of the conditions.
pub fn integrate_velocity(
    state: &State,
    fields: &mut MotionFields,
    conditions: &VelocityConditions,
    params: &MotionParams,
    t_next: f64,
    dt: f64,
) -> MotionWork {
    let old = std::mem::take(&mut fields.velocity);
    let mut velocity: Vec<[f64; 3]> = old
        .par_iter()
        .zip(&fields.acceleration)
        .map(|(v, a)| [0, 1, 2].map(|k| v[k] + dt * a[k]))
        .collect();
    let mut work = MotionWork::default();
    let mut free = Vec::with_capacity(conditions.particles.len());
    free.extend(conditions.particles.iter().map(|&i| velocity[i as usize]));
    conditions.apply(t_next, &mut velocity);
    for (&i, v_free) in conditions.particles.iter().zip(&free) {
        let i = i as usize;
        let (after, before) = (DVec3::from_array(velocity[i]), DVec3::from_array(old[i]));
        work.conditions +=
            state.mass[i] * (after - DVec3::from_array(*v_free)).dot(0.5 * (after + before));
    }
    let g = DVec3::from_array(params.gravity);
    if g != DVec3::ZERO {
        work.gravity = (0..state.len())
            .map(|i| {
                let mean = 0.5 * (DVec3::from_array(velocity[i]) + DVec3::from_array(old[i]));
                dt * state.mass[i] * g.dot(mean)
            })
            .sum();
    }
    fields.velocity = velocity;
    work
}

/// The drift of a step of size `dt` (`integrate_motion`), with the velocities the kick left
/// and the rates `velocity_gradient` and `stress_rate` computed from them:
/// `x += dt (v + xsph correction)`, `rho += dt drho_dt` (continuity), `S += dt ds_dt`.
pub fn integrate_motion(
    state: &mut State,
    fields: &mut MotionFields,
    conditions: &VelocityConditions,
    nb: &Neighbours,
    params: &MotionParams,
    dt: f64,
) {
    let velocity = &fields.velocity;
    let st = &*state;
    let moved: Vec<[f64; 3]> = (0..st.len())
        .into_par_iter()
        .map(|i| {
            let mut v = velocity[i];
            if params.xsph > 0.0 {
                let vi = DVec3::from_array(velocity[i]);
                let mut corr = DVec3::ZERO;
                for &j in nb.of(i) {
                    let j = j as usize;
                    let r = st.periodic.dist2(st.position[i], st.position[j]).sqrt();
                    let w = params.kernel.w(r, pair_h(st.h[i], st.h[j]));
                    let rho_ij = 0.5 * (st.density[i] + st.density[j]);
                    corr += xsph_pair(st.mass[j], rho_ij, DVec3::from_array(velocity[j]) - vi, w);
                }
                for a in (0..3).filter(|&a| !conditions.constrained[i][a]) {
                    v[a] += params.xsph * corr[a];
                }
            }
            let x = st.position[i];
            [0, 1, 2].map(|a| x[a] + dt * v[a])
        })
        .collect();
    state.position = moved;
    if params.density == MotionDensity::Continuity {
        state
            .density
            .par_iter_mut()
            .zip(&fields.drho_dt)
            .for_each(|(rho, d)| *rho += dt * d);
    }
    fields
        .stress
        .par_iter_mut()
        .zip(&fields.ds_dt)
        .for_each(|(s, d)| (0..6).for_each(|k| s[k] += dt * d[k]));
}

use crate::cpu::world::{CpuPass, CpuWorld, StepInfo};
use crate::effects::When;
use crate::scene::ValidScene;

struct Pass;

impl CpuPass for Pass {
    fn step(&mut self, w: &mut CpuWorld, s: &StepInfo) -> Option<usize> {
        let m = w.motion.as_mut()?;
        let r = m.integrate_motion(&mut w.state, &w.neighbours, s.dt);
        crate::cpu::motion::failed(w, r)
    }
}

pub fn build(_scene: &ValidScene, _when: When) -> Box<dyn CpuPass> {
    Box::new(Pass)
}

struct Kick;

impl CpuPass for Kick {
    fn step(&mut self, w: &mut CpuWorld, s: &StepInfo) -> Option<usize> {
        if let Some(m) = w.motion.as_mut() {
            m.integrate_velocity(&w.state, s.t, s.dt);
        }
        None
    }
}

pub fn build_velocity(_scene: &ValidScene, _when: When) -> Box<dyn CpuPass> {
    Box::new(Kick)
}
