//! Rigid planar walls (`[[wall]]`, issue 9), against mechanics:
//!
//! - an elastic bar thrown at a frictionless wall rebounds: the walls' impulse equals the
//!   body's momentum change to round-off (the pair forces cancel), is close to `2 M v0` (an
//!   elastic bar's impact reverses its momentum), no particle is ever behind the plane, and
//!   the bar leaves the wall cleanly;
//! - a bar sliding on a frictional wall under gravity decelerates at `mu g`; while it slides
//!   the tangential impulse is exactly `mu` times the normal one.
//! - the rebound on the GPU (`rigid_wall`'s f32 twin) within f32 bounds of the same checks
//!   and of the CPU's impulse and rebound momentum.

mod common;

use calor::backend::{Backend, Guard};
use calor::cpu::CpuBackend;
use calor::schedule::Schedule;

const DX: f64 = 0.01;
const RHO: f64 = 1000.0;

fn material(e: f64) -> String {
    format!("[materials.rubber]\ndensity = {RHO}\nyoungs_modulus = {e}\npoisson_ratio = 0.25\n")
}

/// Steps `text` on the CPU to `end`, calling `each` after every step.
fn run(text: &str, end: f64, mut each: impl FnMut(&CpuBackend, f64)) -> CpuBackend {
    let scene = common::scene_from("wall", text);
    let setup = calor::setup::build(&scene).expect("setup");
    let mut b = CpuBackend::new(&scene, setup, &Schedule::build(&scene));
    let guard = Guard { bounds: None };
    let mut t = 0.0;
    while t < end * (1.0 - 1e-12) {
        let dt = b.stable_dt(scene.c_th).unwrap().min(end - t);
        assert!(
            b.advance(t, dt, 1, &guard).unwrap().is_none(),
            "breach at t = {t}"
        );
        t += dt;
        each(&b, t);
    }
    b
}

fn momentum(b: &CpuBackend) -> [f64; 3] {
    let w = &b.world;
    let v = &w.motion.as_ref().unwrap().fields.velocity;
    let mut p = [0.0; 3];
    for (m, v) in w.state.mass.iter().zip(v) {
        (0..3).for_each(|a| p[a] += m * v[a]);
    }
    p
}

/// The rebound case: `(scene, E, v0, gap)`, an elastic bar at `v0` towards a frictionless
/// wall at `gap`.
fn rebound_scene() -> (String, f64, f64, f64) {
    let (e, v0, gap) = (1.0e7, 1.0, 0.002);
    let text = format!(
        r#"
[time]
end = 1.0
[heat]
conduction = false
{mat}
[[blocks]]
name = "bar"
material = "rubber"
origin = [{gap}, 0.0, 0.0]
size = [0.1, 0.04, 0.04]
dx = {DX}
[mechanics]
gradient = "standard"
viscosity_alpha = 0.1
viscosity_beta = 0.0
[[initial]]
kind = "velocity"
velocity = [-{v0}, 0.0, 0.0]
[[wall]]
point = [0.0, 0.0, 0.0]
normal = [2.0, 0.0, 0.0]
"#,
        mat = material(e)
    );
    (text, e, v0, gap)
}

/// The rebound's end time: the first layer's centres are `gap + dx/2` from the wall, and the
/// contact lasts `2 L / c` (1-D bar wave speed `sqrt(E / rho)`), four times over.
fn rebound_end(e: f64, v0: f64, gap: f64) -> f64 {
    let c_bar = (e / RHO).sqrt();
    (gap + 0.5 * DX) / v0 + 2.0 * 0.1 / c_bar * 4.0
}

#[test]
fn an_elastic_bar_rebounds_from_a_frictionless_wall() {
    let (text, e, v0, gap) = rebound_scene();
    let scene = common::scene_from("wall", &text);
    let mass: f64 = calor::setup::build(&scene).unwrap().state.mass.iter().sum();
    let end = rebound_end(e, v0, gap);
    let mut deepest: f64 = 0.0;
    let mut b = run(&text, end, |b, _| {
        for p in &b.world.state.position {
            deepest = deepest.min(p[0]);
        }
    });
    // Round-off of x_n + dt (-d_n / dt) only.
    assert!(
        deepest >= -1e-15,
        "a particle reached x = {deepest} behind the wall"
    );
    let walls = b.world.walls.clone().unwrap();
    let p = momentum(&b);
    let j = walls.wall_impulse;
    let p0 = -mass * v0;
    let balance = (p[0] - p0 - j[0]).abs() / (mass * v0);
    assert!(
        balance < 1e-9,
        "momentum change vs wall impulse: {balance:e}"
    );
    assert!(
        j[1].abs() + j[2].abs() < 1e-12 * mass * v0,
        "frictionless: {j:?}"
    );
    let ratio = j[0] / (2.0 * mass * v0);
    eprintln!(
        "impulse / (2 M v0) = {ratio}, rebound p / (M v0) = {}, wall work {:e} J of KE0 {:e} J",
        p[0] / (mass * v0),
        walls.wall_work,
        0.5 * mass * v0 * v0
    );
    let bk = b.mechanical_books().unwrap().unwrap();
    eprintln!("books {bk:?}");
    assert!((ratio - 1.0).abs() < 0.1, "impulse / (2 M v0) = {ratio}");
    // Left cleanly: every particle moving away, none touching the wall.
    let w = &b.world;
    let v = &w.motion.as_ref().unwrap().fields.velocity;
    assert!(
        v.iter().all(|v| v[0] > 0.0),
        "a particle still moves into the wall"
    );
    let nearest = w
        .state
        .position
        .iter()
        .map(|p| p[0])
        .fold(f64::MAX, f64::min);
    assert!(nearest > 0.0, "a particle still on the wall: x = {nearest}");
    let books = b.mechanical_books().unwrap().unwrap();
    assert_eq!(
        books.wall_work,
        Some(b.world.walls.as_ref().unwrap().wall_work)
    );
    assert!(
        books.mechanical_energy_error < 0.01,
        "mechanical energy error {}",
        books.mechanical_energy_error
    );
}

/// The rebound on the GPU (`GpuBackend`, the `rigid_wall` twin in f32): the same checks as on
/// the CPU, with f32 bounds, and the CPU's impulse and rebound momentum.
///
/// Bounds: a contact lands a particle on the plane up to the f32 rounding of
/// `x_n + dt (-d / dt)` in the device frame, a few eps32 of the frame's reach `L` (0.11 m
/// here): no particle deeper than `4 eps32 L`. The momentum balance `p - p0 = J` holds on
/// the CPU to round-off because the pair forces cancel; on the GPU each particle's pair sum
/// is its own f32 sum, so each step leaves `eps32` times about the neighbour count of
/// `sum m |a| dt`; over the contact that sum is a few `M v0`: `1e-5 M v0` (measured 5.9e-8).
/// The CPU and GPU runs, f32 against f64 over some 400 steps (each within
/// `fifty_steps_agree...`'s 1e-4 of the velocity): impulse and rebound momentum to 1e-4 of
/// `M v0` (measured 2e-6).
#[test]
fn the_rebound_on_the_gpu_matches_the_cpu() {
    let Some(ctx) = common::gpu() else { return };
    let (text, e, v0, gap) = rebound_scene();
    let scene = common::scene_from("wall", &text);
    let setup = calor::setup::build(&scene).unwrap();
    let masses = setup.state.mass.clone();
    let mass: f64 = masses.iter().sum();
    let end = rebound_end(e, v0, gap);
    let cpu = run(&text, end, |_, _| {});
    let mut b = calor::gpu::GpuBackend::new(
        ctx,
        &scene,
        &setup,
        &Schedule::build(&scene),
        &calor::gpu::GpuOptions::default(),
    )
    .unwrap();
    let guard = Guard { bounds: None };
    let (mut t, mut deepest) = (0.0, 0.0f64);
    let mut steps = 0;
    while t < end * (1.0 - 1e-12) {
        let dt = b.stable_dt(scene.c_th).unwrap().min(end - t);
        assert!(b.advance(t, dt, 1, &guard).unwrap().is_none());
        t += dt;
        steps += 1;
        for p in &b.snapshot().unwrap().position {
            deepest = deepest.min(p[0]);
        }
    }
    let snap = b.snapshot().unwrap();
    let v = &snap.motion.as_ref().unwrap().velocity;
    let p: f64 = masses.iter().zip(v).map(|(m, v)| m * v[0]).sum();
    let books = b.mechanical_books().unwrap().unwrap();
    let j = books.wall_impulse.unwrap();
    let cpu_j = cpu.world.walls.as_ref().unwrap().wall_impulse;
    let cpu_p = momentum(&cpu)[0];
    let balance = (p + mass * v0 - j[0]).abs() / (mass * v0);
    let deep_bound = 4.0 * calor::effects::EPS32 * 0.11;
    eprintln!(
        "GPU, {steps} steps: deepest {deepest:e} (bound {deep_bound:e}); p - p0 - J {balance:.1e} M v0; impulse {:.6} vs CPU {:.6} (2 M v0), rebound p {:.6} vs CPU {:.6} (M v0); wall work {:e} vs CPU {:e}; energy error {:.2e}",
        j[0] / (2.0 * mass * v0),
        cpu_j[0] / (2.0 * mass * v0),
        p / (mass * v0),
        cpu_p / (mass * v0),
        books.wall_work.unwrap(),
        cpu.world.walls.as_ref().unwrap().wall_work,
        books.mechanical_energy_error
    );
    assert!(deepest >= -deep_bound, "x = {deepest} behind the wall");
    assert!(
        balance < 1e-5,
        "momentum change vs wall impulse: {balance:e}"
    );
    assert!(
        j[1].abs() + j[2].abs() < 1e-12 * mass * v0,
        "frictionless: {j:?}"
    );
    assert!((j[0] - cpu_j[0]).abs() < 1e-4 * mass * v0);
    assert!((p - cpu_p).abs() < 1e-4 * mass * v0);
    // Left cleanly.
    assert!(
        v.iter().all(|v| v[0] > 0.0),
        "a particle still moves into the wall"
    );
    let nearest = snap.position.iter().map(|p| p[0]).fold(f64::MAX, f64::min);
    assert!(nearest > 0.0, "a particle still on the wall: x = {nearest}");
    assert!(
        books.mechanical_energy_error < 0.01,
        "mechanical energy error {}",
        books.mechanical_energy_error
    );
}

#[test]
fn a_bar_sliding_on_a_frictional_wall_decelerates_at_mu_g() {
    let (e, v0, mu, g) = (1.0e6, 1.0, 0.3, 9.81);
    // The bottom layer's centres on the plane z = 0.
    let text = format!(
        r#"
[time]
end = 1.0
[heat]
conduction = false
{mat}
[[blocks]]
name = "bar"
material = "rubber"
origin = [0.0, 0.0, {z0}]
size = [0.08, 0.04, 0.03]
dx = {DX}
[mechanics]
gradient = "standard"
gravity = [0.0, 0.0, -{g}]
[[initial]]
kind = "velocity"
velocity = [{v0}, 0.0, 0.0]
[[wall]]
name = "floor"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
friction = {mu}
"#,
        mat = material(e),
        z0 = -0.5 * DX
    );
    let scene = common::scene_from("slide", &text);
    let mass: f64 = calor::setup::build(&scene).unwrap().state.mass.iter().sum();
    let end = 0.1;
    let mut lowest: f64 = 0.0;
    let mut samples = Vec::new();
    let b = run(&text, end, |b, t| {
        for p in &b.world.state.position {
            lowest = lowest.min(p[2]);
        }
        samples.push((t, momentum(b)[0] / mass));
    });
    assert!(
        lowest >= -1e-15,
        "a particle reached z = {lowest} behind the wall"
    );
    let j = b.world.walls.as_ref().unwrap().wall_impulse;
    // Every contact slid (v_t > mu j_n each time): the tangential impulse is mu times the
    // normal one, along -v_t; v_t is along x but for the bar's slight spreading in y.
    assert!(
        (j[0] + mu * j[2]).abs() < 1e-6 * j[2],
        "tangential {} vs -mu normal {}",
        j[0],
        -mu * j[2]
    );
    // Deceleration: the least-squares slope of the centre-of-mass velocity over the run.
    let n = samples.len() as f64;
    let (mt, mv) = samples
        .iter()
        .fold((0.0, 0.0), |(a, b), (t, v)| (a + t / n, b + v / n));
    let slope = samples
        .iter()
        .map(|(t, v)| (t - mt) * (v - mv))
        .sum::<f64>()
        / samples.iter().map(|(t, _)| (t - mt).powi(2)).sum::<f64>();
    let v_end = samples.last().unwrap().1;
    eprintln!(
        "deceleration {} vs mu g = {}; v(end) {v_end} vs {}",
        -slope,
        mu * g,
        v0 - mu * g * end
    );
    assert!(
        (-slope / (mu * g) - 1.0).abs() < 0.03,
        "deceleration {}",
        -slope
    );
    assert!((v_end - (v0 - mu * g * end)).abs() < 0.03 * mu * g * end);
}

#[test]
fn bad_walls_name_the_key() {
    let base = format!(
        "[time]\nend = 0.01\n[heat]\nconduction = false\n{}[[blocks]]\nname = \"bar\"\nmaterial = \"rubber\"\norigin = [0.0, 0.0, 0.0]\nsize = [0.04, 0.04, 0.04]\ndx = {DX}\n[mechanics]\n[[wall]]\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\n",
        material(1e6)
    );
    for (text, key, what) in [
        (
            base.replace("normal = [0.0, 0.0, 1.0]", "normal = [0.0, 0.0, 0.0]"),
            "wall.0.normal",
            "zero length",
        ),
        (
            base.clone() + "friction = -0.1\n",
            "wall.0.friction",
            ">= 0",
        ),
        (
            base.replace("point = [0.0, 0.0, 0.0]", "point = [0.0, 0.0, 0.02]"),
            "wall.0.point",
            "behind the wall",
        ),
        (
            base.replace("[mechanics]\n", ""),
            "wall.0",
            "needs [mechanics]",
        ),
    ] {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("scene.toml"), &text).unwrap();
        let (code, _, err) = common::calor_in(dir.path(), &["run", "scene.toml", "--out", "out"]);
        assert_eq!(code, 2, "{key}: {err}");
        assert!(err.contains(key) && err.contains(what), "{key}: {err}");
        assert!(!dir.path().join("out").exists());
    }
    // Both backends run a wall scene and book the walls' work and impulse.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.toml"), &base).unwrap();
    let backends: &[&str] = if common::gpu().is_some() {
        &["cpu", "gpu"]
    } else {
        &["cpu"]
    };
    for backend in backends {
        let (code, _, err) = common::calor_in(
            dir.path(),
            &["run", "scene.toml", "--out", backend, "--backend", backend],
        );
        assert_eq!(code, 0, "{backend}: {err}");
        let summary =
            std::fs::read_to_string(dir.path().join(backend).join("summary.json")).unwrap();
        assert!(
            summary.contains("wall_work") && summary.contains("wall_impulse"),
            "{backend}: {summary}"
        );
        // energy.csv carries the same books, as its last four columns; its last row is the
        // summary's end.
        let energy = std::fs::read_to_string(dir.path().join(backend).join("energy.csv")).unwrap();
        let mut lines = energy.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(
            header[header.len() - 4..],
            [
                "wall_work",
                "wall_impulse_x",
                "wall_impulse_y",
                "wall_impulse_z"
            ],
            "{backend}: {header:?}"
        );
        let last: Vec<f64> = lines
            .last()
            .unwrap()
            .split(',')
            .map(|v| v.parse().unwrap())
            .collect();
        let json: serde_json::Value = serde_json::from_str(&summary).unwrap();
        let work = json["wall_work"].as_f64().unwrap();
        let impulse: Vec<f64> = json["wall_impulse"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(last[last.len() - 4], work, "{backend}");
        assert_eq!(last[last.len() - 3..], impulse[..], "{backend}");
    }
}
