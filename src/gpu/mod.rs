//! The GPU backend: wgpu compute passes, one owner per shader in `shaders/`.

pub mod context;

pub use context::GpuContext;
