//! The one place that decides which passes run, in what order and how often, from the
//! validated scene. Both backends execute the schedule; `calor run --explain` prints it.

use std::fmt::Write;

use crate::physics::heat::Laplacian;
use crate::scene::{BoundaryKind, DensityMode, HeatForm, ValidScene};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PassKind {
    /// Cell-list sort and neighbour lists.
    Neighbours,
    /// Rest density, or density summation.
    Density,
    /// Pair conductances of eq 11, computed once (`heat.form = "precomputed"`).
    Conductances,
    /// Eq 11, the pairwise heat exchange.
    HeatExchange,
    /// Temperature and load-curve conditions: hold sets at `T(t)`.
    PrescribedTemperature,
    Flux,
    Convection,
    Radiation,
    Source,
    /// Forward Euler on the free particles.
    Integrate,
}

impl PassKind {
    /// Every pass, in declaration order.
    pub const ALL: [PassKind; 10] = [
        PassKind::Neighbours,
        PassKind::Density,
        PassKind::Conductances,
        PassKind::HeatExchange,
        PassKind::PrescribedTemperature,
        PassKind::Flux,
        PassKind::Convection,
        PassKind::Radiation,
        PassKind::Source,
        PassKind::Integrate,
    ];

    /// The every-step pass that applies a power condition (none for prescribed ones).
    pub fn applying(kind: &BoundaryKind) -> Option<PassKind> {
        match kind {
            BoundaryKind::Flux { .. } => Some(PassKind::Flux),
            BoundaryKind::Convection { .. } => Some(PassKind::Convection),
            BoundaryKind::Radiation { .. } => Some(PassKind::Radiation),
            BoundaryKind::Source { .. } => Some(PassKind::Source),
            BoundaryKind::Temperature { .. } | BoundaryKind::LoadCurve { .. } => None,
        }
    }

    pub const fn name(self) -> &'static str {
        match self {
            PassKind::Neighbours => "neighbours",
            PassKind::Density => "density",
            PassKind::Conductances => "conductances",
            PassKind::HeatExchange => "heat_exchange",
            PassKind::PrescribedTemperature => "prescribed_temperature",
            PassKind::Flux => "flux_boundary",
            PassKind::Convection => "convection_boundary",
            PassKind::Radiation => "radiation_boundary",
            PassKind::Source => "volumetric_source",
            PassKind::Integrate => "integrate",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum When {
    /// Once, before the first step.
    Setup,
    /// Every time step, in schedule order.
    EveryStep,
}

#[derive(Clone, Debug)]
pub struct Pass {
    pub kind: PassKind,
    pub when: When,
    pub reason: String,
}

#[derive(Clone, Debug)]
pub struct Schedule {
    pub passes: Vec<Pass>,
    /// Whether the heat step uses precomputed pair conductances.
    pub precomputed: bool,
}

/// Bytes one stored pair weight costs (an f64 on the CPU; the index is in the neighbour list).
pub const BYTES_PER_WEIGHT: f64 = 8.0;

/// Neighbours per particle on a full lattice: the lattice points within `2h` of a particle,
/// about `4/3 pi (2 h/dx)^3` (an upper estimate: free faces have fewer).
pub fn lattice_neighbours(h_over_dx: f64) -> f64 {
    4.0 / 3.0 * std::f64::consts::PI * (2.0 * h_over_dx).powi(3)
}

/// The `heat.form = "auto"` rule: precompute when particles are static (always, for
/// conduction) and the weights fit `heat.memory_budget_mib`; else recompute on the fly.
pub fn choose_precomputed(scene: &ValidScene) -> (bool, String) {
    let bytes = scene.particles() as f64 * lattice_neighbours(scene.h_over_dx) * BYTES_PER_WEIGHT;
    let mib = bytes / (1024.0 * 1024.0);
    let budget = scene.memory_budget_bytes / (1024.0 * 1024.0);
    match scene.heat_form {
        HeatForm::Precomputed => (true, format!("heat.form = \"precomputed\": pair weights stored once (about {mib:.0} MiB)")),
        HeatForm::OnTheFly => (false, "heat.form = \"on_the_fly\": kernel recomputed per pair each step".into()),
        HeatForm::Auto if scene.laplacian == Laplacian::Corrected => (
            true,
            format!("heat.laplacian = \"corrected\": image weights computed once and stored (about {mib:.0} MiB)"),
        ),
        HeatForm::Auto if bytes <= scene.memory_budget_bytes => (
            true,
            format!("heat.form = \"auto\": particles are static and the weights (about {mib:.0} MiB) fit the {budget:.0} MiB budget"),
        ),
        HeatForm::Auto => (
            false,
            format!("heat.form = \"auto\": the weights (about {mib:.0} MiB) exceed the {budget:.0} MiB budget, recomputed each step"),
        ),
    }
}

/// What runs besides the schedule's passes, by the name `--explain`, `--profile` and
/// `calor check` use, and when.
pub const AUXILIARY: &[(&str, &str, &str)] = &[
    (
        "stable_dt",
        "once, before the first step",
        "min over particles of rho c h^2 / k, for the time step (eq 12)",
    ),
    (
        "watchdog",
        "after every chunk of up to 256 steps",
        "temperature bounds and NaN check (the maximum principle)",
    ),
    (
        "output",
        "at output times",
        "download temperatures, energy sum, probes, frames (probes also at output.probes_every)",
    ),
];

/// Every name a pass goes by in `--explain`, `--profile` and `calor check`.
pub fn all_names() -> Vec<&'static str> {
    let mut v: Vec<&str> = PassKind::ALL.iter().map(|p| p.name()).collect();
    v.extend(AUXILIARY.iter().map(|a| a.0));
    v
}

impl Schedule {
    pub fn build(scene: &ValidScene) -> Schedule {
        let mut passes = Vec::new();
        let mut add = |kind, when, reason: String| passes.push(Pass { kind, when, reason });
        add(
            PassKind::Neighbours,
            When::Setup,
            "particles never move (conduction only): cells and neighbour lists are built once"
                .into(),
        );
        add(
            PassKind::Density,
            When::Setup,
            match scene.density {
                DensityMode::Rest => {
                    "sph.density = \"rest\": m/rho stays the particle volume dx^3 (docs/physics.md), set once"
                        .into()
                }
                DensityMode::Summation => {
                    "sph.density = \"summation\": rho = sum m W, once, since particles do not move".into()
                }
            },
        );
        let users = |pred: &dyn Fn(&BoundaryKind) -> bool| -> Vec<String> {
            scene
                .boundaries
                .iter()
                .filter(|b| pred(&b.kind))
                .map(|b| format!("{} ({})", b.key, b.name))
                .collect()
        };
        let prescribed = users(&|k| k.is_prescribed());
        if !prescribed.is_empty() {
            add(
                PassKind::PrescribedTemperature,
                When::Setup,
                format!("hold at T(0): {}", prescribed.join(", ")),
            );
        }
        let (precomputed, why) = choose_precomputed(scene);
        if precomputed {
            add(PassKind::Conductances, When::Setup, why.clone());
        }
        add(
            PassKind::HeatExchange,
            When::EveryStep,
            format!(
                "eq 11 ({} Laplacian), {} kernel, h = {} dx, {} mean conductivity, eta = {} h; {}",
                scene.laplacian.name(),
                scene.kernel.name(),
                scene.h_over_dx,
                scene.conductivity_mean.name(),
                scene.eta_over_h,
                if precomputed {
                    "from the stored pair weights"
                } else {
                    why.as_str()
                }
            ),
        );
        for kind in [
            PassKind::Flux,
            PassKind::Convection,
            PassKind::Radiation,
            PassKind::Source,
        ] {
            let u = users(&|k| PassKind::applying(k) == Some(kind));
            if !u.is_empty() {
                add(kind, When::EveryStep, u.join(", "));
            }
        }
        add(
            PassKind::Integrate,
            When::EveryStep,
            "forward Euler on the particles no condition holds".into(),
        );
        if !prescribed.is_empty() {
            add(
                PassKind::PrescribedTemperature,
                When::EveryStep,
                format!("hold at T(t + dt): {}", prescribed.join(", ")),
            );
        }
        Schedule {
            passes,
            precomputed,
        }
    }

    pub fn has(&self, kind: PassKind) -> bool {
        self.passes.iter().any(|p| p.kind == kind)
    }

    pub fn every_step(&self) -> impl Iterator<Item = &Pass> {
        self.passes.iter().filter(|p| p.when == When::EveryStep)
    }

    /// Human-readable table for `calor run --explain`.
    pub fn explain(&self) -> String {
        let mut s = String::new();
        for (label, when) in [
            ("once, before the first step", When::Setup),
            ("every step, in this order", When::EveryStep),
        ] {
            let _ = writeln!(s, "{label}:");
            for p in self.passes.iter().filter(|p| p.when == when) {
                let _ = writeln!(s, "  {:<24} {}", p.kind.name(), p.reason);
            }
        }
        let _ = writeln!(s, "besides:");
        for (name, when, what) in AUXILIARY {
            let _ = writeln!(s, "  {name:<24} {when}: {what}");
        }
        s
    }
}
