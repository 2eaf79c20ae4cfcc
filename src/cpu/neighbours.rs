//! Cell-list neighbour search (CPU twin of the GPU `cell_sort` pass): bin particles into
//! cubic cells of at least the support radius, counting-sort them by cell (stable, so the
//! order is deterministic), then gather each particle's neighbours from the 27 cells around
//! it. No O(N^2) anywhere.

use rayon::prelude::*;

use crate::physics::kernel::pair_h;
use crate::physics::Kernel;
use crate::setup::State;

/// A uniform grid of cells over the particles' bounding box.
#[derive(Clone, Debug)]
pub struct CellGrid {
    pub origin: [f64; 3],
    pub cell: f64,
    pub dims: [u32; 3],
}

impl CellGrid {
    /// Cells of side at least `support`, grown where needed so there are at most about
    /// 8 cells per particle (widely separated blocks would otherwise make a huge grid).
    pub fn new(position: &[[f64; 3]], support: f64) -> CellGrid {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in position {
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        if position.is_empty() {
            lo = [0.0; 3];
            hi = [0.0; 3];
        }
        let extent = [0, 1, 2].map(|a| (hi[a] - lo[a]).max(0.0));
        let mut cell = support.max(f64::MIN_POSITIVE);
        let max_cells = (8 * position.len()).max(27) as f64;
        loop {
            let n: f64 = extent.iter().map(|e| (e / cell).floor() + 1.0).product();
            if n <= max_cells {
                break;
            }
            cell *= 1.25;
        }
        let dims = extent.map(|e| ((e / cell).floor() as u32 + 1).max(1));
        CellGrid {
            origin: lo,
            cell,
            dims,
        }
    }

    pub fn cells(&self) -> usize {
        self.dims.iter().map(|&d| d as usize).product()
    }

    /// Integer cell coordinates of a point (clamped into the grid).
    pub fn coord(&self, p: [f64; 3]) -> [u32; 3] {
        [0, 1, 2].map(|a| {
            (((p[a] - self.origin[a]) / self.cell).floor().max(0.0) as u32).min(self.dims[a] - 1)
        })
    }

    /// Linear cell index, x fastest.
    pub fn index(&self, c: [u32; 3]) -> u32 {
        c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])
    }
}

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
        let grid = CellGrid::new(position, support);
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

    pub fn build(state: &State) -> Neighbours {
        let h_max = state.h.iter().cloned().fold(0.0, f64::max);
        let cells = CellList::build(&state.position, Kernel::SUPPORT * h_max);
        let g = &cells.grid;
        let lists: Vec<Vec<u32>> = (0..state.len())
            .into_par_iter()
            .map(|i| {
                let pi = state.position[i];
                let c = g.coord(pi);
                let mut out = Vec::new();
                for dz in -1i64..=1 {
                    for dy in -1i64..=1 {
                        for dx in -1i64..=1 {
                            let n = [c[0] as i64 + dx, c[1] as i64 + dy, c[2] as i64 + dz];
                            if (0..3).any(|a| n[a] < 0 || n[a] >= g.dims[a] as i64) {
                                continue;
                            }
                            let ci = g.index([n[0] as u32, n[1] as u32, n[2] as u32]) as usize;
                            for &j in &cells.sorted
                                [cells.cell_start[ci] as usize..cells.cell_start[ci + 1] as usize]
                            {
                                if j as usize == i {
                                    continue;
                                }
                                let support =
                                    Kernel::SUPPORT * pair_h(state.h[i], state.h[j as usize]);
                                if crate::setup::dist2(pi, state.position[j as usize])
                                    < support * support
                                {
                                    out.push(j);
                                }
                            }
                        }
                    }
                }
                out.sort_unstable();
                out
            })
            .collect();
        let mut start = Vec::with_capacity(state.len() + 1);
        start.push(0u64);
        let mut total = 0u64;
        for l in &lists {
            total += l.len() as u64;
            start.push(total);
        }
        let mut index = Vec::with_capacity(total as usize);
        for l in lists {
            index.extend(l);
        }
        Neighbours { start, index }
    }
}
