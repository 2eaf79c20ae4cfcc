//! The `force` pass (contract pass 6): the symmetric momentum equation (seed eq 7) with artificial
//! viscosity and stress, gravity, and the viscous dissipation rate.

pub mod gpu;
