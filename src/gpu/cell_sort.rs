//! The `cell_sort` pass (`shaders/cell_sort.wgsl`): a stable counting sort of particles by
//! cell in O(n) work and a fixed number of dispatches (count, scan, ranges, scatter, rank),
//! the cell start/end table, and the gather of the particle arrays into cell order.
//! CPU twin: `cpu::neighbours::counting_sort` (the GPU gives exactly its permutation).
//!
//! Deterministic although it uses atomics: the counts are sums (order-free), and the
//! scatter's arbitrary slot order inside each cell is undone by the rank pass, which places
//! each particle by the number of lower indices in its cell. [`CellSort`] needs no host
//! readback and reads its grid box from a uniform ([`SortGrid`]), so it can rerun every step.

use super::buffers::{read, Alloc, Bind, Pipe, Plan};
use super::params::SortGrid;
use super::scan::Scan;
use super::{GpuContext, Particles};
use crate::cpu::neighbours::CellGrid;
use crate::error::{Error, Result};
use crate::physics::Kernel;
use crate::setup::State;

/// Cells are this much wider than the support, so that f32 rounding of positions can never
/// put two particles within the support more than one cell apart (pairs are then symmetric).
pub const CELL_MARGIN: f64 = 1e-4;

/// The grid the GPU sorts by: the CPU's rule for cells of at least the largest pair support.
pub fn grid(state: &State) -> CellGrid {
    let h_max = state.h.iter().cloned().fold(0.0, f64::max);
    CellGrid::new(
        &state.position,
        Kernel::SUPPORT * h_max * (1.0 + CELL_MARGIN),
    )
}

/// The sort's parameters for `n` positions stored relative to the grid's origin (the
/// backend's frame), i.e. a box with `lo = 0`.
pub fn sort_grid(grid: &CellGrid, n: u32) -> SortGrid {
    SortGrid {
        inv_cell: (1.0 / grid.cell) as f32,
        dims_x: grid.dims[0],
        dims_y: grid.dims[1],
        dims_z: grid.dims[2],
        cells: grid.cells() as u32,
        n,
        ..Default::default()
    }
}

/// The sort and its working buffers. `keys` holds `(cell, input index)` per sorted position
/// after [`CellSort::record`]; the cell table is the caller's.
pub struct CellSort {
    count: Pipe,
    ranges: Pipe,
    scatter: Pipe,
    rank: Pipe,
    scan: Scan,
    bg_count: wgpu::BindGroup,
    bg_ranges: wgpu::BindGroup,
    bg_scatter: wgpu::BindGroup,
    bg_rank: wgpu::BindGroup,
    grid: wgpu::Buffer,
    cell_of: wgpu::Buffer,
    counts: wgpu::Buffer,
    cursor: wgpu::Buffer,
    slots: wgpu::Buffer,
    pub keys: wgpu::Buffer,
    n: u64,
    cell_capacity: u64,
}

impl CellSort {
    /// A sort of the first `grid.n` entries of `positions` (`vec4<f32>`, xyz used) into a
    /// cell table of `cell_capacity` entries (`(start, end)` per cell, `cells`).
    pub fn new(
        ctx: &GpuContext,
        alloc: &mut Alloc,
        positions: &wgpu::Buffer,
        grid: &SortGrid,
        cells: &wgpu::Buffer,
        cell_capacity: u64,
    ) -> Result<CellSort> {
        if grid.cells as u64 > cell_capacity || cell_capacity * 8 > cells.size() {
            return Err(Error::Gpu(format!(
                "cell_sort: a grid of {} cells does not fit a table of {cell_capacity}",
                grid.cells
            )));
        }
        if (grid.n as u64) * 16 > positions.size() {
            return Err(Error::Gpu(format!(
                "cell_sort: {} particles but a positions buffer of {} bytes",
                grid.n,
                positions.size()
            )));
        }
        let m = super::buffers::module(ctx, "cell_sort.wgsl", &super::source("cell_sort"))?;
        use Bind::*;
        let count = Pipe::new(
            ctx,
            &m,
            "count_cells",
            &[&[(1, Uniform), (2, Read), (3, ReadWrite), (4, ReadWrite)]],
        );
        let ranges = Pipe::new(
            ctx,
            &m,
            "cell_ranges",
            &[&[(1, Uniform), (4, ReadWrite), (5, ReadWrite), (8, ReadWrite)]],
        );
        let scatter = Pipe::new(
            ctx,
            &m,
            "scatter",
            &[&[(1, Uniform), (3, ReadWrite), (5, ReadWrite), (6, ReadWrite)]],
        );
        let rank = Pipe::new(
            ctx,
            &m,
            "rank_in_cell",
            &[&[
                (1, Uniform),
                (3, ReadWrite),
                (6, ReadWrite),
                (7, ReadWrite),
                (8, ReadWrite),
            ]],
        );
        let n = grid.n as u64;
        let grid_buf = alloc.init("sort grid", &[*grid], false)?;
        let cell_of = alloc.zeroed("cell of each particle (sort)", n * 4, true)?;
        // One entry past the last cell: the scan leaves n there, the end of the last cell.
        let counts = alloc.zeroed("cell counts (sort)", (cell_capacity + 1) * 4, true)?;
        let cursor = alloc.zeroed("cell cursors (sort)", cell_capacity * 4, true)?;
        let slots = alloc.zeroed("scatter slots (sort)", n * 4, true)?;
        let keys = alloc.zeroed("sort keys", n * 8, true)?;
        let scan = Scan::new(ctx, alloc, &counts, cell_capacity + 1)?;
        let g = &grid_buf;
        let bg_count = count.bind(
            ctx,
            0,
            &[
                (1, g, None),
                (2, positions, None),
                (3, &cell_of, None),
                (4, &counts, None),
            ],
        );
        let bg_ranges = ranges.bind(
            ctx,
            0,
            &[
                (1, g, None),
                (4, &counts, None),
                (5, &cursor, None),
                (8, cells, None),
            ],
        );
        let bg_scatter = scatter.bind(
            ctx,
            0,
            &[
                (1, g, None),
                (3, &cell_of, None),
                (5, &cursor, None),
                (6, &slots, None),
            ],
        );
        let bg_rank = rank.bind(
            ctx,
            0,
            &[
                (1, g, None),
                (3, &cell_of, None),
                (6, &slots, None),
                (7, &keys, None),
                (8, cells, None),
            ],
        );
        Ok(CellSort {
            count,
            ranges,
            scatter,
            rank,
            scan,
            bg_count,
            bg_ranges,
            bg_scatter,
            bg_rank,
            grid: grid_buf,
            cell_of,
            counts,
            cursor,
            slots,
            keys,
            n,
            cell_capacity,
        })
    }

    /// A new grid box for the next runs (same particle count, cells within the capacity).
    pub fn set_grid(&self, ctx: &GpuContext, grid: &SortGrid) -> Result<()> {
        if grid.cells as u64 > self.cell_capacity || grid.n as u64 != self.n {
            return Err(Error::Gpu(format!(
                "cell_sort: a grid of {} cells for {} particles; this sort holds {} cells for {}",
                grid.cells, grid.n, self.cell_capacity, self.n
            )));
        }
        ctx.queue
            .write_buffer(&self.grid, 0, bytemuck::bytes_of(grid));
        Ok(())
    }

    /// The whole sort: keys and the cell table from the current positions.
    pub fn record(&self, plan: &mut Plan) {
        plan.clear(&self.counts);
        plan.dispatch("cell_sort", &self.count, &[(&self.bg_count, &[])], self.n);
        self.scan.record(plan);
        plan.dispatch(
            "cell_sort",
            &self.ranges,
            &[(&self.bg_ranges, &[])],
            self.cell_capacity,
        );
        plan.dispatch(
            "cell_sort",
            &self.scatter,
            &[(&self.bg_scatter, &[])],
            self.n,
        );
        plan.dispatch("cell_sort", &self.rank, &[(&self.bg_rank, &[])], self.n);
    }

    /// Frees every working buffer (for a sort that never runs again).
    pub fn release(self, alloc: &mut Alloc) {
        let CellSort {
            scan,
            grid,
            cell_of,
            counts,
            cursor,
            slots,
            keys,
            ..
        } = self;
        scan.release(alloc);
        for b in [grid, cell_of, counts, cursor, slots, keys] {
            alloc.release(b);
        }
    }
}

/// For tests: one sort of `positions` rerun with each grid box in turn (through
/// [`CellSort::set_grid`]), each box `runs` times in one submission (the sort must give the
/// same result every time); the keys and the cell table after each box.
pub fn sort_on_device(
    ctx: &GpuContext,
    positions: &[[f32; 4]],
    grids: &[SortGrid],
    runs: usize,
) -> Result<Vec<SortResult>> {
    let Some(first) = grids.first() else {
        return Ok(Vec::new());
    };
    let mut alloc = Alloc::new(ctx);
    let pos = alloc.init("positions", positions, true)?;
    let cap = grids.iter().map(|g| g.cells as u64).max().unwrap_or(1);
    let cells = alloc.zeroed("cell table", cap * 8, true)?;
    let sort = CellSort::new(ctx, &mut alloc, &pos, first, &cells, cap)?;
    let mut out = Vec::new();
    for g in grids {
        sort.set_grid(ctx, g)?;
        let mut plan = Plan::new(ctx.limits().max_compute_workgroups_per_dimension);
        for _ in 0..runs {
            sort.record(&mut plan);
        }
        plan.submit(ctx, None)?;
        out.push((
            read(ctx, &sort.keys, g.n as usize)?,
            read(ctx, &cells, g.cells as usize)?,
        ));
    }
    Ok(out)
}

/// The sorted `(cell, input index)` keys and the `(start, end)` table of one sort.
pub type SortResult = (Vec<[u32; 2]>, Vec<[u32; 2]>);

/// Scene-order inputs, uploaded once and gathered into cell order.
pub struct Inputs {
    pub pos: wgpu::Buffer,
    pub mat: wgpu::Buffer,
    pub temp: wgpu::Buffer,
    pub held: wgpu::Buffer,
}

/// The setup gather of the scene-order inputs into cell order, by the sort's keys.
pub struct Gather {
    geometry: Pipe,
    state: Pipe,
    bg_geometry: wgpu::BindGroup,
    bg_state: wgpu::BindGroup,
    n: u64,
}

impl Gather {
    pub fn new(
        ctx: &GpuContext,
        p: &Particles,
        inputs: &Inputs,
        keys: &wgpu::Buffer,
    ) -> Result<Gather> {
        let m = super::buffers::module(ctx, "cell_sort.wgsl", &super::source("cell_sort"))?;
        use Bind::*;
        let geometry = Pipe::new(
            ctx,
            &m,
            "reorder_geometry",
            &[&[
                (0, Uniform),
                (7, ReadWrite),
                (9, Read),
                (10, Read),
                (13, ReadWrite),
                (14, ReadWrite),
                (17, ReadWrite),
            ]],
        );
        let state = Pipe::new(
            ctx,
            &m,
            "reorder_state",
            &[&[
                (0, Uniform),
                (7, ReadWrite),
                (11, Read),
                (12, Read),
                (15, ReadWrite),
                (16, ReadWrite),
            ]],
        );
        let g = &p.globals;
        let bg_geometry = geometry.bind(
            ctx,
            0,
            &[
                (0, g, None),
                (7, keys, None),
                (9, &inputs.pos, None),
                (10, &inputs.mat, None),
                (13, &p.pos, None),
                (14, &p.mat, None),
                (17, &p.orig, None),
            ],
        );
        let bg_state = state.bind(
            ctx,
            0,
            &[
                (0, g, None),
                (7, keys, None),
                (11, &inputs.temp, None),
                (12, &inputs.held, None),
                (15, &p.temp, None),
                (16, &p.held, None),
            ],
        );
        Ok(Gather {
            geometry,
            state,
            bg_geometry,
            bg_state,
            n: p.n as u64,
        })
    }

    pub fn record(&self, plan: &mut Plan) {
        plan.dispatch(
            "cell_sort",
            &self.geometry,
            &[(&self.bg_geometry, &[])],
            self.n,
        );
        plan.dispatch("cell_sort", &self.state, &[(&self.bg_state, &[])], self.n);
    }
}
