//! VTU frames carry what ParaView users need (id, spacing, volume, held and condition flags,
//! heat rate), and `calor render` draws a `.pvd` series from a real run.

mod common;

use std::path::Path;
use std::process::Command;

use base64::Engine;

fn calor() -> Command {
    Command::new(env!("CARGO_BIN_EXE_calor"))
}

/// A named point-data array of a calor `.vtu` frame, as raw little-endian bytes.
fn array(text: &str, name: &str) -> Vec<u8> {
    let at = text
        .find(&format!("Name=\"{name}\""))
        .unwrap_or_else(|| panic!("no array {name}"));
    let rest = &text[at..];
    let start = rest.find('>').unwrap() + 1;
    let end = rest.find("</DataArray>").unwrap();
    let raw = base64::engine::general_purpose::STANDARD
        .decode(rest[start..end].trim())
        .unwrap();
    let len = u64::from_le_bytes(raw[..8].try_into().unwrap()) as usize;
    assert_eq!(len, raw.len() - 8, "{name}: header length");
    raw[8..].to_vec()
}

fn f64s(b: &[u8]) -> Vec<f64> {
    b.chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

fn i64s(b: &[u8]) -> Vec<i64> {
    b.chunks_exact(8)
        .map(|c| i64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

fn i32s(b: &[u8]) -> Vec<i32> {
    b.chunks_exact(4)
        .map(|c| i32::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

const HELD_FAR_FACE: &str = r#"
[[boundary]]
kind = "temperature"
select = { block = "bar", face = "xmax" }
temperature = 0.0
"#;

/// bar-flux with a held far face, as a scene file in `dir`.
fn scene_file(dir: &Path) -> std::path::PathBuf {
    let text = calor::scene::builtin::get("bar-flux").unwrap().text;
    // The appended table must not land inside [[output.images]]: put it before.
    let text = text.replacen(
        "[[output.images]]",
        &format!("{HELD_FAR_FACE}\n[[output.images]]"),
        1,
    );
    let path = dir.join("bar.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// The bar shortened: frames at 0, 0.01, 0.02.
fn run(dir: &Path, out: &Path) {
    let scene = scene_file(dir);
    let o = calor()
        .args([
            "run",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--set", "blocks.0.dx=0.02", "--set", "time.end=0.02"])
        .args(["--set", "output.times=[0.01]", "--set", "output.vtu=true"])
        .args(["--set", "output.images=[]"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn frames_carry_id_spacing_volume_flags_and_the_heat_rate() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    run(dir.path(), &out);
    let scene = calor::load_scene(
        scene_file(dir.path()).to_str().unwrap(),
        &["blocks.0.dx=0.02".into()],
    )
    .unwrap();
    let setup = calor::setup::build(&scene).unwrap();
    let n = setup.state.len();
    let frames: Vec<String> = (0..3)
        .map(|k| std::fs::read_to_string(out.join(format!("frames/{k:05}.vtu"))).unwrap())
        .collect();
    let f = &frames[2];
    assert_eq!(i64s(&array(f, "id")), (0..n as i64).collect::<Vec<_>>());
    assert!(f64s(&array(f, "spacing")).iter().all(|&s| s == 0.02));
    assert!(f64s(&array(f, "volume"))
        .iter()
        .all(|&v| (v - 0.02f64.powi(3)).abs() < 1e-18));
    let held = array(f, "held");
    let conditions = i32s(&array(f, "conditions"));
    for i in 0..n {
        let x = setup.state.position[i][0];
        let on_xmin = x < 0.02;
        let on_xmax = x > 0.98;
        assert_eq!(held[i] == 1, on_xmax, "particle {i} at x = {x}");
        assert_eq!(
            conditions[i],
            on_xmin as i32 | (on_xmax as i32) << 1,
            "particle {i}"
        );
    }
    // heat_rate = m c dT/dt over the interval before the frame: summed, the body's energy
    // change per time; frame 0 has none.
    assert!(f64s(&array(&frames[0], "heat_rate"))
        .iter()
        .all(|&r| r == 0.0));
    let energy =
        |f: &str| -> f64 { f64s(&array(f, "temperature")).iter().sum::<f64>() * 0.02f64.powi(3) };
    for k in 1..3 {
        let rate: f64 = f64s(&array(&frames[k], "heat_rate")).iter().sum();
        let want = (energy(&frames[k]) - energy(&frames[k - 1])) / 0.01;
        assert!(
            (rate - want).abs() < 1e-12 * want.abs().max(1e-3),
            "{rate} vs {want}"
        );
    }
    // Over the first interval the held face is still cold and far (0.96 away): the body
    // gains what the flux puts in, q A = 1 x 0.1 x 0.1, to the far face's leak (none yet).
    let rate: f64 = f64s(&array(&frames[1], "heat_rate")).iter().sum();
    assert!((rate - 0.01).abs() < 1e-9, "{rate}");
    // What calor reads back.
    let table = calor::output::vtu::read_frame(&out.join("frames/00002.vtu")).unwrap();
    assert!(table.spacing.iter().all(|&s| s == 0.02));
}

#[test]
fn render_draws_a_pvd_series_with_one_range() {
    let Some(_) = common::gpu() else { return };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    run(dir.path(), &out);
    let pngs = dir.path().join("pngs");
    let o = calor()
        .args(["render", out.join("frames.pvd").to_str().unwrap()])
        .args(["--view", "z", "--out", pngs.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(stdout.lines().count(), 3, "{stdout}");
    // The series' range: the extremes over its frames.
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for k in 0..3 {
        let t = calor::output::vtu::read_frame(&out.join(format!("frames/{k:05}.vtu"))).unwrap();
        for v in t.temperature {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    for k in 0..3 {
        let single = dir.path().join(format!("single{k}.png"));
        let o = calor()
            .args([
                "render",
                out.join(format!("frames/{k:05}.vtu")).to_str().unwrap(),
            ])
            .args(["--view", "z", "--range", &format!("{lo:e},{hi:e}")])
            .args(["--out", single.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let a = image::open(pngs.join(format!("frames_{k:05}.png")))
            .unwrap()
            .to_rgb8();
        let b = image::open(&single).unwrap().to_rgb8();
        assert!(
            a == b,
            "frame {k} of the series differs from the frame drawn alone"
        );
    }
    // --time picks one frame.
    let o = calor()
        .args([
            "render",
            out.join("frames.pvd").to_str().unwrap(),
            "--time",
            "0.011",
        ])
        .args(["--out", dir.path().join("one").to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success());
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.trim().ends_with("frames_00001.png"), "{stdout}");
}
