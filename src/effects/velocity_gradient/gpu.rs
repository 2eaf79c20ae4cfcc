//! GPU twin of `velocity_gradient` (`shaders/velocity_gradient.wgsl`): one thread per
//! particle over its 27 cells; reads positions, masses, densities, velocities and the
//! gradient correction `force` stored; writes the rows of `L` and `drho/dt`.

use crate::error::Result;
use crate::gpu::buffers::{module, Bind, Plan};
use crate::gpu::motion::{MotionFields, MotionPipe};
use crate::gpu::passes::{GpuParts, GpuPass, Shared, StepRecorder};
use crate::gpu::GpuContext;

pub use super::NAME;

pub struct VelocityGradient {
    pipe: MotionPipe,
    n: u64,
}

impl VelocityGradient {
    pub fn new(ctx: &GpuContext, f: &MotionFields) -> Result<VelocityGradient> {
        let m = module(ctx, "velocity_gradient.wgsl", &crate::gpu::source(NAME))?;
        use Bind::*;
        let pipe = f.pipe(
            ctx,
            &m,
            NAME,
            &[
                (0, Uniform),
                (16, Read),
                (1, Read),
                (2, Read),
                (3, Read),
                (9, ReadWrite),
                (10, ReadWrite),
                (11, ReadWrite),
                (22, Uniform),
                (31, Read),
                (32, Read),
                (33, Read),
            ],
            None,
        );
        Ok(VelocityGradient {
            pipe,
            n: f.p.n as u64,
        })
    }

    pub fn record(&self, plan: &mut Plan) {
        self.pipe.record(plan, NAME, self.n, 0);
    }
}

impl StepRecorder for VelocityGradient {
    fn record_step(&self, plan: &mut Plan, _k: u64) {
        self.record(plan);
    }
}

pub fn build(parts: &GpuParts) -> Result<Box<dyn GpuPass>> {
    Ok(Box::new(Shared(parts.motion(NAME)?.gradient.clone())))
}
