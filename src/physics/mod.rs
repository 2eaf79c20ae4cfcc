//! Backend-free physics: the formulas both backends share. The CPU twin calls these
//! functions; each WGSL shader mirrors them with a comment pointing here.

pub mod analytic;
pub mod boundary;
pub mod curve;
pub mod heat;
pub mod kernel;
pub mod material;
pub mod mechanics;
pub mod periodic;
pub mod plasticity;
pub mod timestep;
pub mod wall;

pub use curve::Curve;
pub use kernel::Kernel;
