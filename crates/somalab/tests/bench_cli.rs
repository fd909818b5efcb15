//! `somalab bench dep` and `somalab bench physics` as a user runs them: every case is measured
//! and printed with its reference, and a Python reference that cannot run is named as skipped
//! with its reason. (Speed itself is not asserted: machines are shared.)

mod support;
use support::*;

/// The numbers in a table line after its label.
fn numbers(line: &str) -> Vec<f64> {
    line.split_whitespace()
        .filter_map(|w| w.trim_end_matches('×').parse::<f64>().ok())
        .collect()
}

#[test]
fn bench_dep_reports_the_tick_against_its_references() {
    let (code, out, err) = run(&["bench", "dep", "--reps", "1"]);
    assert_eq!(code, 0, "{err}");
    for shape in ["18 sensors × 9 motors", "600 sensors × 300 motors"] {
        let rows: Vec<&str> = out.lines().filter(|l| l.contains(shape)).collect();
        assert!(
            rows.iter().any(|l| l.contains("tanh(A x)"))
                && rows.iter().any(|l| l.contains("the floor")),
            "{out}"
        );
        for l in rows.iter().filter(|l| !l.contains("SKIPPED")) {
            assert!(numbers(l).iter().all(|v| v.is_finite() && *v > 0.0), "{l}");
        }
    }
    // NumPy either ran (and agreed with somalab's outputs) or is skipped with its reason.
    assert!(
        out.contains("in NumPy") || out.contains("NumPy reference SKIPPED: "),
        "{out}"
    );
}

#[test]
fn bench_physics_times_every_body_and_names_the_mujoco_reference() {
    let (code, out, err) = run(&["bench", "physics", "--reps", "1"]);
    assert_eq!(code, 0, "{err}");
    for body in [
        "muscle_arm pendulum",
        "muscle_arm none",
        "muscle_arm bottle_vertical",
        "muscle_arm wheel_frontal",
        "soft_arm",
        "dev_arm",
        "kinematic_arm",
        "oscillators",
    ] {
        let line = out
            .lines()
            .find(|l| l.starts_with(body) && l.contains(" Hz "))
            .unwrap_or_else(|| panic!("no line for {body}:\n{out}"));
        let v = numbers(line);
        assert!(
            v.len() >= 2 && v.iter().all(|x| x.is_finite() && *x > 0.0),
            "{line}"
        );
    }
    assert!(
        out.contains("ratio somalab / MuJoCo = ") || out.contains("MuJoCo comparison SKIPPED: "),
        "{out}"
    );
    // The MuJoCo backend is timed in a build that has it, and says how to get it otherwise.
    let backend = out
        .lines()
        .find(|l| l.starts_with("muscle_arm pendulum, MuJoCo backend"))
        .unwrap_or_else(|| panic!("no line for the MuJoCo backend:\n{out}"));
    if cfg!(feature = "mujoco") {
        let v = numbers(backend);
        assert!(
            v.len() >= 2 && v.iter().all(|x| x.is_finite() && *x > 0.0),
            "{backend}"
        );
        if out.contains("ratio somalab / MuJoCo = ") {
            assert!(
                out.contains("ratio somalab (MuJoCo backend) / MuJoCo = "),
                "{out}"
            );
        }
    } else {
        assert!(backend.contains("--features mujoco"), "{backend}");
    }
    // The flagship as a whole process: 150 s simulated in a positive time on rapier; on the
    // MuJoCo backend too where it is built, and the set-up named where not.
    let whole = |label: &str| {
        out.lines()
            .find(|l| l.trim_start().starts_with(label))
            .unwrap_or_else(|| panic!("no whole-process line for {label}:\n{out}"))
            .to_string()
    };
    assert!(
        out.contains("dep-pendulum as a whole process (150 s simulated"),
        "{out}"
    );
    let rapier = numbers(&whole("rapier backend"));
    assert!(
        rapier.len() == 2 && rapier.iter().all(|x| x.is_finite() && *x > 0.0),
        "{rapier:?}"
    );
    // The real-time factor is 150 s over the wall time: printed to 0.1 and 0.01 s, they agree
    // within half a unit of the factor's last digit plus the time's rounding, 150 · 0.005 / t².
    let (t, factor) = (rapier[0], rapier[1]);
    assert!(
        (factor - 150.0 / t).abs() <= 0.05 + 150.0 * 0.005 / (t * t) + 1e-9,
        "{rapier:?}"
    );
    let mujoco = whole("MuJoCo backend");
    if cfg!(feature = "mujoco") {
        let v = numbers(&mujoco);
        assert!(
            v.len() == 2 && v.iter().all(|x| x.is_finite() && *x > 0.0),
            "{mujoco}"
        );
    } else {
        assert!(
            mujoco.contains("cannot be timed") && mujoco.contains("--features mujoco"),
            "{mujoco}"
        );
    }
}

#[test]
fn an_unknown_bench_names_the_choices() {
    let (code, _, err) = run(&["bench", "gpu"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("dep, physics or som"), "{err}");
}
