//! The GPU twin of the every-step `neighbours` pass of a moving scene: the device grid fit,
//! the counting cell sort, every field permuted, the scene ids and boundary entries remapped
//! (`gpu::neighbours`, `shaders/neighbours.wgsl`), then summation density when the scene asks.

use crate::error::Result;
use crate::gpu::buffers::Plan;
use crate::gpu::motion::MotionPasses;
use crate::gpu::passes::{GpuParts, GpuPass};

use super::NAME;

struct Twin(MotionPasses);

impl GpuPass for Twin {
    fn record(&self, plan: &mut Plan, _offsets: &[u32], _k: u64) {
        self.0.record_neighbours(plan);
    }
}

pub fn build(parts: &GpuParts) -> Result<Box<dyn GpuPass>> {
    Ok(Box::new(Twin(parts.motion(NAME)?.clone())))
}
