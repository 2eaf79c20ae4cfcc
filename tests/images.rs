//! What users tripped over in images (issue 11): isotherms beyond the colour range, the run's
//! automatic range, round colour-bar ticks, the gaps between spheres in axis and slice views,
//! and a slice that selects nothing.

mod common;

use std::process::Command;

use calor::render::{self, overlay, Colormap, Particles, Renderer};
use calor::scene::{self, SceneSource, ValidScene};

fn scene_from(text: &str) -> ValidScene {
    let src = SceneSource {
        label: "test.toml".into(),
        stem: "test".into(),
        text: text.into(),
    };
    scene::load(&src, &[]).unwrap()
}

/// 20 x 4 x 2 particles, dx = 0.05, T = 10 x: centres at T = 0.25, 0.75, ... 9.75.
const RAMP: &str = r#"
[time]
end = 0.001
[materials.m]
density = 1.0
specific_heat = 1.0
conductivity = 1.0
[[blocks]]
material = "m"
origin = [0.0, 0.0, 0.0]
size = [1.0, 0.2, 0.1]
dx = 0.05
[[initial]]
kind = "linear"
gradient = [10.0, 0.0, 0.0]
[[output.images]]
view = "z"
"#;

fn rgb(img: &image::RgbaImage, x: u32, y: u32) -> [u8; 3] {
    let p = img.get_pixel(x, y);
    [p[0], p[1], p[2]]
}

fn is_line(c: [u8; 3]) -> bool {
    c == [0, 0, 0] || c == [255, 255, 255]
}

fn draw(
    ctx: &calor::gpu::GpuContext,
    scene: &ValidScene,
    temperature: &[f64],
    range: (f64, f64),
) -> render::Image {
    let state = calor::setup::build(scene).unwrap().state;
    let renderer = Renderer::new(ctx).unwrap();
    let p = Particles {
        position: &state.position,
        value: temperature,
        spacing: &state.spacing,
    };
    render::render(ctx, &renderer, p, None, &scene.images[0].options, range).unwrap()
}

/// Columns (pixels) along the row through y = 0.075 where an isotherm line is drawn.
fn line_columns(img: &render::Image) -> Vec<u32> {
    let [x0, y] = img.camera.project([0.0, 0.075, 0.1]);
    let [x1, _] = img.camera.project([1.0, 0.075, 0.1]);
    (x0.ceil() as u32 + 1..x1.floor() as u32 - 1)
        .filter(|&x| is_line(rgb(&img.pixels, x, y as u32)))
        .collect()
}

#[test]
fn isotherms_beyond_the_colour_range_land_where_the_field_crosses_them() {
    let Some(ctx) = common::gpu() else { return };
    // Levels 2.5, 5 and 7.5 lie between particle layers (x = 0.25, 0.5, 0.75); the colour
    // range 0.9..1.1 is far below the two upper ones. Clamping the field to the range made
    // every level above it land on one line near T = 1.3.
    let scene = scene_from(&format!("{RAMP}contours = [2.5, 5.0, 7.5]\n"));
    let t = calor::setup::build(&scene).unwrap().state.temperature;
    let img = draw(ctx, &scene, &t, (0.9, 1.1));
    let cols = line_columns(&img);
    assert!(!cols.is_empty(), "no isotherm drawn");
    for level in [2.5, 5.0, 7.5] {
        let [x, _] = img.camera.project([level / 10.0, 0.075, 0.1]);
        assert!(
            cols.iter().any(|&c| (c as f64 - x).abs() <= 2.0),
            "no line at T = {level} (x = {x:.1} px); lines at {cols:?}"
        );
    }
    // Every line pixel is within 2 px of one of the three crossings (none near T = 1.3).
    for &c in &cols {
        assert!(
            [2.5, 5.0, 7.5].iter().any(|l| {
                let [x, _] = img.camera.project([l / 10.0, 0.075, 0.1]);
                (c as f64 - x).abs() <= 2.0
            }),
            "a line at column {c} where the field crosses no level"
        );
    }
    // A level the field never reaches draws nothing.
    let scene = scene_from(&format!("{RAMP}contours = [25.0]\n"));
    let img = draw(ctx, &scene, &t, (0.9, 1.1));
    assert!(line_columns(&img).is_empty(), "a line at T = 25");
}

#[test]
fn axis_and_slice_views_leave_no_gaps_between_spheres() {
    let Some(ctx) = common::gpu() else { return };
    for extra in ["", "slice = { axis = \"z\", at = 0.075 }\n"] {
        let scene = scene_from(&format!("{RAMP}{extra}"));
        let t = calor::setup::build(&scene).unwrap().state.temperature;
        let img = draw(ctx, &scene, &t, (0.0, 10.0));
        // Every pixel inside the body's outline (one pixel in from it) is drawn.
        let [x0, y1] = img.camera.project([0.0, 0.0, 0.1]);
        let [x1, y0] = img.camera.project([1.0, 0.2, 0.1]);
        let mut background = 0;
        for y in y0.ceil() as u32 + 1..y1.floor() as u32 - 1 {
            for x in x0.ceil() as u32 + 1..x1.floor() as u32 - 1 {
                if rgb(&img.pixels, x, y) == [255, 255, 255] {
                    background += 1;
                }
            }
        }
        assert_eq!(
            background, 0,
            "{extra:?}: {background} white pixels inside the body"
        );
    }
}

#[test]
fn colour_bar_ticks_are_round_numbers() {
    let (t, step) = overlay::nice_ticks(0.037, 0.998, 4);
    assert_eq!(step, 0.2);
    assert_eq!(t.len(), 4);
    for (v, want) in t.iter().zip([0.2, 0.4, 0.6, 0.8]) {
        assert!((v - want).abs() < 1e-12, "{t:?}");
    }
    let (t, step) = overlay::nice_ticks(19.0, 92.3, 4);
    assert_eq!(step, 20.0);
    assert_eq!(t, vec![20.0, 40.0, 60.0, 80.0]);
    let (t, step) = overlay::nice_ticks(-0.5, 0.5, 4);
    assert_eq!(step, 0.2);
    let labels: Vec<String> = t.iter().map(|&v| overlay::format_tick(v, step)).collect();
    assert_eq!(labels, ["-0.4", "-0.2", "0.0", "0.2", "0.4"]);
    let (t, step) = overlay::nice_ticks(0.0, 1.0, 4);
    assert_eq!(step, 0.2);
    let labels: Vec<String> = t.iter().map(|&v| overlay::format_tick(v, step)).collect();
    assert_eq!(labels, ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
    assert_eq!(overlay::format_tick(0.75, 0.25), "0.75");
    // Whatever the range, 2 to 6 ticks, all inside it, equally spaced by 1, 2, 2.5 or 5
    // times a power of ten.
    for (lo, hi) in [
        (0.0, 1e-7),
        (3.3, 3.31),
        (-7.0, 1234.0),
        (1e5, 3e5),
        (0.1, 0.11),
    ] {
        let (t, step) = overlay::nice_ticks(lo, hi, 4);
        assert!((2..=6).contains(&t.len()), "{lo}..{hi}: {t:?}");
        assert!(t
            .iter()
            .all(|&v| v >= lo - 1e-9 * step && v <= hi + 1e-9 * step));
        let m = step / 10f64.powf(step.log10().floor());
        assert!(
            [1.0, 2.0, 2.5, 5.0].iter().any(|k| (m - k).abs() < 1e-9),
            "{lo}..{hi}: step {step}"
        );
    }
}

fn calor() -> Command {
    Command::new(env!("CARGO_BIN_EXE_calor"))
}

/// The bar's colours: the colour-bar column, top to bottom.
fn bar_column(img: &image::RgbImage, layout: &overlay::Layout) -> Vec<[u8; 3]> {
    let x = layout.bar.x + layout.bar.w / 2;
    (layout.bar.y..layout.bar.y + layout.bar.h)
        .map(|y| img.get_pixel(x, y).0)
        .collect()
}

#[test]
fn automatic_range_spans_the_whole_run_in_every_frame() {
    let Some(_) = common::gpu() else { return };
    // The flux bar from a uniform T = 0: the old automatic range was -0.5..0.5 in every
    // frame. Now it spans 0 (the start) to the hottest temperature the run reaches.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = calor()
        .args(["run", "bar-flux", "--out", out.to_str().unwrap()])
        .args(["--set", "blocks.0.dx=0.02", "--set", "output.times=[0.05]"])
        .args(["--set", "output.images=[{times = \"all\", view = \"z\"}]"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let frames: Vec<image::RgbImage> = (0..3)
        .map(|k| {
            image::open(out.join(format!("images/z_{k:05}.png")))
                .unwrap_or_else(|e| panic!("frame {k}: {e}"))
                .to_rgb8()
        })
        .collect();
    assert!(!out.join("images/z_00003.png").exists());
    let layout = overlay::Layout::new(640, 360);
    // The same colour bar and tick labels in every frame.
    let panel = |img: &image::RgbImage| -> Vec<[u8; 3]> {
        (layout.header.h..360)
            .flat_map(|y| (layout.plot.w..640).map(move |x| (x, y)))
            .map(|(x, y)| img.get_pixel(x, y).0)
            .collect()
    };
    assert!(panel(&frames[0]) == panel(&frames[1]) && panel(&frames[1]) == panel(&frames[2]));
    let bar = bar_column(&frames[0], &layout);
    let top = *bar.first().unwrap();
    let bottom = *bar.last().unwrap();
    assert_eq!(top, Colormap::Inferno.eval(1.0));
    assert_eq!(bottom, Colormap::Inferno.eval(0.0));
    // Range = the run's extremes: frame 0 (T = 0 everywhere) is all the bottom colour at a
    // particle centre; the last frame's hottest particle (the heated face) the top colour.
    let final_csv = std::fs::read_to_string(out.join("final.csv")).unwrap();
    let mut hottest = (f64::NEG_INFINITY, [0.0; 3]);
    for line in final_csv.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|s| s.parse().unwrap_or(0.0)).collect();
        if v[4] > hottest.0 {
            hottest = (v[4], [v[1], v[2], v[3]]);
        }
    }
    let scene = calor::load_scene(
        "bar-flux",
        &[
            "blocks.0.dx=0.02".into(),
            "output.images=[{view = \"z\"}]".into(),
        ],
    )
    .unwrap();
    let state = calor::setup::build(&scene).unwrap().state;
    let (lo, hi) = calor::render::camera::bounds(&state.position, 0.01);
    let cam = calor::render::Camera::fit(&calor::render::View::Z, lo, hi, layout.plot).unwrap();
    let [x, y] = cam.project(hottest.1);
    let p = frames[2].get_pixel(x as u32, y as u32).0;
    assert!(
        (0..3).all(|k| (p[k] as i32 - top[k] as i32).abs() <= 3),
        "hottest particle {p:?} vs top of the bar {top:?}"
    );
    let [x, y] = cam.project([0.51, 0.05, 0.09]);
    let p = frames[0].get_pixel(x as u32, y as u32).0;
    assert!(
        (0..3).all(|k| (p[k] as i32 - bottom[k] as i32).abs() <= 3),
        "frame 0 {p:?} vs the bottom of the bar {bottom:?}"
    );
}

#[test]
fn a_slice_that_selects_nothing_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("ramp.toml");
    std::fs::write(&scene, RAMP).unwrap();
    // In a scene: a bad input before the run, like an empty selector.
    let out = dir.path().join("out");
    let o = calor()
        .args([
            "run",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--set", "output.images.0.slice={axis = \"z\", at = 5.0}"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("output.images.0.slice") && err.contains("selects no particle"),
        "{err}"
    );
    assert!(!out.exists(), "a failed check wrote {}", out.display());
    // `calor render` of a saved frame (needs an adapter to get that far).
    let Some(_) = common::gpu() else { return };
    let o = calor()
        .args([
            "run",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--set", "output.images=[]"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let png = dir.path().join("slice.png");
    let o = calor()
        .args([
            "render",
            out.join("final.csv").to_str().unwrap(),
            "--slice",
            "x=3",
        ])
        .args(["--out", png.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--slice") && err.contains("selects no particle"),
        "{err}"
    );
    assert!(!png.exists());
}
