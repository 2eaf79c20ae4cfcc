//! GPU twin of `stress_rate` (`shaders/stress_rate.wgsl`): per particle, no neighbours;
//! reads `L`, S, rho, theta and the material table; writes `dS/dt`, `sigma/rho^2` with the
//! sound speed, and the artificial stress when it is on.

use crate::error::Result;
use crate::gpu::buffers::{module, Bind, Plan};
use crate::gpu::motion::{MotionFields, MotionPipe};
use crate::gpu::GpuContext;

pub const NAME: &str = "stress_rate";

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
                (2, Read),
                (5, Read),
                (6, Read),
                (7, Read),
                (8, Read),
                (9, Read),
                (10, Read),
                (11, Read),
                (12, ReadWrite),
                (13, ReadWrite),
                (14, ReadWrite),
                (15, ReadWrite),
                (17, ReadWrite),
                (18, ReadWrite),
                (22, Uniform),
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
