//! The trait every GPU twin implements, and what the backend lends them when it builds the
//! every-step passes. `GpuBackend` lays out each pass's per-step records (a `Step` uniform
//! each, at dynamic offsets) and records the passes in schedule order, knowing none of them
//! by name.

use std::rc::Rc;

use super::boundary::Boundary;
use super::buffers::Plan;
use super::heat::Heat;
use super::integrate::Integrate;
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
    /// Its dispatches for one step; `offsets` are the dynamic offsets of its records.
    fn record(&self, plan: &mut Plan, offsets: &[u32]);
}

/// The pipeline owners the passes dispatch, and the thermal conditions.
pub struct GpuParts {
    pub heat: Rc<Heat>,
    pub boundary: Rc<Boundary>,
    pub integrate: Rc<Integrate>,
    pub kinds: Vec<BoundaryKind>,
    /// `(first entry, entries)` per condition.
    pub ranges: Vec<(u32, u32)>,
}
