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
}

#[test]
fn an_unknown_bench_names_the_choices() {
    let (code, _, err) = run(&["bench", "gpu"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("dep, physics or som"), "{err}");
}
