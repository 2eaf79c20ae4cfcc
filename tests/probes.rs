//! Probe time histories: `output.probes_every` samples probes on their own interval without
//! changing the steps or forcing frames, and `probes.png` draws them with the closed form.

mod common;

use std::process::Command;

fn calor() -> Command {
    Command::new(env!("CARGO_BIN_EXE_calor"))
}

fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (head, rows)
}

const SET: [&str; 8] = [
    "--set",
    "blocks.0.dx=0.02",
    "--set",
    "heat.laplacian=corrected",
    "--set",
    "output.vtu=true",
    "--set",
    "output.images=[]",
];

#[test]
fn probes_every_samples_on_its_own_interval_and_matches_the_closed_form() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let o = calor()
        .args(["run", "bar-flux", "--out", a.to_str().unwrap()])
        .args(SET)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = calor()
        .args(["run", "bar-flux", "--out", b.to_str().unwrap()])
        .args(SET)
        .args(["--set", "output.probes_every=0.003"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Same steps, same result: sampling does not change the run.
    assert_eq!(
        std::fs::read(a.join("final.csv")).unwrap(),
        std::fs::read(b.join("final.csv")).unwrap()
    );
    // No extra frames: t = 0 and the four output times only.
    let frames = |d: &std::path::Path| std::fs::read_dir(d.join("frames")).unwrap().count();
    assert_eq!(frames(&a), 5);
    assert_eq!(frames(&b), 5);
    let (head, rows) = read_csv(&b.join("probes.csv"));
    assert_eq!(head, ["time", "x0.005", "x0.105"]);
    let (_, rows_a) = read_csv(&a.join("probes.csv"));
    assert_eq!(rows_a.len(), 5);
    // t = 0, 33 samples (0.003 ... 0.099) and the 4 output times, none twice: the sample
    // 25 x 0.003 = 0.075 is an output time.
    assert_eq!(rows.len(), 1 + 33 + 4 - 1, "{rows:?}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(b.join("summary.json")).unwrap()).unwrap();
    let h = s["dt_max"].as_f64().unwrap();
    let times: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    assert!(times.windows(2).all(|w| w[1] > w[0]), "{times:?}");
    for k in 1..=33 {
        let want = k as f64 * 0.003;
        // The first step end at or after k * every.
        assert!(
            times
                .iter()
                .any(|&t| t >= want - 1e-12 && t < want + h * (1.0 + 1e-9)),
            "no sample within a step after {want}: {times:?}"
        );
    }
    // Every sample against the slab's closed form at the probe particle: the corrected
    // Laplacian is second-order accurate at the heated face (docs/accuracy.md), so the
    // history follows the series to a few per cent of the face temperature.
    let scene = calor::load_scene("bar-flux", &["blocks.0.dx=0.02".into()]).unwrap();
    let setup = calor::setup::build(&scene).unwrap();
    let r = calor::reference::Reference::of(&scene, &setup)
        .unwrap()
        .unwrap();
    let scale = rows.last().unwrap()[1];
    for row in &rows[1..] {
        for (k, &p) in setup.probe_particles.iter().enumerate() {
            let want = r.at(setup.state.position[p], row[0]);
            assert!(
                (row[1 + k] - want).abs() < 0.03 * scale,
                "t = {}: probe {k} {} vs closed form {want}",
                row[0],
                row[1 + k]
            );
        }
    }
}

#[test]
fn probes_png_draws_each_probe_and_its_closed_form() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = calor()
        .args(["run", "bar-flux", "--out", out.to_str().unwrap()])
        .args(SET)
        .args(["--set", "output.probes_every=0.005"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(out.join("probes.png")).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (900, 540));
    // Two probes: lines in the first two palette colours, solid and dashed.
    for c in &calor::plot::PALETTE[..2] {
        let n = img.pixels().filter(|p| p.0 == [c.0, c.1, c.2]).count();
        assert!(n > 500, "{c:?}: {n} pixels");
    }
    assert_eq!(
        img.pixels()
            .filter(|p| p.0 == {
                let c = calor::plot::PALETTE[2];
                [c.0, c.1, c.2]
            })
            .count(),
        0,
        "a third series"
    );
    // Text (the embedded font: no system fonts needed): dark pixels in the title strip.
    let ink = (0..30)
        .flat_map(|y| (0..900).map(move |x| (x, y)))
        .filter(|&(x, y)| img.get_pixel(x, y).0.iter().all(|&v| v < 100))
        .count();
    assert!(ink > 100, "no title text ({ink} dark pixels)");
    // A scene without probes writes no chart.
    let o = calor()
        .args([
            "run",
            "noise",
            "--out",
            dir.path().join("n").to_str().unwrap(),
        ])
        .args(["--set", "time.end=1e-5", "--set", "output.images=[]"])
        .args(["--set", "probes=[]"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!dir.path().join("n/probes.png").exists());
}

#[test]
fn probes_every_is_checked() {
    let o = calor()
        .args(["run", "bar-flux", "--set", "output.probes_every=0"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("output.probes_every") && err.contains("> 0"),
        "{err}"
    );
    let o = calor()
        .args(["run", "bar-flux", "--set", "output.probes_every=1e-8"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("limit is 1000000"));
}
