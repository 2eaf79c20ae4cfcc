//! GPU twin of `rigid_wall` (`shaders/rigid_wall.wgsl`): per particle, no neighbours, after
//! `integrate_velocity`; reads positions `x_n`, masses, the kicked velocities, the
//! accelerations and the wall table; writes the constrained velocities and each particle's
//! two-float books (work, impulse), which the host sums ([`GpuMotion::wall_books`]).
//!
//! [`GpuMotion::wall_books`]: crate::gpu::motion::GpuMotion::wall_books

use crate::error::{Error, Result};
use crate::gpu::buffers::{module, Bind, Plan};
use crate::gpu::motion::{MotionFields, MotionPipe};
use crate::gpu::passes::{GpuParts, GpuPass, Shared, StepRecorder};
use crate::gpu::GpuContext;

pub use super::NAME;

pub struct RigidWall {
    pipe: MotionPipe,
    n: u64,
    /// Bytes between consecutive steps' motion records.
    stride: u64,
}

impl RigidWall {
    pub fn new(ctx: &GpuContext, f: &MotionFields) -> Result<RigidWall> {
        let m = module(ctx, "rigid_wall.wgsl", &crate::gpu::source(NAME))?;
        use Bind::*;
        let pipe = f.pipe(
            ctx,
            &m,
            NAME,
            &[
                (0, Uniform),
                (1, Read),
                (2, Read),
                (3, ReadWrite),
                (19, Read),
                (26, ReadWrite),
                (39, Read),
                (40, ReadWrite),
            ],
            Some((
                &f.steps,
                std::mem::size_of::<crate::gpu::params::MotionStep>() as u64,
            )),
        );
        Ok(RigidWall {
            pipe,
            n: f.p.n as u64,
            stride: f.step_stride,
        })
    }

    /// With the step record at `offset` (its `dt`).
    pub fn record(&self, plan: &mut Plan, offset: u32) {
        self.pipe.record(plan, NAME, self.n, offset);
    }
}

impl StepRecorder for RigidWall {
    fn record_step(&self, plan: &mut Plan, k: u64) {
        self.record(plan, (k * self.stride) as u32);
    }
}

pub fn build(parts: &GpuParts) -> Result<Box<dyn GpuPass>> {
    let owner =
        parts.motion(NAME)?.wall.clone().ok_or_else(|| {
            Error::Gpu(format!("`{NAME}` is scheduled but the scene has no wall"))
        })?;
    Ok(Box::new(Shared(owner)))
}
