//! `calor check`: the same scene on both backends from the same state, pass by pass
//! (density, heat exchange power, each boundary condition's power, temperatures after N
//! steps, the energy balance), with the largest absolute and relative difference and the
//! tolerance each must meet. The tolerances are those f32 allows against f64; each is
//! justified where it is computed.

use std::fmt::Write;

use crate::backend::{Backend, Guard};
use crate::cpu::{heat as cpu_heat, CpuBackend, Neighbours};
use crate::effects::{conditions, density, heat, integrate, Effect};
use crate::error::Result;
use crate::gpu::{GpuBackend, GpuContext, GpuOptions};
use crate::physics::heat::HeatParams;
use crate::scene::{BoundaryKind, Material, ValidScene};
use crate::schedule::Schedule;
use crate::setup::{Setup, State};

pub use crate::effects::heat::{position_error, power_tolerance};
pub use crate::effects::EPS32;

#[derive(Clone, Debug)]
pub struct Row {
    /// A pass (its schedule name first, then what is compared) or a field
    /// (`temperature ...`, `energy ...`).
    pub field: String,
    pub max_abs: f64,
    /// `max_abs` over the field's scale (stated in `scale`).
    pub max_rel: f64,
    pub tolerance: f64,
    pub scale: String,
}

impl Row {
    pub fn ok(&self) -> bool {
        self.max_rel <= self.tolerance
    }
}

#[derive(Clone, Debug)]
pub struct Report {
    pub scene: String,
    pub particles: usize,
    pub steps: u64,
    pub rows: Vec<Row>,
}

impl Report {
    pub fn ok(&self) -> bool {
        self.rows.iter().all(Row::ok)
    }

    pub fn table(&self) -> String {
        let mut s = format!(
            "{}: {} particles, CPU (f64) vs GPU (f32), {} steps\n{:<34} {:>11} {:>11} {:>11}  {:<4} scale\n",
            self.scene, self.particles, self.steps, "field / pass", "max abs", "max rel", "tolerance", "ok"
        );
        for r in &self.rows {
            let _ = writeln!(
                s,
                "{:<34} {:>11.3e} {:>11.3e} {:>11.3e}  {:<4} {}",
                r.field,
                r.max_abs,
                r.max_rel,
                r.tolerance,
                if r.ok() { "yes" } else { "NO" },
                r.scale
            );
        }
        s
    }
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn max_abs(a: &[f64]) -> f64 {
    a.iter().map(|x| x.abs()).fold(0.0, f64::max)
}

fn row(field: String, diff: f64, scale: f64, tolerance: f64, what: &str) -> Row {
    Row {
        field,
        max_abs: diff,
        max_rel: if scale > 0.0 { diff / scale } else { diff },
        tolerance,
        scale: what.to_string(),
    }
}

/// The effect's tolerance for a state (every effect `calor check` compares has one).
fn tolerance(effect: &Effect, state: &State) -> f64 {
    effect.tolerance.map_or(0.0, |f| f(state))
}

/// Compare the backends on `scene` over `steps` steps.
pub fn check(
    scene: &ValidScene,
    steps: u64,
    ctx: &GpuContext,
    opts: &GpuOptions,
) -> Result<Report> {
    check_setup(scene, crate::setup::build(scene)?, steps, ctx, opts)
}

/// Compare the backends on a given set of particles (e.g. a disordered cloud) of `scene`.
pub fn check_setup(
    scene: &ValidScene,
    setup: Setup,
    steps: u64,
    ctx: &GpuContext,
    opts: &GpuOptions,
) -> Result<Report> {
    let schedule = Schedule::build(scene);
    let mut cpu = CpuBackend::new(scene, setup.clone(), &schedule);
    let mut gpu = GpuBackend::new(ctx, scene, &setup, &schedule, opts)?;
    compare(scene, &setup, steps, &mut cpu, &mut gpu)
}

/// The backends compared pass by pass through the `Backend` trait: `reference` is the f64
/// CPU, `device` the f32 GPU, both built from `setup`.
pub fn compare(
    scene: &ValidScene,
    setup: &Setup,
    steps: u64,
    reference: &mut dyn Backend,
    device: &mut dyn Backend,
) -> Result<Report> {
    let mut rows = Vec::new();
    let n = setup.state.len();
    // The CPU's state as its passes see it (densities and the initial hold applied), for the
    // scales of the comparisons.
    let mut state = setup.state.clone();
    state.density = reference.densities()?;
    state.temperature = reference.temperatures()?;
    let materials = &setup.materials;
    let nb = Neighbours::build(&state);

    let rho_c = &state.density;
    rows.push(row(
        density::NAME.into(),
        max_abs_diff(rho_c, &device.densities()?),
        max_abs(rho_c),
        tolerance(&density::DENSITY, &state),
        "max rho",
    ));

    // Heat exchange power on the initial temperatures.
    let params = HeatParams {
        kernel: scene.kernel,
        mean: scene.conductivity_mean,
        eta_over_h: scene.eta_over_h,
    };
    let p_cpu = reference.heat_power()?;
    let terms_sum0 = pair_term_sum(&state, materials, &nb, &params);
    rows.push(row(
        format!("{} power (eq 11)", heat::HEAT_EXCHANGE_NAME),
        max_abs_diff(&p_cpu, &device.heat_power()?),
        pair_term_scale(&state, materials, &nb, &params),
        tolerance(&heat::HEAT_EXCHANGE, &state),
        "max_i sum_j |g_ij (T_j - T_i)|",
    ));

    // Each power condition at t = 0 on the initial state, against its scale (the
    // conditions' effects say why each).
    for (b, (bc, set)) in scene.boundaries.iter().zip(&setup.sets).enumerate() {
        let Some(effect) = conditions::applying(&bc.kind) else {
            continue;
        };
        let pc = reference.condition_power(b, 0.0)?;
        let pg = device.condition_power(b, 0.0)?;
        let (scale, what) = match &bc.kind {
            BoundaryKind::Convection { h, t_inf } => {
                let t_max = set
                    .indices
                    .iter()
                    .map(|&i| state.temperature[i as usize].abs())
                    .fold(t_inf.eval(0.0).abs(), f64::max);
                let a_max = set.area.iter().cloned().fold(0.0, f64::max);
                (h * t_max * a_max, "h max|T| A")
            }
            BoundaryKind::Radiation {
                emissivity,
                stefan_boltzmann,
                t_inf,
                t_abs,
            } => {
                let t_max = set
                    .indices
                    .iter()
                    .map(|&i| (state.temperature[i as usize] + t_abs).abs())
                    .fold((t_inf.eval(0.0) + t_abs).abs(), f64::max);
                let a_max = set.area.iter().cloned().fold(0.0, f64::max);
                (
                    emissivity * stefan_boltzmann * t_max.powi(4) * a_max,
                    "eps sigma max|T + T_abs|^4 A",
                )
            }
            _ => (max_abs(&pc), "max |P|"),
        };
        rows.push(row(
            format!("{} {}", effect.name, bc.name),
            max_abs_diff(&pc, &pg),
            scale,
            tolerance(effect, &state),
            what,
        ));
    }

    // Temperatures after `steps` steps of the CPU's stable dt, from the same state.
    let t0 = reference.temperatures()?;
    let e0_c = reference.energy()?;
    let e0_g = device.energy()?;
    let dt = scene.fixed_dt.unwrap_or(reference.stable_dt(scene.c_th)?);
    let guard = Guard { bounds: None };
    run_steps(reference, steps, dt, &guard)?;
    run_steps(device, steps, dt, &guard)?;
    let tc = reference.temperatures()?;
    let tg = device.temperatures()?;
    let change: Vec<f64> = tc.iter().zip(&t0).map(|(a, b)| a - b).collect();
    // Each step's increment carries the power's relative error, and forward Euler below
    // the stable dt is a contraction, so the error of the change stays within a few times
    // the power tolerance of the change's scale; plus the f32 rounding of T itself
    // (two-float, so negligible).
    rows.push(row(
        format!("temperature after {steps} steps"),
        max_abs_diff(&tc, &tg),
        max_abs(&change).max(EPS32 * max_abs(&tc)),
        tolerance(&integrate::INTEGRATE, &state),
        "max(|T(N) - T(0)|, EPS32 |T|) (CPU)",
    ));

    // The heat exchange again, on the evolved (no longer uniform) temperatures: the CPU's,
    // given to both, so the pass is compared on the same input.
    let p_cpu = reference.heat_power()?;
    device.set_temperatures(&tc)?;
    let p_gpu = device.heat_power()?;
    device.set_temperatures(&tg)?;
    state.temperature = tc.clone();
    rows.push(row(
        format!("{} power at step {steps}", heat::HEAT_EXCHANGE_NAME),
        max_abs_diff(&p_cpu, &p_gpu),
        pair_term_scale(&state, materials, &nb, &params),
        tolerance(&heat::HEAT_EXCHANGE, &state),
        "max_i sum_j |g_ij (T_j - T_i)|",
    ));

    // The motion passes of a `[mechanics]` scene at step N, both from the CPU's state (and
    // its temperatures), each against the largest magnitude of its field with its effect's
    // own tolerance (`effects::<pass>::mod.rs`).
    if let Some(inputs) = reference
        .motion_inputs()?
        .filter(|_| scene.mechanics.is_some())
    {
        device.set_temperatures(&tc)?;
        device.set_motion_inputs(&inputs)?;
        if let (Some(rc), Some(rg)) = (reference.motion_rates()?, device.motion_rates()?) {
            motion_rows(&mut rows, scene, &rc, &rg, &state, steps);
        }
        device.set_temperatures(&tg)?;
    }

    if !scene.conduction {
        // No heat moves (conduction off): the books below have nothing to balance.
        return Ok(Report {
            scene: scene.name.clone(),
            particles: n,
            steps,
            rows,
        });
    }

    // Energy balance on the GPU: E(N) - E(0) against the heat the conditions put in. The
    // two-float accumulators and temperatures keep this to the f32 round-off of the power
    // sums, which cancel pairwise in exact arithmetic (eq 11): each P_i is an f32 sum of
    // <= ~100 terms, off by <= 100 EPS32 sum_j |g_ij (T_j - T_i)|, so over N steps the
    // balance is off by <= 100 EPS32 N dt sum_i S_i (S_i the pair-term magnitude at the
    // start or the end, whichever is larger), or of the energy moved if that is larger.
    let e1_g = device.energy()?;
    let in_g: f64 = device.boundary_energy()?.iter().sum();
    let e1_c = reference.energy()?;
    let in_c: f64 = reference.boundary_energy()?.iter().sum();
    // Energy moved: what the conditions put in, or what conduction carried from particle to
    // particle, sum m c |T(N) - T(0)| (CPU), whichever is larger.
    let carried: f64 = (0..n)
        .map(|i| {
            state.mass[i] * materials[state.material[i] as usize].specific_heat * change[i].abs()
        })
        .sum();
    let scale = carried.max(in_c.abs()).max((e1_c - e0_c).abs());
    let pair_energy =
        steps as f64 * dt * terms_sum0.max(pair_term_sum(&state, materials, &nb, &params));
    rows.push(row(
        "energy balance (GPU)".into(),
        (e1_g - e0_g - in_g).abs(),
        scale.max(pair_energy),
        100.0 * EPS32,
        "max(energy moved, N dt sum_i S_i)",
    ));
    rows.push(row(
        "energy in through the conditions".into(),
        (in_g - in_c).abs(),
        scale,
        tolerance(&integrate::INTEGRATE, &state),
        "energy moved (CPU)",
    ));
    Ok(Report {
        scene: scene.name.clone(),
        particles: n,
        steps,
        rows,
    })
}

/// One row per motion pass: `max_i |gpu - cpu| / max_i |cpu|` over every component.
fn motion_rows(
    rows: &mut Vec<Row>,
    scene: &ValidScene,
    cpu: &crate::backend::MotionRates,
    gpu: &crate::backend::MotionRates,
    state: &State,
    steps: u64,
) {
    use crate::effects::{force, relative_max_difference, stress_rate, velocity_gradient};
    let scale = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let one = |v: &[f64]| v.iter().map(|&x| [x]).collect::<Vec<[f64; 1]>>();
    let mut add = |name: String, rel: f64, s: f64, effect: &Effect, what: &str| {
        rows.push(Row {
            field: name,
            max_abs: rel * s,
            max_rel: rel,
            tolerance: tolerance(effect, state),
            scale: what.into(),
        });
    };
    add(
        format!("{} L at step {steps}", velocity_gradient::NAME),
        relative_max_difference(&gpu.velocity_gradient, &cpu.velocity_gradient),
        scale(cpu.velocity_gradient.as_flattened()),
        &velocity_gradient::VELOCITY_GRADIENT,
        "max |L| (CPU)",
    );
    add(
        format!("{} drho/dt at step {steps}", velocity_gradient::NAME),
        relative_max_difference(&one(&gpu.drho_dt), &one(&cpu.drho_dt)),
        scale(&cpu.drho_dt),
        &velocity_gradient::VELOCITY_GRADIENT,
        "max |drho/dt| (CPU)",
    );
    add(
        format!("{} dS/dt at step {steps}", stress_rate::NAME),
        relative_max_difference(&gpu.ds_dt, &cpu.ds_dt),
        scale(cpu.ds_dt.as_flattened()),
        &stress_rate::STRESS_RATE,
        "max |dS/dt| (CPU)",
    );
    // The force reads p = K (rho / rho_T - 1) of an f32 density: rho handed over in f32 is
    // off by EPS32 rho, so each p by M EPS32 (M = K + 4G/3, the stiffest material's), and
    // the pressure gradient by about that over rho h. While the stress is still small
    // against M EPS32 (early steps of a slow load) that floor, 8 M EPS32 / (rho h) (min
    // rho, min h), is what f32 can resolve: the row passes when the difference is within
    // the effect's tolerance of max |a| plus the floor.
    let modulus = scene
        .materials
        .iter()
        .filter_map(|m| m.elastic.map(|e| e.bulk + 4.0 * e.shear / 3.0))
        .fold(0.0, f64::max);
    let rho_h = (0..state.len())
        .map(|i| state.density[i] * state.h[i])
        .fold(f64::INFINITY, f64::min);
    let floor = 8.0 * modulus * EPS32 / rho_h;
    let a_max = scale(cpu.acceleration.as_flattened());
    let tol = tolerance(&force::FORCE, state);
    let diff = cpu
        .acceleration
        .as_flattened()
        .iter()
        .zip(gpu.acceleration.as_flattened())
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    let s = a_max + if tol > 0.0 { floor / tol } else { 0.0 };
    rows.push(row(
        format!("{} acceleration at step {steps}", force::NAME),
        diff,
        s,
        tol,
        "max |a| (CPU) + (8 M EPS32 / (rho h)) / tolerance",
    ));
}

fn run_steps(backend: &mut dyn Backend, steps: u64, dt: f64, guard: &Guard) -> Result<()> {
    let mut done = 0;
    while done < steps {
        let k = backend.steps_per_advance().min(steps - done);
        backend.advance(done as f64 * dt, dt, k, guard)?;
        done += k;
    }
    Ok(())
}

/// `S_i = sum_j |g_ij (T_j - T_i)|`, the magnitude of the pair terms before they cancel.
fn pair_terms(s: &State, materials: &[Material], nb: &Neighbours, params: &HeatParams) -> Vec<f64> {
    (0..s.len())
        .map(|i| {
            nb.of(i)
                .iter()
                .map(|&j| {
                    let j = j as usize;
                    (cpu_heat::conductance(s, materials, params, i, j)
                        * (s.temperature[j] - s.temperature[i]))
                        .abs()
                })
                .sum::<f64>()
        })
        .collect()
}

fn pair_term_scale(s: &State, materials: &[Material], nb: &Neighbours, params: &HeatParams) -> f64 {
    pair_terms(s, materials, nb, params)
        .into_iter()
        .fold(0.0, f64::max)
}

fn pair_term_sum(s: &State, materials: &[Material], nb: &Neighbours, params: &HeatParams) -> f64 {
    pair_terms(s, materials, nb, params).into_iter().sum()
}
