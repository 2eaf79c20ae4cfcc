//! The `rigid_motion` pass (a `[motion]` scene): positions and velocities of a rigid map.

pub mod gpu;
