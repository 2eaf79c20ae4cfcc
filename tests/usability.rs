//! What a new user trips over on the command line (issue 11): one name per pass in
//! `--explain`, `--profile` and `check`; `--backend auto`; the runtime-dir warnings; progress
//! without a terminal; the step size and count in `--explain` and the run line; help texts;
//! `calor scenes --show`.

mod common;

use std::process::{Command, Output};

fn calor(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_calor"))
        .args(args)
        .output()
        .expect("calor runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// A small plate with every kind of condition, so every pass runs.
const EVERY_PASS: &str = r#"
[time]
end = 0.002
[materials.m]
density = 1.0
specific_heat = 1.0
conductivity = 1.0
[[blocks]]
name = "plate"
material = "m"
origin = [0.0, 0.0, 0.0]
size = [0.1, 0.08, 0.04]
dx = 0.01
temperature = 1.0
[[boundary]]
kind = "temperature"
select = { block = "plate", face = "xmin" }
temperature = 2.0
[[boundary]]
kind = "flux"
select = { block = "plate", face = "xmax" }
q = 1.0
[[boundary]]
kind = "convection"
select = { block = "plate", face = "ymin" }
h = 2.0
t_inf = 0.5
[[boundary]]
kind = "radiation"
select = { block = "plate", face = "ymax" }
emissivity = 0.5
t_inf = 0.0
t_abs = 1.0
stefan_boltzmann = 1.0
[[boundary]]
kind = "source"
select = { block = "plate" }
power = 3.0
"#;

fn first_words(s: &str, after: &str, until: &str) -> Vec<String> {
    s.lines()
        .skip_while(|l| !l.starts_with(after))
        .skip(1)
        .take_while(|l| !l.starts_with(until))
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .collect()
}

#[test]
fn explain_profile_and_check_use_the_same_pass_names() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("plate.toml");
    std::fs::write(&scene, EVERY_PASS).unwrap();
    let scene = scene.to_str().unwrap();
    let o = calor(&["run", scene, "--explain"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let explain = text(&o.stdout);
    let listed: Vec<String> = explain
        .lines()
        .filter(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .collect();
    let all = calor::schedule::all_names();
    for name in &listed {
        assert!(all.contains(&name.as_str()), "--explain lists {name}");
    }
    for kind in [
        "neighbours",
        "heat_exchange",
        "prescribed_temperature",
        "flux_boundary",
        "convection_boundary",
        "radiation_boundary",
        "volumetric_source",
        "integrate",
        "watchdog",
        "output",
    ] {
        assert!(
            listed.iter().any(|l| l == kind),
            "{kind} not in:\n{explain}"
        );
    }
    let Some(_) = common::gpu() else { return };
    let out = dir.path().join("out");
    let o = calor(&[
        "run",
        scene,
        "--backend",
        "gpu",
        "--profile",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let profile = text(&o.stdout);
    if !profile.contains("does not support timestamp") {
        let rows = first_words(&profile, "pass", "total");
        assert!(rows.len() >= 8, "{profile}");
        for name in &rows {
            assert!(
                listed.contains(name),
                "--profile times {name}, which --explain does not list:\n{profile}\n{explain}"
            );
        }
        for name in ["flux_boundary", "prescribed_temperature", "heat_exchange"] {
            assert!(rows.iter().any(|r| r == name), "{name}: {profile}");
        }
    }
    let o = calor(&["check", scene, "--steps", "20"]);
    let check = text(&o.stdout);
    assert!(o.status.success(), "{check}");
    let rows = first_words(&check, "field / pass", "all within");
    for r in &rows {
        assert!(
            listed.contains(r) || r == "temperature" || r == "energy",
            "check row {r} is neither a pass --explain lists nor a field:\n{check}"
        );
    }
    for name in [
        "density",
        "heat_exchange",
        "flux_boundary",
        "convection_boundary",
        "radiation_boundary",
        "volumetric_source",
    ] {
        assert!(rows.iter().any(|r| r == name), "{name}: {check}");
    }
}

#[test]
fn backend_auto_prefers_hardware_and_says_why() {
    let Some(ctx) = common::gpu() else { return };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = calor(&[
        "run",
        "bar-flux",
        "--backend",
        "auto",
        "--set",
        "blocks.0.dx=0.05",
        "--set",
        "output.images=[]",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = text(&o.stderr);
    assert!(o.status.success(), "{err}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let choice = summary["backend_choice"].as_str().unwrap().to_string();
    assert!(err.contains(&format!("backend auto: {choice}")), "{err}");
    let software = ctx.report.device_type == "Cpu";
    let all = calor::device::list_adapters();
    let hardware = all.iter().any(|a| a.device_type != "Cpu");
    if hardware {
        assert_eq!(summary["backend"], "gpu", "{choice}");
        assert!(choice.contains("hardware adapter"), "{choice}");
    } else {
        assert!(software);
        assert_eq!(summary["backend"], "cpu", "{choice}");
        assert!(
            choice.contains("software") && choice.contains(&ctx.report.name),
            "{choice}"
        );
    }
    // `--backend gpu` still uses whatever adapter there is.
    let o = calor(&[
        "run",
        "bar-flux",
        "--backend",
        "gpu",
        "--set",
        "blocks.0.dx=0.05",
        "--set",
        "output.images=[]",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["backend"], "gpu");
    assert!(summary["backend_choice"].is_null());
}

#[test]
fn no_runtime_dir_warnings_when_xdg_runtime_dir_is_unset() {
    // `calor info` probes every adapter (the most Mesa warnings); a run draws an image.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for args in [
        vec!["info"],
        vec![
            "run",
            "bar-flux",
            "--set",
            "blocks.0.dx=0.05",
            "--out",
            out.to_str().unwrap(),
        ],
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_calor"))
            .args(&args)
            .env_remove("XDG_RUNTIME_DIR")
            .output()
            .unwrap();
        let err = text(&o.stderr);
        assert!(o.status.success(), "{args:?}: {err}");
        assert!(!err.contains("XDG_RUNTIME_DIR"), "{args:?}: {err}");
    }
}

#[test]
fn progress_lines_without_a_terminal() {
    assert_eq!(
        calor::progress::LINE_INTERVAL_SECONDS,
        5.0,
        "the issue asks for a line at least every 5 s"
    );
    let p = calor::progress::line("bar", 250, 1000, 0.025, 0.1, 2.0);
    assert_eq!(
        p,
        "bar: step 250/1000 (25.0%), t = 2.5000e-2 of 1.0000e-1, 2 s elapsed, about 6 s left"
    );
    // A moving scene's steps shrink below the plan's: past the planned count the fraction
    // is still the simulated time's and the count is re-estimated (it used to print
    // "step 1477/10 (14770%), about -5 s left").
    let p = calor::progress::line("plate", 1477, 10, 0.025, 0.1, 2.0);
    assert_eq!(
        p,
        "plate: step 1477/5908 (25.0%), t = 2.5000e-2 of 1.0000e-1, 2 s elapsed, about 6 s left"
    );
    // A run of a few seconds, stderr piped, lines every 0.2 s.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let started = std::time::Instant::now();
    let o = Command::new(env!("CARGO_BIN_EXE_calor"))
        .args([
            "run",
            "bar-flux",
            "--set",
            "output.images=[]",
            "--set",
            "blocks.0.dx=0.02",
        ])
        .args(["--set", "time.end=0.3", "--set", "output.times=[]"])
        .args(["--out", out.to_str().unwrap()])
        .env("CALOR_PROGRESS_SECONDS", "0.2")
        .output()
        .unwrap();
    let wall = started.elapsed().as_secs_f64();
    let err = text(&o.stderr);
    assert!(o.status.success(), "{err}");
    let lines: Vec<&str> = err.lines().filter(|l| l.contains(": step ")).collect();
    // At least one line per 0.2 s of the run, less the setup before the first step.
    assert!(
        wall < 0.6 || lines.len() as f64 >= (wall - 0.5) / 0.2 * 0.5,
        "{} lines in {wall:.1} s:\n{err}",
        lines.len()
    );
    assert!(!lines.is_empty(), "no progress line in {wall:.1} s:\n{err}");
    for l in &lines {
        assert!(
            l.starts_with("bar-flux: step ") && l.contains("%)") && l.contains(" of 3.0000e-1"),
            "{l}"
        );
    }
    // The step count only grows.
    let steps: Vec<u64> = lines
        .iter()
        .map(|l| {
            l.split("step ")
                .nth(1)
                .unwrap()
                .split('/')
                .next()
                .unwrap()
                .parse()
                .unwrap()
        })
        .collect();
    assert!(steps.windows(2).all(|w| w[0] <= w[1]), "{steps:?}");
}

#[test]
fn explain_and_the_run_line_state_the_step_size_and_count() {
    // output.every = 0.007 does not divide the 1e-4-ish step: steps are rounded per interval.
    let set = [
        "--set",
        "blocks.0.dx=0.02",
        "--set",
        "output.every=0.007",
        "--set",
        "output.times=[]",
        "--set",
        "output.images=[]",
    ];
    let mut args = vec!["run", "bar-flux", "--explain"];
    args.extend(set);
    let o = calor(&args);
    let explain = text(&o.stdout);
    assert!(o.status.success(), "{explain}");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let mut args = vec!["run", "bar-flux", "--out", out.to_str().unwrap()];
    args.extend(set);
    let o = calor(&args);
    let line = text(&o.stdout);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let dt = s["dt"].as_f64().unwrap();
    let steps = s["steps"].as_u64().unwrap();
    assert!(
        explain.contains(&format!("time step: dt = {dt:.4e}")),
        "{dt}:\n{explain}"
    );
    assert!(explain.contains("block bar (bar)"), "{explain}");
    assert!(
        explain.contains(&format!("steps: {steps} (")),
        "{steps}:\n{explain}"
    );
    // The run line gives the mean step (time / steps) and the range, not the limit.
    let mean = s["dt_mean"].as_f64().unwrap();
    assert!((mean - s["time"].as_f64().unwrap() / steps as f64).abs() < 1e-15);
    let (lo, hi) = (s["dt_min"].as_f64().unwrap(), s["dt_max"].as_f64().unwrap());
    assert!(lo < hi && hi <= dt && lo <= mean && mean <= hi, "{s}");
    assert!(
        line.contains(&format!(
            "{steps} steps of mean dt {mean:.3e} ({lo:.3e} to {hi:.3e})"
        )),
        "{line}"
    );
}

#[test]
fn help_describes_every_argument_and_warns_about_the_preset_study() {
    let o = calor(&["check", "--help"]);
    let help = text(&o.stdout);
    assert!(o.status.success());
    for (arg, words) in [
        ("[SCENE]", "built-in scene"),
        ("--set", "dotted path"),
        ("--adapter", "adapter by"),
        ("--steps", "Steps"),
    ] {
        let line = help
            .lines()
            .skip_while(|l| !l.trim_start().starts_with(arg))
            .take(2)
            .collect::<String>();
        assert!(line.contains(words), "{arg}: {help}");
    }
    let o = calor(&["study", "--help"]);
    let help = text(&o.stdout);
    assert!(
        help.contains("about 40 minutes") && help.contains("estimate"),
        "{help}"
    );
}

#[test]
fn scenes_show_prints_a_builtin_to_start_from() {
    let o = calor(&["scenes", "--show", "bar-flux"]);
    assert!(o.status.success());
    let toml = text(&o.stdout);
    assert_eq!(toml, calor::scene::builtin::get("bar-flux").unwrap().text);
    // What it prints is a scene file that runs as the built-in does.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("my.toml");
    std::fs::write(&file, &toml).unwrap();
    let a = calor::load_scene(file.to_str().unwrap(), &[]).unwrap();
    let b = calor::load_scene("bar-flux", &[]).unwrap();
    assert_eq!(a.particles(), b.particles());
    assert_eq!(a.output_times, b.output_times);
    let o = calor(&["scenes", "--show", "no-such-scene"]);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(
        err.contains("--show") && err.contains("bar-dirichlet"),
        "{err}"
    );
}
