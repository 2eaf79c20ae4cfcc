//! The `cell_sort` pass (`shaders/cell_sort.wgsl`): cell index per particle, a bitonic sort of
//! `(cell, particle)` keys, the cell start/end tables, and the reordering of the particle
//! arrays into cell order. CPU twin: `cpu::neighbours::CellList` (its stable counting sort
//! gives the same order as sorting the pairs). Deterministic: no atomics anywhere.

use super::buffers::{Alloc, Bind, Pipe, Plan};
use super::params::{Globals, SortStage};
use super::{GpuContext, Particles};
use crate::cpu::neighbours::CellGrid;
use crate::error::Result;
use crate::physics::Kernel;
use crate::setup::State;

const NEIGHBOURS: &str = crate::schedule::PassKind::Neighbours.name();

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

/// The f32 twin of WGSL `cell_index(cell_coord(p))` for a position relative to the grid
/// origin, with the same correctly rounded operations, so the sort can be checked exactly.
pub fn cell_of(g: &Globals, p: [f32; 3]) -> u32 {
    let dims = [g.dims_x, g.dims_y, g.dims_z];
    let c: [u32; 3] =
        [0, 1, 2].map(|a| ((p[a] * g.inv_cell).max(0.0).floor() as u32).min(dims[a] - 1));
    c[0] + g.dims_x * (c[1] + g.dims_y * c[2])
}

/// Scene-order inputs, uploaded once and gathered into cell order.
pub struct Inputs {
    pub pos: wgpu::Buffer,
    pub mat: wgpu::Buffer,
    pub temp: wgpu::Buffer,
    pub held: wgpu::Buffer,
}

pub struct CellSort {
    keys: Pipe,
    bitonic: Pipe,
    ranges: Pipe,
    geometry: Pipe,
    state: Pipe,
    bg_keys: wgpu::BindGroup,
    bg_bitonic: wgpu::BindGroup,
    bg_stage: wgpu::BindGroup,
    bg_ranges: wgpu::BindGroup,
    bg_geometry: wgpu::BindGroup,
    bg_state: wgpu::BindGroup,
    stages: usize,
    stride: u64,
    n: u64,
    n_pad: u64,
    cells: u64,
}

impl CellSort {
    pub fn new(
        ctx: &GpuContext,
        alloc: &mut Alloc,
        p: &Particles,
        inputs: &Inputs,
    ) -> Result<CellSort> {
        let src = super::source("cell_sort");
        let m = super::buffers::module(ctx, "cell_sort.wgsl", &src)?;
        use Bind::*;
        let keys = Pipe::new(
            ctx,
            &m,
            "cell_keys",
            &[&[(0, Uniform), (1, Read), (2, ReadWrite)]],
        );
        let bitonic = Pipe::new(
            ctx,
            &m,
            "bitonic",
            &[
                &[(0, Uniform), (2, ReadWrite)],
                &[(0, UniformDyn(std::mem::size_of::<SortStage>() as u64))],
            ],
        );
        let ranges = Pipe::new(
            ctx,
            &m,
            "cell_ranges",
            &[&[(0, Uniform), (2, ReadWrite), (3, ReadWrite)]],
        );
        let geometry = Pipe::new(
            ctx,
            &m,
            "reorder_geometry",
            &[&[
                (0, Uniform),
                (1, Read),
                (2, ReadWrite),
                (4, Read),
                (7, ReadWrite),
                (8, ReadWrite),
                (11, ReadWrite),
            ]],
        );
        let state = Pipe::new(
            ctx,
            &m,
            "reorder_state",
            &[&[
                (0, Uniform),
                (2, ReadWrite),
                (5, Read),
                (6, Read),
                (9, ReadWrite),
                (10, ReadWrite),
            ]],
        );

        let mut stage_data = Vec::new();
        let stride = (ctx.limits().min_uniform_buffer_offset_alignment as u64)
            .max(std::mem::size_of::<SortStage>() as u64);
        let mut k = 2u64;
        while k <= p.n_pad {
            let mut j = k / 2;
            while j >= 1 {
                let rec = SortStage {
                    k: k as u32,
                    j: j as u32,
                    ..Default::default()
                };
                let mut bytes = bytemuck::bytes_of(&rec).to_vec();
                bytes.resize(stride as usize, 0);
                stage_data.extend(bytes);
                j /= 2;
            }
            k *= 2;
        }
        let stages = stage_data.len() / stride as usize;
        let stage_buf = alloc.init("sort stages", &stage_data, false)?;

        let g = &p.globals;
        let bg_keys = keys.bind(
            ctx,
            0,
            &[(0, g, None), (1, &inputs.pos, None), (2, &p.keys, None)],
        );
        let bg_bitonic = bitonic.bind(ctx, 0, &[(0, g, None), (2, &p.keys, None)]);
        let bg_stage = bitonic.bind(
            ctx,
            1,
            &[(0, &stage_buf, Some(std::mem::size_of::<SortStage>() as u64))],
        );
        let bg_ranges = ranges.bind(
            ctx,
            0,
            &[(0, g, None), (2, &p.keys, None), (3, &p.cells, None)],
        );
        let bg_geometry = geometry.bind(
            ctx,
            0,
            &[
                (0, g, None),
                (1, &inputs.pos, None),
                (2, &p.keys, None),
                (4, &inputs.mat, None),
                (7, &p.pos, None),
                (8, &p.mat, None),
                (11, &p.orig, None),
            ],
        );
        let bg_state = state.bind(
            ctx,
            0,
            &[
                (0, g, None),
                (2, &p.keys, None),
                (5, &inputs.temp, None),
                (6, &inputs.held, None),
                (9, &p.temp, None),
                (10, &p.held, None),
            ],
        );
        Ok(CellSort {
            keys,
            bitonic,
            ranges,
            geometry,
            state,
            bg_keys,
            bg_bitonic,
            bg_stage,
            bg_ranges,
            bg_geometry,
            bg_state,
            stages,
            stride,
            n: p.n as u64,
            n_pad: p.n_pad,
            cells: p.cells_count,
        })
    }

    /// Keys, the whole sorting network, the cell tables and the reordering (the schedule's
    /// `neighbours` pass: `--profile` times it under that name).
    pub fn record(&self, plan: &mut Plan) {
        plan.dispatch(NEIGHBOURS, &self.keys, &[(&self.bg_keys, &[])], self.n_pad);
        for s in 0..self.stages {
            let off = [(s as u64 * self.stride) as u32];
            plan.dispatch(
                NEIGHBOURS,
                &self.bitonic,
                &[(&self.bg_bitonic, &[]), (&self.bg_stage, &off)],
                self.n_pad / 2,
            );
        }
        plan.dispatch(
            NEIGHBOURS,
            &self.ranges,
            &[(&self.bg_ranges, &[])],
            self.cells,
        );
        plan.dispatch(
            NEIGHBOURS,
            &self.geometry,
            &[(&self.bg_geometry, &[])],
            self.n,
        );
        plan.dispatch(NEIGHBOURS, &self.state, &[(&self.bg_state, &[])], self.n);
    }
}
