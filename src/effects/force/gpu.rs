//! GPU twin of `force` (`shaders/force.wgsl`): one thread per particle over its 27 cells;
//! reads positions, masses, densities, velocities and the stress sides; writes the
//! acceleration and the viscous dissipation rate.

use crate::error::Result;
use crate::gpu::buffers::{module, Bind, Plan};
use crate::gpu::motion::{MotionFields, MotionPipe};
use crate::gpu::GpuContext;

pub const NAME: &str = "force";

pub struct Force {
    pipe: MotionPipe,
    n: u64,
}

impl Force {
    pub fn new(ctx: &GpuContext, f: &MotionFields) -> Result<Force> {
        let m = module(ctx, "force.wgsl", &crate::gpu::source(NAME))?;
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
                (14, Read),
                (15, Read),
                (17, Read),
                (18, Read),
                (19, ReadWrite),
                (22, Uniform),
            ],
            None,
        );
        Ok(Force {
            pipe,
            n: f.p.n as u64,
        })
    }

    pub fn record(&self, plan: &mut Plan) {
        self.pipe.record(plan, NAME, self.n, 0);
    }
}
