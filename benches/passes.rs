//! Pass throughput on the CPU reference path: particles/s and neighbour interactions/s for
//! each pass, on cubic lattices (cubic spline, h = 1.3 dx). Prints a table and writes
//! `target/bench.csv`. `CALOR_BENCH_SIZES=10000,100000,1000000` picks the particle counts
//! (default 10^4 and 10^5).

use std::io::Write;
use std::time::Instant;

use calor::backend::{Backend, Guard};
use calor::cpu::{density, heat, integrate, CpuBackend, Neighbours};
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
    let mut rows = Vec::new();
    println!(
        "{:<10} {:<26} {:>10} {:>14} {:>16} {:>12}",
        "backend", "pass", "N", "particles/s", "interactions/s", "bytes/part."
    );
    for &n in &sizes {
        let side = (n as f64).cbrt().round() as usize;
        let scene = cube_scene(side);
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
        for (pass, t, with_pairs) in [
            ("neighbours (cell sort)", t_nb, true),
            ("density", t_density, true),
            ("conductances (once)", t_cond, true),
            ("heat_exchange on_the_fly", t_fly, true),
            ("heat_exchange precomputed", t_pre, true),
            ("integrate", t_int, false),
            ("whole step", t_step, true),
        ] {
            let ps = np as f64 / t;
            let is = if with_pairs { pairs / t } else { f64::NAN };
            println!(
                "{:<10} {:<24} {:>10} {:>14.3e} {:>16.3e}",
                "cpu", pass, np, ps, is
            );
            rows.push(format!("cpu,{pass},{np},{t:e},{ps:e},{is:e}"));
        }
    }
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target");
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join("bench.csv");
    let mut f = std::fs::File::create(&path).expect("bench.csv");
    writeln!(
        f,
        "backend,pass,particles,seconds,particles_per_second,interactions_per_second"
    )
    .unwrap();
    for r in rows {
        writeln!(f, "{r}").unwrap();
    }
    println!("wrote {}", path.display());
}
