//! Only what a scene calls for (issue 8, section 3): the exact setup and every-step pass
//! lists of every built-in scene, from the schedule and from `calor run NAME --explain`.

mod common;

use calor::schedule::{Schedule, When};

/// Heat passes: none may run in a scene with `heat.conduction = false`, except the
/// temperature conditions, which still apply (contract "Scene keys").
const HEAT: &[&str] = &[
    "conductances",
    "heat_exchange",
    "flux_boundary",
    "convection_boundary",
    "radiation_boundary",
    "volumetric_source",
    "integrate",
];
/// Motion passes: none may run in a conduction scene.
const MOTION: &[&str] = &[
    "thermal_expansion",
    "force",
    "integrate_velocity",
    "velocity_gradient",
    "stress_rate",
    "integrate_motion",
    "rigid_motion",
];
/// A `[mechanics]` step in the CPU twin's kick-drift order.
const MECHANICS: &[&str] = &[
    "force",
    "integrate_velocity",
    "velocity_gradient",
    "stress_rate",
    "integrate_motion",
];

struct Expected {
    name: &'static str,
    setup: Vec<&'static str>,
    every_step: Vec<&'static str>,
}

fn static_scene(name: &'static str, setup: &[&'static str], step: &[&'static str]) -> Expected {
    Expected {
        name,
        setup: [&["neighbours", "density", "conductances"], setup].concat(),
        every_step: [&["heat_exchange"], step].concat(),
    }
}

/// An isothermal (or temperature-prescribed) `[mechanics]` scene: no heat pass.
fn mechanics_scene(name: &'static str, held: bool, expands: bool) -> Expected {
    let hold: &[&str] = if held {
        &["prescribed_temperature"]
    } else {
        &[]
    };
    let expansion: &[&str] = if expands { &["thermal_expansion"] } else { &[] };
    Expected {
        name,
        setup: [&["neighbours", "density"], hold].concat(),
        every_step: [&["neighbours"], hold, expansion, MECHANICS].concat(),
    }
}

fn expected() -> Vec<Expected> {
    vec![
        static_scene(
            "bar-dirichlet",
            &["prescribed_temperature"],
            &["integrate", "prescribed_temperature"],
        ),
        static_scene("bar-flux", &[], &["flux_boundary", "integrate"]),
        static_scene("two-blocks", &[], &["integrate"]),
        static_scene("gaussian", &[], &["integrate"]),
        static_scene(
            "layered-slab",
            &["prescribed_temperature"],
            &["integrate", "prescribed_temperature"],
        ),
        static_scene("noise", &[], &["integrate"]),
        mechanics_scene("expansion-cube", true, true),
        mechanics_scene("constrained-expansion", true, true),
        mechanics_scene("elastic-wave", false, false),
        mechanics_scene("rod-impact", false, false),
        mechanics_scene("oscillating-plate", false, false),
        // Conduction in a rigidly moving body: the heat step of a moving scene (kernel
        // recomputed, no stored conductances), then the rigid map; neighbours every step.
        Expected {
            name: "moving-bar",
            setup: vec!["neighbours", "density", "prescribed_temperature"],
            every_step: vec![
                "neighbours",
                "heat_exchange",
                "integrate",
                "prescribed_temperature",
                "rigid_motion",
            ],
        },
        taylor_scene("taylor-bar"),
        taylor_scene("taylor-bar-jc"),
    ]
}

/// A Taylor bar (issue 9): an adiabatic plastic impact on a rigid wall. No heat pass (the
/// plastic heating is part of `plasticity`); the wall constrains the kick's velocities before
/// the rates read them, and the radial return follows the elastic update.
fn taylor_scene(name: &'static str) -> Expected {
    Expected {
        name,
        setup: vec!["neighbours", "density"],
        every_step: vec![
            "neighbours",
            "force",
            "integrate_velocity",
            "rigid_wall",
            "velocity_gradient",
            "stress_rate",
            "integrate_motion",
            "plasticity",
        ],
    }
}

fn names(schedule: &Schedule, when: When) -> Vec<&'static str> {
    schedule
        .passes
        .iter()
        .filter(|p| p.when == when)
        .map(|p| p.name())
        .collect()
}

#[test]
fn every_builtin_scene_runs_exactly_its_passes() {
    let expected = expected();
    let builtins: Vec<&str> = calor::scene::builtin::ALL.iter().map(|b| b.name).collect();
    let listed: Vec<&str> = expected.iter().map(|e| e.name).collect();
    assert_eq!(
        listed, builtins,
        "every built-in scene has its expected lists"
    );
    for e in &expected {
        let scene = common::load(e.name, &[]);
        let schedule = Schedule::build(&scene);
        let (setup, step) = (
            names(&schedule, When::Setup),
            names(&schedule, When::EveryStep),
        );
        assert_eq!(setup, e.setup, "{}: setup passes", e.name);
        assert_eq!(step, e.every_step, "{}: every-step passes", e.name);
        assert_eq!(schedule.every_step_names(), e.every_step, "{}", e.name);
        // The physical rules behind the lists.
        let all: Vec<&str> = setup.iter().chain(&step).copied().collect();
        if !scene.moves() {
            assert!(
                all.iter().all(|p| !MOTION.contains(p)),
                "{}: a conduction scene runs no motion pass: {all:?}",
                e.name
            );
            assert!(!step.contains(&"neighbours"), "{}", e.name);
        } else {
            assert_eq!(step[0], "neighbours", "{}: re-sort first", e.name);
            assert!(!schedule.precomputed, "{}: no stored weights", e.name);
            assert!(!all.contains(&"conductances"), "{}", e.name);
        }
        if !scene.conduction {
            assert!(
                all.iter().all(|p| !HEAT.contains(p)),
                "{}: heat.conduction = false runs no heat pass: {all:?}",
                e.name
            );
        }
    }
}

/// The pass names of `--explain`'s two lists (the first word of each indented line under
/// "once, before the first step:" and "every step, in this order:").
fn explained(stdout: &str) -> (Vec<String>, Vec<String>) {
    let (mut setup, mut step) = (Vec::new(), Vec::new());
    let mut into: Option<&mut Vec<String>> = None;
    for line in stdout.lines() {
        match line {
            "once, before the first step:" => into = Some(&mut setup),
            "every step, in this order:" => into = Some(&mut step),
            l if !l.starts_with("  ") => into = None,
            l => {
                if let Some(v) = into.as_mut() {
                    v.push(l.split_whitespace().next().unwrap_or("").to_string());
                }
            }
        }
    }
    (setup, step)
}

#[test]
fn explain_prints_exactly_the_scheduled_passes() {
    let dir = tempfile::tempdir().expect("temp dir");
    for e in expected() {
        let (code, stdout, stderr) = common::calor_in(dir.path(), &["run", e.name, "--explain"]);
        assert_eq!(code, 0, "{}: {stderr}", e.name);
        let (setup, step) = explained(&stdout);
        assert_eq!(setup, e.setup, "{}: --explain setup list\n{stdout}", e.name);
        assert_eq!(
            step, e.every_step,
            "{}: --explain every-step list\n{stdout}",
            e.name
        );
    }
    // `--explain` plans only: nothing was written.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn turning_conduction_off_or_on_changes_only_the_heat_passes() {
    // The moving bar without conduction: the rigid map alone (temperature held, not solved).
    let scene = common::load("moving-bar", &["heat.conduction=false"]);
    let schedule = Schedule::build(&scene);
    assert_eq!(
        names(&schedule, When::EveryStep),
        ["neighbours", "prescribed_temperature", "rigid_motion"]
    );
    // An elastic wave that conducts too: today's on-the-fly heat step before the mechanics.
    let scene = common::load(
        "elastic-wave",
        &[
            "heat.conduction=true",
            "materials.steel.specific_heat=460",
            "materials.steel.conductivity=50",
        ],
    );
    let schedule = Schedule::build(&scene);
    assert_eq!(
        names(&schedule, When::EveryStep),
        [&["neighbours", "heat_exchange", "integrate"], MECHANICS].concat()
    );
}
