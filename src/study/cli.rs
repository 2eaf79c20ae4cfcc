//! `calor study` as the command line runs it: the grids, the runs, the three files, and the
//! summary printed at the end.

use std::path::Path;

use super::{
    convergence, markdown, plot, preset_for, seed_comparison, write_csv, Grid, JobCost, Row,
    StudyBackend, Vary,
};
use crate::driver::RunOptions;
use crate::error::{Error, Result};
use crate::scene::SceneSource;

/// Particle-steps per second this estimate assumes: the f64 CPU path and lavapipe (the
/// shaders on the same cores) as measured on a 2-core machine (the preset's 60 CPU and 60
/// GPU runs took about 7 and 33 minutes there), and a hardware GPU, for which only an order of
/// magnitude is known.
pub const CPU_RATE: f64 = 3.0e6;
pub const SOFTWARE_GPU_RATE: f64 = 7.0e5;
pub const HARDWARE_GPU_RATE: f64 = 1.0e8;
/// The same for a moving step (every motion pass and a neighbour re-sort per step):
/// BENCHMARKS.md's moving step at 1e4-1e5 particles on a quiet 2-core machine (CPU 6.6e4 to
/// 6.9e4, lavapipe 3.0e4 to 3.2e4); a hardware GPU again only to an order of magnitude.
pub const MOVING_CPU_RATE: f64 = 6.5e4;
pub const MOVING_SOFTWARE_GPU_RATE: f64 = 3.0e4;
pub const MOVING_HARDWARE_GPU_RATE: f64 = 1.0e7;

/// What the study will cost, in words, before it starts.
pub fn estimate(cost: &[JobCost], software_gpu: bool) -> String {
    let sum = |b: StudyBackend| {
        cost.iter()
            .filter(|c| c.backend == b)
            .fold(0.0, |a, c| a + c.particle_steps)
    };
    let (cpu, gpu) = (sum(StudyBackend::Cpu), sum(StudyBackend::Gpu));
    let seconds: f64 = cost
        .iter()
        .map(|c| c.particle_steps / rate(c, software_gpu))
        .sum();
    let when = if seconds < 120.0 {
        format!("{seconds:.0} s")
    } else {
        format!("{:.0} minutes", seconds / 60.0)
    };
    let moving = cost.iter().any(|c| c.moving);
    // The rates of the kind of step the study runs, for the message.
    let at = |backend| {
        let c = JobCost {
            backend,
            particle_steps: 0.0,
            moving,
        };
        rate(&c, software_gpu)
    };
    format!(
        "study: {} runs, {:.2e} particle-steps ({:.2e} cpu, {:.2e} gpu); estimate about {when} at {:.1e} particle-steps/s on the CPU{}{}{} (rates from a 2-core machine; yours differ)",
        cost.len(),
        cpu + gpu,
        cpu,
        gpu,
        at(StudyBackend::Cpu),
        if gpu > 0.0 {
            format!(" and {:.1e} on the GPU", at(StudyBackend::Gpu))
        } else {
            String::new()
        },
        if moving {
            " for a moving step (steps planned from the initial state's limits)"
        } else {
            ""
        },
        if software_gpu && gpu > 0.0 {
            " (a software adapter: the shaders run on the CPU)"
        } else {
            ""
        }
    )
}

/// The particle-steps per second a run is estimated at.
pub fn rate(c: &JobCost, software_gpu: bool) -> f64 {
    match (c.backend, c.moving, software_gpu) {
        (StudyBackend::Cpu, false, _) => CPU_RATE,
        (StudyBackend::Cpu, true, _) => MOVING_CPU_RATE,
        (StudyBackend::Gpu, false, true) => SOFTWARE_GPU_RATE,
        (StudyBackend::Gpu, false, false) => HARDWARE_GPU_RATE,
        (StudyBackend::Gpu, true, true) => MOVING_SOFTWARE_GPU_RATE,
        (StudyBackend::Gpu, true, false) => MOVING_HARDWARE_GPU_RATE,
    }
}

/// Run a study: `vary` empty means the preset grids; `backends` empty means every backend
/// the machine has.
pub fn run(scene: &str, vary: &[String], backends: &[String], out: &Path) -> Result<Vec<Row>> {
    let src = SceneSource::resolve(scene)?;
    let mut chosen: Vec<StudyBackend> = backends
        .iter()
        .flat_map(|b| b.split(','))
        .filter(|b| !b.is_empty())
        .map(StudyBackend::parse)
        .collect::<Result<_>>()?;
    if chosen.is_empty() {
        chosen = vec![StudyBackend::Cpu, StudyBackend::Gpu];
    }
    // A scene with an every-step pass the GPU cannot run yet is studied on the CPU alone.
    if chosen.contains(&StudyBackend::Gpu) {
        let base = crate::scene::load(&src, &[])?;
        if let Some(p) = crate::schedule::Schedule::build(&base).without_gpu_twin() {
            eprintln!(
                "notice: the study runs the CPU backend only: the `{}` pass has no GPU twin yet",
                p.name()
            );
            chosen.retain(|b| *b == StudyBackend::Cpu);
        }
    }
    let ctx = if chosen.contains(&StudyBackend::Gpu) {
        match crate::gpu::GpuContext::new(None) {
            Ok(c) => Some(c),
            Err(e) => {
                eprintln!("notice: the study runs the CPU backend only: {e}");
                chosen.retain(|b| *b == StudyBackend::Cpu);
                None
            }
        }
    } else {
        None
    };
    let mut grids = if vary.is_empty() {
        preset_for(&src.stem)
    } else {
        vec![Grid {
            varies: vary.iter().map(|v| Vary::parse(v)).collect::<Result<_>>()?,
            backends: Vec::new(),
        }]
    };
    for g in &mut grids {
        g.backends = if g.backends.is_empty() {
            chosen.clone()
        } else {
            g.backends
                .iter()
                .copied()
                .filter(|b| chosen.contains(b))
                .collect()
        };
    }
    let software_gpu = ctx.as_ref().is_some_and(|c| c.report.device_type == "Cpu");
    eprintln!(
        "{}",
        estimate(&super::plan_cost(&src, &grids)?, software_gpu)
    );
    let mut runner = |scene: &crate::scene::ValidScene,
                      backend: StudyBackend,
                      opts: &RunOptions| match backend {
        StudyBackend::Cpu => crate::run_cpu(scene, opts),
        StudyBackend::Gpu => match &ctx {
            Some(ctx) => crate::run_gpu(scene, opts, ctx, &Default::default()).map(|(r, _)| r),
            None => Err(Error::Gpu(crate::device::NO_ADAPTER_HELP.into())),
        },
    };
    let rows = super::run(&src, &grids, &mut runner, |n, total, label| {
        if n < total {
            eprintln!("[{}/{total}] {label}", n + 1);
        }
    })?;
    crate::output::create_dir(out)?;
    write_csv(&out.join("study.csv"), &rows)?;
    let table = markdown(&rows);
    let mut md = format!("# calor study: {}\n\n{table}\n", src.stem);
    let orders = convergence(&rows);
    if !orders.is_empty() {
        md.push_str("\n## Observed convergence order (L-inf, h = 1.3 dx, C_th = 0.1)\n\n| series | dx | order |\n|---|---|---|\n");
        for (s, dx, p) in &orders {
            md.push_str(&format!("| {s} | {dx} | {p:.2} |\n"));
        }
    }
    crate::output::write_atomic(&out.join("study.md"), |w| w.write_all(md.as_bytes()))?;
    let what = if rows.iter().any(|r| !r.quantities.is_empty()) {
        "each quantity vs wall time, reference bands shaded"
    } else {
        "L-inf error vs wall time"
    };
    let img = plot::draw(&rows, &format!("{}: {what}", src.stem))?;
    crate::render::write_png(&out.join("study.png"), &img)?;
    print!("{md}");
    if src.stem == "bar-dirichlet" {
        let scene = crate::scene::load(&src, &[])?;
        let setup = crate::setup::build(&scene)?;
        let schedule = crate::schedule::Schedule::build(&scene);
        let mut be = crate::cpu::CpuBackend::new(&scene, setup, &schedule);
        let dt = crate::backend::Backend::stable_dt(&mut be, scene.c_th)?;
        println!(
            "\n{}",
            seed_comparison(dt, scene.c_th, (scene.end_time / dt).ceil() as u64)
        );
    }
    println!(
        "wrote {}, study.md, study.png",
        out.join("study.csv").display()
    );
    Ok(rows)
}
