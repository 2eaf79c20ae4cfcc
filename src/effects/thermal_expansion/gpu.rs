//! GPU twin of `thermal_expansion` (`shaders/thermal_expansion.wgsl`): per particle; reads
//! the two-float temperature, the material table and the alpha curve table (every material's
//! (T, alpha) points, f32); writes `theta` and `T_e`.

use std::rc::Rc;

use crate::error::{Error, Result};
use crate::gpu::buffers::{module, Bind, Plan};
use crate::gpu::motion::{MotionFields, MotionPipe};
use crate::gpu::passes::{GpuParts, GpuPass};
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
                (5, Read),
                (8, ReadWrite),
                (23, Read),
                (24, Read),
                (25, Read),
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

/// The every-step twin: the owner [`GpuMotion`](crate::gpu::motion::GpuMotion) built.
struct Twin(Rc<ThermalExpansion>);

impl GpuPass for Twin {
    fn record(&self, plan: &mut Plan, _offsets: &[u32], _k: u64) {
        self.0.record(plan);
    }
}

pub fn build(parts: &GpuParts) -> Result<Box<dyn GpuPass>> {
    let owner = parts
        .motion(NAME)?
        .expansion
        .clone()
        .ok_or_else(|| Error::Gpu(format!("`{NAME}` is scheduled but no material expands")))?;
    Ok(Box::new(Twin(owner)))
}
