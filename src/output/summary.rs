//! `summary.json`.

use std::path::Path;

use serde::Serialize;

use super::cylinders::CylinderMeasure;
use super::write_atomic;
use crate::backend::MechanicalBooks;
use crate::error::Result;

#[derive(Clone, Debug, Serialize)]
pub struct BoundaryEnergy {
    pub name: String,
    pub kind: String,
    /// The prefix of its `energy.csv` columns, `bc<index>_<kind>`.
    pub column: String,
    /// Net heat it put in.
    pub energy_in: f64,
    /// Heat it moved in either direction (per particle and step, magnitudes summed).
    pub energy_gross: f64,
    /// The power it puts in at `time` (a held set: the heat it conducts into the body plus
    /// `sum m c dT/dt` of its curve).
    pub heat_rate: f64,
}

/// The energy books at one output time (a row of `energy.csv`).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct EnergyRow {
    pub time: f64,
    pub thermal_energy: f64,
    /// Per condition, scene order.
    pub heat_in: Vec<f64>,
    pub heat_rate: Vec<f64>,
    /// A scene whose particles move: its mechanical books at that time (`kinetic_energy`,
    /// `strain_energy`, `viscous_dissipation`, `work_gravity`, `work_velocity_conditions`,
    /// `work_thermal_expansion`, `initial_mechanical_energy`, `mechanical_energy_error`);
    /// absent otherwise.
    #[serde(flatten)]
    pub mechanical: Option<MechanicalBooks>,
}

#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub scene: String,
    pub file: String,
    /// `"ok"`; `"unstable"` when the run stopped early (the outputs then hold the last good
    /// state, at `time`); `"interrupted"` when a signal stopped it (the outputs hold `time`).
    pub status: String,
    pub backend: String,
    pub device: String,
    /// `--backend auto`: which backend it chose and why (`null` otherwise).
    pub backend_choice: Option<String>,
    /// The GPU adapter (`null` on the CPU backend).
    pub adapter: Option<String>,
    /// Bytes of device buffers the GPU backend allocated, in all and per particle.
    pub gpu_bytes: Option<u64>,
    pub gpu_bytes_per_particle: Option<f64>,
    pub particles: usize,
    pub steps: u64,
    /// The step size asked for: `time.dt`, or the stability rule's `dt_stable`.
    pub dt: f64,
    /// Steps are uniform within each interval between output times, so they are at most
    /// `dt`: their mean (`time / steps`), smallest and largest.
    pub dt_mean: f64,
    pub dt_min: f64,
    pub dt_max: f64,
    pub dt_stable: f64,
    pub c_th: f64,
    pub end_time: f64,
    /// Simulated time the outputs hold.
    pub time: f64,
    pub wall_seconds: f64,
    pub particle_steps_per_second: f64,
    pub mean_neighbours: f64,
    /// Neighbour-list builds from a cell sort in this run (`mechanics.neighbour_skin`); `null`
    /// where the backend does not count them.
    pub neighbour_rebuilds: Option<u64>,
    pub kernel: String,
    pub h_over_dx: f64,
    pub conductivity_mean: String,
    /// `precomputed` or `on_the_fly` (the schedule's `heat.form` decision).
    pub heat_form: String,
    /// `standard` or `corrected`.
    pub laplacian: String,
    pub energy_initial: f64,
    pub energy_final: f64,
    /// Net heat that entered through boundary conditions and sources.
    pub energy_boundary_in: f64,
    /// Gross heat the conditions moved, summed over them, plus the heat plastic work gave
    /// (`mechanical.plastic_heat`, a plastic scene).
    pub energy_gross: f64,
    /// `|E_final - E_initial - E_in - plastic heat|` over `energy_gross` (over the larger of
    /// `|E_initial|` and `|E_final|` when no condition or plastic work moved heat).
    pub energy_error_relative: f64,
    /// A scene whose particles move: the mechanical books at `time` (kinetic and strain
    /// energy, viscous dissipation, work of gravity and of the velocity conditions, and the
    /// balance error `mechanical_energy_error`); absent otherwise.
    #[serde(flatten)]
    pub mechanical: Option<MechanicalBooks>,
    /// A scene with cylinder blocks: each one's length and end and largest radii on the
    /// final state (`output::cylinders`); absent when there are none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub cylinders: Vec<CylinderMeasure>,
    pub boundaries: Vec<BoundaryEnergy>,
    /// The energy books at t = 0 and every output time (what `energy.csv` holds).
    pub energy_history: Vec<EnergyRow>,
    pub warnings: Vec<String>,
    pub error: Option<String>,
    /// The time of the checkpoint this run resumed from (`calor resume`), else `null`.
    pub resumed_from: Option<f64>,
    /// The memory estimate made before allocating, and the measured peak (resident set, where
    /// the OS reports it), in bytes.
    pub memory_estimate_bytes: Option<u64>,
    pub memory_peak_bytes: Option<u64>,
    pub calor_version: String,
}

pub fn write(path: &Path, s: &Summary) -> Result<()> {
    write_atomic(path, |w| {
        serde_json::to_writer_pretty(&mut *w, s).map_err(std::io::Error::other)?;
        writeln!(w)
    })
}
