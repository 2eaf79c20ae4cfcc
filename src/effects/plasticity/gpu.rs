//! GPU twin of `plasticity` (`shaders/plasticity.wgsl`): per particle, no neighbours, after
//! `integrate_motion`; reads the trial deviator, the plastic strain, the two-float
//! temperature, the held flags and the yield-law table; writes the returned deviator,
//! `plastic_strain` / `plastic_strain_rate`, the heated temperature and each particle's
//! two-float books (plastic work, heat), which the host sums ([`GpuMotion::plastic_books`]).
//!
//! [`GpuMotion::plastic_books`]: crate::gpu::motion::GpuMotion::plastic_books

use crate::error::{Error, Result};
use crate::gpu::buffers::{module, Bind, Plan};
use crate::gpu::motion::{MotionFields, MotionPipe};
use crate::gpu::passes::{GpuParts, GpuPass, Shared, StepRecorder};
use crate::gpu::GpuContext;

pub use super::NAME;

pub struct Plasticity {
    pipe: MotionPipe,
    n: u64,
    /// Bytes between consecutive steps' motion records.
    stride: u64,
}

impl Plasticity {
    pub fn new(ctx: &GpuContext, f: &MotionFields) -> Result<Plasticity> {
        let m = module(ctx, "plasticity.wgsl", &crate::gpu::source(NAME))?;
        use Bind::*;
        let pipe = f.pipe(
            ctx,
            &m,
            NAME,
            &[
                (0, Uniform),
                (2, Read),
                (5, Read),
                (6, ReadWrite),
                (7, ReadWrite),
                (25, ReadWrite),
                (26, ReadWrite),
                (35, ReadWrite),
                (36, Read),
                (37, Read),
                (38, ReadWrite),
            ],
            Some((
                &f.steps,
                std::mem::size_of::<crate::gpu::params::MotionStep>() as u64,
            )),
        );
        Ok(Plasticity {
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

impl StepRecorder for Plasticity {
    fn record_step(&self, plan: &mut Plan, k: u64) {
        self.record(plan, (k * self.stride) as u32);
    }
}

pub fn build(parts: &GpuParts) -> Result<Box<dyn GpuPass>> {
    let owner =
        parts.motion(NAME)?.plasticity.clone().ok_or_else(|| {
            Error::Gpu(format!("`{NAME}` is scheduled but no material is plastic"))
        })?;
    Ok(Box::new(Shared(owner)))
}
