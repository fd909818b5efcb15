//! `run.sensor_noise` changes during a run: from the event's tick on, the brain sees the body's
//! sensors with the new noise (none at 0); other run settings, and bad values, are refused
//! when the scenario is read.

use somalab_core::{MemorySink, Quiet};
use somalab_experiments::scenario::Scenario;
use somalab_experiments::Report;

const BASE: &str = "[scenario]\nname = \"n\"\n[run]\nduration = 2.0\ncontrol_hz = 50.0\n\
                    sensor_noise = 0.01\n[body]\nkind = \"oscillators\"\n[brain]\nkind = \"dep\"\n";

fn event(key: &str, value: &str) -> String {
    format!("{BASE}[[event]]\nat = 1.0\naction = \"set\"\nkey = \"{key}\"\nvalue = {value}\n")
}

#[test]
fn the_noise_the_brain_sees_changes_at_the_event() {
    let sc = Scenario::parse(&event("run.sensor_noise", "0.0"), "n.toml", &[]).unwrap();
    let mut sink = MemorySink::default();
    let Report::Loop(lr) = somalab_experiments::run(&sc, &mut sink, &mut Quiet).unwrap() else {
        panic!("a closed loop")
    };
    assert!(lr.failure.is_none());
    let outcome = sink.outcome.as_ref().unwrap();
    assert!(outcome
        .events
        .iter()
        .any(|e| e.what == "set" && e.detail == "run.sensor_noise = 0"));
    let rec = &outcome.recording;
    let (t, x, q) = (
        rec.column("t").unwrap(),
        rec.column("x0").unwrap(),
        rec.column("q0").unwrap(),
    );
    // The sensor is the probe q plus the noise: σ = 0.01 before 1 s, nothing after.
    let mut before = Vec::new();
    for k in 0..t.len() {
        let d = x[k] - q[k];
        if t[k] < 1.0 - 1e-9 {
            before.push(d);
        } else {
            assert_eq!(d, 0.0, "noise after the event at t = {}", t[k]);
        }
    }
    let sd = (before.iter().map(|d| d * d).sum::<f64>() / before.len() as f64).sqrt();
    // 50 samples of N(0, 0.01²): the sample σ lies within ±30 % with probability > 0.99.
    assert!((sd - 0.01).abs() < 0.003, "σ before the event: {sd}");
}

#[test]
fn only_the_noise_may_change_and_only_to_a_noise() {
    let e = Scenario::parse(&event("run.duration", "3.0"), "n.toml", &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("run.duration") && e.contains("run.sensor_noise"),
        "{e}"
    );
    let e = Scenario::parse(&event("run.sensor_noise", "-1.0"), "n.toml", &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("sensor_noise") && e.contains("-1"), "{e}");
}
