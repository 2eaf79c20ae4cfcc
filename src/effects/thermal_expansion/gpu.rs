//! GPU twin of `thermal_expansion` (`shaders/thermal_expansion.wgsl`): per particle; reads
//! the two-float temperature, the material table and the alpha curve table (every material's
//! (T, alpha) points, f32), the density and the stress; writes `theta` and `T_e` and adds the
//! step's `work_thermal_expansion` to the particle's two-float book.

use crate::error::{Error, Result};
use crate::gpu::buffers::{module, Bind, Plan};
use crate::gpu::motion::{MotionFields, MotionPipe};
use crate::gpu::passes::{GpuParts, GpuPass, Shared, StepRecorder};
use crate::gpu::GpuContext;

pub use super::NAME;

pub struct ThermalExpansion {
    pipe: MotionPipe,
    n: u64,
}

impl ThermalExpansion {
    pub fn new(ctx: &GpuContext, f: &MotionFields) -> Result<ThermalExpansion> {
        let m = module(ctx, "thermal_expansion.wgsl", &crate::gpu::source(NAME))?;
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
                (8, ReadWrite),
                (23, Read),
                (24, Read),
                (25, Read),
                (34, ReadWrite),
            ],
            None,
        );
        Ok(ThermalExpansion {
            pipe,
            n: f.p.n as u64,
        })
    }

    pub fn record(&self, plan: &mut Plan) {
        self.pipe.record(plan, NAME, self.n, 0);
    }
}

impl StepRecorder for ThermalExpansion {
    fn record_step(&self, plan: &mut Plan, _k: u64) {
        self.record(plan);
    }
}

pub fn build(parts: &GpuParts) -> Result<Box<dyn GpuPass>> {
    let owner = parts
        .motion(NAME)?
        .expansion
        .clone()
        .ok_or_else(|| Error::Gpu(format!("`{NAME}` is scheduled but no material expands")))?;
    Ok(Box::new(Shared(owner)))
}
