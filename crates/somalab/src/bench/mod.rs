//! `somalab bench`: medians over repetitions, each hot path reported as a ratio against a
//! reference measured in the same run (machines are shared and noisy; ratios travel, absolute
//! times do not).

mod dep;
mod physics;
mod som;

pub use dep::dep;
pub use physics::physics;
pub use som::{arm2_data, som};

use std::time::Instant;

/// The median of `v`.
pub(crate) fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Median seconds per call of `f` over `reps` timings of `iters` calls each.
pub(crate) fn time_per_iter(reps: usize, iters: usize, mut f: impl FnMut()) -> f64 {
    let samples = (0..reps)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..iters {
                f();
            }
            t.elapsed().as_secs_f64() / iters as f64
        })
        .collect();
    median(samples)
}

/// The Python that runs the references: `SOMALAB_PYTHON` when set, else `python3`.
pub(crate) fn python() -> String {
    std::env::var("SOMALAB_PYTHON").unwrap_or_else(|_| "python3".into())
}

/// Runs `script` (written to a temporary file this function removes again) with `args` under
/// [`python`]; its last stdout line parsed as JSON, or why not.
pub(crate) fn python_json(
    name: &str,
    script: &str,
    args: &[String],
) -> Result<serde_json::Value, String> {
    let py = python();
    let path = std::env::temp_dir().join(format!("somalab-{}-{name}", std::process::id()));
    std::fs::write(&path, script).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    let out = std::process::Command::new(&py)
        .arg(&path)
        .args(args)
        .output();
    let _ = std::fs::remove_file(&path);
    let out = out.map_err(|e| format!("cannot start `{py}`: {e}"))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        let last = err.lines().last().unwrap_or("").trim().to_string();
        return Err(format!("`{py}` failed: {last}"));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text.lines().last().unwrap_or("");
    serde_json::from_str(line).map_err(|e| format!("unreadable output from `{py}`: {e}"))
}

/// The hint printed when a Python reference is skipped.
pub(crate) const PYTHON_HINT: &str =
    "set SOMALAB_PYTHON to a Python that has it (e.g. the venv of README's Python line)";
