//! Helpers shared by the command-line tests.
#![allow(dead_code, unreachable_pub)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs `gianduja` with `args`.
pub fn gianduja(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gianduja")).args(args).output().expect("gianduja runs")
}

/// The `epuck-runtime` binary of the same build (built on demand when testing this crate alone).
pub fn epuck_runtime() -> PathBuf {
    let path = Path::new(env!("CARGO_BIN_EXE_gianduja")).with_file_name("epuck-runtime");
    if !path.exists() {
        let profile_dir = path.parent().unwrap().file_name().unwrap().to_string_lossy().to_string();
        let mut build = Command::new(env!("CARGO"));
        build.args(["build", "-p", "runtime", "--bin", "epuck-runtime"]);
        if profile_dir != "debug" {
            build.args(["--profile", &profile_dir]);
        }
        assert!(build.status().unwrap().success(), "building epuck-runtime");
    }
    path
}

/// A fresh empty directory under the system's temporary directory, removed with what it holds
/// when dropped, unless the test is failing (its files are then kept, for a look).
pub fn temp_dir(name: &str) -> TempDir {
    let dir = std::env::temp_dir().join(format!("gianduja-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    TempDir(dir)
}

/// A test's scratch directory (see [`temp_dir`]): a path, for as long as the test runs.
#[derive(Debug)]
pub struct TempDir(PathBuf);

impl std::ops::Deref for TempDir {
    type Target = Path;

    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for TempDir {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<std::ffi::OsStr> for TempDir {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.0.as_os_str()
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// Imports an AutoMoDe string of `method` into `dir/name.gfsm` and returns the path.
pub fn import(dir: &Path, name: &str, method: &str, string: &str) -> String {
    import_from(dir, name, method, "--automode", string)
}

/// [`import`] from `source` given as `flag` (`--automode`, `--irace-line`).
pub fn import_from(dir: &Path, name: &str, method: &str, flag: &str, source: &str) -> String {
    let file = dir.join(format!("{name}.gfsm"));
    let out = gianduja(&["controller", "import", "--method", method, flag, source, "-o", file.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    file.to_str().unwrap().to_string()
}
