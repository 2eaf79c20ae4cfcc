//! The GPU twin of `heat_exchange` (`gpu::heat`, `shaders/heat.wgsl`).

use std::rc::Rc;

use crate::error::Result;
use crate::gpu::buffers::Plan;
use crate::gpu::heat::Heat;
use crate::gpu::passes::{GpuParts, GpuPass};

struct Exchange(Rc<Heat>);

impl GpuPass for Exchange {
    fn record(&self, plan: &mut Plan, _offsets: &[u32], _k: u64) {
        self.0.record(plan);
    }
}

pub fn exchange(parts: &GpuParts) -> Result<Box<dyn GpuPass>> {
    Ok(Box::new(Exchange(parts.heat.clone())))
}
