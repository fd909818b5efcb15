//! MuJoCo in somalab (docs/mujoco.md): with the `mujoco` feature the flagship on the MuJoCo
//! backend shows rapier's regime, and a MuJoCo model given by its file (`body.kind = "mjcf"`)
//! runs under DEP, from the scenario's folder or a `--set` path; without it, both are refused
//! with the set-up to do.

mod support;

#[cfg(feature = "mujoco")]
use std::path::Path;

#[cfg(feature = "mujoco")]
use support::{metric, scenario};
use support::{run, tmp};

#[cfg(feature = "mujoco")]
#[test]
fn the_flagship_on_mujoco_shows_the_rapier_regime() {
    // The same arm, tendons and pendulum, its links and joints in either engine: the swing
    // and the frequency the arm settles into agree within 10 % (the integrators and joint
    // limits differ at the solvers' tolerance, which a chaotic 150 s run amplifies, not in the
    // model), and the tendons stay taut in both.
    let d = tmp("flagship");
    let on = |backend: &str| {
        scenario(
            "dep-pendulum",
            &d.join(backend),
            &[&format!("body.backend={backend}")],
        )
    };
    let (rapier, mujoco) = (on("rapier"), on("mujoco"));
    for key in [
        "pendulum.swing_amplitude_deg",
        "pendulum.frequency_hz",
        "arm.dominant_frequency_hz",
    ] {
        let (a, b) = (metric(&rapier, key), metric(&mujoco, key));
        assert!(
            a > 0.0 && (a - b).abs() < 0.1 * a,
            "{key}: rapier {a}, MuJoCo {b}"
        );
    }
    assert!(metric(&mujoco, "slack.share") < 0.02);
}

#[cfg(not(feature = "mujoco"))]
#[test]
fn without_mujoco_the_backend_names_the_set_up() {
    let d = tmp("no-backend");
    let (code, o, e) = run(&[
        "run",
        "dep-pendulum",
        "--out",
        d.join("r").to_str().unwrap(),
        "--set",
        "body.backend=mujoco",
    ]);
    assert_eq!(code, 2, "{o}\n{e}");
    assert!(
        e.contains("body.backend") && e.contains("scripts/setup-mujoco.sh"),
        "{e}"
    );
    assert!(!d.join("r").exists(), "a refused run leaves no directory");
}

fn example() -> String {
    format!(
        "{}/../../examples/mjcf/dep-two-link.toml",
        env!("CARGO_MANIFEST_DIR")
    )
}

/// The range a record's column spans after `after` seconds.
#[cfg(feature = "mujoco")]
fn span(dir: &Path, column: &str, after: f64) -> f64 {
    let mut r = csv::Reader::from_path(dir.join("record.csv")).unwrap();
    let at = r
        .headers()
        .unwrap()
        .iter()
        .position(|h| h == column)
        .unwrap();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for row in r.records() {
        let row = row.unwrap();
        if row[0].parse::<f64>().unwrap() > after {
            let v: f64 = row[at].parse().unwrap();
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    hi - lo
}

#[cfg(feature = "mujoco")]
#[test]
fn an_mjcf_model_given_by_path_runs_under_dep() {
    let d = tmp("dep");
    let run_at = |kappa: &str, sub: &str| {
        let out = d.join(sub);
        let (code, o, e) = run(&[
            "run",
            &example(),
            "--out",
            out.to_str().unwrap(),
            "--set",
            "run.duration=30",
            "--set",
            &format!("brain.kappa={kappa}"),
        ]);
        assert_eq!(code, 0, "{o}\n{e}");
        out
    };
    // Above its critical gain DEP drives the arm through commands of order one control range
    // (±1 rad at the shoulder); far below it, the arm is its damped servos and rests once the
    // push at 1 s has died away (the slow mode decays as e^(−0.5 t)).
    let driven = run_at("1.0", "driven");
    let quiet = run_at("0.05", "quiet");
    let (moving, resting) = (
        span(&driven, "shoulder", 5.0),
        span(&quiet, "shoulder", 5.0),
    );
    assert!(moving > 0.3, "the driven shoulder spans {moving} rad");
    assert!(resting < 0.1, "the quiet shoulder spans {resting} rad");
    let header = std::fs::read_to_string(driven.join("record.csv")).unwrap();
    let header = header.lines().next().unwrap();
    assert!(
        header.starts_with("t,shoulder,elbow,shoulder_servo,elbow_servo,shoulder_servo_force"),
        "{header}"
    );
    // The run directory names the model by its absolute path: its scenario runs again from
    // anywhere, to the same record.
    let copy = std::fs::read_to_string(driven.join("scenario.toml")).unwrap();
    let model = std::fs::canonicalize(format!(
        "{}/../../examples/mjcf/two-link.xml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    assert!(
        copy.contains(&format!("model = \"{}\"", model.display())),
        "{copy}"
    );
    let again = d.join("again");
    let (code, o, e) = run(&[
        "run",
        driven.join("scenario.toml").to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{o}\n{e}");
    assert_eq!(
        std::fs::read(driven.join("record.csv")).unwrap(),
        std::fs::read(again.join("record.csv")).unwrap()
    );
}

#[cfg(feature = "mujoco")]
#[test]
fn a_set_model_path_is_read_from_the_current_folder() {
    let d = tmp("set");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let scenario = d.join("s.toml");
    std::fs::write(
        &scenario,
        std::fs::read_to_string(example())
            .unwrap()
            .replace("model = \"two-link.xml\"", "model = \"elsewhere.xml\""),
    )
    .unwrap();
    let go = |model: &str| {
        support::somalab()
            .current_dir(&root)
            .args(["run", scenario.to_str().unwrap(), "--quiet", "--out"])
            .arg(d.join(model.replace('/', "_")))
            .args(["--set", "run.duration=1", "--set"])
            .arg(format!("body.model={model}"))
            .output()
            .unwrap()
    };
    let ok = go("examples/mjcf/two-link.xml");
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let missing = go("no/such/model.xml");
    assert_eq!(missing.status.code(), Some(2));
    let e = String::from_utf8_lossy(&missing.stderr);
    assert!(
        e.contains("body.model") && e.contains("no/such/model.xml"),
        "{e}"
    );
}

#[cfg(not(feature = "mujoco"))]
#[test]
fn without_mujoco_an_mjcf_body_names_the_set_up() {
    let d = tmp("none");
    let (code, o, e) = run(&["run", &example(), "--out", d.join("r").to_str().unwrap()]);
    assert_eq!(code, 2, "{o}\n{e}");
    assert!(
        e.contains("scripts/setup-mujoco.sh") && e.contains("--features mujoco"),
        "{e}"
    );
    assert!(!d.join("r").exists(), "a refused run leaves no directory");
}
