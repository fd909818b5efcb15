//! What the command-line tests share: the binary, fresh temporary directories, a run with its
//! exit code and output, a catalog scenario run into a directory, and a metric of its
//! `metrics.json`.

// Each test binary compiles this module and uses its own subset of it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// The `somalab` binary under test.
pub fn somalab() -> Command {
    Command::new(env!("CARGO_BIN_EXE_somalab"))
}

/// A test's own scratch directory: removed when the test passes, kept (and named on stderr)
/// when it fails, so a failure can be looked into and passing runs leave nothing behind.
pub struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<std::ffi::OsStr> for Scratch {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.0.as_os_str()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("kept for inspection: {}", self.0.display());
        } else {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// An empty directory of its own for `name`, unique to this test binary and process.
pub fn tmp(name: &str) -> Scratch {
    let d = std::env::temp_dir().join(format!(
        "somalab-{}-{}-{name}",
        env!("CARGO_CRATE_NAME"),
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    Scratch(d)
}

/// Runs `somalab ARGS`: (exit code, stdout, stderr).
pub fn run(args: &[&str]) -> (i32, String, String) {
    let out = somalab().args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Runs catalog scenario `name` with `--set` values into `dir` (which must not hold a run),
/// asserts that it succeeds, and returns its metrics.
pub fn scenario(name: &str, dir: &Path, sets: &[&str]) -> serde_json::Value {
    let _ = std::fs::remove_dir_all(dir);
    let mut args = vec!["run", name, "--out", dir.to_str().unwrap(), "--quiet"];
    for s in sets {
        args.push("--set");
        args.push(s);
    }
    let (code, out, err) = run(&args);
    assert_eq!(code, 0, "{name}: {out}\n{err}");
    serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap()
}

/// The value of the dotted metric `key` (`a.b` is `{"a": {"b": {"value": …}}}`); NaN where the
/// run wrote none (metrics.json writes a non-finite value as null).
pub fn metric(m: &serde_json::Value, key: &str) -> f64 {
    let mut v = m;
    for part in key.split('.') {
        v = &v[part];
    }
    assert!(v.is_object(), "metric `{key}` missing");
    v["value"].as_f64().unwrap_or(f64::NAN)
}

pub mod bridge;
