//! Outputs of a body that moves (issue 8 §1, §4): `final.csv`'s motion columns, VTU frames'
//! deformed points and motion arrays, and an image coloured by displacement, drawn where the
//! particles are. The motion comes from a test backend that wraps the CPU reference and
//! shears the body by a known field, `u = (0, 0, K_SHEAR x0 t / T)`, so every output value
//! has a closed form independent of the mechanics passes.

mod common;

use base64::Engine;
use calor::backend::{Backend, Breach, Guard, MechanicalBooks};
use calor::cpu::CpuBackend;
use calor::physics::material::Elastic;
use calor::scene::{self, SceneSource, ValidScene};
use calor::snapshot::{FieldName, Motion, MotionState, Snapshot};

const K_SHEAR: f64 = 0.5;
const END: f64 = 0.002;
const RHO0: f64 = 2.0;
/// `S = s (2/3, -1/3, -1/3)` with `s = S_SCALE x0`: von Mises `|s|`.
const S_SCALE: f64 = 100.0;

fn elastic() -> Elastic {
    Elastic {
        bulk: 1.0e3,
        shear: 5.0e2,
    }
}

/// 20 x 4 x 2 particles, dx = 0.05, over [0, 1] x [0, 0.2] x [0, 0.1].
const BAR: &str = r#"
[time]
end = 0.002
[materials.m]
density = 2.0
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
[output]
vtu = true
[[output.images]]
view = "y"
range = [0.0, 0.5]
name = "shear"
"#;

fn scene_from(text: &str) -> ValidScene {
    let src = SceneSource {
        label: "test.toml".into(),
        stem: "test".into(),
        text: text.into(),
    };
    scene::load(&src, &[]).unwrap()
}

/// Expected per particle at time `t`: (position, velocity, displacement, density, pressure,
/// von Mises), from the initial position `x0`.
fn expected(x0: [f64; 3], t: f64) -> ([f64; 3], [f64; 3], [f64; 3], f64, f64, f64) {
    let u = K_SHEAR * x0[0] * t / END;
    let rho = RHO0 * (1.0 + 0.01 * x0[0]);
    (
        [x0[0], x0[1], x0[2] + u],
        [0.0, 0.0, K_SHEAR * x0[0] / END],
        [0.0, 0.0, u],
        rho,
        elastic().bulk * 0.01 * x0[0],
        S_SCALE * x0[0],
    )
}

/// The CPU backend's heat, with the body sheared by the known field.
struct Sheared {
    cpu: CpuBackend,
    x0: Vec<[f64; 3]>,
    mass: Vec<f64>,
    t: f64,
}

impl Backend for Sheared {
    fn name(&self) -> &'static str {
        "cpu"
    }
    fn device(&self) -> String {
        self.cpu.device()
    }
    fn stable_dt(&mut self, c_th: f64) -> calor::Result<f64> {
        self.cpu.stable_dt(c_th)
    }
    fn advance(
        &mut self,
        t0: f64,
        dt: f64,
        steps: u64,
        g: &Guard,
    ) -> calor::Result<Option<Breach>> {
        self.t = t0 + steps as f64 * dt;
        self.cpu.advance(t0, dt, steps, g)
    }
    fn temperatures(&mut self) -> calor::Result<Vec<f64>> {
        self.cpu.temperatures()
    }
    fn snapshot(&mut self) -> calor::Result<Snapshot> {
        let n = self.x0.len();
        let mut position = Vec::with_capacity(n);
        let mut velocity = Vec::with_capacity(n);
        let mut density = Vec::with_capacity(n);
        let mut deviatoric = Vec::with_capacity(n);
        for &x0 in &self.x0 {
            let (x, v, _, rho, _, _) = expected(x0, self.t);
            position.push(x);
            velocity.push(v);
            density.push(rho);
            let s = S_SCALE * x0[0];
            deviatoric.push([2.0 * s / 3.0, -s / 3.0, -s / 3.0, 0.0, 0.0, 0.0]);
        }
        let motion = Motion::of(&MotionState {
            position: &position,
            reference: &self.x0,
            velocity: &velocity,
            density: &density,
            rest_density: &vec![RHO0; n],
            theta: &vec![0.0; n],
            deviatoric: &deviatoric,
            material: &vec![0; n],
            elastic: &[Some(elastic())],
        });
        Ok(Snapshot {
            position,
            temperature: self.cpu.temperatures()?,
            motion: Some(motion),
        })
    }
    fn densities(&mut self) -> calor::Result<Vec<f64>> {
        self.cpu.densities()
    }
    fn heat_power(&mut self) -> calor::Result<Vec<f64>> {
        Backend::heat_power(&mut self.cpu)
    }
    fn condition_power(&mut self, b: usize, t: f64) -> calor::Result<Vec<f64>> {
        self.cpu.condition_power(b, t)
    }
    fn set_temperatures(&mut self, t: &[f64]) -> calor::Result<()> {
        self.cpu.set_temperatures(t)
    }
    fn energy(&mut self) -> calor::Result<f64> {
        self.cpu.energy()
    }
    fn boundary_energy(&mut self) -> calor::Result<Vec<f64>> {
        self.cpu.boundary_energy()
    }
    fn boundary_gross(&mut self) -> calor::Result<Vec<f64>> {
        self.cpu.boundary_gross()
    }
    fn boundary_rates(&mut self, t: f64) -> calor::Result<Vec<f64>> {
        self.cpu.boundary_rates(t)
    }
    fn mean_neighbours(&self) -> f64 {
        self.cpu.mean_neighbours()
    }
    fn epsilon(&self) -> f64 {
        self.cpu.epsilon()
    }
    fn steps_per_advance(&self) -> u64 {
        self.cpu.steps_per_advance()
    }
    fn save_state(&mut self) -> calor::Result<Vec<u8>> {
        self.cpu.save_state()
    }
    fn restore_state(&mut self, bytes: &[u8]) -> calor::Result<()> {
        self.cpu.restore_state(bytes)
    }
    fn mechanical_books(&mut self) -> calor::Result<Option<MechanicalBooks>> {
        // The kinetic energy of the known velocity field, with its (constant) value as the
        // initial energy: the books balance.
        let ke = kinetic_energy(&self.x0, &self.mass);
        Ok(Some(MechanicalBooks::new(ke, 0.0, 0.0, 0.0, 0.0, 0.0, ke)))
    }
}

fn kinetic_energy(x0: &[[f64; 3]], mass: &[f64]) -> f64 {
    x0.iter()
        .zip(mass)
        .map(|(&p, m)| {
            let v = expected(p, 0.0).1;
            0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        })
        .sum()
}

fn run_sheared(scene: &ValidScene) -> (tempfile::TempDir, calor::setup::Setup) {
    let setup = calor::setup::build(scene).unwrap();
    let schedule = calor::schedule::Schedule::build(scene);
    let mut be = Sheared {
        cpu: CpuBackend::new(scene, setup.clone(), &schedule),
        x0: setup.state.position.clone(),
        mass: setup.state.mass.clone(),
        t: 0.0,
    };
    let dir = tempfile::tempdir().unwrap();
    let opts = calor::driver::RunOptions {
        out_dir: dir.path().to_path_buf(),
        progress: false,
        backend_choice: None,
    };
    calor::driver::run(scene, &setup, &mut be, &opts).unwrap();
    (dir, setup)
}

fn near(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + b.abs())
}

/// A VTU point-data array of `name`, decoded (header `UInt64` byte count, then f64 LE).
fn vtu_array(text: &str, name: &str) -> (Vec<f64>, String) {
    let marker = format!(r#"Name="{name}""#);
    let at = text
        .find(&marker)
        .unwrap_or_else(|| panic!("no {name} array"));
    let rest = &text[at + marker.len()..];
    let tag_end = rest.find('>').unwrap();
    let attrs = rest[..tag_end].to_string();
    let end = rest.find("</DataArray>").unwrap();
    let raw = base64::engine::general_purpose::STANDARD
        .decode(rest[tag_end + 1..end].trim())
        .unwrap();
    let values = raw[8..]
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    (values, attrs)
}

#[test]
fn final_csv_and_vtu_frames_carry_the_motion_fields_at_the_deformed_positions() {
    let scene = scene_from(BAR);
    let (dir, setup) = run_sheared(&scene);
    let x0 = &setup.state.position;

    let text = std::fs::read_to_string(dir.path().join("final.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "id,x,y,z,temperature,material,dx,vx,vy,vz,ux,uy,uz,density,pressure,von_mises"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), x0.len());
    for (i, r) in rows.iter().enumerate() {
        let (x, v, u, rho, p, vm) = expected(x0[i], END);
        assert_eq!(r[0], i as f64);
        let want = [
            x[0], x[1], x[2], v[0], v[1], v[2], u[0], u[1], u[2], rho, p, vm,
        ];
        let got = [
            r[1], r[2], r[3], r[7], r[8], r[9], r[10], r[11], r[12], r[13], r[14], r[15],
        ];
        for (k, (g, w)) in got.iter().zip(&want).enumerate() {
            assert!(near(*g, *w), "particle {i} value {k}: {g} vs {w}");
        }
    }
    // The right end has risen by K_SHEAR x0 = 0.4875: the csv holds the deformed body.
    let top = rows.iter().map(|r| r[3]).fold(f64::MIN, f64::max);
    assert!(near(top, 0.075 + K_SHEAR * 0.975), "top z = {top}");

    // Frames: t = 0 undeformed, the last one deformed, with the same values as final.csv.
    let frames = calor::output::vtu::read_collection(&dir.path().join("frames.pvd")).unwrap();
    let first = calor::output::vtu::read_frame(&frames[0].1).unwrap();
    assert_eq!(&first.position, x0);
    let last_path = &frames.last().unwrap().1;
    let last = calor::output::vtu::read_frame(last_path).unwrap();
    let text = std::fs::read_to_string(last_path).unwrap();
    let (velocity, attrs) = vtu_array(&text, "velocity");
    assert!(attrs.contains(r#"NumberOfComponents="3""#), "{attrs}");
    let (displacement, attrs) = vtu_array(&text, "displacement");
    assert!(attrs.contains(r#"NumberOfComponents="3""#), "{attrs}");
    let (density, _) = vtu_array(&text, "density");
    let (pressure, _) = vtu_array(&text, "pressure");
    let (von_mises, _) = vtu_array(&text, "von_mises");
    let (volume, _) = vtu_array(&text, "volume");
    for i in 0..x0.len() {
        let (x, v, u, rho, p, vm) = expected(x0[i], END);
        for a in 0..3 {
            assert!(near(last.position[i][a], x[a]), "frame point {i}");
            assert!(near(velocity[3 * i + a], v[a]), "frame velocity {i}");
            assert!(
                near(displacement[3 * i + a], u[a]),
                "frame displacement {i}"
            );
        }
        assert!(near(density[i], rho) && near(pressure[i], p) && near(von_mises[i], vm));
        // The current volume m / rho, not the setup's.
        assert!(near(volume[i], setup.state.mass[i] / rho), "volume {i}");
    }
    // `calor render` reads the motion fields back from both files.
    let from_csv = calor::output::csv::read_particles(&dir.path().join("final.csv")).unwrap();
    let m = from_csv
        .motion
        .as_ref()
        .expect("final.csv's motion columns");
    assert_eq!(from_csv.field(FieldName::VonMises).unwrap(), von_mises);
    assert_eq!(m.displacement.len(), x0.len());
    let m_vtu = last.motion.as_ref().expect("the frame's motion arrays");
    assert_eq!(m_vtu.density, density);
    for i in 0..x0.len() {
        assert!(near(m.displacement[i][2], displacement[3 * i + 2]));
        assert!(near(m_vtu.velocity[i][2], velocity[3 * i + 2]));
    }
    assert!(first.motion.is_some());
}

#[test]
fn render_refuses_a_motion_field_a_file_lacks_and_an_unknown_one() {
    let dir = tempfile::tempdir().unwrap();
    let opts = calor::driver::RunOptions {
        out_dir: dir.path().to_path_buf(),
        progress: false,
        backend_choice: None,
    };
    calor::run_cpu(&scene_from(BAR), &opts).unwrap();
    let csv = dir.path().join("final.csv");
    let args = |field: &str| calor::render::cli::RenderArgs {
        view: "iso".into(),
        size: "640x360".into(),
        colormap: "inferno".into(),
        range: None,
        slice: None,
        contours: None,
        field: field.into(),
        unit: None,
        time: None,
    };
    let e = calor::render::cli::render_file(&csv, &args("velocity"), None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("--field") && e.contains("has no velocity"),
        "{e}"
    );
    let e = calor::render::cli::render_file(&csv, &args("speed"), None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("--field") && e.contains(FieldName::NAMES), "{e}");
    assert!(!dir.path().join("final.png").exists(), "nothing written");
}

fn rgb(img: &image::RgbaImage, x: f64, y: f64) -> [u8; 3] {
    let p = img.get_pixel(x as u32, y as u32);
    [p[0], p[1], p[2]]
}

fn close(a: [u8; 3], b: [u8; 3], tol: i32) -> bool {
    a.iter()
        .zip(&b)
        .all(|(x, y)| (*x as i32 - *y as i32).abs() <= tol)
}

#[test]
fn an_image_coloured_by_displacement_draws_the_sheared_body_in_its_colours() {
    let Some(_) = common::gpu() else { return };
    let mut scene = scene_from(BAR);
    // Validation allows motion fields only on scenes that move; this one moves through the
    // test backend, so the request is set on the checked scene.
    scene.images[0].options.field = FieldName::Displacement;
    scene.images[0].options.unit = FieldName::Displacement.default_unit().into();
    // The same with the automatic range: the displacement's own extremes over the run
    // (0 at t = 0 to 0.4875 at the end), not the temperature's (0.25 to 9.75).
    let mut auto = scene.images[0].clone();
    auto.name = "auto".into();
    auto.options.range = None;
    scene.images.push(auto);
    let (dir, setup) = run_sheared(&scene);
    let png = dir.path().join("images/shear_00000.png");
    let img = image::open(&png).unwrap().to_rgba8();

    // Redraw through the library to get the camera the run's image used.
    let ctx = common::gpu().unwrap();
    let renderer = calor::render::Renderer::new(ctx).unwrap();
    let x0 = &setup.state.position;
    let position: Vec<[f64; 3]> = x0.iter().map(|&p| expected(p, END).0).collect();
    let u: Vec<f64> = x0.iter().map(|&p| expected(p, END).2[2]).collect();
    let drawn = calor::render::render(
        ctx,
        &renderer,
        calor::render::Particles {
            position: &position,
            value: &u,
            spacing: &setup.state.spacing,
        },
        Some(END),
        &scene.images[0].options,
        (0.0, 0.5),
    )
    .unwrap();
    let differ = drawn
        .pixels
        .pixels()
        .zip(img.pixels())
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(differ, 0, "the run's image is the library's drawing");

    let cmap = calor::render::Colormap::default();
    // Front layer (y = 0.025, nearest the -y camera): each particle's centre has the colour
    // of its displacement, where the sheared body puts it.
    let mut checked = 0;
    for (i, p) in position.iter().enumerate() {
        if (x0[i][1] - 0.025).abs() > 1e-9 {
            continue;
        }
        let [px, py] = drawn.camera.project(*p);
        let want = cmap.eval(u[i] / 0.5);
        let got = rgb(&img, px, py);
        assert!(
            close(got, want, 4),
            "particle {i} at {p:?}: {got:?} vs {want:?}"
        );
        checked += 1;
    }
    assert_eq!(checked, 40);
    let auto = image::open(dir.path().join("images/auto_00000.png"))
        .unwrap()
        .to_rgba8();
    let u_max = K_SHEAR * 0.975;
    for (i, p) in position.iter().enumerate() {
        if (x0[i][1] - 0.025).abs() > 1e-9 {
            continue;
        }
        let [px, py] = drawn.camera.project(*p);
        let want = cmap.eval(u[i] / u_max);
        let got = rgb(&auto, px, py);
        assert!(
            close(got, want, 4),
            "auto range, particle {i}: {got:?} vs {want:?}"
        );
    }
    // Where the right end's bottom layer started (x = 0.975, z = 0.025) there is nothing now:
    // it has risen by 0.4875.
    let [px, py] = drawn.camera.project([0.975, 0.025, 0.025]);
    assert_eq!(
        rgb(&img, px, py),
        [255, 255, 255],
        "background where the body was"
    );
    // The caption names the field: a temperature image of the same frame differs.
    let mut opts = scene.images[0].options.clone();
    opts.field = FieldName::Temperature;
    let t = std::fs::read_to_string(dir.path().join("final.csv")).unwrap();
    let temps: Vec<f64> = t
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(4).unwrap().parse().unwrap())
        .collect();
    let by_t = calor::render::render(
        ctx,
        &renderer,
        calor::render::Particles {
            position: &position,
            value: &temps,
            spacing: &setup.state.spacing,
        },
        Some(END),
        &opts,
        (0.0, 0.5),
    )
    .unwrap();
    assert!(by_t.pixels.as_raw() != img.as_raw());
}

#[test]
fn energy_csv_and_summary_carry_the_mechanical_books() {
    let scene = scene_from(BAR);
    let (dir, setup) = run_sheared(&scene);
    let ke = kinetic_energy(&setup.state.position, &setup.state.mass);
    assert!(ke > 0.0);
    let text = std::fs::read_to_string(dir.path().join("energy.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[..2], ["time", "thermal_energy"]);
    assert_eq!(header[2..], calor::output::csv::MECHANICAL_COLUMNS);
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(
        rows.len(),
        scene.output_times.len() + 1,
        "t = 0 and every output time"
    );
    for r in &rows {
        assert_eq!(r[2], ke, "kinetic_energy at t = {}", r[0]);
        assert_eq!(r[3..], [0.0; 6]);
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    for key in calor::output::csv::MECHANICAL_COLUMNS {
        assert!(
            json.get(key).is_some_and(|v| v.is_f64()),
            "summary.json lacks {key}"
        );
    }
    assert_eq!(json["kinetic_energy"].as_f64(), Some(ke));
    assert_eq!(json["mechanical_energy_error"].as_f64(), Some(0.0));
    assert_eq!(
        json["energy_history"][0]["kinetic_energy"].as_f64(),
        Some(ke)
    );
}

#[test]
fn a_body_at_rest_has_no_motion_columns_or_books() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_from(BAR);
    let opts = calor::driver::RunOptions {
        out_dir: dir.path().to_path_buf(),
        progress: false,
        backend_choice: None,
    };
    calor::run_cpu(&scene, &opts).unwrap();
    let csv = std::fs::read_to_string(dir.path().join("final.csv")).unwrap();
    assert_eq!(csv.lines().next(), Some("id,x,y,z,temperature,material,dx"));
    let energy = std::fs::read_to_string(dir.path().join("energy.csv")).unwrap();
    assert_eq!(energy.lines().next(), Some("time,thermal_energy"));
    let json = std::fs::read_to_string(dir.path().join("summary.json")).unwrap();
    assert!(!json.contains("kinetic_energy"), "{json}");
    let frame = std::fs::read_to_string(dir.path().join("frames/00000.vtu")).unwrap();
    assert!(!frame.contains(r#"Name="velocity""#));
}

#[test]
fn an_unknown_field_or_a_motion_field_on_a_body_at_rest_is_refused() {
    let text = format!("{BAR}field = \"stress\"\n");
    let src = SceneSource {
        label: "test.toml".into(),
        stem: "test".into(),
        text,
    };
    let e = scene::load(&src, &[]).unwrap_err().to_string();
    assert!(e.contains("output.images.0.field"), "{e}");
    assert!(e.contains(FieldName::NAMES), "{e}");
    let src = SceneSource {
        label: "test.toml".into(),
        stem: "test".into(),
        text: format!("{BAR}field = \"displacement\"\n"),
    };
    let e = scene::load(&src, &[]).unwrap_err().to_string();
    assert!(
        e.contains("output.images.0.field") && e.contains("move"),
        "{e}"
    );
    // A scene whose particles move (here rigidly, `[motion]`) may draw any field; its unit
    // defaults to the field's dimension.
    let moving = scene_from(&format!(
        "{BAR}field = \"von_mises\"\n[motion]\nkind = \"rigid\"\nvelocity = [1.0, 0.0, 0.0]\n"
    ));
    assert_eq!(moving.images[0].options.field, FieldName::VonMises);
    assert_eq!(moving.images[0].options.unit, "F/L^2");
    // Temperature is the default, and named explicitly it is the same request.
    let a = scene_from(BAR);
    let b = scene_from(&format!("{BAR}field = \"temperature\"\n"));
    assert_eq!(a.images, b.images);
    assert_eq!(a.images[0].options.field, FieldName::Temperature);
}
