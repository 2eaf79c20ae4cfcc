//! The uniform cell grid both backends bin particles into (CPU `cpu::neighbours`, GPU
//! `gpu::cell_sort`): cubic cells of at least the support radius over the particles' box
//! (along a periodic axis, over the period).

use crate::physics::periodic::Periodic;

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
        CellGrid::with_periodic(position, support, &Periodic::NONE)
    }

    /// The same rule with periodic axes (`position` already wrapped into the period): along
    /// a periodic axis the grid is the period `[min, max)` in `floor(P / cell)` cells, the last
    /// one wider by the remainder (so no cell is narrower than `cell` and index `c` wraps to
    /// `c mod dims`).
    pub fn with_periodic(position: &[[f64; 3]], support: f64, periodic: &Periodic) -> CellGrid {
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
        for a in (0..3).filter(|&a| periodic.is_periodic(a)) {
            lo[a] = periodic.origin[a];
            hi[a] = periodic.origin[a] + periodic.period[a];
        }
        let extent = [0, 1, 2].map(|a| (hi[a] - lo[a]).max(0.0));
        let cells_along = |a: usize, cell: f64| {
            if periodic.is_periodic(a) {
                (extent[a] / cell).floor().max(1.0)
            } else {
                (extent[a] / cell).floor() + 1.0
            }
        };
        let mut cell = support.max(f64::MIN_POSITIVE);
        let max_cells = (8 * position.len()).max(27) as f64;
        loop {
            let n: f64 = (0..3).map(|a| cells_along(a, cell)).product();
            if n <= max_cells {
                break;
            }
            cell *= 1.25;
        }
        let dims = [0, 1, 2].map(|a| (cells_along(a, cell) as u32).max(1));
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

    /// The slab `[lo, hi)` of cell `c` along `axis`; along a periodic axis the last cell
    /// reaches the period's end.
    pub fn slab(&self, axis: usize, c: u32, periodic: &Periodic) -> (f64, f64) {
        let lo = self.origin[axis] + c as f64 * self.cell;
        if periodic.is_periodic(axis) && c + 1 == self.dims[axis] {
            (lo, periodic.origin[axis] + periodic.period[axis])
        } else {
            (lo, lo + self.cell)
        }
    }

    /// Linear cell index, x fastest.
    pub fn index(&self, c: [u32; 3]) -> u32 {
        c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])
    }
}
