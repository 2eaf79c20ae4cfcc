//! The `density` pass (`shaders/density.wgsl`): summation `rho_i = sum_j m_j W_ij`, once,
//! when the scene asks for it (`sph.density = "summation"`). CPU twin: `cpu::density`.

use super::buffers::{Alloc, Bind, Pipe, Plan};
use super::{GpuContext, Particles};
use crate::error::Result;

pub struct Density {
    sum: Pipe,
    store: Pipe,
    bg_sum: wgpu::BindGroup,
    bg_store: wgpu::BindGroup,
    n: u64,
}

impl Density {
    pub fn new(ctx: &GpuContext, alloc: &mut Alloc, p: &Particles) -> Result<Density> {
        let m = super::buffers::module(ctx, "density.wgsl", &super::source("density"))?;
        use Bind::*;
        let sum = Pipe::new(
            ctx,
            &m,
            "density",
            &[&[
                (0, Uniform),
                (1, Read),
                (2, ReadWrite),
                (16, Read),
                (4, ReadWrite),
            ]],
        );
        let store = Pipe::new(
            ctx,
            &m,
            "store",
            &[&[(0, Uniform), (2, ReadWrite), (4, ReadWrite)]],
        );
        let rho = alloc.zeroed("density", p.n as u64 * 4, true)?;
        let g = &p.globals;
        let bg_sum = sum.bind(
            ctx,
            0,
            &[
                (0, g, None),
                (1, &p.pos, None),
                (2, &p.mat, None),
                (16, &p.cells, None),
                (4, &rho, None),
            ],
        );
        let bg_store = store.bind(ctx, 0, &[(0, g, None), (2, &p.mat, None), (4, &rho, None)]);
        Ok(Density {
            sum,
            store,
            bg_sum,
            bg_store,
            n: p.n as u64,
        })
    }

    pub fn record(&self, plan: &mut Plan) {
        plan.dispatch(
            crate::effects::density::NAME,
            &self.sum,
            &[(&self.bg_sum, &[])],
            self.n,
        );
        plan.dispatch(
            crate::effects::density::NAME,
            &self.store,
            &[(&self.bg_store, &[])],
            self.n,
        );
    }
}
