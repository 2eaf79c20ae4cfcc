//! `calor check`: the same scene on both backends from the same state, pass by pass
//! (density, heat exchange power, each boundary condition's power, temperatures after N
//! steps, the energy balance), with the largest absolute and relative difference and the
//! tolerance each must meet. The tolerances are those f32 allows against f64; each is
//! justified where it is computed.

use std::fmt::Write;

use crate::backend::{Backend, Guard};
use crate::cpu::{boundary as cpu_boundary, heat as cpu_heat, CpuBackend};
use crate::error::Result;
use crate::gpu::{GpuBackend, GpuContext, GpuOptions};
use crate::physics::heat::HeatParams;
use crate::scene::{BoundaryKind, ValidScene};
use crate::schedule::{PassKind, Schedule};
use crate::setup::{Setup, State};

/// f32 unit round-off.
pub const EPS32: f64 = f32::EPSILON as f64 * 0.5;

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

/// Relative error f32 positions put into a pair's r^2: coordinates are stored relative to
/// the grid origin, so each carries up to `EPS32 * extent` absolute error, and
/// `r^2 = |x_i - x_j|^2` over the smallest spacing magnifies that by `2 extent / dx`.
pub fn position_error(state: &State) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in &state.position {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let dx = state.spacing.iter().cloned().fold(f64::INFINITY, f64::min);
    let extent = (0..3).map(|a| hi[a] - lo[a]).fold(0.0, f64::max);
    if state.is_empty() || extent <= 0.0 {
        return 0.0;
    }
    2.0 * EPS32 * extent / dx
}

/// Tolerance of the heat exchange power relative to `max_i sum_j |g_ij (T_j - T_i)|`: the
/// pair conductance in f32 carries the position error above (through r^2 and F(r), at most
/// twice) plus about 20 rounded operations (kernel, mean, volumes: 32 EPS32 with margin),
/// and the f32 sum over up to ~100 neighbours adds 100 EPS32 of the summed magnitudes.
pub fn power_tolerance(state: &State) -> f64 {
    4.0 * position_error(state) + 132.0 * EPS32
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
    let mut rows = Vec::new();

    // Density: rest densities are f32 roundings (EPS32); a summation adds the f32 kernel
    // (~16 EPS32) and a sum of <= ~100 positive terms (100 EPS32 relative).
    let rho_g = gpu.densities()?;
    let rho_c = &cpu.state.density;
    rows.push(row(
        "density".into(),
        max_abs_diff(rho_c, &rho_g),
        max_abs(rho_c),
        128.0 * EPS32,
        "max rho",
    ));

    // Heat exchange power on the initial temperatures.
    let params = HeatParams {
        kernel: scene.kernel,
        mean: scene.conductivity_mean,
        eta_over_h: scene.eta_over_h,
    };
    let n = cpu.state.len();
    let p_cpu = cpu.heat_power();
    let terms = pair_term_scale(&cpu, &params);
    let terms_sum0 = pair_term_sum(&cpu, &params);
    let p_gpu = gpu.heat_power()?;
    rows.push(row(
        format!("{} power (eq 11)", PassKind::HeatExchange.name()),
        max_abs_diff(&p_cpu, &p_gpu),
        terms,
        power_tolerance(&setup.state),
        "max_i sum_j |g_ij (T_j - T_i)|",
    ));

    // Each power condition at t = 0 on the initial state. Flux and source are one or two
    // f32 products of f32-rounded inputs (4 EPS32 of max |P|); convection and radiation
    // difference the ambient and particle temperature, so their scale is the magnitude
    // of the terms before cancelling, and the factored fourth powers add ~8 roundings.
    let mut held = vec![false; n];
    for (bc, set) in scene.boundaries.iter().zip(&setup.sets) {
        if bc.kind.is_prescribed() {
            set.indices.iter().for_each(|&i| held[i as usize] = true);
        }
    }
    for (b, (bc, set)) in scene.boundaries.iter().zip(&setup.sets).enumerate() {
        if bc.kind.is_prescribed() {
            continue;
        }
        let mut pc = vec![0.0; n];
        cpu_boundary::add_power(&bc.kind, 0.0, &cpu.state, set, &held, &mut pc);
        let pg = gpu.boundary_power(b, 0.0)?;
        let (scale, tol, what) = match &bc.kind {
            BoundaryKind::Convection { h, t_inf } => {
                let t_max = set
                    .indices
                    .iter()
                    .map(|&i| cpu.state.temperature[i as usize].abs())
                    .fold(t_inf.eval(0.0).abs(), f64::max);
                let a_max = set.area.iter().cloned().fold(0.0, f64::max);
                (h * t_max * a_max, 16.0 * EPS32, "h max|T| A")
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
                    .map(|&i| (cpu.state.temperature[i as usize] + t_abs).abs())
                    .fold((t_inf.eval(0.0) + t_abs).abs(), f64::max);
                let a_max = set.area.iter().cloned().fold(0.0, f64::max);
                (
                    emissivity * stefan_boltzmann * t_max.powi(4) * a_max,
                    64.0 * EPS32,
                    "eps sigma max|T + T_abs|^4 A",
                )
            }
            _ => (max_abs(&pc), 8.0 * EPS32, "max |P|"),
        };
        rows.push(row(
            format!(
                "{} {}",
                PassKind::applying(&bc.kind).map_or("boundary", PassKind::name),
                bc.name
            ),
            max_abs_diff(&pc, &pg),
            scale,
            tol,
            what,
        ));
    }

    // Temperatures after `steps` steps of the CPU's stable dt, from the same state.
    let t0 = cpu.temperatures()?;
    let e0_c = cpu.energy()?;
    let e0_g = gpu.energy()?;
    let dt = scene.fixed_dt.unwrap_or(cpu.stable_dt(scene.c_th)?);
    let guard = Guard { bounds: None };
    let mut done = 0;
    while done < steps {
        let k = crate::driver::CHUNK_STEPS.min(steps - done);
        cpu.advance(done as f64 * dt, dt, k, &guard)?;
        gpu.advance(done as f64 * dt, dt, k, &guard)?;
        done += k;
    }
    let tc = cpu.temperatures()?;
    let tg = gpu.temperatures()?;
    let change: Vec<f64> = tc.iter().zip(&t0).map(|(a, b)| a - b).collect();
    // Each step's increment carries the power's relative error, and forward Euler below
    // the stable dt is a contraction, so the error of the change stays within a few times
    // the power tolerance of the change's scale; plus the f32 rounding of T itself
    // (two-float, so negligible). Factor 4 for the mixing of the two.
    rows.push(row(
        format!("temperature after {steps} steps"),
        max_abs_diff(&tc, &tg),
        max_abs(&change).max(EPS32 * max_abs(&tc)),
        4.0 * power_tolerance(&setup.state),
        "max(|T(N) - T(0)|, EPS32 |T|) (CPU)",
    ));

    // The heat exchange again, on the evolved (no longer uniform) temperatures: the CPU's,
    // given to both, so the pass is compared on the same input.
    let p_cpu = cpu.heat_power();
    let t_gpu = gpu.temperatures()?;
    gpu.set_temperatures(&tc)?;
    let p_gpu = gpu.heat_power()?;
    gpu.set_temperatures(&t_gpu)?;
    rows.push(row(
        format!("{} power at step {steps}", PassKind::HeatExchange.name()),
        max_abs_diff(&p_cpu, &p_gpu),
        pair_term_scale(&cpu, &params),
        power_tolerance(&setup.state),
        "max_i sum_j |g_ij (T_j - T_i)|",
    ));

    // Energy balance on the GPU: E(N) - E(0) against the heat the conditions put in. The
    // two-float accumulators and temperatures keep this to the f32 round-off of the power
    // sums, which cancel pairwise in exact arithmetic (eq 11): each P_i is an f32 sum of
    // <= ~100 terms, off by <= 100 EPS32 sum_j |g_ij (T_j - T_i)|, so over N steps the
    // balance is off by <= 100 EPS32 N dt sum_i S_i (S_i the pair-term magnitude at the
    // start or the end, whichever is larger), or of the energy moved if that is larger.
    let e1_g = gpu.energy()?;
    let in_g: f64 = gpu.boundary_energy()?.iter().sum();
    let e1_c = cpu.energy()?;
    let in_c: f64 = cpu.boundary_energy()?.iter().sum();
    // Energy moved: what the conditions put in, or what conduction carried from particle to
    // particle, sum m c |T(N) - T(0)| (CPU), whichever is larger.
    let carried: f64 = (0..n)
        .map(|i| {
            cpu.state.mass[i]
                * cpu.materials()[cpu.state.material[i] as usize].specific_heat
                * change[i].abs()
        })
        .sum();
    let scale = carried.max(in_c.abs()).max((e1_c - e0_c).abs());
    let pair_energy = steps as f64 * dt * terms_sum0.max(pair_term_sum(&cpu, &params));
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
        4.0 * power_tolerance(&setup.state),
        "energy moved (CPU)",
    ));
    Ok(Report {
        scene: scene.name.clone(),
        particles: n,
        steps,
        rows,
    })
}

/// `S_i = sum_j |g_ij (T_j - T_i)|`, the magnitude of the pair terms before they cancel.
fn pair_terms(cpu: &CpuBackend, params: &HeatParams) -> Vec<f64> {
    let s = &cpu.state;
    let nb = cpu.neighbours();
    (0..s.len())
        .map(|i| {
            nb.of(i)
                .iter()
                .map(|&j| {
                    let j = j as usize;
                    (cpu_heat::conductance(s, cpu.materials(), params, i, j)
                        * (s.temperature[j] - s.temperature[i]))
                        .abs()
                })
                .sum::<f64>()
        })
        .collect()
}

fn pair_term_scale(cpu: &CpuBackend, params: &HeatParams) -> f64 {
    pair_terms(cpu, params).into_iter().fold(0.0, f64::max)
}

fn pair_term_sum(cpu: &CpuBackend, params: &HeatParams) -> f64 {
    pair_terms(cpu, params).into_iter().sum()
}
