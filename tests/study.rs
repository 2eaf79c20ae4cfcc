//! `calor study` reads well: every row says what it ran with (the scene's own value where a
//! grid does not vary a key), points are labelled by what varies whatever the key's
//! spelling, the plot is drawn, and the cost is estimated before starting.

use calor::scene::SceneSource;
use calor::study::{self, Grid, StudyBackend, Vary};

fn vary(key: &str, values: &[&str]) -> Vary {
    Vary {
        key: key.into(),
        values: values.iter().map(|v| v.to_string()).collect(),
    }
}

fn grids() -> Vec<Grid> {
    vec![
        Grid {
            varies: vec![
                vary("time.end", &["0.002"]),
                vary("laplacian", &["corrected"]),
            ],
            backends: vec![StudyBackend::Cpu],
        },
        Grid {
            varies: vec![
                vary("time.end", &["0.002"]),
                vary("blocks.0.dx", &["0.05", "0.025"]),
            ],
            backends: vec![StudyBackend::Cpu],
        },
    ]
}

fn run() -> Vec<study::Row> {
    let src = SceneSource::resolve("bar-dirichlet").unwrap();
    let mut runner = |s: &calor::scene::ValidScene,
                      _b: StudyBackend,
                      o: &calor::driver::RunOptions| { calor::run_cpu(s, o) };
    study::run(&src, &grids(), &mut runner, |_, _, _| {}).unwrap()
}

#[test]
fn rows_name_the_scene_value_of_keys_a_grid_does_not_vary() {
    let rows = run();
    assert_eq!(rows.len(), 3);
    // Grid 1 does not vary dx: the scene's 0.01. Grid 2 does not vary the Laplacian: the
    // scene's default, "standard" (as the README's table says), not "-".
    assert_eq!(rows[0].get("blocks.0.dx"), Some("0.01"));
    assert_eq!(rows[0].particles, 10000);
    for r in &rows[1..] {
        assert_eq!(r.get("laplacian"), Some("standard"));
    }
    let md = study::markdown(&rows);
    assert!(!md.contains("| - |"), "{md}");
    let line = md.lines().find(|l| l.contains("| 0.05 |")).unwrap();
    assert!(line.contains("| standard |"), "{line}");
    // And the plot labels say what varies: dx (from blocks.0.dx) and the Laplacian is in
    // the series, so it is not repeated.
    let labels = study::plot::labels(&rows);
    assert_eq!(labels, ["dx 0.01", "dx 0.05", "dx 0.025"]);
    let img = study::plot::draw(&rows, "test").unwrap();
    assert_eq!(img.dimensions(), (1100, 700));
    // Two series (standard, corrected): two palette colours on the plot.
    for c in &calor::plot::PALETTE[..2] {
        let n = img.pixels().filter(|p| p.0[..3] == [c.0, c.1, c.2]).count();
        assert!(n > 50, "{c:?}: {n} pixels");
    }
}

#[test]
fn labels_follow_whatever_key_varies() {
    let row = |settings: &[(&str, &str)]| study::Row {
        settings: settings
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect(),
        backend: "cpu".into(),
        particles: 1,
        steps: 1,
        dt: 1.0,
        wall_seconds: 1.0,
        seconds_per_step: 1.0,
        l2: 0.1,
        linf: 0.1,
        energy_error: 0.0,
        heat_rate_error: None,
    };
    let rows = vec![
        row(&[("dx", "0.04"), ("c_th", "0.1"), ("kernel", "cubic")]),
        row(&[("dx", "0.02"), ("c_th", "0.1"), ("kernel", "wendland")]),
        row(&[("dx", "0.02"), ("c_th", "0.25"), ("kernel", "cubic")]),
    ];
    assert_eq!(
        study::plot::labels(&rows),
        [
            "dx 0.04, C_th 0.1",
            "dx 0.02, C_th 0.1",
            "dx 0.02, C_th 0.25"
        ]
    );
    let rows = vec![
        row(&[("sph.h_over_dx", "1.2")]),
        row(&[("sph.h_over_dx", "1.5")]),
    ];
    assert_eq!(study::plot::labels(&rows), ["h/dx 1.2", "h/dx 1.5"]);
}

#[test]
fn the_cost_is_estimated_before_starting() {
    let src = SceneSource::resolve("bar-dirichlet").unwrap();
    let cost = study::plan_cost(&src, &grids()).unwrap();
    // The bar 1 x 0.1 x 0.1: 10000 particles at dx 0.01, 80 at 0.05, 640 at 0.025, each for
    // its steps of dt = C_th (1.3 dx)^2 to t = 0.002.
    let steps = |dx: f64| {
        let dt = 0.1 * 1.3f64.powi(2) * dx * dx;
        (0.002 / dt * (1.0 - 1e-12)).ceil()
    };
    let want = [
        10000.0 * steps(0.01),
        80.0 * steps(0.05),
        640.0 * steps(0.025),
    ];
    for ((b, c), w) in cost.iter().zip(want) {
        assert_eq!(*b, StudyBackend::Cpu);
        assert_eq!(*c, w);
    }
    let text = study::cli::estimate(&cost, true);
    assert!(
        text.starts_with("study: 3 runs") && text.contains("estimate about"),
        "{text}"
    );
    // The preset: about 40 minutes on a 2-core machine with lavapipe, as --help says.
    let preset = study::plan_cost(&src, &study::preset()).unwrap();
    let minutes = preset
        .iter()
        .map(|(b, c)| match b {
            StudyBackend::Cpu => c / study::cli::CPU_RATE,
            StudyBackend::Gpu => c / study::cli::SOFTWARE_GPU_RATE,
        })
        .sum::<f64>()
        / 60.0;
    assert!((20.0..80.0).contains(&minutes), "{minutes} minutes");
}
