//! GPU twin of `stress_rate` (`shaders/stress_rate.wgsl`): per particle, no neighbours;
//! reads `L`, S and the material table; writes `dS/dt`.

use std::rc::Rc;

use crate::error::Result;
use crate::gpu::buffers::{module, Bind, Plan};
use crate::gpu::motion::{MotionFields, MotionPipe};
use crate::gpu::passes::{GpuParts, GpuPass};
use crate::gpu::GpuContext;

pub use super::NAME;

pub struct StressRate {
    pipe: MotionPipe,
    n: u64,
}

impl StressRate {
    pub fn new(ctx: &GpuContext, f: &MotionFields) -> Result<StressRate> {
        let m = module(ctx, "stress_rate.wgsl", &crate::gpu::source(NAME))?;
        use Bind::*;
        let pipe = f.pipe(
            ctx,
            &m,
            NAME,
            &[
                (0, Uniform),
                (5, Read),
                (6, Read),
                (7, Read),
                (9, Read),
                (10, Read),
                (11, Read),
                (12, ReadWrite),
                (13, ReadWrite),
                (23, Read),
            ],
            None,
        );
        Ok(StressRate {
            pipe,
            n: f.p.n as u64,
        })
    }

    pub fn record(&self, plan: &mut Plan) {
        self.pipe.record(plan, NAME, self.n, 0);
    }
}

/// The every-step twin: the owner [`GpuMotion`](crate::gpu::motion::GpuMotion) built.
struct Twin(Rc<StressRate>);

impl GpuPass for Twin {
    fn record(&self, plan: &mut Plan, _offsets: &[u32], _k: u64) {
        self.0.record(plan);
    }
}

pub fn build(parts: &GpuParts) -> Result<Box<dyn GpuPass>> {
    Ok(Box::new(Twin(parts.motion(NAME)?.stress_rate.clone())))
}
