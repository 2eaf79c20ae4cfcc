//! The CPU reference backend: f64, parallel with rayon. Each pass lives in its own module,
//! the twin of the GPU pass of the same name.

pub mod boundary;
pub mod density;
pub mod heat;
pub mod integrate;
pub mod neighbours;

use crate::backend::{Backend, Breach, Guard};
use crate::error::Result;
use crate::physics::heat::{HeatParams, Laplacian};
use crate::physics::timestep;
use crate::scene::{BoundaryKind, DensityMode, Material, ValidScene};
use crate::schedule::{PassKind, Schedule, When};
use crate::setup::{ParticleSet, Setup, State};

pub use neighbours::Neighbours;

pub struct CpuBackend {
    pub state: State,
    materials: Vec<Material>,
    kinds: Vec<BoundaryKind>,
    sets: Vec<ParticleSet>,
    /// The every-step passes of the schedule, in order.
    every_step: Vec<PassKind>,
    params: HeatParams,
    neighbours: Neighbours,
    conductances: Option<heat::Conductances>,
    /// Which boundary (index) holds each particle, if any.
    holder: Vec<Option<u32>>,
    held: Vec<bool>,
    power: Vec<f64>,
    next: Vec<f64>,
    energy_in: Vec<f64>,
    /// Gross heat per condition (`Backend::boundary_gross`).
    gross: Vec<f64>,
    /// Per-step scratch for the heat each condition puts in and its gross (no allocation per
    /// step).
    gained: Vec<f64>,
    gained_gross: Vec<f64>,
}

impl CpuBackend {
    /// Runs the setup passes of the schedule.
    pub fn new(scene: &ValidScene, setup: Setup, schedule: &Schedule) -> CpuBackend {
        let n = setup.state.len();
        let mut holder = vec![None; n];
        for (b, (bc, set)) in scene.boundaries.iter().zip(&setup.sets).enumerate() {
            if bc.kind.is_prescribed() {
                for &i in &set.indices {
                    holder[i as usize] = Some(b as u32);
                }
            }
        }
        let held = holder.iter().map(Option::is_some).collect();
        let mirrors = setup.mirror_views.clone();
        let mut be = CpuBackend {
            state: setup.state,
            materials: setup.materials,
            kinds: scene.boundaries.iter().map(|b| b.kind.clone()).collect(),
            sets: setup.sets,
            every_step: schedule.every_step().map(|p| p.kind).collect(),
            params: HeatParams {
                kernel: scene.kernel,
                mean: scene.conductivity_mean,
                eta_over_h: scene.eta_over_h,
            },
            neighbours: Neighbours::default(),
            conductances: None,
            holder,
            held,
            power: vec![0.0; n],
            next: vec![0.0; n],
            energy_in: vec![0.0; scene.boundaries.len()],
            gross: vec![0.0; scene.boundaries.len()],
            gained: vec![0.0; scene.boundaries.len()],
            gained_gross: vec![0.0; scene.boundaries.len()],
        };
        for pass in schedule.passes.iter().filter(|p| p.when == When::Setup) {
            match pass.kind {
                PassKind::Neighbours => be.neighbours = Neighbours::build(&be.state),
                PassKind::Density if scene.density == DensityMode::Summation => {
                    be.state.density =
                        density::density_summation(&be.state, &be.neighbours, scene.kernel);
                }
                PassKind::Conductances => {
                    be.conductances = Some(match scene.laplacian {
                        Laplacian::Standard => heat::Conductances::build(
                            &be.state,
                            &be.materials,
                            &be.neighbours,
                            &be.params,
                        ),
                        Laplacian::Corrected => heat::Conductances::build_corrected(
                            &be.state,
                            &be.materials,
                            &be.neighbours,
                            &be.params,
                            &mirrors,
                            scene.h_over_dx,
                        ),
                    })
                }
                // The initial hold is part of the initial state, not heat put in.
                PassKind::PrescribedTemperature => {
                    be.prescribe(0.0);
                    be.energy_in.iter_mut().for_each(|e| *e = 0.0);
                    be.gross.iter_mut().for_each(|e| *e = 0.0);
                }
                _ => {}
            }
        }
        be
    }

    /// The heat exchange power on the current temperatures, computed as a step computes it
    /// (stored or recomputed weights, standard or corrected Laplacian).
    pub fn heat_power(&self) -> Vec<f64> {
        let mut p = vec![0.0; self.state.len()];
        match &self.conductances {
            Some(c) => heat::heat_exchange_precomputed(&self.state, &self.neighbours, c, &mut p),
            None => heat::heat_exchange(
                &self.state,
                &self.materials,
                &self.neighbours,
                &self.params,
                &mut p,
            ),
        }
        p
    }

    pub fn neighbours(&self) -> &Neighbours {
        &self.neighbours
    }

    pub fn materials(&self) -> &[Material] {
        &self.materials
    }

    /// Hold every prescribed set at its value at time `t`, counting the energy it takes.
    fn prescribe(&mut self, t: f64) {
        for (b, kind) in self.kinds.iter().enumerate() {
            if let BoundaryKind::Temperature { temperature }
            | BoundaryKind::LoadCurve { temperature } = kind
            {
                let (e, gross) = boundary::prescribe(
                    &mut self.state,
                    &self.materials,
                    &self.sets[b],
                    temperature.eval(t),
                );
                self.energy_in[b] += e;
                self.gross[b] += gross;
            }
        }
    }

    /// One forward-Euler step from `t` to `t + dt`; `Some(particle)` if the guard tripped.
    fn step(&mut self, t: f64, dt: f64, guard: &Guard) -> Option<usize> {
        // Heat each condition puts in this step; committed only if the step is good.
        let mut gained = std::mem::take(&mut self.gained);
        let mut gained_gross = std::mem::take(&mut self.gained_gross);
        gained.iter_mut().for_each(|g| *g = 0.0);
        gained_gross.iter_mut().for_each(|g| *g = 0.0);
        for k in 0..self.every_step.len() {
            let pass = self.every_step[k];
            match pass {
                PassKind::HeatExchange => {
                    match &self.conductances {
                        Some(c) => heat::heat_exchange_precomputed(
                            &self.state,
                            &self.neighbours,
                            c,
                            &mut self.power,
                        ),
                        None => heat::heat_exchange(
                            &self.state,
                            &self.materials,
                            &self.neighbours,
                            &self.params,
                            &mut self.power,
                        ),
                    }
                    // What flows out of a held particle is heat its condition puts in.
                    for (i, h) in self.holder.iter().enumerate() {
                        if let Some(b) = h {
                            let q = dt * self.power[i];
                            gained[*b as usize] -= q;
                            gained_gross[*b as usize] += q.abs();
                        }
                    }
                }
                PassKind::Flux | PassKind::Convection | PassKind::Radiation | PassKind::Source => {
                    for (b, kind) in self.kinds.iter().enumerate() {
                        if PassKind::applying(kind) == Some(pass) {
                            let (p, gross) = boundary::add_power(
                                kind,
                                t,
                                &self.state,
                                &self.sets[b],
                                &self.held,
                                &mut self.power,
                            );
                            gained[b] += dt * p;
                            gained_gross[b] += dt * gross;
                        }
                    }
                }
                PassKind::Integrate => {
                    if let Some(bad) = integrate::forward_euler(
                        &self.state,
                        &self.materials,
                        &self.power,
                        &self.held,
                        dt,
                        guard.bounds,
                        &mut self.next,
                    ) {
                        self.gained = gained;
                        self.gained_gross = gained_gross;
                        return Some(bad);
                    }
                    std::mem::swap(&mut self.state.temperature, &mut self.next);
                }
                // Prescribing books into energy_in and gross directly: it runs after the
                // integration, so the step is good by then.
                PassKind::PrescribedTemperature => self.prescribe(t + dt),
                PassKind::Neighbours | PassKind::Density | PassKind::Conductances => {}
            }
        }
        for (e, g) in self.energy_in.iter_mut().zip(&gained) {
            *e += g;
        }
        for (e, g) in self.gross.iter_mut().zip(&gained_gross) {
            *e += g;
        }
        self.gained = gained;
        self.gained_gross = gained_gross;
        None
    }
}

impl Backend for CpuBackend {
    fn name(&self) -> &'static str {
        "cpu"
    }

    fn device(&self) -> String {
        format!("cpu (f64, {} threads)", rayon::current_num_threads())
    }

    fn stable_dt(&mut self, c_th: f64) -> Result<f64> {
        let s = &self.state;
        let m = &self.materials;
        Ok(timestep::thermal_dt(
            c_th,
            (0..s.len()).map(|i| {
                let mat = &m[s.material[i] as usize];
                timestep::thermal_time(s.density[i], mat.specific_heat, s.h[i], mat.conductivity)
            }),
        ))
    }

    fn advance(&mut self, t0: f64, dt: f64, steps: u64, guard: &Guard) -> Result<Option<Breach>> {
        for k in 0..steps {
            if let Some(i) = self.step(t0 + k as f64 * dt, dt, guard) {
                let t = self.next[i];
                let p = self.state.position[i];
                return Ok(Some(Breach {
                    step: k,
                    message: format!(
                        "particle {i} at ({:.4e}, {:.4e}, {:.4e}) would reach T = {t:e}",
                        p[0], p[1], p[2]
                    ),
                }));
            }
        }
        Ok(None)
    }

    fn temperatures(&mut self) -> Result<Vec<f64>> {
        Ok(self.state.temperature.clone())
    }

    fn snapshot(&mut self) -> Result<crate::snapshot::Snapshot> {
        Ok(crate::snapshot::Snapshot::at_rest(
            self.state.position.clone(),
            self.state.temperature.clone(),
        ))
    }

    fn energy(&mut self) -> Result<f64> {
        Ok(self.state.energy(&self.materials))
    }

    fn boundary_energy(&mut self) -> Result<Vec<f64>> {
        Ok(self.energy_in.clone())
    }

    fn boundary_gross(&mut self) -> Result<Vec<f64>> {
        Ok(self.gross.clone())
    }

    fn boundary_rates(&mut self, t: f64) -> Result<Vec<f64>> {
        let exchange = self.heat_power();
        let mut scratch = vec![0.0; self.state.len()];
        Ok((0..self.kinds.len())
            .map(|b| match &self.kinds[b] {
                BoundaryKind::Temperature { temperature }
                | BoundaryKind::LoadCurve { temperature } => {
                    let slope = temperature.slope(t);
                    self.sets[b]
                        .indices
                        .iter()
                        .map(|&i| {
                            let i = i as usize;
                            let mc = self.state.mass[i]
                                * self.materials[self.state.material[i] as usize].specific_heat;
                            mc * slope - exchange[i]
                        })
                        .sum()
                }
                kind => {
                    boundary::add_power(
                        kind,
                        t,
                        &self.state,
                        &self.sets[b],
                        &self.held,
                        &mut scratch,
                    )
                    .0
                }
            })
            .collect())
    }

    fn mean_neighbours(&self) -> f64 {
        self.neighbours.pairs() as f64 / self.state.len().max(1) as f64
    }

    fn steps_per_advance(&self) -> u64 {
        1
    }

    fn save_state(&mut self) -> Result<Vec<u8>> {
        Ok(crate::checkpoint::pack::<f64>(&[
            &self.state.temperature,
            &self.energy_in,
            &self.gross,
        ]))
    }

    fn restore_state(&mut self, bytes: &[u8]) -> Result<()> {
        let mut parts = crate::checkpoint::unpack::<f64>(
            bytes,
            &[
                (self.state.len(), "temperatures"),
                (self.energy_in.len(), "condition energy books"),
                (self.gross.len(), "condition gross books"),
            ],
        )?;
        self.gross = parts.pop().unwrap_or_default();
        self.energy_in = parts.pop().unwrap_or_default();
        self.state.temperature = parts.pop().unwrap_or_default();
        Ok(())
    }

    fn epsilon(&self) -> f64 {
        f64::EPSILON
    }
}
