//! The `stress_rate` pass (contract pass 5): Hooke + Jaumann `dS/dt`, and each particle's side of
//! the momentum term (`sigma/rho^2`, sound speed, artificial stress).

pub mod gpu;
