//! One folder per effect: its spec (`mod.rs`), CPU twin (`cpu.rs`, f64 reference) and GPU twin
//! (`gpu.rs`, the owner of `shaders/<effect>.wgsl`).

pub mod force;
pub mod integrate_motion;
pub mod rigid_motion;
pub mod stress_rate;
pub mod thermal_expansion;
pub mod velocity_gradient;
