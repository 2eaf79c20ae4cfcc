//! Cell-list neighbour search (CPU twin of the GPU `cell_sort` pass): bin particles into
//! cubic cells (the GPU's of at least the support radius, the CPU lists' of half of it),
//! counting-sort them by cell (stable, so the order is deterministic), then gather each
//! particle's neighbours from the cells around it. No O(N^2) anywhere.

use rayon::prelude::*;

use crate::physics::kernel::pair_h;
use crate::physics::periodic::Periodic;
use crate::physics::Kernel;
use crate::setup::State;

pub use crate::grid::CellGrid;

/// Particles sorted by cell: `sorted[cell_start[c]..cell_start[c + 1]]` are the particles of
/// cell `c`, in ascending particle index.
#[derive(Clone, Debug)]
pub struct CellList {
    pub grid: CellGrid,
    pub cell_of: Vec<u32>,
    pub cell_start: Vec<u32>,
    pub sorted: Vec<u32>,
}

impl CellList {
    /// Counting sort by cell index: count, exclusive prefix sum, stable scatter.
    pub fn build(position: &[[f64; 3]], support: f64) -> CellList {
        CellList::build_periodic(position, support, &Periodic::NONE)
    }

    /// The same with periodic axes: `position` already wrapped into the period
    /// (`Periodic::wrap`), the grid spanning it (`CellGrid::with_periodic`).
    pub fn build_periodic(position: &[[f64; 3]], support: f64, periodic: &Periodic) -> CellList {
        let grid = CellGrid::with_periodic(position, support, periodic);
        let cell_of: Vec<u32> = position
            .par_iter()
            .map(|&p| grid.index(grid.coord(p)))
            .collect();
        let (cell_start, sorted) = counting_sort(&cell_of, grid.cells());
        CellList {
            grid,
            cell_of,
            cell_start,
            sorted,
        }
    }
}

/// Stable counting sort of particles by cell index: count, exclusive prefix sum, scatter.
/// Returns `(cell_start, sorted)`; `sorted` lists each cell's particles in ascending index.
/// The GPU's `cell_sort` must give exactly this order for the same cell indices.
pub fn counting_sort(cell_of: &[u32], cells: usize) -> (Vec<u32>, Vec<u32>) {
    let mut cell_start = vec![0u32; cells + 1];
    for &c in cell_of {
        cell_start[c as usize + 1] += 1;
    }
    for c in 0..cells {
        cell_start[c + 1] += cell_start[c];
    }
    let mut fill = cell_start.clone();
    let mut sorted = vec![0u32; cell_of.len()];
    for (i, &c) in cell_of.iter().enumerate() {
        sorted[fill[c as usize] as usize] = i as u32;
        fill[c as usize] += 1;
    }
    (cell_start, sorted)
}

/// Compressed neighbour lists: `index[start[i]..start[i + 1]]` are the particles within the
/// pair support `2 h_ij` of particle `i`, itself excluded, in ascending index.
#[derive(Clone, Debug, Default)]
pub struct Neighbours {
    pub start: Vec<u64>,
    pub index: Vec<u32>,
}

impl Neighbours {
    pub fn of(&self, i: usize) -> &[u32] {
        &self.index[self.start[i] as usize..self.start[i + 1] as usize]
    }

    pub fn pairs(&self) -> usize {
        self.index.len()
    }

    /// Every particle's neighbours. Cells of half the largest support: the 5 x 5 x 5 cells
    /// around a particle cover its support with about half the candidates of 3 x 3 x 3 cells of
    /// the full support, and the cells of a row (x fastest) are one contiguous run of the
    /// cell-ordered positions; rows and row ends farther than the support are skipped
    /// (conservatively: a particle may sit a rounding outside its cell). Candidates are
    /// scanned without a branch on the distance test, in parallel over fixed blocks of
    /// particles (the lists do not depend on the thread count), each list sorted ascending.
    pub fn build(state: &State) -> Neighbours {
        const BLOCK: usize = 256;
        const REACH: u32 = 2;
        let n = state.len();
        let h_max = state.h.iter().cloned().fold(0.0, f64::max);
        // Along periodic axes particles are binned (and compared) at their coordinate wrapped
        // into the period; pair distances are minimum images (`State::periodic`).
        let pd = state.periodic;
        let wrapped: Vec<[f64; 3]>;
        let position: &[[f64; 3]] = if pd.any() {
            wrapped = state.position.par_iter().map(|&p| pd.wrap(p)).collect();
            &wrapped
        } else {
            &state.position
        };
        let cells = CellList::build_periodic(position, 0.5 * Kernel::SUPPORT * h_max, &pd);
        let g = &cells.grid;
        let sorted_position: Vec<[f64; 3]> =
            cells.sorted.iter().map(|&j| position[j as usize]).collect();
        let sorted_h: Vec<f64> = cells.sorted.iter().map(|&j| state.h[j as usize]).collect();
        // One h: the squared pair support is one number (the same bits as per pair).
        let one_h = state
            .h
            .first()
            .filter(|&&h0| state.h.iter().all(|h| h.to_bits() == h0.to_bits()))
            .map(|&h0| {
                let s = Kernel::SUPPORT * pair_h(h0, h0);
                s * s
            });
        // Distance from a coordinate to a cell's slab along an axis (along a periodic axis to
        // the slab's nearest image), less a margin for a particle binned a rounding across the
        // cell's face.
        let scale = (0..3).fold(0.0f64, |m, a| {
            m.max(g.origin[a].abs())
                .max((g.origin[a] + g.dims[a] as f64 * g.cell).abs())
        });
        let margin = 1e-9 * (g.cell + scale);
        let gap = |a: usize, p: f64, c: u32| {
            let (lo, hi) = g.slab(a, c, &pd);
            let to = |q: f64| (lo - q).max(q - hi);
            let d = if pd.is_periodic(a) {
                let period = pd.period[a];
                to(p).min(to(p - period)).min(to(p + period))
            } else {
                to(p)
            };
            (d - margin).max(0.0)
        };
        // The cells within REACH of cell c along an axis, as at most two runs of consecutive
        // cells: clipped to the grid, or wrapped along a periodic axis (each cell at most once,
        // however few cells the period holds).
        let window = |a: usize, c: u32| -> ([(u32, u32); 2], usize) {
            let dim = g.dims[a];
            if !pd.is_periodic(a) {
                return (
                    [(c.saturating_sub(REACH), (c + REACH).min(dim - 1)), (0, 0)],
                    1,
                );
            }
            if dim <= 2 * REACH + 1 {
                return ([(0, dim - 1), (0, 0)], 1);
            }
            if c < REACH {
                ([(0, c + REACH), (dim + c - REACH, dim - 1)], 2)
            } else if c + REACH >= dim {
                ([(c - REACH, dim - 1), (0, c + REACH - dim)], 2)
            } else {
                ([(c - REACH, c + REACH), (0, 0)], 1)
            }
        };
        let blocks: Vec<(Vec<u32>, Vec<u32>)> = (0..n.div_ceil(BLOCK))
            .into_par_iter()
            .map(|b| {
                let mut lens = Vec::with_capacity(BLOCK);
                let mut index = Vec::new();
                let mut buf: Vec<u32> = Vec::new();
                for (i, &pi) in (b * BLOCK..).zip(&position[b * BLOCK..((b + 1) * BLOCK).min(n)]) {
                    let hi = state.h[i];
                    let reach = Kernel::SUPPORT * pair_h(hi, h_max);
                    let reach2 = reach * reach;
                    let c = g.coord(pi);
                    let mut len = 0;
                    let (wz, nz) = window(2, c[2]);
                    let (wy, ny) = window(1, c[1]);
                    let (wx, nx) = window(0, c[0]);
                    for z in wz[..nz].iter().flat_map(|&(a, e)| a..=e) {
                        let gz = gap(2, pi[2], z);
                        for y in wy[..ny].iter().flat_map(|&(a, e)| a..=e) {
                            let gy = gap(1, pi[1], y);
                            let gyz = gy * gy + gz * gz;
                            if gyz >= reach2 {
                                continue;
                            }
                            let near_x = |x: u32| {
                                let gx = gap(0, pi[0], x);
                                gx * gx + gyz < reach2
                            };
                            for &(mut x0, mut x1) in &wx[..nx] {
                                // A row's cells are one contiguous run of the sort; its ends
                                // beyond the support are dropped.
                                while x0 < x1 && !near_x(x0) {
                                    x0 += 1;
                                }
                                while x1 > x0 && !near_x(x1) {
                                    x1 -= 1;
                                }
                                if !near_x(x0) {
                                    continue;
                                }
                                let a = cells.cell_start[g.index([x0, y, z]) as usize] as usize;
                                let e = cells.cell_start[g.index([x1, y, z]) as usize + 1] as usize;
                                if buf.len() < len + (e - a) {
                                    buf.resize(len + (e - a), 0);
                                }
                                for k in a..e {
                                    let j = cells.sorted[k];
                                    let s2 = one_h.unwrap_or_else(|| {
                                        let s = Kernel::SUPPORT * pair_h(hi, sorted_h[k]);
                                        s * s
                                    });
                                    let near = pd.dist2(pi, sorted_position[k]) < s2;
                                    buf[len] = j;
                                    len += (near && j as usize != i) as usize;
                                }
                            }
                        }
                    }
                    let list = &mut buf[..len];
                    list.sort_unstable();
                    index.extend_from_slice(list);
                    lens.push(len as u32);
                }
                (lens, index)
            })
            .collect();
        let total: usize = blocks.iter().map(|(_, idx)| idx.len()).sum();
        let mut start = Vec::with_capacity(n + 1);
        let mut index = Vec::with_capacity(total);
        start.push(0u64);
        let mut at = 0u64;
        for (lens, idx) in blocks {
            for l in lens {
                at += l as u64;
                start.push(at);
            }
            index.extend(idx);
        }
        Neighbours { start, index }
    }
}
