//! Density by summation, `rho_i = sum_j m_j W_ij`, self included (docs/physics.md, "Particles and
//! motion"). Static solids keep their rest density instead (free faces would under-count).

use rayon::prelude::*;

use super::neighbours::Neighbours;
use crate::physics::kernel::pair_h;
use crate::physics::Kernel;
use crate::setup::State;

pub fn density_summation(state: &State, nb: &Neighbours, kernel: Kernel) -> Vec<f64> {
    (0..state.len())
        .into_par_iter()
        .map(|i| {
            let mut rho = state.mass[i] * kernel.w(0.0, state.h[i]);
            for &j in nb.of(i) {
                let j = j as usize;
                let r = state
                    .periodic
                    .dist2(state.position[i], state.position[j])
                    .sqrt();
                rho += state.mass[j] * kernel.w(r, pair_h(state.h[i], state.h[j]));
            }
            rho
        })
        .collect()
}
