//! The f64 twin of `velocity_gradient`: a gather per particle (rayon), neighbours in
//! ascending index, so the result does not depend on the thread count.

use glam::{DMat3, DVec3};
use rayon::prelude::*;

use crate::cpu::Neighbours;
use crate::effects::motion_fields::{MotionDensity, MotionFields, MotionParams, VelocityGradient};
use crate::physics::kernel::{pair_h, Kernel};
use crate::physics::mechanics::{
    continuity_pair, correction, correction_moment_pair, correction_threshold, grad_w,
    mat_from_rows, mat_to_rows, velocity_gradient_pair,
};
use crate::setup::State;

/// The determinant cut-off of the corrected gradient for each particle:
/// `physics::mechanics::correction_threshold` of its own `h / spacing`
/// (computed once per distinct ratio: one per block or particle list).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CorrectionThresholds {
    pub per_particle: Vec<f64>,
}

impl CorrectionThresholds {
    pub fn new(state: &State, kernel: Kernel) -> CorrectionThresholds {
        CorrectionThresholds::of(&state.h, &state.spacing, kernel)
    }

    /// Each particle's `physics::mechanics::correction_threshold` of `h / spacing` (the GPU
    /// uploads the same values).
    pub fn of(h: &[f64], spacing: &[f64], kernel: Kernel) -> CorrectionThresholds {
        let mut seen: Vec<(u64, f64)> = Vec::new();
        let per_particle = h
            .iter()
            .zip(spacing)
            .map(|(h, dx)| {
                let ratio = h / dx;
                match seen.iter().find(|(r, _)| *r == ratio.to_bits()) {
                    Some(&(_, t)) => t,
                    None => {
                        let t = correction_threshold(kernel, ratio);
                        seen.push((ratio.to_bits(), t));
                        t
                    }
                }
            })
            .collect();
        CorrectionThresholds { per_particle }
    }
}

/// One particle's gradient correction `M_i^-1` (row-major; `I` below the determinant
/// cut-off), `M_i = sum_j V_j (x_j - x_i) (x) grad_i W_ij` at the current positions.
pub fn particle_correction(
    state: &State,
    nb: &Neighbours,
    kernel: Kernel,
    threshold: f64,
    i: usize,
) -> [f64; 9] {
    let mut moment = DMat3::ZERO;
    for &j in nb.of(i) {
        let j = j as usize;
        let x_ji = DVec3::from_array(
            state
                .periodic
                .min_image(state.position[j], state.position[i]),
        );
        let g = grad_w(kernel, -x_ji, pair_h(state.h[i], state.h[j]));
        moment += correction_moment_pair(state.mass[j], state.density[j], x_ji, g);
    }
    mat_to_rows(correction(moment, threshold))
}

/// Writes `fields.correction` at the current positions and densities (once per step, before
/// `force`; contract s3): `M_i^-1` for `gradient = "corrected"`, `I` for `"standard"`.
pub fn gradient_correction(
    state: &State,
    fields: &mut MotionFields,
    nb: &Neighbours,
    params: &MotionParams,
    thresholds: &CorrectionThresholds,
) {
    let identity = mat_to_rows(DMat3::IDENTITY);
    fields
        .correction
        .par_iter_mut()
        .enumerate()
        .for_each(|(i, c)| {
            *c = match params.gradient {
                VelocityGradient::Corrected => {
                    particle_correction(state, nb, params.kernel, thresholds.per_particle[i], i)
                }
                VelocityGradient::Standard => identity,
            };
        });
}

/// One particle's `L_i` (row-major) and `drho_dt_i`, with its stored correction
/// (`fields.correction`, from [`gradient_correction`] at the same positions).
pub fn particle(
    state: &State,
    velocity: &[[f64; 3]],
    correction: &[f64; 9],
    nb: &Neighbours,
    params: &MotionParams,
    i: usize,
) -> ([f64; 9], f64) {
    let vi = DVec3::from_array(velocity[i]);
    let mut l = DMat3::ZERO;
    let mut drho = 0.0;
    for &j in nb.of(i) {
        let j = j as usize;
        let x_ji = DVec3::from_array(
            state
                .periodic
                .min_image(state.position[j], state.position[i]),
        );
        let v_ji = DVec3::from_array(velocity[j]) - vi;
        let g = grad_w(params.kernel, -x_ji, pair_h(state.h[i], state.h[j]));
        l += velocity_gradient_pair(state.mass[j], state.density[j], v_ji, g);
        if params.gradient == VelocityGradient::Standard {
            drho += continuity_pair(state.mass[j], -v_ji, g);
        }
    }
    if params.gradient == VelocityGradient::Corrected {
        l *= mat_from_rows(*correction);
        drho = -state.density[i] * (l.x_axis.x + l.y_axis.y + l.z_axis.z);
    }
    if params.density == MotionDensity::Summation {
        drho = 0.0;
    }
    (mat_to_rows(l), drho)
}

/// Writes `fields.velocity_gradient` and `fields.drho_dt` from the current velocities at
/// the step's starting positions, with the correction [`gradient_correction`] stored there.
pub fn velocity_gradient(
    state: &State,
    fields: &mut MotionFields,
    nb: &Neighbours,
    params: &MotionParams,
) {
    let velocity = &fields.velocity;
    let correction = &fields.correction;
    fields
        .velocity_gradient
        .par_iter_mut()
        .zip(fields.drho_dt.par_iter_mut())
        .enumerate()
        .for_each(|(i, (l, drho))| {
            (*l, *drho) = particle(state, velocity, &correction[i], nb, params, i);
        });
}

use crate::cpu::world::{CpuPass, CpuWorld, StepInfo};
use crate::effects::When;
use crate::scene::ValidScene;

struct Pass;

impl CpuPass for Pass {
    fn step(&mut self, w: &mut CpuWorld, _s: &StepInfo) -> Option<usize> {
        if let Some(m) = w.motion.as_mut() {
            m.velocity_gradient(&w.state, &w.neighbours);
        }
        None
    }
}

pub fn build(_scene: &ValidScene, _when: When) -> Box<dyn CpuPass> {
    Box::new(Pass)
}
