//! `calor run` and `calor resume`, from a validated scene to its outputs: the memory estimate
//! checked before anything is allocated, the backend, and the long-run controls (a clean stop
//! on a signal, checkpoints, resuming).

use std::path::Path;
use std::time::Duration;

use crate::checkpoint::{scene_hash, Checkpoint, SceneOrigin};
use crate::driver::{self, CheckpointPlan, LongRun, RunOptions, RunResult};
use crate::error::{Error, Result};
use crate::gpu::{GpuContext, GpuOptions};
use crate::interrupt::Stop;
use crate::resources::{self, MemoryEstimate};
use crate::scene::ValidScene;
use crate::schedule::Schedule;

/// One run to launch.
pub struct Launch<'a> {
    pub scene: &'a ValidScene,
    /// Where the scene came from (recorded in checkpoints).
    pub origin: SceneOrigin,
    pub opts: RunOptions,
    /// The GPU backend on this context, or the CPU when `None`.
    pub gpu: Option<(&'a GpuContext, GpuOptions)>,
    /// Time every pass on the CPU backend (`--profile`; the GPU's is `GpuOptions::profile`).
    pub cpu_profile: bool,
    pub checkpoint_every: Option<Duration>,
    pub resume: Option<Checkpoint>,
    pub stop: Option<&'a Stop>,
    pub warn: Option<&'a dyn Fn(&str)>,
}

/// Checks memory, builds the backend and runs; returns the result and, with
/// `GpuOptions::profile` (`cpu_profile` on the CPU), the per-pass timing table (or a note).
pub fn launch(l: Launch) -> Result<(RunResult, Option<String>)> {
    let scene = l.scene;
    let est = MemoryEstimate::new(scene, l.gpu.is_some());
    resources::check_host(scene, &est)?;
    if let Some((ctx, _)) = &l.gpu {
        resources::check_gpu(scene, &est, &ctx.report.name, &ctx.limits())?;
    }
    if let Some(c) = &l.resume {
        let want = if l.gpu.is_some() { "gpu" } else { "cpu" };
        if c.backend != want {
            return Err(Error::Input {
                file: crate::checkpoint::FILE.into(),
                message: format!(
                    "the checkpoint holds {} state; it resumes on the {} backend only",
                    c.backend, c.backend
                ),
            });
        }
    }
    let long = LongRun {
        stop: l.stop,
        checkpoint: l.checkpoint_every.map(|every| CheckpointPlan {
            every,
            origin: l.origin.clone(),
            scene_hash: scene_hash(scene),
        }),
        resume: l.resume,
        warn: l.warn,
        memory_estimate: Some(est.host()),
    };
    let setup = crate::setup::build(scene)?;
    let schedule = Schedule::build(scene);
    match l.gpu {
        None => {
            let mut be = crate::cpu::CpuBackend::with_profile(
                scene,
                setup.clone(),
                &schedule,
                l.cpu_profile,
            );
            let result = driver::run_long(scene, &setup, &mut be, &l.opts, &long)?;
            Ok((result, be.profile_table()))
        }
        Some((ctx, gpu_opts)) => {
            let mut be = crate::gpu::GpuBackend::new(ctx, scene, &setup, &schedule, &gpu_opts)?;
            let result = driver::run_long(scene, &setup, &mut be, &l.opts, &long)?;
            let profile = gpu_opts.profile.then(|| {
                be.profile_table().unwrap_or_else(|| {
                    format!(
                        "profile: {} does not support timestamp queries; no per-pass timing",
                        ctx.report.name
                    )
                })
            });
            Ok((result, profile))
        }
    }
}

/// The checkpoint in `dir` and the scene it resumes, refused (exit 2) when it was written by
/// another calor version or its scene no longer resolves to the same scene.
pub fn open_checkpoint(dir: &Path) -> Result<(Checkpoint, ValidScene)> {
    let c = Checkpoint::read(dir)?;
    let file = dir.join(crate::checkpoint::FILE).display().to_string();
    let scene = c.scene(&file)?;
    let n = scene.output_times.len();
    if c.segment >= n {
        return Err(Error::Input {
            file,
            message: format!(
                "the checkpoint is at output segment {} of a scene with {n}",
                c.segment
            ),
        });
    }
    Ok((c, scene))
}
