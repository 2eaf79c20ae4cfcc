//! `[[reference]]` bands (docs/scenes.md): a run judges each named `summary.json` number
//! against its band, writes `references` and prints a line per band; a quantity that is not
//! in the summary, or a malformed band, is exit 2 naming the key, with nothing written.

use calor::output::summary::{self, ReferenceResult};
use calor::scene::bands::ReferenceBand;

mod common;

use common::{calor_in as calor, DRIFTING_CUBE as CUBE, DRIFTING_CUBE_KE};

fn with_references(refs: &str) -> String {
    format!("{CUBE}\n{refs}")
}

#[test]
fn a_run_judges_each_band_and_prints_a_line() {
    let ke = DRIFTING_CUBE_KE;
    let refs = format!(
        r#"
[[reference]]
quantity = "kinetic_energy"
min = {lo}
max = {hi}
source = "M v^2 / 2, +-0.1%"

[[reference]]
quantity = "kinetic_energy"
min = {above}
max = {far}
source = "a band 10% above the closed form"

[[reference]]
quantity = "time"
min = 1.0e-6
max = 1.5e-6
source = "a band below the end time"
"#,
        lo = ke * 0.999,
        hi = ke * 1.001,
        above = ke * 1.1,
        far = ke * 1.2,
    );
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.toml"), with_references(&refs)).unwrap();
    let (code, stdout, stderr) = calor(
        dir.path(),
        &["run", "scene.toml", "--backend", "cpu", "--out", "out"],
    );
    assert_eq!(code, 0, "{stderr}");
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("out/summary.json")).unwrap(),
    )
    .unwrap();
    let refs = json["references"].as_array().expect("references");
    assert_eq!(refs.len(), 3);
    let value = refs[0]["value"].as_f64().unwrap();
    assert!(
        (value / ke - 1.0).abs() < 1e-12,
        "KE {value} vs M v^2/2 = {ke}"
    );
    assert_eq!(refs[0]["within"], true);
    assert_eq!(refs[0]["relative_off"].as_f64(), Some(0.0));
    assert_eq!(refs[0]["quantity"], "kinetic_energy");
    assert_eq!(refs[0]["source"], "M v^2 / 2, +-0.1%");
    // 10% above the closed form: the value is 1/1.1 - 1 = -9.09% off the lower bound.
    assert_eq!(refs[1]["within"], false);
    let off = refs[1]["relative_off"].as_f64().unwrap();
    assert!((off - (1.0 / 1.1 - 1.0)).abs() < 1e-9, "{off}");
    // The end time 2e-6 against [1e-6, 1.5e-6]: 33.3% above.
    assert_eq!(refs[2]["value"].as_f64(), Some(2.0e-6));
    let off = refs[2]["relative_off"].as_f64().unwrap();
    assert!((off - 1.0 / 3.0).abs() < 1e-12, "{off}");
    for key in ["min", "max"] {
        assert!(refs[2][key].is_number(), "{key}");
    }
    // One printed line per band, in scene order.
    let lines: Vec<&str> = stdout
        .lines()
        .filter(|l| l.starts_with("reference "))
        .collect();
    assert_eq!(lines.len(), 3, "{stdout}");
    assert!(lines[0].contains("kinetic_energy") && lines[0].contains("within"));
    assert!(lines[1].contains("9.09% below the band"), "{}", lines[1]);
    assert!(lines[2].contains("33.33% above the band"), "{}", lines[2]);
}

/// `calor run` with the scene: exit 2, stderr names every fragment, no output folder.
fn rejects(refs: &str, fragments: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.toml"), with_references(refs)).unwrap();
    let (code, _, stderr) = calor(dir.path(), &["run", "scene.toml", "--out", "out"]);
    assert_eq!(code, 2, "{refs}: exit {code}: {stderr}");
    for f in fragments {
        assert!(stderr.contains(f), "stderr lacks {f:?}: {stderr}");
    }
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(
        !dir.path().join("out").exists(),
        "output folder was created"
    );
}

#[test]
fn a_bad_band_is_exit_2_naming_its_key() {
    let band = |q: &str, min: &str, max: &str, source: &str| {
        format!(
            "[[reference]]\nquantity = \"time\"\nmin = 0.0\nmax = 1.0\nsource = \"ok\"\n\n\
             [[reference]]\nquantity = {q:?}\nmin = {min}\nmax = {max}\nsource = {source:?}\n"
        )
    };
    // A quantity the summary does not have: the key, and the paths that exist (the moving
    // scene's books among them).
    rejects(
        &band("cylinders.0.length", "1.0", "2.0", "x"),
        &[
            "scene.toml",
            "reference.1.quantity",
            "\"cylinders.0.length\"",
            "paths that exist",
            "kinetic_energy",
            "mechanical_energy_error",
        ],
    );
    // A path into an object that is not a number.
    rejects(
        &band("boundaries", "1.0", "2.0", "x"),
        &["reference.1.quantity"],
    );
    rejects(
        &band("time", "2.0", "1.0", "x"),
        &["reference.1.max", "allowed max >= min"],
    );
    rejects(&band("time", "nan", "1.0", "x"), &["reference.1.min"]);
    rejects(&band("time", "0.0", "inf", "x"), &["reference.1.max"]);
    rejects(&band("time", "0.0", "1.0", " "), &["reference.1.source"]);
    rejects(
        "[[reference]]\nquantity = \"time\"\nmin = 0.0\nmax = 1.0\n",
        &["source"],
    );
}

/// The paths a scene's bands may name are the numbers a real run's summary holds: the
/// template's shape (conditions, books) is the run's, save what only a backend knows.
#[test]
fn the_quantity_paths_are_those_of_a_real_summary() {
    let scene = calor::scene::load(
        &calor::scene::SceneSource {
            label: "cube.toml".into(),
            stem: "cube".into(),
            text: CUBE.into(),
        },
        &[],
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let opts = calor::driver::RunOptions {
        out_dir: dir.path().to_path_buf(),
        progress: false,
        backend_choice: None,
    };
    let run = calor::run_cpu(&scene, &opts).unwrap();
    let json = serde_json::to_value(&run.summary).unwrap();
    let paths = summary::quantity_paths(&scene);
    for p in &paths {
        assert!(
            summary::lookup(&json, p).is_some(),
            "{p} is not a number of the run"
        );
    }
    // Every number the run has outside the history is a path, or one the backend decides.
    let backend_only = [
        "neighbour_rebuilds",
        "memory_peak_bytes",
        "memory_estimate_bytes",
        "gpu_bytes",
        "gpu_bytes_per_particle",
        "resumed_from",
    ];
    for (k, v) in json.as_object().unwrap() {
        if v.is_number() && k != "energy_history" {
            assert!(
                paths.contains(k) || backend_only.contains(&k.as_str()),
                "{k} is in the run's summary but not a quantity path"
            );
        }
    }
    assert!(paths.contains(&"kinetic_energy".to_string()));
    // A heat scene has its conditions' numbers and no mechanical books.
    let bar = calor::load_scene("bar-flux", &[]).unwrap();
    let bar_paths = summary::quantity_paths(&bar);
    assert!(bar_paths.contains(&"boundaries.0.heat_rate".to_string()));
    assert!(!bar_paths.contains(&"kinetic_energy".to_string()));
}

#[test]
fn relative_off_is_signed_from_the_nearer_bound() {
    let band = |min: f64, max: f64| ReferenceBand {
        key: "reference.0".into(),
        quantity: "q".into(),
        min,
        max,
        source: "s".into(),
    };
    let off = |b: &ReferenceBand, v: f64| ReferenceResult::judge(b, Some(v)).relative_off;
    let b = band(21.42, 21.48);
    assert_eq!(off(&b, 21.45), Some(0.0));
    assert_eq!(off(&b, 21.42), Some(0.0));
    assert!((off(&b, 22.61).unwrap() - (22.61 / 21.48 - 1.0)).abs() < 1e-15);
    assert!((off(&b, 21.0).unwrap() - (21.0 / 21.42 - 1.0)).abs() < 1e-15);
    // A zero bound is measured against the band's larger magnitude.
    assert_eq!(off(&band(0.0, 2.0), -1.0), Some(-0.5));
    assert_eq!(off(&band(-4.0, 0.0), 1.0), Some(0.25));
    assert_eq!(off(&band(0.0, 0.0), 3.0), Some(3.0));
    // No finite value: not within, no distance.
    let r = ReferenceResult::judge(&b, Some(f64::NAN));
    assert!(!r.within && r.value.is_none() && r.relative_off.is_none());
    assert!(r.line().contains("no finite value"), "{}", r.line());
}
