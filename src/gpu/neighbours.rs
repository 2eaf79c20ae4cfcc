//! The `neighbours` pass of a moving scene (`shaders/neighbours.wgsl` + `cell_sort.wgsl`),
//! every step: the grid box from a device min/max reduction of the positions (or the scene's
//! fixed domain, set once), the O(n) counting cell sort with ties by scene id (so the order is
//! the CPU's stable counting sort of the scene-order particles whatever order they were in),
//! every named per-particle field permuted into the new order (through a scratch array: the
//! velocity gradient's first row, dead between steps), each scene id's new index
//! (`sorted_of`) and the boundary entries remapped through it. No host readback.

use super::buffers::{Alloc, Bind, Pipe, Plan, WG};
use super::cell_sort::{Arrays, CellSort, Permute};
use super::params::{GridFit, SortGrid};
use super::{GpuContext, Particles};
use crate::error::Result;

const NEIGHBOURS: &str = crate::effects::neighbours::NAME;

/// The fields a re-sort moves, by element size: `(field, bytes per particle)`.
pub struct Fields<'b> {
    pub vec4: Vec<&'b wgpu::Buffer>,
    pub vec2: Vec<&'b wgpu::Buffer>,
    pub u32s: Vec<&'b wgpu::Buffer>,
}

pub struct Neighbours {
    sort: CellSort,
    permute: Permute,
    /// `(destination field, bytes)` per permute op, in the permute's order.
    copies: Vec<(wgpu::Buffer, u64)>,
    scratch: wgpu::Buffer,
    /// `None` with a fixed domain (the grid is set once).
    fit: Option<Fit>,
    order_index: Pipe,
    bg_order: wgpu::BindGroup,
    remap: Option<(Pipe, wgpu::BindGroup, u64)>,
    n: u64,
}

struct Fit {
    bounds: Pipe,
    grid: Pipe,
    bg: wgpu::BindGroup,
    fitted_globals: wgpu::Buffer,
    fitted_sort: wgpu::Buffer,
}

impl Neighbours {
    /// A re-sort of `p` (positions, the scene ids in `p.orig` and the cell table of
    /// `capacity` cells) moving `fields` along, with `scratch` (at least `16 n` bytes) as the
    /// permutes' destination. `follow`: fit the grid to the particles every step (else the
    /// globals and `grid` stay as written). `entries`: boundary entries to remap.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        ctx: &GpuContext,
        alloc: &mut Alloc,
        p: &Particles,
        grid: &SortGrid,
        capacity: u64,
        cell_min: f64,
        follow: bool,
        fields: &Fields,
        scratch: &wgpu::Buffer,
        sorted_of: &wgpu::Buffer,
        entries: Option<(&wgpu::Buffer, u64)>,
    ) -> Result<Neighbours> {
        let n = p.n as u64;
        let sort = CellSort::new(ctx, alloc, &p.pos, Some(&p.orig), grid, &p.cells, capacity)?;
        let mut arrays = Arrays::default();
        let mut copies = Vec::new();
        // Positions, materials, temperatures, held flags and the scene ids, then the motion
        // fields: the ids last but one is fine, the sort has read them already.
        let own4 = [&p.pos, &p.mat];
        for f in own4.into_iter().chain(fields.vec4.iter().copied()) {
            arrays.vec4.push((f, scratch));
            copies.push((f.clone(), n * 16));
        }
        for f in std::iter::once(&p.temp).chain(fields.vec2.iter().copied()) {
            arrays.vec2.push((f, scratch));
            copies.push((f.clone(), n * 8));
        }
        for f in [&p.held, &p.orig]
            .into_iter()
            .chain(fields.u32s.iter().copied())
        {
            arrays.u32s.push((f, scratch));
            copies.push((f.clone(), n * 4));
        }
        let permute = Permute::new(ctx, &sort, &arrays)?;
        let m = super::buffers::module(ctx, "neighbours.wgsl", &super::source("neighbours"))?;
        use Bind::*;
        let fit = if follow {
            let groups = n.div_ceil(WG as u64).max(1);
            let bounds_buf = alloc.zeroed("grid bounds partials", groups * 32, true)?;
            let fit_params = alloc.init(
                "grid fit",
                &[GridFit {
                    groups: groups as u32,
                    capacity: capacity as u32,
                    cell_min: cell_min as f32,
                    _pad0: 0,
                }],
                false,
            )?;
            let fitted_globals = alloc.zeroed(
                "fitted globals",
                std::mem::size_of::<super::params::Globals>() as u64,
                true,
            )?;
            let fitted_sort = alloc.zeroed(
                "fitted sort grid",
                std::mem::size_of::<SortGrid>() as u64,
                true,
            )?;
            let layout: &[(u32, Bind)] = &[
                (0, Uniform),
                (1, Read),
                (2, ReadWrite),
                (3, Uniform),
                (4, ReadWrite),
                (5, ReadWrite),
            ];
            let bounds = Pipe::new(ctx, &m, "bounds_partial", &[layout]);
            let grid = Pipe::with_layouts(ctx, &m, "fit_grid", bounds.layouts.clone());
            let bg = bounds.bind(
                ctx,
                0,
                &[
                    (0, &p.globals, None),
                    (1, &p.pos, None),
                    (2, &bounds_buf, None),
                    (3, &fit_params, None),
                    (4, &fitted_globals, None),
                    (5, &fitted_sort, None),
                ],
            );
            Some(Fit {
                bounds,
                grid,
                bg,
                fitted_globals,
                fitted_sort,
            })
        } else {
            None
        };
        let order_index = Pipe::new(
            ctx,
            &m,
            "order_index",
            &[&[(0, Uniform), (6, Read), (7, ReadWrite)]],
        );
        let bg_order = order_index.bind(
            ctx,
            0,
            &[
                (0, &p.globals, None),
                (6, &p.orig, None),
                (7, sorted_of, None),
            ],
        );
        let remap = entries.and_then(|e| remap(ctx, &m, sorted_of, e));
        Ok(Neighbours {
            sort,
            permute,
            copies,
            scratch: scratch.clone(),
            fit,
            order_index,
            bg_order,
            remap,
            n,
        })
    }

    /// Remap `count` boundary entries (`entries`) through `sorted_of` after every re-sort
    /// from now on (a backend whose conditions are built after the first sort).
    pub fn set_entries(
        &mut self,
        ctx: &GpuContext,
        sorted_of: &wgpu::Buffer,
        entries: &wgpu::Buffer,
        count: u64,
    ) -> Result<()> {
        let m = super::buffers::module(ctx, "neighbours.wgsl", &super::source("neighbours"))?;
        self.remap = remap(ctx, &m, sorted_of, (entries, count));
        Ok(())
    }

    /// The sort's grid uniform, for a host-set (fixed domain) grid.
    pub fn set_grid(&self, ctx: &GpuContext, grid: &SortGrid) -> Result<()> {
        self.sort.set_grid(ctx, grid)
    }

    /// One re-sort: grid fit (when following), sort, permutes, ids, entries.
    pub fn record(&self, plan: &mut Plan, globals: &wgpu::Buffer) {
        if self.n == 0 {
            return;
        }
        if let Some(f) = &self.fit {
            plan.dispatch(NEIGHBOURS, &f.bounds, &[(&f.bg, &[])], self.n);
            plan.dispatch(NEIGHBOURS, &f.grid, &[(&f.bg, &[])], WG as u64);
            plan.copy(&f.fitted_globals, globals, f.fitted_globals.size());
            plan.copy(
                &f.fitted_sort,
                self.sort.grid_buffer(),
                std::mem::size_of::<SortGrid>() as u64,
            );
        }
        self.sort.record(plan);
        for (k, (dst, bytes)) in self.copies.iter().enumerate() {
            self.permute.record_one(plan, k);
            plan.copy(&self.scratch, dst, *bytes);
        }
        plan.dispatch(
            NEIGHBOURS,
            &self.order_index,
            &[(&self.bg_order, &[])],
            self.n,
        );
        if let Some((pipe, bg, count)) = &self.remap {
            plan.dispatch(NEIGHBOURS, pipe, &[(bg, &[])], *count);
        }
    }
}

/// The pipeline that points each boundary entry at its particle's new cell-order index.
fn remap(
    ctx: &GpuContext,
    m: &wgpu::ShaderModule,
    sorted_of: &wgpu::Buffer,
    (buf, count): (&wgpu::Buffer, u64),
) -> Option<(Pipe, wgpu::BindGroup, u64)> {
    if count == 0 {
        return None;
    }
    use Bind::*;
    let pipe = Pipe::new(
        ctx,
        m,
        "remap_entries",
        &[&[(7, ReadWrite), (8, ReadWrite)]],
    );
    let bg = pipe.bind(ctx, 0, &[(7, sorted_of, None), (8, buf, None)]);
    Some((pipe, bg, count))
}
