//! How many steps a run takes and of what size: the time-step rule (docs/physics.md, "Time
//! step"), which particle's limit binds, and the uniform steps between output times. The
//! driver and `calor run --explain` both use it, so they agree.

use std::fmt::Write as _;

use crate::physics::timestep;
use crate::scene::{DensityMode, ValidScene};
use crate::setup::Setup;

/// Steps and step size to go from `t0` to `t1` with steps no longer than `dt`.
pub fn segment_steps(t0: f64, t1: f64, dt: f64) -> (u64, f64) {
    let span = t1 - t0;
    if span <= 0.0 {
        return (0, dt);
    }
    let n = ((span / dt) * (1.0 - 1e-12)).ceil().max(1.0) as u64;
    (n, span / n as f64)
}

/// Steps over all output intervals, and the smallest and largest step taken.
pub fn plan(output_times: &[f64], dt: f64) -> (u64, f64, f64) {
    let mut t = 0.0;
    let (mut steps, mut lo, mut hi) = (0u64, f64::INFINITY, 0.0f64);
    for &t1 in output_times {
        let (n, h) = segment_steps(t, t1, dt);
        if n > 0 {
            steps += n;
            lo = lo.min(h);
            hi = hi.max(h);
        }
        t = t1;
    }
    if steps == 0 {
        (0, dt, dt)
    } else {
        (steps, lo, hi)
    }
}

/// The run line's step size: one value when every step is the same (to 4 digits), else the
/// mean and the range.
pub fn describe_dt(min: f64, max: f64, mean: f64) -> String {
    if (max - min) <= 5e-5 * max.abs() {
        format!("dt {mean:.3e}")
    } else {
        format!("mean dt {mean:.3e} ({min:.3e} to {max:.3e})")
    }
}

/// A value to 7 significant digits, without trailing noise (`0.013`, not
/// `0.013000000000000001`).
fn short(v: f64) -> String {
    format!("{v:.6e}")
        .parse::<f64>()
        .map_or_else(|_| v.to_string(), |r| r.to_string())
}

/// The step size a scene runs with, why, and the steps it takes.
#[derive(Clone, Debug)]
pub struct StepPlan {
    /// `C_th min_i rho_i c_i h_i^2 / k_i`.
    pub dt_stable: f64,
    /// The step size asked for: `time.dt`, or `dt_stable`.
    pub dt: f64,
    /// Which limit binds, in words.
    pub binding: String,
    pub steps: u64,
    pub dt_min: f64,
    pub dt_max: f64,
    /// Moving particles: the limit is recomputed every step, so `steps` is the count at the
    /// initial limit.
    pub varies: bool,
}

impl StepPlan {
    /// From the particles as set up (rest densities; `sph.density = "summation"` changes the
    /// densities, hence the limit, slightly: the run reports what it used).
    pub fn of(scene: &ValidScene, setup: &Setup) -> StepPlan {
        let st = &setup.state;
        let mut best: Option<(usize, f64)> = None;
        for i in 0..st.len() {
            let m = &setup.materials[st.material[i] as usize];
            let t = timestep::thermal_time(st.density[i], m.specific_heat, st.h[i], m.conductivity);
            if best.is_none_or(|(_, b)| t < b) {
                best = Some((i, t));
            }
        }
        let (dt_stable, limit) = match best {
            Some((i, t)) => {
                let m = &setup.materials[st.material[i] as usize];
                // Particle lists are numbered after the blocks.
                let k = st.block[i] as usize;
                let body = match scene.blocks.get(k) {
                    Some(b) => format!("block {}", b.name),
                    None => format!(
                        "particle list {}",
                        scene.clouds[k - scene.blocks.len()].name
                    ),
                };
                (
                    scene.c_th * t,
                    format!(
                        "{body} ({}): rho c h^2 / k = {} x {} x {}^2 / {} = {t:.4e}",
                        m.name,
                        short(st.density[i]),
                        short(m.specific_heat),
                        short(st.h[i]),
                        short(m.conductivity)
                    ),
                )
            }
            None => (f64::INFINITY, "no particles".into()),
        };
        let (dt, binding) = match scene.fixed_dt {
            Some(dt) => (
                dt,
                format!(
                    "time.dt = {dt:e} (fixed); the stability limit C_th min(rho c h^2 / k) would be {dt_stable:.4e}, from {limit}"
                ),
            ),
            None => (
                dt_stable,
                format!(
                    "dt = C_th min(rho c h^2 / k) with C_th = {} (docs/physics.md, eq 12); the minimum is in {limit}{}",
                    scene.c_th,
                    if scene.density == DensityMode::Summation {
                        " (rest density; the run uses the summed one)"
                    } else {
                        ""
                    }
                ),
            ),
        };
        let (steps, dt_min, dt_max) = plan(&scene.output_times, dt);
        StepPlan {
            dt_stable,
            dt,
            binding,
            steps,
            dt_min,
            dt_max,
            varies: false,
        }
    }

    /// A moving scene's plan: the smaller of the thermal limit (when conduction runs) and the
    /// mechanical limits of the initial state (`cpu` built from the scene, so its initial
    /// accelerations are known), recomputed every step by the run.
    pub fn of_moving(scene: &ValidScene, setup: &Setup, cpu: &crate::cpu::CpuBackend) -> StepPlan {
        let thermal = if scene.conduction {
            Some(StepPlan::of(scene, setup))
        } else {
            None
        };
        let limits = cpu
            .world
            .motion
            .as_ref()
            .and_then(|m| m.limits(&cpu.world.state));
        let mut parts = Vec::new();
        let mut dt = f64::INFINITY;
        if let Some(t) = &thermal {
            dt = dt.min(t.dt_stable);
            parts.push(format!("thermal {:.4e} ({})", t.dt_stable, t.binding));
        }
        if let Some(l) = limits {
            let at = |p: Option<usize>| p.map_or("none".to_string(), |i| format!("particle {i}"));
            dt = dt.min(l.dt());
            parts.push(format!(
                "CFL c_cfl h/(c + |v|) {:.4e} ({}), force c_force sqrt(h/|a|) {:.4e} ({})",
                l.cfl.0,
                at(l.cfl.1),
                l.force.0,
                at(l.force.1)
            ));
        }
        if let Some(f) = scene.fixed_dt {
            dt = dt.min(f);
            parts.push(format!("time.dt = {f:e} (fixed, an upper bound)"));
        }
        let binding = format!(
            "the smallest of the active limits at t = 0, recomputed every step as the particles move: {}",
            if parts.is_empty() {
                "none (rigid motion without conduction: one step per output interval)".into()
            } else {
                parts.join("; ")
            }
        );
        if !dt.is_finite() {
            dt = scene.end_time;
        }
        let (steps, dt_min, dt_max) = plan(&scene.output_times, dt);
        StepPlan {
            dt_stable: dt,
            dt,
            binding,
            steps,
            dt_min,
            dt_max,
            varies: true,
        }
    }

    /// The `--explain` lines.
    pub fn explain(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "time step: dt = {:.4e}: {}", self.dt, self.binding);
        let sizes = if (self.dt_max - self.dt_min) <= 5e-5 * self.dt_max {
            format!("all of dt {:.4e}", self.dt_max)
        } else {
            format!("dt {:.4e} to {:.4e}", self.dt_min, self.dt_max)
        };
        if self.varies {
            let _ = writeln!(
                s,
                "steps: about {} at the initial limit (the step follows the limit as the state changes; outputs still land on their times)",
                self.steps
            );
        } else {
            let _ = writeln!(
                s,
                "steps: {} ({sizes}: each interval between output times takes equal steps no longer than dt, so outputs land on their times)",
                self.steps
            );
        }
        s
    }
}
