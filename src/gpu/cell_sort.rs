//! The `cell_sort` pass (`shaders/cell_sort.wgsl`): a stable counting sort of particles by
//! cell in O(n) work and a fixed number of dispatches (count, scan, ranges, scatter, rank),
//! the cell start/end table, and the permutes of the particle arrays into the new order.
//! CPU twin: `cpu::neighbours::counting_sort` (the GPU gives exactly its permutation).
//!
//! Deterministic although it uses atomics: the counts are sums (order-free), and the
//! scatter's arbitrary slot order inside each cell is undone by the rank pass, which places
//! each particle by the number of lower ids in its cell. A re-sort of arrays already in cell
//! order passes the particles' scene ids, so its result is the CPU's sort of the scene-order
//! particles whatever order they were in before. [`CellSort`] needs no host readback and
//! reads its grid box from a uniform ([`SortGrid`]), so it can rerun every step.

use super::buffers::{read, Alloc, Bind, Pipe, Plan};
use super::params::SortGrid;
use super::scan::Scan;
use super::GpuContext;
use crate::error::{Error, Result};
use crate::grid::CellGrid;
use crate::physics::Kernel;
use crate::setup::State;

const NEIGHBOURS: &str = crate::effects::neighbours::NAME;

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
    module: wgpu::ShaderModule,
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
    /// The stable ids ties go by, or a placeholder when ties go by input index.
    ids: Option<wgpu::Buffer>,
    tie_by_id: u32,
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
    /// cell table of `cell_capacity` entries (`(start, end)` per cell, `cells`). Within a
    /// cell, particles go by `ids` (a `u32` per input, e.g. the scene index of arrays
    /// already permuted) or, with `None`, by input index.
    pub fn new(
        ctx: &GpuContext,
        alloc: &mut Alloc,
        positions: &wgpu::Buffer,
        ids: Option<&wgpu::Buffer>,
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
                (9, Read),
            ]],
        );
        let n = grid.n as u64;
        let tie_by_id = ids.is_some() as u32;
        let grid_buf = alloc.init("sort grid", &[SortGrid { tie_by_id, ..*grid }], false)?;
        let placeholder = match ids {
            Some(_) => None,
            None => Some(alloc.zeroed("ids placeholder (sort)", 16, true)?),
        };
        let ids_buf = ids.or(placeholder.as_ref()).expect("ids or placeholder");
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
                (9, ids_buf, None),
            ],
        );
        Ok(CellSort {
            module: m,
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
            ids: placeholder,
            tie_by_id,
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
        let grid = SortGrid {
            tie_by_id: self.tie_by_id,
            ..*grid
        };
        ctx.queue
            .write_buffer(&self.grid, 0, bytemuck::bytes_of(&grid));
        Ok(())
    }

    /// The uniform the sort bins by, for a device pass that fits the grid (a copy into it
    /// between dispatches of one plan).
    pub fn grid_buffer(&self) -> &wgpu::Buffer {
        &self.grid
    }

    /// The whole sort: keys and the cell table from the current positions.
    pub fn record(&self, plan: &mut Plan) {
        plan.clear(&self.counts);
        plan.dispatch(NEIGHBOURS, &self.count, &[(&self.bg_count, &[])], self.n);
        self.scan.record(plan);
        plan.dispatch(
            NEIGHBOURS,
            &self.ranges,
            &[(&self.bg_ranges, &[])],
            self.cell_capacity,
        );
        plan.dispatch(
            NEIGHBOURS,
            &self.scatter,
            &[(&self.bg_scatter, &[])],
            self.n,
        );
        plan.dispatch(NEIGHBOURS, &self.rank, &[(&self.bg_rank, &[])], self.n);
    }

    /// Frees every working buffer (for a sort that never runs again).
    pub fn release(self, alloc: &mut Alloc) {
        let CellSort {
            scan,
            grid,
            ids,
            cell_of,
            counts,
            cursor,
            slots,
            keys,
            ..
        } = self;
        scan.release(alloc);
        for b in [grid, cell_of, counts, cursor, slots, keys]
            .into_iter()
            .chain(ids)
        {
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
    let sort = CellSort::new(ctx, &mut alloc, &pos, None, first, &cells, cap)?;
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

/// Scene index per sorted particle, the sorted positions and the cell table of a re-sort.
pub type Resorted = (Vec<u32>, Vec<[f32; 4]>, Vec<[u32; 2]>);

/// For tests: a first sort of the scene-order `before` positions, the particles then moved
/// to `after` (scene order; written over the cell-order positions, standing in for a step),
/// and a re-sort of the cell-order arrays with their scene ids, all on the device. Returns
/// the scene index of each sorted particle, the sorted positions and the cell table.
pub fn resort_on_device(
    ctx: &GpuContext,
    before: &[[f32; 4]],
    after: &[[f32; 4]],
    grid: &SortGrid,
) -> Result<Resorted> {
    let n = grid.n as usize;
    if before.len() != n || after.len() != n {
        return Err(Error::Gpu(
            "resort_on_device: one position per particle".into(),
        ));
    }
    let mut alloc = Alloc::new(ctx);
    let cap = grid.cells as u64;
    let cells = alloc.zeroed("cell table", cap * 8, true)?;
    let scene_pos = alloc.init("positions (scene order)", before, true)?;
    let (pos_a, pos_b) = (
        alloc.zeroed("positions a", n as u64 * 16, true)?,
        alloc.zeroed("positions b", n as u64 * 16, true)?,
    );
    let (id_a, id_b) = (
        alloc.zeroed("ids a", n as u64 * 4, true)?,
        alloc.zeroed("ids b", n as u64 * 4, true)?,
    );
    let max = ctx.limits().max_compute_workgroups_per_dimension;
    let first = CellSort::new(ctx, &mut alloc, &scene_pos, None, grid, &cells, cap)?;
    let setup = Permute::new(
        ctx,
        &first,
        &Arrays {
            vec4: vec![(&scene_pos, &pos_a)],
            order: Some(&id_a),
            ..Default::default()
        },
    )?;
    let mut plan = Plan::new(max);
    first.record(&mut plan);
    setup.record(&mut plan);
    plan.submit(ctx, None)?;
    let order: Vec<u32> = read(ctx, &id_a, n)?;
    let moved: Vec<[f32; 4]> = order.iter().map(|&o| after[o as usize]).collect();
    if n > 0 {
        ctx.queue
            .write_buffer(&pos_a, 0, bytemuck::cast_slice(&moved));
    }
    let again = CellSort::new(ctx, &mut alloc, &pos_a, Some(&id_a), grid, &cells, cap)?;
    let resort = Permute::new(
        ctx,
        &again,
        &Arrays {
            vec4: vec![(&pos_a, &pos_b)],
            u32s: vec![(&id_a, &id_b)],
            ..Default::default()
        },
    )?;
    let mut plan = Plan::new(max);
    again.record(&mut plan);
    resort.record(&mut plan);
    plan.submit(ctx, None)?;
    Ok((
        read(ctx, &id_b, n)?,
        read(ctx, &pos_b, n)?,
        read(ctx, &cells, grid.cells as usize)?,
    ))
}

/// The arrays a [`Permute`] moves into the sort's order, `(source, destination)` by element
/// type, and where the first sort's order goes (`keys.y`, the scene index when the inputs
/// are in scene order).
#[derive(Default)]
pub struct Arrays<'b> {
    pub vec4: Vec<(&'b wgpu::Buffer, &'b wgpu::Buffer)>,
    pub vec2: Vec<(&'b wgpu::Buffer, &'b wgpu::Buffer)>,
    pub u32s: Vec<(&'b wgpu::Buffer, &'b wgpu::Buffer)>,
    pub order: Option<&'b wgpu::Buffer>,
}

/// `dst[s] = src[keys[s].y]` for each pair of arrays, after a [`CellSort`] run.
pub struct Permute {
    pipes: [Pipe; 4],
    /// `(pipe, bind group)` per array.
    ops: Vec<(usize, wgpu::BindGroup)>,
    n: u64,
}

impl Permute {
    pub fn new(ctx: &GpuContext, sort: &CellSort, arrays: &Arrays) -> Result<Permute> {
        use Bind::*;
        let m = &sort.module;
        let layout = |src: u32, dst: u32| -> Vec<(u32, Bind)> {
            vec![(1, Uniform), (7, ReadWrite), (src, Read), (dst, ReadWrite)]
        };
        let pipes = [
            Pipe::new(ctx, m, "permute_vec4", &[&layout(10, 11)]),
            Pipe::new(ctx, m, "permute_vec2", &[&layout(12, 13)]),
            Pipe::new(ctx, m, "permute_u32", &[&layout(14, 15)]),
            Pipe::new(
                ctx,
                m,
                "order_of_keys",
                &[&[(1, Uniform), (7, ReadWrite), (15, ReadWrite)]],
            ),
        ];
        let n = sort.n;
        let mut ops = Vec::new();
        let groups = [(0, 10, 11, 16), (1, 12, 13, 8), (2, 14, 15, 4)];
        for ((pipe, src_b, dst_b, elem), list) in
            groups
                .into_iter()
                .zip([&arrays.vec4, &arrays.vec2, &arrays.u32s])
        {
            for &(src, dst) in list {
                if src.size() < n * elem || dst.size() < n * elem {
                    return Err(Error::Gpu(format!(
                        "cell_sort: a permuted array is shorter than {n} elements"
                    )));
                }
                let bg = pipes[pipe].bind(
                    ctx,
                    0,
                    &[
                        (1, &sort.grid, None),
                        (7, &sort.keys, None),
                        (src_b, src, None),
                        (dst_b, dst, None),
                    ],
                );
                ops.push((pipe, bg));
            }
        }
        if let Some(order) = arrays.order {
            let bg = pipes[3].bind(
                ctx,
                0,
                &[
                    (1, &sort.grid, None),
                    (7, &sort.keys, None),
                    (15, order, None),
                ],
            );
            ops.push((3, bg));
        }
        Ok(Permute { pipes, ops, n })
    }

    pub fn record(&self, plan: &mut Plan) {
        for k in 0..self.ops.len() {
            self.record_one(plan, k);
        }
    }

    /// Only the `k`-th array's permute (in `Arrays` order: vec4, vec2, u32, then the order),
    /// so that several arrays can share one destination, each copied out before the next.
    pub fn record_one(&self, plan: &mut Plan, k: usize) {
        let (pipe, bg) = &self.ops[k];
        plan.dispatch(NEIGHBOURS, &self.pipes[*pipe], &[(bg, &[])], self.n);
    }
}
