//! Resources and advice (issue 10): output modes honour the umask, a fixed `time.dt` above
//! the stable limit is warned about up front and the instability advice names a dt, and a
//! scene too large for the machine is refused before anything is allocated.

use std::path::Path;
use std::process::Command;

fn calor(dir: &Path, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_calor"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run calor");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[cfg(unix)]
#[test]
fn output_files_honour_the_umask() {
    use std::os::unix::fs::PermissionsExt;
    for (umask, want) in [("022", 0o644), ("027", 0o640), ("077", 0o600)] {
        let dir = tempfile::tempdir().unwrap();
        let script = format!(
            "umask {umask}; exec \"$0\" run bar-dirichlet --set blocks.0.dx=0.04 --set output.vtu=true --out o"
        );
        let out = Command::new("sh")
            .arg("-c")
            .arg(&script)
            .arg(env!("CARGO_BIN_EXE_calor"))
            .current_dir(dir.path())
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let o = dir.path().join("o");
        for f in ["final.csv", "probes.csv", "summary.json", "frames.pvd", "frames/00000.vtu"] {
            let mode = std::fs::metadata(o.join(f)).unwrap().permissions().mode() & 0o777;
            assert_eq!(mode, want, "{f} with umask {umask}: {mode:o}");
        }
    }
}
