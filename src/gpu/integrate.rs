//! The `integrate` pass (`shaders/integrate.wgsl`): forward Euler on the free particles.
//! CPU twin: `cpu::integrate::forward_euler`.

use super::buffers::{Bind, Pipe, Plan};
use super::params::Step;
use super::{GpuContext, Particles};
use crate::error::Result;

pub struct Integrate {
    pipe: Pipe,
    bg: (wgpu::BindGroup, wgpu::BindGroup),
    n: u64,
}

impl Integrate {
    pub fn new(ctx: &GpuContext, p: &Particles, steps: &wgpu::Buffer) -> Result<Integrate> {
        let m = super::buffers::module(ctx, "integrate.wgsl", &super::source("integrate"))?;
        use Bind::*;
        let rec = std::mem::size_of::<Step>() as u64;
        let pipe = Pipe::new(
            ctx,
            &m,
            "forward_euler",
            &[
                &[
                    (0, Uniform),
                    (1, ReadWrite),
                    (2, Read),
                    (3, Read),
                    (4, Read),
                ],
                &[(0, UniformDyn(rec))],
            ],
        );
        let bg = (
            pipe.bind(
                ctx,
                0,
                &[
                    (0, &p.globals, None),
                    (1, &p.temp, None),
                    (2, &p.power, None),
                    (3, &p.mat, None),
                    (4, &p.held, None),
                ],
            ),
            pipe.bind(ctx, 1, &[(0, steps, Some(rec))]),
        );
        Ok(Integrate {
            pipe,
            bg,
            n: p.n as u64,
        })
    }

    /// One step; `offset` selects the step's `Step` record (its `dt`).
    pub fn record(&self, plan: &mut Plan, offset: u32) {
        plan.dispatch(
            crate::effects::integrate::NAME,
            &self.pipe,
            &[(&self.bg.0, &[]), (&self.bg.1, &[offset])],
            self.n,
        );
    }
}
