//! `somalab bench physics`: each body's cost per control period, and the flagship body's against
//! MuJoCo on the same model (scripts/mjcf/arm_pendulum.xml), timed in the same run when the
//! Python of [`super::python`] has `mujoco`.

use std::collections::BTreeMap;

use somalab_core::Value;
use somalab_experiments::kinds;

use super::{median, python, python_json, time_per_iter, PYTHON_HINT};

const MUJOCO_BENCH: &str = include_str!("../../../../scripts/mujoco_arm_bench.py");
const ARM_MJCF: &str = include_str!("../../../../scripts/mjcf/arm_pendulum.xml");

/// The bodies timed: kind, object (muscle arm; `+2it`: with 2 solver iterations instead of
/// 4; `+mujoco`: on the MuJoCo backend, in a build with the `mujoco` feature), control rate of
/// their catalog scenarios.
const BODIES: &[(&str, &str, f64)] = &[
    ("muscle_arm", "pendulum", 100.0),
    ("muscle_arm", "pendulum+mujoco", 100.0),
    ("muscle_arm", "pendulum+2it", 100.0),
    ("muscle_arm", "none", 100.0),
    ("muscle_arm", "bottle_vertical", 100.0),
    ("muscle_arm", "wheel_frontal", 100.0),
    ("soft_arm", "", 10.0),
    ("dev_arm", "", 100.0),
    ("kinematic_arm", "", 50.0),
    ("oscillators", "", 100.0),
];

/// Median seconds per control period of one body under the anchor's commands: a slow sine on
/// every motor, `y_i = 0.05 sin(2π · 0.5 Hz · t + 2π i / n)` (for the muscle arm, 0.05 of the
/// 0.03 m stroke, as scripts/mujoco_arm_bench.py drives MuJoCo's).
fn body_period(kind: &str, object: &str, hz: f64, reps: usize) -> Result<f64, String> {
    let mut given = BTreeMap::new();
    let (object, iterations) = match object.split_once("+2it") {
        Some((o, _)) => (o, Some(2)),
        None => (object, None),
    };
    let (object, backend) = match object.split_once("+mujoco") {
        Some((o, _)) => (o, "mujoco"),
        None => (object, "rapier"),
    };
    if kind == "muscle_arm" {
        given.insert("backend".to_string(), Value::Text(backend.into()));
    }
    if !object.is_empty() {
        given.insert("object".to_string(), Value::Text(object.into()));
    }
    if let Some(n) = iterations {
        given.insert("solver_iterations".to_string(), Value::Num(n as f64));
    }
    period_of(kind, &given, hz, reps)
}

/// Median seconds per control period of body `kind` built from `given`, under the sine commands
/// of [`body_period`].
fn period_of(
    kind: &str,
    given: &BTreeMap<String, Value>,
    hz: f64,
    reps: usize,
) -> Result<f64, String> {
    let mut body = kinds::body(kind)
        .and_then(|k| k.build(given, 1))
        .map_err(|e| e.to_string())?;
    let n = body.motors().len();
    let dt = 1.0 / hz;
    let mut k = 0usize;
    let mut y = vec![0.0; n];
    let mut failure = None;
    let iters = if hz <= 10.0 { 20 } else { 200 };
    let t = time_per_iter(reps, iters, || {
        let t = k as f64 * dt;
        for (i, v) in y.iter_mut().enumerate() {
            let phase = std::f64::consts::TAU * i as f64 / n as f64;
            *v = 0.05 * (std::f64::consts::TAU * 0.5 * t + phase).sin();
        }
        body.set_motors(&y);
        if let Err(e) = body.step(dt) {
            failure.get_or_insert(e.to_string());
        }
        k += 1;
    });
    match failure {
        Some(e) => Err(format!("the body failed: {e}")),
        None => Ok(t),
    }
}

/// The cost of a body against its size: the soft arm against its segments (three generalised
/// coordinates each), the mass–spring network against its point masses.
fn scaling(reps: usize) {
    println!("\nbody cost against its size, per control period:");
    let cases: [(&str, &str, &[i64], f64); 2] = [
        ("soft_arm", "segments", &[1, 2, 4, 8], 10.0),
        ("mass_spring", "nodes", &[20, 40, 80, 160, 320], 100.0),
    ];
    for (kind, key, sizes, hz) in cases {
        let mut row = format!("  {:22} {key:>10}", format!("{kind} at {hz} Hz"));
        let mut times = format!("  {:22} {:>10}", "", "per period");
        for &n in sizes {
            let mut given = BTreeMap::new();
            given.insert(key.to_string(), Value::Num(n as f64));
            row.push_str(&format!(" {n:>10}"));
            match period_of(kind, &given, hz, reps) {
                Ok(t) => times.push_str(&format!(" {:>7} µs", three_figures(t * 1e6))),
                Err(e) => times.push_str(&format!(" (cannot be timed: {e})")),
            }
        }
        println!("{row}\n{times}");
    }
}

/// The flagship's simulated time, s (its catalog `run.duration`).
const FLAGSHIP_SECONDS: f64 = 150.0;

/// Median wall seconds of `somalab run dep-pendulum` on `backend` as a whole process: start-up,
/// the 150 s closed loop, the recording, the analyses and the figures.
fn flagship_process(backend: &str, reps: usize) -> Result<f64, String> {
    let exe = std::env::current_exe().map_err(|e| format!("cannot find this program: {e}"))?;
    let mut samples = Vec::new();
    for r in 0..reps {
        let dir = std::env::temp_dir().join(format!(
            "somalab-{}-flagship-{backend}-{r}",
            std::process::id()
        ));
        let start = std::time::Instant::now();
        let out = std::process::Command::new(&exe)
            .args(["run", "dep-pendulum", "--quiet", "--out"])
            .arg(&dir)
            .args(["--set", &format!("body.backend={backend}")])
            .output()
            .map_err(|e| format!("cannot start {}: {e}", exe.display()))?;
        let took = start.elapsed().as_secs_f64();
        // Only this function wrote there.
        let _ = std::fs::remove_dir_all(&dir);
        if !out.status.success() {
            let err = String::from_utf8_lossy(&out.stderr);
            return Err(err.trim().lines().last().unwrap_or("it failed").to_string());
        }
        samples.push(took);
    }
    Ok(median(samples))
}

/// MuJoCo's median seconds per 10 ms period of the same arm, and its version.
fn mujoco_period(reps: usize) -> Result<(f64, String), String> {
    let model = std::env::temp_dir().join(format!("somalab-{}-arm.xml", std::process::id()));
    std::fs::write(&model, ARM_MJCF).map_err(|e| format!("cannot write the model: {e}"))?;
    let args = vec![
        "--model".to_string(),
        model.display().to_string(),
        "--runs".into(),
        reps.to_string(),
        "--seconds".into(),
        "20".into(),
    ];
    let v = python_json("mujoco_arm_bench.py", MUJOCO_BENCH, &args);
    let _ = std::fs::remove_file(&model);
    let v = v?;
    let t = v["per_period_s"]
        .as_f64()
        .ok_or("no per_period_s in its answer")?;
    Ok((t, v["mujoco"].as_str().unwrap_or("?").to_string()))
}

/// `v` with at least three significant figures and one decimal, so that a body cheaper than
/// 0.05 µs per period does not print as 0.
fn three_figures(v: f64) -> String {
    let decimals = if v > 0.0 && v.is_finite() {
        (2 - v.log10().floor() as i64).clamp(1, 12) as usize
    } else {
        1
    };
    format!("{v:.decimals$}")
}

/// Runs the physics benchmarks and prints a table.
pub fn physics(reps: usize) {
    println!(
        "somalab bench physics: median of {reps} repetitions, per control period of each body\n"
    );
    println!(
        "{:42} {:>8} {:>14} {:>16}",
        "body", "rate", "per period", "real-time factor"
    );
    let (mut arm, mut arm_mujoco) = (None, None);
    for &(kind, object, hz) in BODIES {
        let name = format!(
            "{kind} {}",
            object
                .replace("+2it", ", solver_iterations 2")
                .replace("+mujoco", ", MuJoCo backend")
        )
        .trim()
        .to_string();
        match body_period(kind, object, hz, reps) {
            Ok(t) => {
                println!(
                    "{name:42} {:>5.0} Hz {:>11} µs {:>15.1}×",
                    hz,
                    three_figures(t * 1e6),
                    1.0 / (hz * t)
                );
                match (kind, object) {
                    ("muscle_arm", "pendulum") => arm = Some(t),
                    ("muscle_arm", "pendulum+mujoco") => arm_mujoco = Some(t),
                    _ => {}
                }
            }
            Err(e) => println!("{name:42} cannot be timed: {e}"),
        }
    }
    scaling(reps);
    let runs = reps.clamp(1, 3);
    println!(
        "\ndep-pendulum as a whole process ({FLAGSHIP_SECONDS} s simulated; recording, analyses \
         and figures included), median of {runs}:"
    );
    for (backend, label) in [("rapier", "rapier backend"), ("mujoco", "MuJoCo backend")] {
        match flagship_process(backend, runs) {
            Ok(t) => println!(
                "  {label:15} {t:6.2} s  {:6.1}× real time",
                FLAGSHIP_SECONDS / t
            ),
            Err(e) => println!("  {label:15} cannot be timed: {e}"),
        }
    }
    println!();
    match (arm, mujoco_period(reps)) {
        (Some(ours), Ok((theirs, version))) => {
            println!(
                "muscle arm with pendulum against MuJoCo {version} on the same body \
                 (scripts/mjcf/arm_pendulum.xml, 10 × 1 ms steps per period, Python loop at 100 Hz):\n  \
                 somalab {:.1} µs, MuJoCo {:.1} µs, ratio somalab / MuJoCo = {:.2}",
                ours * 1e6,
                theirs * 1e6,
                ours / theirs
            );
            if let Some(m) = arm_mujoco {
                println!(
                    "  somalab on its MuJoCo backend (body.backend = \"mujoco\": links and \
                     joints in MuJoCo, tendons, motors and pendulum drive in somalab) {:.1} µs, \
                     ratio somalab (MuJoCo backend) / MuJoCo = {:.2}",
                    m * 1e6,
                    m / theirs
                );
            }
        }
        (None, _) => println!("MuJoCo comparison skipped: the muscle arm could not be timed"),
        (_, Err(why)) => println!(
            "MuJoCo comparison SKIPPED: {why} ({PYTHON_HINT}, with `pip install mujoco numpy`; now `{}`)",
            python()
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::three_figures;

    #[test]
    fn small_periods_keep_three_figures() {
        assert_eq!(three_figures(0.0481), "0.0481");
        assert_eq!(three_figures(2.346), "2.35");
        assert_eq!(three_figures(281.4), "281.4");
        assert_eq!(three_figures(0.0), "0.0");
    }
}
