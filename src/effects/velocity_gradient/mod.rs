//! The `velocity_gradient` pass (contract pass 4): the velocity gradient `L`, Bonet–Lok corrected or
//! standard, and the continuity rate `drho/dt` (seed eq 6).

pub mod gpu;
