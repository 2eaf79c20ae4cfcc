//! Heat exchange, gather form (docs/physics.md eq 11): `P_i = m_i c_i dT_i/dt = sum_j g_ij (T_j - T_i)`
//! with the symmetric conductance of `physics::heat::pair_conductance`, evaluated with the
//! lower index first so both sides of a pair use identical bits.

use rayon::prelude::*;

use super::neighbours::Neighbours;
use crate::physics::heat::{
    lattice_constant, mirrored_shape, pair_conductance, HeatParams, MirrorViews, PairSide,
};
use crate::physics::kernel::pair_h;
use crate::scene::Material;
use crate::setup::{dist2, State};

fn side(state: &State, materials: &[Material], i: usize) -> PairSide {
    PairSide {
        volume: state.volume(i),
        conductivity: materials[state.material[i] as usize].conductivity,
        h: state.h[i],
    }
}

/// The conductance of the pair (i, j), identical for (j, i).
pub fn conductance(
    state: &State,
    materials: &[Material],
    p: &HeatParams,
    i: usize,
    j: usize,
) -> f64 {
    let (lo, hi) = if i < j { (i, j) } else { (j, i) };
    let r2 = dist2(state.position[lo], state.position[hi]);
    pair_conductance(
        p,
        &side(state, materials, lo),
        &side(state, materials, hi),
        r2,
    )
}

/// Writes `P_i` (power into particle i from its neighbours) into `power`, recomputing the
/// kernel for every pair (the `on_the_fly` form).
pub fn heat_exchange(
    state: &State,
    materials: &[Material],
    nb: &Neighbours,
    p: &HeatParams,
    power: &mut [f64],
) {
    power.par_iter_mut().enumerate().for_each(|(i, out)| {
        let ti = state.temperature[i];
        let mut sum = 0.0;
        for &j in nb.of(i) {
            let j = j as usize;
            sum += conductance(state, materials, p, i, j) * (state.temperature[j] - ti);
        }
        *out = sum;
    });
}

/// The pair conductances of every neighbour entry, for particles that never move: the heat
/// step then is a sparse matrix-vector product (the `precomputed` form).
#[derive(Clone, Debug, Default)]
pub struct Conductances {
    /// `g[k]` belongs to the neighbour entry `k` of the `Neighbours` it was built from.
    pub g: Vec<f64>,
}

impl Conductances {
    pub fn build(
        state: &State,
        materials: &[Material],
        nb: &Neighbours,
        p: &HeatParams,
    ) -> Conductances {
        let g = (0..state.len())
            .into_par_iter()
            .flat_map_iter(|i| {
                nb.of(i)
                    .iter()
                    .map(move |&j| conductance(state, materials, p, i, j as usize))
            })
            .collect();
        Conductances { g }
    }

    /// The corrected operator's conductances: image weights across the free planes both
    /// particles of a pair see (docs/accuracy.md; pairs within one block and pairs across
    /// touching blocks alike), every pair divided by the lattice constant.
    pub fn build_corrected(
        state: &State,
        materials: &[Material],
        nb: &Neighbours,
        p: &HeatParams,
        mirrors: &MirrorViews,
        h_over_dx: f64,
    ) -> Conductances {
        let c_inf = lattice_constant(p, h_over_dx);
        let g = (0..state.len())
            .into_par_iter()
            .flat_map_iter(|i| {
                nb.of(i).iter().map(move |&j| {
                    let (lo, hi) = if i < j as usize {
                        (i, j as usize)
                    } else {
                        (j as usize, i)
                    };
                    let (a, b) = (side(state, materials, lo), side(state, materials, hi));
                    let h = pair_h(a.h, b.h);
                    let shape = mirrored_shape(
                        p,
                        h,
                        state.position[lo],
                        state.position[hi],
                        &mirrors.pair(lo, hi),
                    );
                    a.volume * b.volume * p.mean.pair(a.conductivity, b.conductivity) * shape
                        / c_inf
                })
            })
            .collect();
        Conductances { g }
    }

    pub fn bytes(&self) -> usize {
        self.g.len() * std::mem::size_of::<f64>()
    }
}

/// Same as `heat_exchange`, from precomputed conductances (bit-identical results).
pub fn heat_exchange_precomputed(
    state: &State,
    nb: &Neighbours,
    c: &Conductances,
    power: &mut [f64],
) {
    power.par_iter_mut().enumerate().for_each(|(i, out)| {
        let ti = state.temperature[i];
        let range = nb.start[i] as usize..nb.start[i + 1] as usize;
        let mut sum = 0.0;
        for (&g, &j) in c.g[range.clone()].iter().zip(&nb.index[range]) {
            sum += g * (state.temperature[j as usize] - ti);
        }
        *out = sum;
    });
}
