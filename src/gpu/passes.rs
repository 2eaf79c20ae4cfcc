//! The trait every GPU twin implements, and what the backend lends them when it builds the
//! every-step passes. `GpuBackend` lays out each pass's per-step records (a `Step` uniform
//! each, at dynamic offsets) and records the passes in schedule order, knowing none of them
//! by name.

use std::rc::Rc;

use super::boundary::Boundary;
use super::buffers::Plan;
use super::heat::Heat;
use super::integrate::Integrate;
use super::motion::MotionPasses;
use super::params::Step;
use crate::scene::BoundaryKind;

/// A GPU twin: the f32 device version of one every-step pass.
pub trait GpuPass {
    /// `Step` records it needs per step.
    fn slots(&self) -> usize {
        0
    }
    /// Its records for the step from `t` to `t + dt` (curves evaluated in f64 at the step's
    /// time, as on the CPU), `slots()` of them.
    fn write_step(&self, _t: f64, _dt: f64, _out: &mut [Step]) {}
    /// Its dispatches for the `k`-th step of a submission; `offsets` are the dynamic
    /// offsets of its `Step` records (the motion passes read their own records of step `k`,
    /// written by `GpuMotion::write_steps`).
    fn record(&self, plan: &mut Plan, offsets: &[u32], k: u64);
}

/// The pipeline owners the passes dispatch, and the thermal conditions.
pub struct GpuParts {
    pub heat: Rc<Heat>,
    pub boundary: Rc<Boundary>,
    pub integrate: Rc<Integrate>,
    pub kinds: Vec<BoundaryKind>,
    /// `(first entry, entries)` per condition.
    pub ranges: Vec<(u32, u32)>,
    /// The motion pass owners of a scene whose particles move.
    pub motion: Option<MotionPasses>,
}

impl GpuParts {
    /// The motion passes, or an error naming the pass that needs them.
    pub fn motion(&self, pass: &str) -> crate::error::Result<&MotionPasses> {
        self.motion.as_ref().ok_or_else(|| {
            crate::error::Error::Gpu(format!(
                "the pass `{pass}` runs on moving particles, but the scene has no motion fields"
            ))
        })
    }
}
