//! A private `XDG_RUNTIME_DIR` when the environment has none: Mesa's Vulkan drivers print
//! "XDG_RUNTIME_DIR is invalid or not set" on every probe without one (dozens of lines per
//! run on a headless machine, CI, or under `sudo`/containers).

use std::path::Path;

/// A directory Mesa accepts: exists, is a directory, and only its owner may enter it.
fn usable(dir: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(dir).is_ok_and(|m| m.is_dir() && m.permissions().mode() & 0o077 == 0)
}

/// Make sure `XDG_RUNTIME_DIR` names a private directory before any GPU instance exists.
/// When it is unset or unusable, a fresh 0700 directory is created under the temporary
/// folder and set for this process; the returned guard removes it when dropped (keep it
/// alive for the whole process). `None` when the variable was fine, or when no directory
/// could be made (the warnings then stay, and nothing else changes).
pub fn ensure() -> Option<tempfile::TempDir> {
    if std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| usable(Path::new(&d))) {
        return None;
    }
    // `tempdir` creates the folder with mode 0700.
    let dir = tempfile::Builder::new()
        .prefix("calor-runtime-")
        .tempdir()
        .ok()?;
    // Called first thing in `main`, before any thread exists.
    std::env::set_var("XDG_RUNTIME_DIR", dir.path());
    Some(dir)
}
