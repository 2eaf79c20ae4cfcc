//! The `reduce` pass (`shaders/reduce.wgsl`): per-workgroup partials for the stable time
//! step, the total energy and the guard's bounds; the host combines the few partials in f64
//! when it needs the value (output times, once per advance for the guard), never per step.

use super::buffers::{read, Alloc, Bind, Pipe, Plan, WG};
use super::{GpuContext, Particles};
use crate::error::Result;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reduction {
    Energy,
    ThermalTime,
    Bounds,
}

impl Reduction {
    /// The name `--explain` and `--profile` give it (`schedule::AUXILIARY`).
    pub fn name(self) -> &'static str {
        match self {
            Reduction::Energy => "output",
            Reduction::ThermalTime => "stable_dt",
            Reduction::Bounds => "watchdog",
        }
    }
}

pub struct Reduce {
    energy: Pipe,
    thermal_time: Pipe,
    bounds: Pipe,
    bgs: [wgpu::BindGroup; 3],
    pub partials: wgpu::Buffer,
    pub groups: usize,
    n: u64,
}

impl Reduce {
    pub fn new(ctx: &GpuContext, alloc: &mut Alloc, p: &Particles) -> Result<Reduce> {
        let m = super::buffers::module(ctx, "reduce.wgsl", &super::source("reduce"))?;
        use Bind::*;
        let layout: &[(u32, Bind)] = &[
            (0, Uniform),
            (1, Read),
            (2, Read),
            (3, Read),
            (4, ReadWrite),
        ];
        let energy = Pipe::new(ctx, &m, "energy", &[layout]);
        let thermal_time = Pipe::new(ctx, &m, "thermal_time", &[layout]);
        let bounds = Pipe::new(ctx, &m, "bounds", &[layout]);
        let groups = (p.n as usize).div_ceil(WG as usize).max(1);
        let partials = alloc.zeroed("reduction partials", groups as u64 * 16, true)?;
        let bufs = [
            (0, &p.globals, None),
            (1, &p.pos, None),
            (2, &p.mat, None),
            (3, &p.temp, None),
            (4, &partials, None),
        ];
        let bgs = [
            energy.bind(ctx, 0, &bufs),
            thermal_time.bind(ctx, 0, &bufs),
            bounds.bind(ctx, 0, &bufs),
        ];
        Ok(Reduce {
            energy,
            thermal_time,
            bounds,
            bgs,
            partials,
            groups,
            n: p.n as u64,
        })
    }

    pub fn record(&self, plan: &mut Plan, r: Reduction) {
        let (pipe, bg) = match r {
            Reduction::Energy => (&self.energy, &self.bgs[0]),
            Reduction::ThermalTime => (&self.thermal_time, &self.bgs[1]),
            Reduction::Bounds => (&self.bounds, &self.bgs[2]),
        };
        plan.dispatch(r.name(), pipe, &[(bg, &[])], self.n);
    }

    /// The partials after a recorded reduction has been submitted.
    pub fn partials(&self, ctx: &GpuContext) -> Result<Vec<[f32; 4]>> {
        read(ctx, &self.partials, self.groups)
    }
}
