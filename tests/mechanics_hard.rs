//! Hard mechanical cases (issue 8 section 3: "stay stable or stop with exit 3 naming the step
//! and the limit that broke"), through the binary on small steel blocks: large velocities
//! (the CFL limit binds and `--explain` says so) and nu -> 0.5 (runs with the smaller step,
//! energy bounded).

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
    Outcome {
        code,
        stdout,
        stderr,
        summary,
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
