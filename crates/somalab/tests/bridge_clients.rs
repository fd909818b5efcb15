//! The reference clients of docs/protocol.md §7 against a real `somalab serve`: the
//! header-only C client, compiled here with the system C compiler, and the standard-library
//! Python client. Each drives two damped servo-oscillators (the `oscillators` body, written
//! in the client's language) in lock-step; DEP must find the same circular mode as in process.

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use support::bridge::{events, Serve};
use support::{metric, scenario, tmp};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn serve_oscillators(dir: &Path) -> Serve {
    Serve::start(&[
        "--brain",
        "dep-oscillators",
        "--set",
        "run.duration=60",
        "--listen",
        "127.0.0.1:0",
        "--out",
        dir.to_str().unwrap(),
    ])
}

/// The served run shows the in-process mode: the same amplitude (to 2 %: the client's noise
/// is its own and, in C, its values are f32), the same frequency within the spectral
/// resolution 1/(40 s) of the analysis window, and quadrature within 5°.
fn same_mode(served: &Path, inproc: &serde_json::Value) {
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(served.join("metrics.json")).unwrap())
            .unwrap();
    let (a, a0) = (metric(&m, "activity.rms"), metric(inproc, "activity.rms"));
    assert!((a - a0).abs() <= 0.02 * a0, "rms {a} against {a0}");
    let (f, f0) = (
        metric(&m, "osc.dominant_frequency_hz"),
        metric(inproc, "osc.dominant_frequency_hz"),
    );
    assert!((f - f0).abs() <= 1.0 / 40.0, "{f} Hz against {f0} Hz");
    let (p, p0) = (
        metric(&m, "phase.difference_deg").abs(),
        metric(inproc, "phase.difference_deg").abs(),
    );
    assert!((p - p0).abs() <= 5.0, "phase {p}° against {p0}°");
    let rows = std::fs::read_to_string(served.join("record.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(rows, 6001, "one row per tick of the 60 s run");
}

#[test]
fn the_c_client_compiles_and_completes_a_run() {
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    if Command::new(&cc).arg("--version").output().is_err() {
        eprintln!("SKIPPED: no C compiler `{cc}` on this machine (set CC to one)");
        return;
    }
    let d = tmp("c-client");
    let exe = d.join("example_robot");
    let src = repo().join("clients/c/example_robot.c");
    let out = Command::new(&cc)
        .args([
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-pedantic",
            "-Werror",
            "-O2",
            "-o",
        ])
        .arg(&exe)
        .arg(&src)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{cc} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let inproc = scenario("dep-oscillators", &d.join("run"), &["run.duration=60"]);
    let served = d.join("serve");
    let serve = serve_oscillators(&served);
    let port = serve.addr.port().to_string();
    let out = Command::new(&exe)
        .args(["127.0.0.1", &port, "6000"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.starts_with("ticks 6000 "), "{text}");
    let (code, log) = serve.wait(Duration::from_secs(30));
    assert_eq!(code, 0, "{log}");
    same_mode(&served, &inproc);
    // f32 on the wire: every sensor value in the record is an f32.
    let rec = std::fs::read_to_string(served.join("record.csv")).unwrap();
    let x0: f64 = rec
        .lines()
        .nth(500)
        .unwrap()
        .split(',')
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(x0, x0 as f32 as f64);
}

#[test]
fn the_python_client_runs_and_changes_a_parameter() {
    let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    if Command::new(&python).arg("--version").output().is_err() {
        eprintln!("SKIPPED: no `{python}` on this machine (set PYTHON to an interpreter)");
        return;
    }
    let d = tmp("py-client");
    let inproc = scenario("dep-oscillators", &d.join("run"), &["run.duration=60"]);
    let served = d.join("serve");
    let serve = serve_oscillators(&served);
    let port = serve.addr.port();
    // The demo's plant, with parameter changes in the middle of the run: an accepted one
    // (κ to its own value, so the mode is the in-process one) and a refused one.
    let script = format!(
        r#"
import sys
sys.path.insert(0, {dir:?})
import somalab_bridge as sb
addr = ("127.0.0.1", {port})
w2, gamma, dt, sub = (2 * 3.141592653589793) ** 2, 2.0, 0.01, 10
h = dt / sub
q, qd, kick = [0.0, 0.0], [0.0, 0.0], [14.0, -9.0]
import random
noise = random.Random(7)
with sb.Robot(addr, ["x0", "x1"], ["y0", "y1"], [(-2, 2), (-2, 2)], 100.0) as robot:
    for k in range(6000):
        if k == 3000:
            print(sb.set_param(addr, "brain.kappa=0.5"))
            try:
                sb.set_param(addr, "brain.kapa=0.5")
                print("accepted a wrong key")
            except RuntimeError as e:
                print("refused:", e)
        y = robot.step([qi + 1e-4 * noise.gauss(0, 1) for qi in q])
        for s in range(sub):
            t = k * dt + s * h
            a = [w2 * (y[i] - q[i]) - gamma * qd[i] + (kick[i] if t < 0.1 else 0.0) for i in range(2)]
            for i in range(2):
                qd[i] += h * a[i]
                q[i] += h * qd[i]
"#,
        dir = repo().join("clients/python").to_str().unwrap(),
    );
    let out = Command::new(&python)
        .arg("-c")
        .arg(&script)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("ok brain.kappa = 0.5"), "{text}");
    assert!(
        text.contains("refused:") && text.contains("kappa"),
        "{text}"
    );
    let (code, log) = serve.wait(Duration::from_secs(30));
    assert_eq!(code, 0, "{log}");
    same_mode(&served, &inproc);
    let set = events(&served).into_iter().find(|e| e.1 == "set").unwrap();
    assert!(
        (set.0 - 29.99).abs() < 0.02,
        "the change lands at tick 3000: {set:?}"
    );
}
