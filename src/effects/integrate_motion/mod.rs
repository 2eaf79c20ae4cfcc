//! The `integrate_motion` pass (contract pass 7): symplectic Euler, velocity conditions, XSPH,
//! the domain check.

pub mod gpu;
