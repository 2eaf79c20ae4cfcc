//! Hard mechanical cases (issue 8 section 3: "stay stable or stop with exit 3 naming the step
//! and the limit that broke"), through the binary on small steel blocks: large velocities
//! (the CFL limit binds and `--explain` says so), nu -> 0.5 (runs with the smaller step,
//! energy bounded), and the tensile plate with and without artificial stress (without it the
//! stretched plate clumps, and the test detects it; with it, it does not).

mod common;

/// A steel block 6 x 6 x 6 (dx = 0.01) with `[mechanics]`, conduction off, plus `extra`.
fn scene(poisson: f64, extra: &str) -> String {
    format!(
        r#"
[heat]
conduction = false

[materials.steel]
density = 7850.0
youngs_modulus = 2.0e11
poisson_ratio = {poisson}

[[blocks]]
name = "cube"
material = "steel"
origin = [0.0, 0.0, 0.0]
size = [0.06, 0.06, 0.06]
dx = 0.01

[mechanics]
{extra}
"#
    )
}

struct Outcome {
    code: i32,
    stdout: String,
    stderr: String,
    summary: Option<serde_json::Value>,
    final_csv: Option<String>,
}

fn run(toml: &str, args: &[&str]) -> Outcome {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("hard.toml"), toml).unwrap();
    let mut all = vec!["run", "hard.toml", "--backend", "cpu", "--out", "out"];
    all.extend_from_slice(args);
    let (code, stdout, stderr) = common::calor_in(dir.path(), &all);
    let summary = std::fs::read_to_string(dir.path().join("out/summary.json"))
        .ok()
        .and_then(|s| serde_json::from_str(&s).ok());
    let final_csv = std::fs::read_to_string(dir.path().join("out/final.csv")).ok();
    Outcome {
        code,
        stdout,
        stderr,
        summary,
        final_csv,
    }
}

fn number(v: &serde_json::Value, key: &str) -> f64 {
    fn find(v: &serde_json::Value, key: &str) -> Option<f64> {
        match v {
            serde_json::Value::Object(m) => m
                .get(key)
                .and_then(|x| x.as_f64())
                .or_else(|| m.values().find_map(|x| find(x, key))),
            _ => None,
        }
    }
    find(v, key).unwrap_or_else(|| panic!("summary.json has no {key}"))
}

/// A block thrown at 3000 m/s (half the sound speed) and spinning: the CFL limit
/// `c_cfl h / (c + |v|)` binds (not the force limit: nothing accelerates it) and `--explain`
/// says so with its value; the run finishes, the body translating as a whole.
#[test]
fn large_velocities_make_the_cfl_limit_bind() {
    let v = 3000.0;
    let toml = format!(
        "{}\n[[initial]]\nkind = \"velocity\"\nvelocity = [{v}, 0.0, 0.0]\nangular_velocity = [0.0, 0.0, 1.0e4]\ncenter = [0.03, 0.03, 0.03]\n\n[time]\nend = 2.0e-5\n",
        scene(0.3, "")
    );
    let explained = run(&toml, &["--explain"]);
    assert_eq!(explained.code, 0, "{}", explained.stderr);
    let text = format!("{}{}", explained.stdout, explained.stderr);
    let line = text
        .lines()
        .find(|l| l.starts_with("time step:"))
        .unwrap_or_else(|| panic!("no time step line: {text}"));
    // c = sqrt((K + 4G/3) / rho) = 5856 m/s; |v| up to 3000 + 1e4 x 0.035; h = 0.013.
    let c = ((2e11 / (3.0 * 0.4) + 4.0 / 3.0 * 2e11 / 2.6) / 7850.0f64).sqrt();
    let want = 0.3 * 0.013 / (c + v);
    eprintln!("{line}\n(c = {c}, c_cfl h / (c + v0) = {want:e})");
    assert!(line.contains("CFL"), "{line}");
    let dt: f64 = line
        .split("dt = ")
        .nth(1)
        .and_then(|s| s.split(':').next())
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or_else(|| panic!("{line}"));
    // The spin adds up to w r = 1e4 x 0.035 to |v|: the bound lies between these.
    let fastest = 0.3 * 0.013 / (c + v + 1e4 * 0.03 * 3f64.sqrt());
    assert!(
        dt <= want && dt >= 0.999 * fastest,
        "dt {dt:e} vs {fastest:e}..{want:e}"
    );
    let done = run(&toml, &[]);
    assert_eq!(done.code, 0, "{}", done.stderr);
    let s = done.summary.expect("summary.json");
    let e = number(&s, "mechanical_energy_error");
    eprintln!("mechanical_energy_error {e:e}");
    // Measured 6.1e-6: a rigid motion does no work on the stress.
    assert!(e < 1e-3, "energy error {e}");
}

/// nu = 0.499: K = E / (3 (1 - 2 nu)) is 200 times nu = 0.3's, the sound speed 11.1 times,
/// and the CFL step as much smaller; the nearly incompressible block, squeezed by a
/// spin against a held face, runs stably with it: finite, energy balance within 2%
/// (measured 6.2e-3 at nu = 0.3, 6.7e-3 at 0.499; dt 6.6e-7 and 6.0e-8).
#[test]
fn a_nearly_incompressible_block_runs_with_the_smaller_step() {
    let mut dts = Vec::new();
    for nu in [0.3, 0.499] {
        let toml = format!(
            "{}\n[[initial]]\nkind = \"velocity\"\nvelocity = [0.0, 0.0, 0.0]\nangular_velocity = [0.0, 0.0, 20.0]\ncenter = [0.03, 0.03, 0.03]\n\n[[velocity]]\nkind = \"fixed\"\nselect = {{ block = \"cube\", face = \"xmin\" }}\n\n[time]\nend = 1.0e-4\n",
            scene(nu, "")
        );
        let r = run(&toml, &[]);
        assert_eq!(r.code, 0, "nu {nu}: {}", r.stderr);
        let s = r.summary.expect("summary.json");
        let (dt, e) = (number(&s, "dt_mean"), number(&s, "mechanical_energy_error"));
        eprintln!("nu {nu}: dt_mean {dt:e}, mechanical_energy_error {e:e}");
        assert!(e < 2e-2, "nu {nu}: energy error {e}");
        dts.push(dt);
    }
    // The sound speed ratio sqrt((K + 4G/3) / rho): 11.1x at equal E.
    let ratio = dts[0] / dts[1];
    assert!(ratio > 10.0 && ratio < 12.0, "dt ratio {ratio}");
}

/// The tensile plate: the oscillating plate's material (rho 1000, E 2e6, nu 0.3975) in a
/// plate 0.1 x 0.02 (dx 0.005, 4 particles through the thickness), plane strain (periodic in
/// y, as `oscillating-plate`), held over its first two columns (x < 0.01) and pulled along x
/// over its last two (x > 0.09) by a prescribed velocity: a ramp to `v0` in 2 ms, held to
/// 10 ms, back to rest at 12 ms (extension 0.01 s x `v0`), then held still in tension to
/// 24 ms (8 acoustic transits 2 L / c).
fn tensile_plate(v0: f64, artificial_stress: f64) -> String {
    format!(
        r#"
[time]
end = 0.024

[heat]
conduction = false

[materials.plate]
density = 1000.0
youngs_modulus = 2.0e6
poisson_ratio = 0.3975

[[blocks]]
name = "plate"
material = "plate"
origin = [0.0, 0.0, 0.0]
size = [0.1, 0.03, 0.02]
dx = 0.005

[mechanics]
artificial_stress = {artificial_stress}
domain = {{ min = [-0.05, 0.0, -0.05], max = [0.2, 0.03, 0.07], periodic = ["y"] }}

[[velocity]]
name = "held"
kind = "fixed"
select = {{ block = "plate", min = [-1.0, -1.0, -1.0], max = [0.01, 1.0, 1.0] }}

[[velocity]]
name = "pulled"
kind = "prescribed"
axis = "x"
velocity = [[0.0, 0.0], [0.002, {v0}], [0.01, {v0}], [0.012, 0.0]]
select = {{ block = "plate", min = [0.09, -1.0, -1.0], max = [1.0, 1.0, 1.0] }}
"#
    )
}

/// The closest pair in `final.csv` (minimum image across the periodic width) over `dx`,
/// with the reference positions (x - u) of the pair.
fn closest_pair(toml: &str, csv: &str) -> (f64, [f64; 3], [f64; 3]) {
    let scene = common::scene_from("tensile", toml);
    let periodic = scene.mechanics.as_ref().unwrap().periodic();
    let dx = scene.blocks[0].dx;
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (x, ux) = (col("x"), col("ux"));
    let rows: Vec<[f64; 6]> = lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|s| s.parse().unwrap()).collect();
            [v[x], v[x + 1], v[x + 2], v[ux], v[ux + 1], v[ux + 2]]
        })
        .collect();
    assert!(rows.iter().flatten().all(|v| v.is_finite()), "finite");
    let at = |r: &[f64; 6]| [r[0], r[1], r[2]];
    let reference = |r: &[f64; 6]| [r[0] - r[3], r[1] - r[4], r[2] - r[5]];
    let mut best = (f64::INFINITY, [0.0; 3], [0.0; 3]);
    for (i, a) in rows.iter().enumerate() {
        for b in &rows[..i] {
            let d = periodic.dist2(at(a), at(b)).sqrt() / dx;
            if d < best.0 {
                best = (d, reference(a), reference(b));
            }
        }
    }
    best
}

/// The stretched plate (extension 2 mm over the 85 mm between the held and pulled columns:
/// 2.4% strain, sigma_xx ~ E / (1 - nu^2) x 0.024 = 5.6e4 Pa) with and without Gray,
/// Monaghan & Swift's artificial stress (epsilon 0.3, n 4). Clumping is measured as the
/// closest pair over the lattice spacing at the end: the lateral (Poisson) contraction alone
/// brings neighbours to 0.985 dx.
/// - Without artificial stress the tensile instability pairs up whole columns along the pull
///   (measured: the columns at x0 = 0.0525 and 0.0575 at 0.671 dx),
///   and the kinetic energy of the clumping goes into artificial viscosity; the run stays
///   finite (exit 0), the books balance to 1.65e-3 (measured). Stretched 5 times as far
///   (12%) it clumps to 0.44 dx and still runs to the end (measured, not in the test).
/// - With it the closest pair stays at 0.950 dx (measured: Poisson contraction beside the
///   held end), no clumping. Its balance is off by 5.30e-2 (measured): the artificial-stress
///   force does work no book counts (it has no potential), so the bound here is looser, and
///   documented. At 12% it does not prevent clumping either (0.49 dx, measured).
#[test]
fn the_tensile_plate_clumps_without_artificial_stress_and_not_with_it() {
    let mut closest = Vec::new();
    for eps in [0.0, 0.3] {
        let toml = tensile_plate(0.2, eps);
        let r = run(&toml, &[]);
        assert_eq!(r.code, 0, "epsilon {eps}: {}", r.stderr);
        let s = r.summary.expect("summary.json");
        let (d, a, b) = closest_pair(&toml, r.final_csv.as_deref().expect("final.csv"));
        let work = number(&s, "work_velocity_conditions");
        let held = number(&s, "kinetic_energy")
            + number(&s, "strain_energy")
            + number(&s, "viscous_dissipation");
        let e = number(&s, "mechanical_energy_error");
        eprintln!(
            "epsilon {eps}: closest pair {d:.3} dx (reference positions {a:?}, {b:?}); work of the pull {work:.4e}, KE + SE + dissipation {held:.4e}, mechanical_energy_error {e:.2e}"
        );
        // The strain energy of 2.4% over the plate: 1/2 sigma eps V = 0.034 J.
        assert!(work > 0.02 && work < 0.05, "epsilon {eps}: work {work}");
        closest.push((d, e));
    }
    let (bare, with) = (closest[0], closest[1]);
    assert!(
        bare.0 < 0.8,
        "no clumping without artificial stress: {bare:?}"
    );
    assert!(
        bare.1 < 1e-2,
        "energy balance without artificial stress: {bare:?}"
    );
    assert!(with.0 > 0.9, "clumping with artificial stress: {with:?}");
    assert!(
        with.1 < 0.1,
        "energy balance with artificial stress: {with:?}"
    );
}
