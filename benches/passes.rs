//! Pass throughput: particles/s and neighbour interactions/s for each CPU pass, and the GPU's
//! whole step for both heat forms (with its per-pass timestamp profile), on cubic lattices
//! (cubic spline, h = 1.3 dx), plus bytes per particle. Prints a table and writes
//! `target/bench.csv`. `CALOR_BENCH_SIZES=10000,100000,1000000` picks the particle counts
//! (default 10^4 and 10^5); `CALOR_BENCH_BACKENDS=cpu,gpu` the backends (default both, GPU
//! when an adapter exists).

use std::io::Write;
use std::time::Instant;

use calor::backend::{Backend, Guard};
use calor::cpu::{density, heat, integrate, CpuBackend, Neighbours};
use calor::gpu::{GpuBackend, GpuContext, GpuOptions};
use calor::physics::heat::{ConductivityMean, HeatParams};
use calor::physics::Kernel;
use calor::schedule::Schedule;

fn cube_scene(n_side: usize) -> calor::scene::ValidScene {
    let dx = 1.0 / n_side as f64;
    let text = format!(
        "[time]\nend = 1.0\n[materials.m]\ndensity = 1.0\nspecific_heat = 1.0\nconductivity = 1.0\n\
         [[blocks]]\nname = \"cube\"\nmaterial = \"m\"\norigin = [0.0, 0.0, 0.0]\nsize = [1.0, 1.0, 1.0]\ndx = {dx}\n\
         [[initial]]\nkind = \"noise\"\namplitude = 1.0\n\
         [[boundary]]\nkind = \"flux\"\nselect = {{ block = \"cube\", face = \"xmin\" }}\nq = 1.0\n"
    );
    let src = calor::scene::SceneSource {
        label: "bench".into(),
        stem: "bench".into(),
        text,
    };
    calor::scene::load(&src, &[]).expect("bench scene")
}

/// Best of `reps` timings of `f`, in seconds.
fn time(reps: usize, mut f: impl FnMut()) -> f64 {
    (0..reps)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let sizes: Vec<usize> = std::env::var("CALOR_BENCH_SIZES")
        .ok()
        .map(|s| s.split(',').filter_map(|v| v.trim().parse().ok()).collect())
        .unwrap_or_else(|| vec![10_000, 100_000]);
    let backends = std::env::var("CALOR_BENCH_BACKENDS").unwrap_or_else(|_| "cpu,gpu".into());
    let ctx = if backends.contains("gpu") {
        match GpuContext::new(None) {
            Ok(c) => Some(c),
            Err(e) => {
                eprintln!("no GPU benchmarks: {e}");
                None
            }
        }
    } else {
        None
    };
    let mut rows = Vec::new();
    println!(
        "{:<10} {:<26} {:>10} {:>14} {:>16} {:>12}",
        "backend", "pass", "N", "particles/s", "interactions/s", "bytes/part."
    );
    for &n in &sizes {
        let side = (n as f64).cbrt().round() as usize;
        let scene = cube_scene(side);
        if let Some(ctx) = &ctx {
            rows.extend(gpu_rows(ctx, side));
        }
        if !backends.contains("cpu") {
            continue;
        }
        let setup = calor::setup::build(&scene).expect("setup");
        let st = &setup.state;
        let np = st.len();
        let reps = if np > 200_000 { 2 } else { 5 };
        let mut nb = Neighbours::default();
        let t_nb = time(reps.min(2), || nb = Neighbours::build(st));
        let pairs = nb.pairs() as f64;
        let p = HeatParams {
            kernel: Kernel::Cubic,
            mean: ConductivityMean::Harmonic,
            eta_over_h: 0.1,
        };
        let t_density = time(reps, || {
            std::hint::black_box(density::density_summation(st, &nb, Kernel::Cubic));
        });
        let mut power = vec![0.0; np];
        let t_fly = time(reps, || {
            heat::heat_exchange(st, &setup.materials, &nb, &p, &mut power)
        });
        let mut cond = heat::Conductances::default();
        let t_cond = time(reps.min(2), || {
            cond = heat::Conductances::build(st, &setup.materials, &nb, &p)
        });
        let t_pre = time(reps, || {
            heat::heat_exchange_precomputed(st, &nb, &cond, &mut power)
        });
        let held = vec![false; np];
        let mut next = vec![0.0; np];
        let t_int = time(reps, || {
            integrate::forward_euler(st, &setup.materials, &power, &held, 1e-6, None, &mut next);
        });
        let schedule = Schedule::build(&scene);
        let mut be = CpuBackend::new(&scene, setup.clone(), &schedule);
        let dt = be.stable_dt(0.1).unwrap();
        let steps = if np > 200_000 { 5 } else { 20 };
        let guard = Guard { bounds: None };
        let t_step = time(2, || {
            be.advance(0.0, dt, steps, &guard).unwrap();
        }) / steps as f64;
        // Memory the heat step touches per particle: state (position, mass, density, T,
        // material, h, dx, block: 72 B), power and next T (16 B), neighbour offsets (8 B) and
        // indices (4 B per entry), and for the precomputed form 8 B per stored weight.
        let state_bytes = 72.0 + 16.0 + 8.0 + 4.0 * pairs / np as f64;
        let weight_bytes = cond.bytes() as f64 / np as f64;
        for (pass, t, with_pairs, bytes) in [
            ("neighbours (cell sort)", t_nb, true, f64::NAN),
            ("density", t_density, true, f64::NAN),
            ("conductances (once)", t_cond, true, f64::NAN),
            ("heat_exchange on_the_fly", t_fly, true, state_bytes),
            (
                "heat_exchange precomputed",
                t_pre,
                true,
                state_bytes + weight_bytes,
            ),
            ("integrate", t_int, false, f64::NAN),
            ("whole step", t_step, true, state_bytes + weight_bytes),
        ] {
            let ps = np as f64 / t;
            let is = if with_pairs { pairs / t } else { f64::NAN };
            println!(
                "{:<10} {:<26} {:>10} {:>14.3e} {:>16.3e} {:>12.0}",
                "cpu", pass, np, ps, is, bytes
            );
            rows.push(format!("cpu,{pass},{np},{t:e},{ps:e},{is:e},{bytes}"));
        }
    }
    if let Some(ctx) = &ctx {
        println!("gpu adapter: {} ({})", ctx.report.name, ctx.report.backend);
    }
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target");
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join("bench.csv");
    let mut f = std::fs::File::create(&path).expect("bench.csv");
    writeln!(
        f,
        "backend,pass,particles,seconds,particles_per_second,interactions_per_second,bytes_per_particle"
    )
    .unwrap();
    for r in rows {
        writeln!(f, "{r}").unwrap();
    }
    println!("wrote {}", path.display());
}

/// The GPU's whole step for both heat forms: particle-steps/s, interactions/s and the device
/// bytes per particle; the per-pass timestamp profile is printed for each.
fn gpu_rows(ctx: &GpuContext, side: usize) -> Vec<String> {
    let mut rows = Vec::new();
    for form in ["on_the_fly", "precomputed"] {
        let mut scene = cube_scene(side);
        scene.heat_form = if form == "precomputed" {
            calor::scene::HeatForm::Precomputed
        } else {
            calor::scene::HeatForm::OnTheFly
        };
        let setup = calor::setup::build(&scene).expect("setup");
        let schedule = Schedule::build(&scene);
        let np = setup.state.len();
        let t0 = Instant::now();
        let mut be = match GpuBackend::new(
            ctx,
            &scene,
            &setup,
            &schedule,
            &GpuOptions {
                profile: true,
                ..Default::default()
            },
        ) {
            Ok(b) => b,
            Err(e) => {
                println!(
                    "{:<10} {:<26} {:>10} {e}",
                    "gpu",
                    format!("whole step {form}"),
                    np
                );
                continue;
            }
        };
        let t_setup = t0.elapsed().as_secs_f64();
        let dt = be.stable_dt(0.1).unwrap();
        let steps = if np > 2_000_000 {
            3
        } else if np > 200_000 {
            10
        } else {
            50
        };
        let guard = Guard { bounds: None };
        be.advance(0.0, dt, 1, &guard).unwrap();
        let _ = be.energy();
        let t = time(2, || {
            be.advance(0.0, dt, steps, &guard).unwrap();
            let _ = be.energy();
        }) / steps as f64;
        let pairs = be.mean_neighbours() * np as f64;
        let bytes = be.gpu_bytes() as f64 / np as f64;
        let ps = np as f64 / t;
        let pass = format!("whole step {form}");
        println!(
            "{:<10} {:<26} {:>10} {:>14.3e} {:>16.3e} {:>12.0}",
            "gpu",
            pass,
            np,
            ps,
            pairs / t,
            bytes
        );
        println!(
            "{:<10} {:<26} {:>10} {:>14.3e}",
            "gpu",
            format!("setup {form} (s)"),
            np,
            t_setup
        );
        if let Some(p) = be.profile_table() {
            for line in p.lines() {
                println!("    {line}");
            }
        }
        rows.push(format!(
            "gpu,{pass},{np},{t:e},{ps:e},{:e},{bytes}",
            pairs / t
        ));
    }
    rows
}
