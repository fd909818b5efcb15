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

/// Median seconds per call of `f` and of `g`, and the median of their per-repetition ratio
/// f / g: each repetition times `iters` calls of `f`, then `iters` of `g`, so that a slow
/// spell of a shared machine slows both sides of a ratio alike.
pub(crate) fn time_pair(
    reps: usize,
    iters: usize,
    mut f: impl FnMut(),
    mut g: impl FnMut(),
) -> (f64, f64, f64) {
    let time = |h: &mut dyn FnMut()| {
        let t = Instant::now();
        for _ in 0..iters {
            h();
        }
        t.elapsed().as_secs_f64() / iters as f64
    };
    let (mut fs, mut gs, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..reps {
        let (a, b) = (time(&mut f), time(&mut g));
        fs.push(a);
        gs.push(b);
        ratios.push(a / b);
    }
    (median(fs), median(gs), median(ratios))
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

/// A Python reference running as a server (`--serve`): each request is a line, each answer a
/// JSON line, so that its timings can be interleaved with somalab's.
pub(crate) struct PythonServer {
    child: std::process::Child,
    to: Option<std::process::ChildStdin>,
    from: std::io::BufReader<std::process::ChildStdout>,
    py: String,
}

impl PythonServer {
    /// Starts `script` (written to a temporary file, removed again once the server has
    /// answered) with `args` and `--serve` under [`python`]; the server and its first line.
    pub(crate) fn start(
        name: &str,
        script: &str,
        args: &[String],
    ) -> Result<(Self, serde_json::Value), String> {
        use std::process::{Command, Stdio};
        let py = python();
        let path = std::env::temp_dir().join(format!("somalab-{}-{name}", std::process::id()));
        std::fs::write(&path, script)
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        let child = Command::new(&py)
            .arg(&path)
            .args(args)
            .arg("--serve")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn();
        let mut child = match child {
            Ok(c) => c,
            Err(e) => {
                let _ = std::fs::remove_file(&path);
                return Err(format!("cannot start `{py}`: {e}"));
            }
        };
        let to = child.stdin.take();
        let from = std::io::BufReader::new(child.stdout.take().expect("piped stdout"));
        let mut server = Self {
            child,
            to,
            from,
            py,
        };
        let first = server.answer();
        let _ = std::fs::remove_file(&path);
        Ok((server, first?))
    }

    /// Sends one request line and reads its answer.
    pub(crate) fn ask(&mut self, request: &str) -> Result<serde_json::Value, String> {
        use std::io::Write;
        let to = self.to.as_mut().expect("open until dropped");
        writeln!(to, "{request}")
            .and_then(|_| to.flush())
            .map_err(|e| format!("`{}` stopped listening: {e}", self.py))?;
        self.answer()
    }

    fn answer(&mut self) -> Result<serde_json::Value, String> {
        use std::io::{BufRead, Read};
        let mut line = String::new();
        let n = self
            .from
            .read_line(&mut line)
            .map_err(|e| format!("unreadable output from `{}`: {e}", self.py))?;
        if n == 0 {
            let mut err = String::new();
            if let Some(mut e) = self.child.stderr.take() {
                let _ = e.read_to_string(&mut err);
            }
            let last = err.lines().last().unwrap_or("").trim().to_string();
            return Err(format!("`{}` failed: {last}", self.py));
        }
        serde_json::from_str(&line)
            .map_err(|e| format!("unreadable output from `{}`: {e}", self.py))
    }
}

impl Drop for PythonServer {
    fn drop(&mut self) {
        // Closing stdin ends the server's loop; wait so that no process is left behind.
        drop(self.to.take());
        let _ = self.child.wait();
    }
}

/// The hint printed when a Python reference is skipped.
pub(crate) const PYTHON_HINT: &str =
    "set SOMALAB_PYTHON to a Python that has it (e.g. the venv of README's Python line)";
