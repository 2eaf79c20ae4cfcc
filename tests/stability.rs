//! Hard cases stay stable (issue 5), on the CPU reference path: disorder, huge conductivity
//! contrasts, a large temperature offset, unit systems, degenerate bodies, long runs, and the
//! instability detector.

mod common;

use calor::backend::{Backend, Guard};
use calor::cpu::CpuBackend;
use calor::schedule::Schedule;
use common::*;

#[test]
fn jittered_bar_still_converges_to_the_series() {
    // 30% of dx jitter: the operator is no longer the lattice one, but stays consistent
    // enough that the error falls with dx. Bounds: about 1.3x the lattice errors (5.45%,
    // 2.85%) measured, first order.
    let mut e = Vec::new();
    for dx in ["0.02", "0.01"] {
        let d = format!("blocks.0.dx={dx}");
        let run = run_cpu(
            "bar-dirichlet",
            &[&d, "blocks.0.jitter=0.3", "output.times=[]"],
        );
        let (_, linf) = reference_errors(&run);
        println!("jittered dx={dx}: Linf {linf:.4e}");
        assert!(run.result.summary.energy_error_relative < 1e-12);
        e.push(linf);
    }
    assert!(e[0] < 0.075, "dx 0.02: {}", e[0]);
    assert!(e[1] < 0.04, "dx 0.01: {}", e[1]);
    assert!(e[1] < 0.7 * e[0], "no convergence: {e:?}");
}

fn contrast_scene(ratio: f64) -> String {
    // A hot block (k = ratio) against a cold one (k = 1), both rho = c = 1, at the automatic dt
    // (set by the conductive side).
    format!(
        r#"
[time]
end = 0.002

[materials.hi]
density = 1.0
specific_heat = 1.0
conductivity = {ratio}

[materials.lo]
density = 1.0
specific_heat = 1.0
conductivity = 1.0

[[blocks]]
name = "hot"
material = "hi"
origin = [-0.2, 0.0, 0.0]
size = [0.2, 0.06, 0.06]
dx = 0.02
temperature = 1.0

[[blocks]]
name = "cold"
material = "lo"
origin = [0.0, 0.0, 0.0]
size = [0.2, 0.06, 0.06]
dx = 0.02
temperature = 0.0
"#
    )
}

#[test]
fn conductivity_contrast_1e4_and_1e6_does_not_oscillate() {
    for ratio in [1e4, 1e6] {
        let scene = scene_from("contrast", &contrast_scene(ratio));
        let setup = calor::setup::build(&scene).unwrap();
        let schedule = Schedule::build(&scene);
        let mut be = CpuBackend::new(&scene, setup.clone(), &schedule);
        let dt = be.stable_dt(scene.c_th).unwrap();
        let guard = Guard { bounds: None };
        let st = &setup.state;
        let e0 = be.energy().unwrap();
        for step in 0..400 {
            assert!(be
                .advance(step as f64 * dt, dt, 1, &guard)
                .unwrap()
                .is_none());
            let t = be.temperatures().unwrap();
            // Maximum principle, every step, to round-off.
            for &v in &t {
                assert!(
                    (-1e-12..=1.0 + 1e-12).contains(&v),
                    "ratio {ratio} step {step}: T = {v}"
                );
            }
        }
        // No oscillation: the layer means fall monotonically from hot to cold.
        let t = be.temperatures().unwrap();
        let mut layers: Vec<(f64, f64, usize)> = Vec::new();
        for (p, &ti) in st.position.iter().zip(&t) {
            let x = p[0];
            match layers.iter_mut().find(|l| (l.0 - x).abs() < 1e-9) {
                Some(l) => {
                    l.1 += ti;
                    l.2 += 1;
                }
                None => layers.push((x, ti, 1)),
            }
        }
        layers.sort_by(|a, b| a.0.total_cmp(&b.0));
        let means: Vec<f64> = layers.iter().map(|l| l.1 / l.2 as f64).collect();
        for w in means.windows(2) {
            assert!(
                w[1] <= w[0] + 1e-12,
                "ratio {ratio}: profile not monotone {means:?}"
            );
        }
        assert!(((be.energy().unwrap() - e0) / e0).abs() < 1e-12);
    }
}

#[test]
fn temperature_offset_does_not_change_diffusion() {
    // T = 1000 +- 0.01 and T = 0 +- 0.01 must diffuse alike. In f64 the offset costs
    // 1000 / 0.01 = 1e5 of the 1e16 of precision: differences stay below 1e-9 of the amplitude.
    let a = run_cpu(
        "noise",
        &[
            "blocks.0.temperature=0.0",
            "initial.0.amplitude=0.01",
            "time.end=0.004",
        ],
    );
    let b = run_cpu(
        "noise",
        &[
            "blocks.0.temperature=1000.0",
            "initial.0.amplitude=0.01",
            "time.end=0.004",
        ],
    );
    let worst = a
        .result
        .temperatures
        .iter()
        .zip(&b.result.temperatures)
        .map(|(x, y)| (y - 1000.0 - x).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-11, "{worst}");
}

#[test]
fn si_and_mm_ms_tonne_give_the_same_profile() {
    // Steel bar, 10 x 10 x 100 mm... as metres: rho 7850 kg/m^3, c 460 J/(kg K), k 50 W/(m K).
    // In mm-ms-tonne-K: rho 7.85e-9 t/mm^3, c 460 mm^2/(ms^2 K), k 5e-8 t mm/(ms^3 K): the
    // diffusivity 1.385e-5 m^2/s = 1.385e-2 mm^2/ms. Same Fourier number a t / L^2 = 0.1.
    let si = [
        "materials.bar.density=7850.0",
        "materials.bar.specific_heat=460.0",
        "materials.bar.conductivity=50.0",
        "blocks.0.size=[1.0, 0.1, 0.1]",
        "blocks.0.dx=0.02",
        "time.end=7220.0",
        "output.times=[]",
        // The scene's probe interval scaled with the time (40 samples).
        "output.probes_every=180.5",
    ];
    let mm = [
        "materials.bar.density=7.85e-9",
        "materials.bar.specific_heat=460.0",
        "materials.bar.conductivity=5e-8",
        "blocks.0.size=[1000.0, 100.0, 100.0]",
        "blocks.0.dx=20.0",
        "time.end=7220000.0",
        "output.times=[]",
        "output.probes_every=180500.0",
    ];
    let a = run_cpu("bar-dirichlet", &si);
    let b = run_cpu("bar-dirichlet", &mm);
    assert_eq!(a.result.summary.steps, b.result.summary.steps);
    let worst = a
        .result
        .temperatures
        .iter()
        .zip(&b.result.temperatures)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    // Only rounding differs (the unit factors are not powers of two).
    assert!(worst < 1e-10, "{worst}");
    let (_, linf) = reference_errors(&a);
    assert!((linf - 5.45e-2).abs() < 1e-3, "SI bar Linf {linf}");
}

fn tiny(blocks: &str, extra: &str) -> String {
    format!(
        "[time]\nend = 0.01\n[materials.m]\ndensity = 2.0\nspecific_heat = 3.0\nconductivity = 1.0\n{blocks}{extra}"
    )
}

#[test]
fn an_isolated_particle_only_feels_its_conditions() {
    let blocks = "[[blocks]]\nname = \"p\"\nmaterial = \"m\"\norigin = [0.0, 0.0, 0.0]\nsize = [0.1, 0.1, 0.1]\ndx = 0.1\n";
    let extra =
        "[[boundary]]\nkind = \"flux\"\nselect = { block = \"p\", face = \"xmin\" }\nq = 5.0\n";
    let run = run_scene_cpu(scene_from("one", &tiny(blocks, extra)));
    assert_eq!(run.setup.state.len(), 1);
    // m c dT/dt = q A: T = q A t / (m c), A = dx^2, m = rho dx^3.
    let expect = 5.0 * 0.01 * run.result.summary.time / (2.0 * 1e-3 * 3.0);
    assert!((run.result.temperatures[0] / expect - 1.0).abs() < 1e-12);
    assert_eq!(run.result.summary.mean_neighbours, 0.0);
}

#[test]
fn two_particles_relax_exactly_as_the_discrete_law_says() {
    // Two particles 1 dx apart: T1 - T2 shrinks by (1 - dt g (1/(m1 c1) + 1/(m2 c2))) a step.
    let blocks = "[[blocks]]\nname = \"a\"\nmaterial = \"m\"\norigin = [0.0, 0.0, 0.0]\nsize = [0.1, 0.1, 0.1]\ndx = 0.1\ntemperature = 1.0\n\
                  [[blocks]]\nname = \"b\"\nmaterial = \"m\"\norigin = [0.1, 0.0, 0.0]\nsize = [0.1, 0.1, 0.1]\ndx = 0.1\n";
    let scene = scene_from("two", &tiny(blocks, ""));
    let setup = calor::setup::build(&scene).unwrap();
    let schedule = Schedule::build(&scene);
    let p = calor::physics::heat::HeatParams {
        kernel: scene.kernel,
        mean: scene.conductivity_mean,
        eta_over_h: scene.eta_over_h,
    };
    let g = calor::cpu::heat::conductance(&setup.state, &setup.materials, &p, 0, 1);
    let mut be = CpuBackend::new(&scene, setup.clone(), &schedule);
    let dt = be.stable_dt(scene.c_th).unwrap();
    let mc = 2.0 * 1e-3 * 3.0;
    let factor = 1.0 - dt * g * 2.0 / mc;
    let steps = 50;
    be.advance(0.0, dt, steps, &Guard { bounds: None }).unwrap();
    let t = be.temperatures().unwrap();
    let expect = factor.powi(steps as i32);
    assert!(
        ((t[0] - t[1]) / expect - 1.0).abs() < 1e-12,
        "{} vs {expect}",
        t[0] - t[1]
    );
    assert!(((t[0] + t[1]) - 1.0).abs() < 1e-15);
}

#[test]
fn a_block_one_particle_thick_conducts_and_conserves() {
    let blocks = "[[blocks]]\nname = \"plate\"\nmaterial = \"m\"\norigin = [0.0, 0.0, 0.0]\nsize = [0.4, 0.4, 0.02]\ndx = 0.02\n";
    let extra = "[[initial]]\nkind = \"noise\"\namplitude = 1.0\nseed = 3\n";
    let run = run_scene_cpu(scene_from("plate", &tiny(blocks, extra)));
    assert_eq!(run.setup.state.len(), 400);
    assert!(run.result.summary.energy_error_relative < 1e-12);
    assert!(run.result.temperatures.iter().all(|t| t.abs() <= 1.0));
}

#[test]
fn a_100000_step_run_conserves_energy() {
    let mut text = cube_scene(0.05, 0.01, 1.0, 1.0, 1.0, 0.0, 1.69);
    text.push_str("[[initial]]\nkind = \"noise\"\namplitude = 1.0\n");
    let run = run_scene_cpu(scene_from("long", &text));
    assert!(
        run.result.summary.steps >= 100_000,
        "{}",
        run.result.summary.steps
    );
    // Round-off accumulates like a random walk: sqrt(1e5) x 1e-16 ~ 3e-14 of the energy scale.
    assert!(
        run.result.summary.energy_error_relative < 1e-12,
        "{}",
        run.result.summary.energy_error_relative
    );
}

#[test]
fn overflow_to_infinity_is_caught_as_an_instability() {
    // A tiny heat capacity makes one step of an absurd flux overflow to infinity.
    let dir = tempfile::tempdir().unwrap();
    let scene = load(
        "bar-flux",
        &[
            "blocks.0.dx=0.02",
            "boundary.0.q=1e308",
            "materials.bar.specific_heat=1e-10",
            "materials.bar.conductivity=1e-10",
        ],
    );
    let opts = calor::driver::RunOptions {
        out_dir: dir.path().to_path_buf(),
        progress: false,
        backend_choice: None,
    };
    let e = calor::run_cpu(&scene, &opts).unwrap_err();
    assert_eq!(e.exit_code(), 3);
    assert!(e.to_string().contains("inf"), "{e}");
}

// The same hard cases on the GPU (f32 arithmetic, two-float temperatures and accumulators).

fn gpu_run(scene: &calor::scene::ValidScene) -> calor::Result<calor::driver::RunResult> {
    let ctx = gpu().expect("checked by the caller");
    let dir = tempfile::tempdir().unwrap();
    let opts = calor::driver::RunOptions {
        out_dir: dir.path().to_path_buf(),
        progress: false,
        backend_choice: None,
    };
    calor::run_gpu(scene, &opts, ctx, &Default::default()).map(|(r, _)| r)
}

#[test]
fn gpu_temperature_offset_does_not_change_diffusion() {
    if gpu().is_none() {
        return;
    }
    let small = [
        "blocks.0.size=[0.08, 0.08, 0.08]",
        "probes=[]",
        "initial.0.amplitude=0.01",
        "time.end=0.004",
        "output.images=[]",
    ];
    let with = |t0: &str| {
        let mut o: Vec<&str> = small.to_vec();
        o.push(t0);
        gpu_run(&load("noise", &o)).unwrap()
    };
    let a = with("blocks.0.temperature=0.0");
    let b = with("blocks.0.temperature=1000.0");
    // Temperatures are two f32s (~48 bits), and T_j - T_i is formed from them before any
    // rounding to f32, so the offset of 1000 costs about 1e5 x 2^-48 ~ 4e-10 of the 0.01
    // amplitude; the f32 conductances err alike for both. Bound: 1e-6 of the amplitude.
    let worst = a
        .temperatures
        .iter()
        .zip(&b.temperatures)
        .map(|(x, y)| (y - 1000.0 - x).abs())
        .fold(0.0, f64::max);
    println!("offset difference {worst:e}");
    assert!(worst < 1e-8, "{worst}");
    // And both match the CPU's f64 run.
    let c = run_cpu(
        "noise",
        &[
            "blocks.0.size=[0.08, 0.08, 0.08]",
            "probes=[]",
            "initial.0.amplitude=0.01",
            "time.end=0.004",
            "blocks.0.temperature=1000.0",
        ],
    );
    let dev = b
        .temperatures
        .iter()
        .zip(&c.result.temperatures)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(dev < 1e-8, "gpu vs cpu at T = 1000: {dev}");
}

#[test]
fn gpu_conductivity_contrast_1e6_keeps_the_maximum_principle() {
    let Some(ctx) = gpu() else { return };
    for ratio in [1e4, 1e6] {
        let scene = scene_from("contrast", &contrast_scene(ratio));
        let setup = calor::setup::build(&scene).unwrap();
        let schedule = Schedule::build(&scene);
        let mut be =
            calor::gpu::GpuBackend::new(ctx, &scene, &setup, &schedule, &Default::default())
                .unwrap();
        let dt = be.stable_dt(scene.c_th).unwrap();
        let e0 = be.energy().unwrap();
        // 400 steps at the automatic dt (set by the conductive side), the guard checking
        // [0, 1] (with f32 slack) after every chunk.
        let guard =
            calor::driver::Watchdog::new(&scene, &setup, &setup.state.temperature, be.epsilon())
                .guard(0.0);
        for chunk in 0..4 {
            let b = be
                .advance(chunk as f64 * 100.0 * dt, dt, 100, &guard)
                .unwrap();
            assert!(b.is_none(), "ratio {ratio}: {b:?}");
        }
        let t = be.temperatures().unwrap();
        assert!(
            t.iter().all(|v| (-1e-6..=1.0 + 1e-6).contains(v)),
            "ratio {ratio}"
        );
        assert!(
            ((be.energy().unwrap() - e0) / e0).abs() < 1e-6,
            "ratio {ratio}"
        );
    }
}

#[test]
fn gpu_jittered_bar_matches_the_cpu() {
    if gpu().is_none() {
        return;
    }
    let o = [
        "blocks.0.dx=0.02",
        "blocks.0.jitter=0.3",
        "output.images=[]",
        "output.times=[]",
    ];
    let g = gpu_run(&load("bar-dirichlet", &o)).unwrap();
    let c = run_cpu("bar-dirichlet", &o);
    let (_, linf_c) = reference_errors(&c);
    let (_, linf_g) = errors(&g.temperatures, &reference_field(&c));
    assert!((linf_g - linf_c).abs() < 1e-5, "gpu {linf_g}, cpu {linf_c}");
}

#[test]
fn gpu_overflow_to_infinity_is_caught_as_an_instability() {
    if gpu().is_none() {
        return;
    }
    let scene = load(
        "bar-flux",
        &[
            "blocks.0.dx=0.02",
            "boundary.0.q=1e30",
            "materials.bar.specific_heat=1e-10",
            "materials.bar.conductivity=1e-10",
            "output.images=[]",
        ],
    );
    let e = gpu_run(&scene).unwrap_err();
    assert_eq!(e.exit_code(), 3, "{e}");
}

/// A scene run on both backends: the GPU's temperatures against the CPU's, relative to the
/// largest temperature change (f32 arithmetic on two-float temperatures: 1e-5 is ~100 EPS32).
fn gpu_matches_cpu(scene: calor::scene::ValidScene, what: &str) {
    let g = gpu_run(&scene).unwrap_or_else(|e| panic!("{what}: {e}"));
    let c = run_scene_cpu(scene);
    let t0 = &c.setup.state.temperature;
    let change = c
        .result
        .temperatures
        .iter()
        .zip(t0)
        .map(|(a, b)| (a - b).abs())
        .fold(1e-300, f64::max);
    let dev = g
        .temperatures
        .iter()
        .zip(&c.result.temperatures)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        dev <= 1e-5 * change,
        "{what}: gpu vs cpu {dev:e} of a change {change:e}"
    );
    assert_eq!(g.summary.steps, c.result.summary.steps, "{what}");
}

#[test]
fn gpu_degenerate_bodies_and_unit_systems_match_the_cpu() {
    if gpu().is_none() {
        return;
    }
    let one = "[[blocks]]\nname = \"p\"\nmaterial = \"m\"\norigin = [0.0, 0.0, 0.0]\nsize = [0.1, 0.1, 0.1]\ndx = 0.1\n";
    let flux =
        "[[boundary]]\nkind = \"flux\"\nselect = { block = \"p\", face = \"xmin\" }\nq = 5.0\n";
    gpu_matches_cpu(scene_from("one", &tiny(one, flux)), "isolated particle");
    let two = "[[blocks]]\nname = \"a\"\nmaterial = \"m\"\norigin = [0.0, 0.0, 0.0]\nsize = [0.1, 0.1, 0.1]\ndx = 0.1\ntemperature = 1.0\n\
               [[blocks]]\nname = \"b\"\nmaterial = \"m\"\norigin = [0.1, 0.0, 0.0]\nsize = [0.1, 0.1, 0.1]\ndx = 0.1\n";
    gpu_matches_cpu(scene_from("two", &tiny(two, "")), "two particles");
    let plate = "[[blocks]]\nname = \"plate\"\nmaterial = \"m\"\norigin = [0.0, 0.0, 0.0]\nsize = [0.4, 0.4, 0.02]\ndx = 0.02\n";
    gpu_matches_cpu(
        scene_from(
            "plate",
            &tiny(
                plate,
                "[[initial]]\nkind = \"noise\"\namplitude = 1.0\nseed = 3\n",
            ),
        ),
        "plate",
    );
    // The bar in SI and in mm-ms-tonne-K (see si_and_mm_ms_tonne_give_the_same_profile),
    // shortened: the same dimensionless profile on the GPU too.
    let common = [
        "blocks.0.dx=0.02",
        "output.times=[]",
        "output.images=[]",
        "materials.bar.specific_heat=460.0",
    ];
    let mut si: Vec<&str> = common.to_vec();
    si.extend([
        "materials.bar.density=7850.0",
        "materials.bar.conductivity=50.0",
        "blocks.0.size=[1.0, 0.1, 0.1]",
        "time.end=722.0",
        "output.probes_every=18.05",
    ]);
    let mut mm: Vec<&str> = common.to_vec();
    mm.extend([
        "materials.bar.density=7.85e-9",
        "materials.bar.conductivity=5e-8",
        "blocks.0.size=[1000.0, 100.0, 100.0]",
        "blocks.0.dx=20.0",
        "time.end=722000.0",
        "output.probes_every=18050.0",
    ]);
    let a = gpu_run(&load("bar-dirichlet", &si)).unwrap();
    let b = gpu_run(&load("bar-dirichlet", &mm)).unwrap();
    assert_eq!(a.summary.steps, b.summary.steps);
    let worst = a
        .temperatures
        .iter()
        .zip(&b.temperatures)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    // f32 positions and material constants round differently in the two unit systems.
    assert!(worst < 1e-5, "SI vs mm: {worst}");
}
