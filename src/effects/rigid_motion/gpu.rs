//! GPU twin of `rigid_motion` (`shaders/rigid_motion.wgsl`): per particle, positions and
//! velocities of the rigid map at t + dt from the reference positions (the map itself is
//! evaluated in f64 on the host, `gpu::motion::rigid_map`, one record per step).

use std::rc::Rc;

use crate::error::{Error, Result};
use crate::gpu::buffers::{module, Bind, Plan};
use crate::gpu::motion::{MotionFields, MotionPipe};
use crate::gpu::passes::{GpuParts, GpuPass};
use crate::gpu::GpuContext;

pub use super::NAME;

pub struct RigidMotion {
    pipe: MotionPipe,
    n: u64,
}

impl RigidMotion {
    pub fn new(ctx: &GpuContext, f: &MotionFields) -> Result<RigidMotion> {
        let m = module(ctx, "rigid_motion.wgsl", &crate::gpu::source(NAME))?;
        use Bind::*;
        let step = Some((
            &f.rigid_steps,
            std::mem::size_of::<crate::gpu::params::RigidStep>() as u64,
        ));
        let pipe = f.pipe(
            ctx,
            &m,
            NAME,
            &[(0, Uniform), (1, ReadWrite), (3, ReadWrite), (4, Read)],
            step,
        );
        Ok(RigidMotion {
            pipe,
            n: f.p.n as u64,
        })
    }

    /// With the rigid record at `offset`.
    pub fn record(&self, plan: &mut Plan, offset: u32) {
        self.pipe.record(plan, NAME, self.n, offset);
    }
}

/// The every-step twin, reading the rigid record of step `k`.
struct Twin(Rc<RigidMotion>, u64);

impl GpuPass for Twin {
    fn record(&self, plan: &mut Plan, _offsets: &[u32], k: u64) {
        self.0.record(plan, (k * self.1) as u32);
    }
}

pub fn build(parts: &GpuParts) -> Result<Box<dyn GpuPass>> {
    let m = parts.motion(NAME)?;
    let owner = m.rigid.clone().ok_or_else(|| {
        Error::Gpu(format!(
            "`{NAME}` is scheduled but the scene has no [motion]"
        ))
    })?;
    Ok(Box::new(Twin(owner, m.rigid_stride)))
}
