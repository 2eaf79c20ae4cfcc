//! The GPU twin of `integrate` (`gpu::integrate`, `shaders/integrate.wgsl`).

use std::rc::Rc;

use crate::error::Result;
use crate::gpu::buffers::Plan;
use crate::gpu::integrate::Integrate;
use crate::gpu::params::Step;
use crate::gpu::passes::{GpuParts, GpuPass};

struct Euler(Rc<Integrate>);

impl GpuPass for Euler {
    fn slots(&self) -> usize {
        1
    }
    fn write_step(&self, _t: f64, dt: f64, out: &mut [Step]) {
        out[0] = Step {
            dt: dt as f32,
            ..Default::default()
        };
    }
    fn record(&self, plan: &mut Plan, offsets: &[u32], _k: u64) {
        self.0.record(plan, offsets[0]);
    }
}

pub fn build(parts: &GpuParts) -> Result<Box<dyn GpuPass>> {
    Ok(Box::new(Euler(parts.integrate.clone())))
}
