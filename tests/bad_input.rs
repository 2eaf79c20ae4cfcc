//! Bad input, through the binary: each class gives a clear error naming the file and key,
//! exit code 2, and leaves no output behind.

use std::path::Path;
use std::process::Command;

struct Outcome {
    code: i32,
    stderr: String,
}

fn calor(dir: &Path, args: &[&str]) -> Outcome {
    let out = Command::new(env!("CARGO_BIN_EXE_calor"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run calor");
    Outcome {
        code: out.status.code().unwrap_or(-1),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// Runs `calor run <scene> --out out <extra>` and checks exit 2, that stderr names every
/// fragment, and that nothing was written.
fn rejects(scene: &str, extra: &[&str], fragments: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.toml"), scene).unwrap();
    let mut args = vec!["run", "scene.toml", "--out", "out"];
    args.extend_from_slice(extra);
    let o = calor(dir.path(), &args);
    assert_eq!(
        o.code, 2,
        "args {extra:?}: exit {} stderr {}",
        o.code, o.stderr
    );
    for f in fragments {
        assert!(
            o.stderr.contains(f),
            "args {extra:?}: stderr lacks {f:?}: {}",
            o.stderr
        );
    }
    assert!(!o.stderr.contains("panicked"), "{}", o.stderr);
    assert!(
        !dir.path().join("out").exists(),
        "args {extra:?}: output folder was created"
    );
}

const GOOD: &str = r#"
[time]
end = 0.01

[materials.steel]
density = 1.0
specific_heat = 1.0
conductivity = 1.0

[[blocks]]
name = "bar"
material = "steel"
origin = [0.0, 0.0, 0.0]
size = [0.2, 0.04, 0.04]
dx = 0.02

[[boundary]]
kind = "flux"
select = { block = "bar", face = "xmin" }
q = 1.0
"#;

#[test]
fn the_good_scene_runs() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.toml"), GOOD).unwrap();
    let o = calor(dir.path(), &["run", "scene.toml", "--out", "out"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(dir.path().join("out/final.csv").exists());
}

#[test]
fn missing_and_unknown_keys() {
    rejects(
        &GOOD.replace("end = 0.01", ""),
        &[],
        &["scene.toml", "time", "missing field `end`"],
    );
    rejects(
        &GOOD.replace("conductivity = 1.0", ""),
        &[],
        &["materials.steel", "missing field `conductivity`"],
    );
    rejects(
        &GOOD.replace("end = 0.01", "end = 0.01\nende = 2"),
        &[],
        &["time", "unknown field `ende`"],
    );
    rejects(
        GOOD,
        &["--set", "sph.kernal=\"cubic\""],
        &["sph", "unknown field `kernal`"],
    );
    rejects(
        GOOD,
        &["--set", "sph.kernel=\"quintic\""],
        &["sph.kernel", "unknown variant `quintic`"],
    );
    rejects(
        GOOD,
        &["--set", "blocks.3.dx=0.1"],
        &["blocks.3", "out of range"],
    );
    rejects(GOOD, &["--set", "noequals"], &["expected KEY=VALUE"]);
}

#[test]
fn non_positive_material_and_spacing() {
    for key in ["density", "specific_heat", "conductivity"] {
        for v in ["0", "-1.5"] {
            let set = format!("materials.steel.{key}={v}");
            rejects(
                GOOD,
                &["--set", &set],
                &[&format!("materials.steel.{key}"), "> 0"],
            );
        }
    }
    for v in ["0", "-0.01"] {
        let set = format!("blocks.0.dx={v}");
        rejects(GOOD, &["--set", &set], &["blocks.0.dx", "> 0"]);
    }
}

#[test]
fn nan_and_infinity() {
    rejects(
        GOOD,
        &["--set", "materials.steel.conductivity=nan"],
        &["materials.steel.conductivity", "finite"],
    );
    rejects(
        GOOD,
        &["--set", "blocks.0.origin=[0.0, inf, 0.0]"],
        &["blocks.0.origin.1", "finite"],
    );
    rejects(
        GOOD,
        &["--set", "boundary.0.q=nan"],
        &["boundary.0.q", "finite"],
    );
    rejects(GOOD, &["--set", "time.end=nan"], &["time.end"]);
}

#[test]
fn empty_block_and_selections_that_select_nothing() {
    rejects(
        GOOD,
        &["--set", "blocks.0.size=[0.2, 0.005, 0.04]"],
        &["blocks.0.size.1", "no particle"],
    );
    rejects(
        GOOD,
        &["--set", "blocks.0.size=[0.2, 0.0, 0.04]"],
        &["blocks.0.size.1", "> 0"],
    );
    rejects(
        GOOD,
        &[
            "--set",
            "boundary.0.select={ min = [5.0, 5.0, 5.0], max = [6.0, 6.0, 6.0] }",
        ],
        &["boundary.0.select", "selects no particle"],
    );
    rejects(
        GOOD,
        &["--set", "boundary.0.select.block=\"rod\""],
        &["boundary.0.select.block", "no block named \"rod\""],
    );
    rejects(
        GOOD,
        &["--set", "boundary.0.select.face=\"top\""],
        &["boundary.0.select.face", "unknown face \"top\""],
    );
    rejects(
        GOOD,
        &["--set", "blocks.0.material=\"gold\""],
        &["blocks.0.material", "no material named \"gold\""],
    );
}

#[test]
fn boundary_kinds_need_their_keys() {
    rejects(
        GOOD,
        &["--set", "boundary.0.kind=\"convection\""],
        &["boundary.0.q", "not used by kind = \"convection\""],
    );
    rejects(
        &GOOD.replace("q = 1.0", ""),
        &[],
        &["boundary.0.q", "required for kind = \"flux\""],
    );
    rejects(
        GOOD,
        &["--set", "boundary.0.kind=\"magic\""],
        &["boundary.0.kind", "unknown boundary kind"],
    );
    rejects(
        GOOD,
        &["--set", "boundary.0.q=[[0.0, 1.0], [0.0, 2.0]]"],
        &["boundary.0.q.1.0", "increase strictly"],
    );
}

#[test]
fn end_time_and_safety_factor_out_of_range() {
    for v in ["0", "-1"] {
        let set = format!("time.end={v}");
        rejects(GOOD, &["--set", &set], &["time.end", "> 0"]);
    }
    for v in ["0", "-0.1", "1.5"] {
        let set = format!("time.c_th={v}");
        rejects(GOOD, &["--set", &set], &["time.c_th", "(0, 1]"]);
    }
    rejects(
        GOOD,
        &["--set", "time.dt=0.5"],
        &["time.dt", "must not exceed time.end"],
    );
    rejects(
        GOOD,
        &["--set", "sph.h_over_dx=5"],
        &["sph.h_over_dx", "[1, 3]"],
    );
}

#[test]
fn unreadable_and_malformed_files() {
    let dir = tempfile::tempdir().unwrap();
    let o = calor(dir.path(), &["run", "missing.toml", "--out", "out"]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(
        o.stderr.contains("missing.toml") && o.stderr.contains("cannot read"),
        "{}",
        o.stderr
    );
    std::fs::create_dir(dir.path().join("folder.toml")).unwrap();
    let o = calor(dir.path(), &["run", "folder.toml", "--out", "out"]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(o.stderr.contains("folder.toml"), "{}", o.stderr);
    let o = calor(dir.path(), &["run", "no-such-builtin", "--out", "out"]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(
        o.stderr.contains("bar-dirichlet"),
        "names the built-ins: {}",
        o.stderr
    );
    assert!(!dir.path().join("out").exists());
    rejects("[time\nend = 1", &[], &["scene.toml", "not valid TOML"]);
    rejects(
        &GOOD.replace("dx = 0.02", "dx = \"fine\""),
        &[],
        &["blocks.0.dx", "invalid type"],
    );
}
