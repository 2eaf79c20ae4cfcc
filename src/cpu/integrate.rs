//! Forward Euler, `T_i += dt P_i / (m_i c_i)`, for the particles no condition holds.

use rayon::prelude::*;

use crate::scene::Material;
use crate::setup::State;

/// Writes the new temperatures into `next` (held particles keep theirs). Returns the first
/// particle whose new value is not finite or leaves `bounds`, if any.
pub fn forward_euler(
    state: &State,
    materials: &[Material],
    power: &[f64],
    held: &[bool],
    dt: f64,
    bounds: Option<(f64, f64)>,
    next: &mut [f64],
) -> Option<usize> {
    next.par_iter_mut().enumerate().for_each(|(i, out)| {
        let t = state.temperature[i];
        *out = if held[i] {
            t
        } else {
            t + dt * power[i]
                / (state.mass[i] * materials[state.material[i] as usize].specific_heat)
        };
    });
    next.par_iter()
        .position_first(|&t| !t.is_finite() || bounds.is_some_and(|(lo, hi)| t < lo || t > hi))
}
