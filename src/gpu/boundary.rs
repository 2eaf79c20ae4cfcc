//! The `boundary` pass (`shaders/boundary.wgsl`): temperature and load-curve conditions,
//! flux, convection, radiation and volumetric sources, one dispatch per condition and step,
//! with the CPU's energy bookkeeping kept per entry in two floats. CPU twin: `cpu::boundary`.

use super::buffers::{Alloc, Bind, Pipe, Plan};
use super::params::{Entry, Step};
use super::{GpuContext, Particles};
use crate::error::Result;

pub struct Boundary {
    add_power: Pipe,
    prescribe: Pipe,
    bg_power: (wgpu::BindGroup, wgpu::BindGroup),
    bg_prescribe: (wgpu::BindGroup, wgpu::BindGroup),
    /// Per entry, two-float heat put in and two-float gross (`[net hi, net lo, gross hi,
    /// gross lo]`).
    pub acc: wgpu::Buffer,
    pub entries: usize,
    /// The entries themselves (`Entry`, cell-order particle and scene id): a moving scene's
    /// re-sort remaps them (`gpu::neighbours`).
    pub entry_buf: wgpu::Buffer,
}

impl Boundary {
    pub fn new(
        ctx: &GpuContext,
        alloc: &mut Alloc,
        p: &Particles,
        entries: &[Entry],
        steps: &wgpu::Buffer,
    ) -> Result<Boundary> {
        let m = super::buffers::module(ctx, "boundary.wgsl", &super::source("boundary"))?;
        use Bind::*;
        let rec = std::mem::size_of::<Step>() as u64;
        let groups: [&[(u32, Bind)]; 2] = [
            &[
                (0, Uniform),
                (1, ReadWrite),
                (2, ReadWrite),
                (3, Read),
                (4, Read),
                (5, ReadWrite),
            ],
            &[(0, UniformDyn(rec))],
        ];
        let add_power = Pipe::new(ctx, &m, "add_power", &groups);
        let prescribe = Pipe::with_layouts(ctx, &m, "prescribe", add_power.layouts.clone());
        let entry_buf = alloc.init("boundary entries", entries, true)?;
        let acc = alloc.zeroed("boundary energy", entries.len() as u64 * 16, true)?;
        let bufs = [
            (0, &p.globals, None),
            (1, &p.temp, None),
            (2, &p.power, None),
            (3, &p.mat, None),
            (4, &entry_buf, None),
            (5, &acc, None),
        ];
        let bind = |pipe: &Pipe| {
            (
                pipe.bind(ctx, 0, &bufs),
                pipe.bind(ctx, 1, &[(0, steps, Some(rec))]),
            )
        };
        let entry_buf = entry_buf.clone();
        Ok(Boundary {
            bg_power: bind(&add_power),
            bg_prescribe: bind(&prescribe),
            add_power,
            prescribe,
            acc,
            entries: entries.len(),
            entry_buf,
        })
    }

    /// One condition for one step, as the schedule's pass `name` (which names it in
    /// `--profile`): a prescribed hold or a power condition; `offset` selects its `Step`
    /// record, `count` its entries.
    pub fn record(
        &self,
        plan: &mut Plan,
        name: &'static str,
        prescribed: bool,
        offset: u32,
        count: u32,
    ) {
        let (pipe, bg) = if prescribed {
            (&self.prescribe, &self.bg_prescribe)
        } else {
            (&self.add_power, &self.bg_power)
        };
        plan.dispatch(
            name,
            pipe,
            &[(&bg.0, &[]), (&bg.1, &[offset])],
            count as u64,
        );
    }
}
