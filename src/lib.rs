//! calor: SPH heat conduction with a CPU reference path (f64, rayon) and GPU compute passes.
//!
//! Data flows one way: `scene.toml` → [`scene::load`] → [`scene::ValidScene`] →
//! [`setup::build`] → [`schedule::Schedule`] → a [`backend::Backend`] → [`driver::run`] →
//! outputs (`final.csv`, `probes.csv`, `summary.json`, `frames/*.vtu`, `images/*.png`).

pub mod backend;
pub mod cpu;
pub mod driver;
pub mod error;
pub mod gpu;
pub mod output;
pub mod physics;
pub mod reference;
pub mod render;
pub mod scene;
pub mod schedule;
pub mod setup;
pub mod study;

pub use error::{Error, Result};

/// Load a scene by path or built-in name, with `--set` overrides.
pub fn load_scene(arg: &str, overrides: &[String]) -> Result<scene::ValidScene> {
    scene::load(&scene::SceneSource::resolve(arg)?, overrides)
}

/// Build and run a scene on the CPU reference backend.
pub fn run_cpu(scene: &scene::ValidScene, opts: &driver::RunOptions) -> Result<driver::RunResult> {
    let setup = setup::build(scene)?;
    let schedule = schedule::Schedule::build(scene);
    let mut backend = cpu::CpuBackend::new(scene, setup.clone(), &schedule);
    driver::run(scene, &setup, &mut backend, opts)
}
