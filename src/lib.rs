//! calor: SPH heat conduction with a CPU reference path (f64, rayon) and GPU compute passes.
//!
//! Data flows one way: `scene.toml` → [`scene::load`] → [`scene::ValidScene`] →
//! [`setup::build`] → [`schedule::Schedule`] → a [`backend::Backend`] → [`driver::run`] →
//! outputs (`final.csv`, `probes.csv`, `summary.json`, `frames/*.vtu`, `images/*.png`).

pub mod backend;
pub mod check;
pub mod checkpoint;
pub mod cpu;
pub mod device;
pub mod driver;
pub mod effects;
pub mod error;
pub mod gpu;
pub mod grid;
pub mod interrupt;
pub mod longrun;
pub mod output;
pub mod physics;
pub mod plot;
pub mod probes;
pub mod progress;
pub mod reference;
pub mod render;
pub mod resources;
pub mod runtime_dir;
pub mod scene;
pub mod schedule;
pub mod setup;
pub mod snapshot;
pub mod steps;
pub mod study;

pub use error::{Error, Result};

/// Load a scene by path or built-in name, with `--set` overrides. A path ending in `.k`,
/// `.key` or `.dyn` is read as an LS-DYNA keyword deck.
pub fn load_scene(arg: &str, overrides: &[String]) -> Result<scene::ValidScene> {
    load_scene_as(arg, overrides, false)
}

/// The same; `keyword` reads the file as a keyword deck whatever its extension.
pub fn load_scene_as(arg: &str, overrides: &[String], keyword: bool) -> Result<scene::ValidScene> {
    let path = std::path::Path::new(arg);
    if keyword || scene::keyword::is_deck(path) {
        return scene::keyword::load(path, overrides);
    }
    scene::load(&scene::SceneSource::resolve(arg)?, overrides)
}

/// Build and run a scene on the CPU reference backend.
pub fn run_cpu(scene: &scene::ValidScene, opts: &driver::RunOptions) -> Result<driver::RunResult> {
    let setup = setup::build(scene)?;
    let schedule = schedule::Schedule::build(scene);
    let mut backend = cpu::CpuBackend::new(scene, setup.clone(), &schedule);
    driver::run(scene, &setup, &mut backend, opts)
}

/// Build and run a scene on the GPU backend; returns the summary and, with
/// `gpu_opts.profile`, the per-pass timing table (or a note when timestamps are unsupported).
pub fn run_gpu(
    scene: &scene::ValidScene,
    opts: &driver::RunOptions,
    ctx: &gpu::GpuContext,
    gpu_opts: &gpu::GpuOptions,
) -> Result<(driver::RunResult, Option<String>)> {
    let setup = setup::build(scene)?;
    let schedule = schedule::Schedule::build(scene);
    let mut backend = gpu::GpuBackend::new(ctx, scene, &setup, &schedule, gpu_opts)?;
    let result = driver::run(scene, &setup, &mut backend, opts)?;
    let profile = gpu_opts.profile.then(|| {
        backend.profile_table().unwrap_or_else(|| {
            format!(
                "profile: {} does not support timestamp queries; no per-pass timing",
                ctx.report.name
            )
        })
    });
    Ok((result, profile))
}
