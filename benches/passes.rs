//! Pass throughput: particles/s and neighbour interactions/s for each CPU pass, and the GPU's
//! whole step for both heat forms (with its per-pass timestamp profile), on cubic lattices
//! (cubic spline, h = 1.3 dx), plus bytes per particle. Prints a table and writes
//! `target/bench.csv`. `CALOR_BENCH_SIZES=10000,100000,1000000` picks the particle counts
//! (default 10^4 and 10^5; empty for none); `CALOR_BENCH_BACKENDS=cpu,gpu` the backends
//! (default both, GPU when an adapter exists).
//!
//! First, with the CPU backend: "cpu on-the-fly heat, seed bar", the issue 8 figure (PySPH
//! runs the same operator at 3.05e6 particle-steps/s, `scripts/pysph-compare.sh`): the heat
//! pass alone, the neighbour rebuild a moving particle pays every step, and the whole step.
//! With the GPU: the cost of a re-sort (counting sort + permutes) against a heat pass at
//! `CALOR_RESORT_SIDE`^3 particles (default 46, 97,336; 100 for 10^6).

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
    if backends.contains("cpu") {
        rows.extend(seed_bar_rows());
    }
    if let Some(ctx) = &ctx {
        rows.extend(resort_rows(ctx));
    }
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

/// "cpu on-the-fly heat, seed bar": `bar-dirichlet --set heat.form=on_the_fly` (10^4
/// particles, 1.3 dx), with the run's own thread pool.
fn seed_bar_rows() -> Vec<String> {
    let scene = calor::load_scene("bar-dirichlet", &["heat.form=on_the_fly".to_string()])
        .expect("bar-dirichlet");
    let setup = calor::setup::build(&scene).expect("setup");
    let st = &setup.state;
    let np = st.len();
    let reps = 50;
    let mut nb = Neighbours::build(st);
    let pairs = nb.pairs() as f64;
    let p = HeatParams {
        kernel: scene.kernel,
        mean: scene.conductivity_mean,
        eta_over_h: scene.eta_over_h,
    };
    let mut power = vec![0.0; np];
    // Best of `reps` single passes: the pass is ~1 ms, so each timing is one pass.
    let t_heat = time(reps, || {
        heat::heat_exchange(st, &setup.materials, &nb, &p, &mut power)
    });
    let t_general = time(reps, || {
        heat::heat_exchange_general(st, &setup.materials, &nb, &p, &mut power)
    });
    // Linked lists (what a conducting run builds): each pair's conductance once.
    let mut linked = nb.clone();
    let t_link = time(reps, || {
        linked = nb.clone();
        linked.link();
    });
    let t_linked = time(reps, || {
        heat::heat_exchange(st, &setup.materials, &linked, &p, &mut power)
    });
    let t_nb = time(reps, || nb = Neighbours::build(st));
    let schedule = Schedule::build(&scene);
    let mut be = CpuBackend::new(&scene, setup.clone(), &schedule);
    let dt = be.stable_dt(scene.c_th).unwrap();
    let guard = Guard { bounds: None };
    let steps = 20;
    let t_step = time(5, || {
        be.advance(0.0, dt, steps, &guard).unwrap();
    }) / steps as f64;
    let case = "cpu on-the-fly heat, seed bar";
    println!(
        "{case}: {np} particles, {:.1} neighbours each, {} threads",
        pairs / np as f64,
        rayon::current_num_threads()
    );
    let mut rows = Vec::new();
    for (pass, t) in [
        ("seed bar heat_exchange", t_linked),
        ("seed bar heat (unlinked)", t_heat),
        ("seed bar heat (general)", t_general),
        ("seed bar link lists", t_link),
        ("seed bar neighbours", t_nb),
        ("seed bar whole step", t_step),
        ("seed bar step + rebuild", t_step + t_nb),
    ] {
        let ps = np as f64 / t;
        println!(
            "{:<10} {:<26} {:>10} {:>14.3e} {:>16.3e} {:>9.3} ms",
            "cpu",
            pass,
            np,
            ps,
            pairs / t,
            t * 1e3
        );
        rows.push(format!("cpu,{pass},{np},{t:e},{ps:e},{:e},", pairs / t));
    }
    println!(
        "{case}: {:.2e} particle-steps/s = {:.2}x PySPH's 3.05e6 (unlinked lists {:.2e}); whole static step {:.2e}, \
         with the neighbour rebuild of a moving step {:.2e}",
        np as f64 / t_linked,
        np as f64 / t_linked / 3.05e6,
        np as f64 / t_heat,
        np as f64 / t_step,
        np as f64 / (t_step + t_nb)
    );
    rows
}

/// A re-sort (the counting sort and the permutes of the four particle arrays and the ids, as
/// a re-sort of cell-order arrays runs them) against the GPU heat pass and whole step, on a
/// lattice of `CALOR_RESORT_SIDE`^3 particles; issue 8 asks that it cost less than the heat
/// pass at 10^6 particles.
fn resort_rows(ctx: &GpuContext) -> Vec<String> {
    use calor::gpu::buffers::{wait, Alloc, Plan};
    use calor::gpu::cell_sort;
    let side: usize = std::env::var("CALOR_RESORT_SIDE")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(46);
    let best = |reps: usize, f: &mut dyn FnMut()| time(reps, f);
    let mut scene = cube_scene(side);
    scene.heat_form = calor::scene::HeatForm::OnTheFly;
    let s = calor::setup::build(&scene).expect("setup");
    let n = s.state.len();
    let mut gpu = match GpuBackend::new(
        ctx,
        &scene,
        &s,
        &Schedule::build(&scene),
        &GpuOptions::default(),
    ) {
        Ok(b) => b,
        Err(e) => {
            println!("{:<10} {:<26} {:>10} {e}", "gpu", "re-sort", n);
            return Vec::new();
        }
    };
    let dt = gpu.stable_dt(0.1).unwrap();
    let step = best(3, &mut || {
        gpu.advance(0.0, dt, 1, &Guard { bounds: None }).unwrap();
        gpu.energy().unwrap();
    });
    let heat = best(3, &mut || {
        gpu.heat_power().unwrap();
    });
    let grid = cell_sort::grid(&s.state);
    let g = cell_sort::sort_grid(&grid, n as u32);
    let mut alloc = Alloc::new(ctx);
    let pos: Vec<[f32; 4]> = s
        .state
        .position
        .iter()
        .map(|p| {
            let r = [0, 1, 2].map(|a| (p[a] - grid.origin[a]) as f32);
            [r[0], r[1], r[2], s.state.h[0] as f32]
        })
        .collect();
    let nb = n as u64;
    let ids: Vec<u32> = (0..n as u32).collect();
    let mut b = |label: &str, bytes: u64| alloc.zeroed(label, bytes, true).unwrap();
    let (pos2, mat, mat2, temp, temp2, held, held2, ids2) = (
        b("p", nb * 16),
        b("m", nb * 16),
        b("m2", nb * 16),
        b("t", nb * 8),
        b("t2", nb * 8),
        b("h", nb * 4),
        b("h2", nb * 4),
        b("i2", nb * 4),
    );
    let cells = b("c", g.cells as u64 * 8);
    let pos1 = alloc.init("p", &pos, true).unwrap();
    let ids1 = alloc.init("i", &ids, true).unwrap();
    let sort = cell_sort::CellSort::new(
        ctx,
        &mut alloc,
        &pos1,
        Some(&ids1),
        &g,
        &cells,
        g.cells as u64,
    )
    .unwrap();
    let permute = cell_sort::Permute::new(
        ctx,
        &sort,
        &cell_sort::Arrays {
            vec4: vec![(&pos1, &pos2), (&mat, &mat2)],
            vec2: vec![(&temp, &temp2)],
            u32s: vec![(&held, &held2), (&ids1, &ids2)],
            order: None,
        },
    )
    .unwrap();
    let max = ctx.limits().max_compute_workgroups_per_dimension;
    let sort_only = best(3, &mut || {
        let mut plan = Plan::new(max);
        sort.record(&mut plan);
        plan.submit(ctx, None).unwrap();
        wait(ctx).unwrap();
    });
    let resort = best(3, &mut || {
        let mut plan = Plan::new(max);
        sort.record(&mut plan);
        permute.record(&mut plan);
        plan.submit(ctx, None).unwrap();
        wait(ctx).unwrap();
    });
    println!(
        "gpu re-sort: N {n}, {} cells: counting sort {:.3} ms, sort + permutes {:.3} ms, heat pass {:.3} ms, whole step {:.3} ms ({})",
        g.cells,
        sort_only * 1e3,
        resort * 1e3,
        heat * 1e3,
        step * 1e3,
        if resort < heat {
            "a re-sort costs less than a heat pass"
        } else {
            "a re-sort costs MORE than a heat pass"
        }
    );
    [
        ("counting sort", sort_only),
        ("sort + permutes", resort),
        ("heat pass", heat),
    ]
    .iter()
    .map(|(pass, t)| format!("gpu,{pass},{n},{t:e},{:e},,", n as f64 / t))
    .collect()
}
