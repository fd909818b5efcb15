//! Any brain on any body, through the library: DEP drives the soft arm and the developmental
//! arm (catalog scenarios `dep-soft-arm` and `dep-dev-arm`, shortened), recorded in memory.

use somalab_core::{MemorySink, Quiet};
use somalab_experiments::{catalog, scenario::Scenario, Report};

fn run(name: &str, sets: &[&str]) -> (Report, MemorySink) {
    let (text, file) = catalog::load(name).unwrap();
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let sc = Scenario::parse(&text, &file, &sets).unwrap();
    let mut sink = MemorySink::default();
    let report = somalab_experiments::run(&sc, &mut sink, &mut Quiet).unwrap();
    (report, sink)
}

fn metric(r: &Report, key: &str) -> f64 {
    r.metrics()
        .get(key)
        .unwrap_or_else(|| panic!("metric {key} missing"))
}

#[test]
fn dep_self_excites_the_soft_arm_from_c_zero() {
    let (r, sink) = run("dep-soft-arm", &["run.duration=120"]);
    let Report::Loop(lr) = &r else {
        panic!("dep-soft-arm is a closed loop")
    };
    assert!(lr.failure.is_none(), "{:?}", lr.failure);
    let rec = &sink.outcome.as_ref().unwrap().recording;
    // 48 body sensors, 3 motors, 6 probes, and the time column.
    assert_eq!(rec.columns.len(), 1 + 48 + 3 + 6);
    // C starts at 0: the first commands are zero, and the push sets the arm going.
    let y0 = rec.column("y0").unwrap();
    assert_eq!(y0[0], 0.0);
    assert!(metric(&r, "activity.rms") > 0.1, "the motors stay quiet");
    // Commands live in [−1, 1]; the pressures they set, in [p_min, p_max] = [1, 3] bar.
    let p = rec.column("p1").unwrap();
    assert!(p.iter().all(|v| (1.0..=3.0).contains(v)));
    assert!(metric(&r, "tip.major") > 0.01, "the tip does not move");
    for f in [
        "motors_and_tip",
        "tip_from_above",
        "eigen_cumulative",
        "c_snapshots",
    ] {
        assert!(sink.figures.contains_key(f), "figure {f} missing");
    }
    // One seed, one result.
    let (again, _) = run("dep-soft-arm", &["run.duration=120"]);
    assert_eq!(r.metrics(), again.metrics());
}

#[test]
fn dep_drives_the_developmental_arm_between_its_stops() {
    let (r, sink) = run("dep-dev-arm", &["run.duration=60"]);
    let rec = &sink.outcome.as_ref().unwrap().recording;
    assert_eq!(
        rec.indexed_columns("x").len() + rec.indexed_columns("y").len(),
        4
    );
    // The joint angles (probes, free of the loop's sensor noise) never pass the end stops
    // at 0 and 90°.
    for q in ["q1", "q2"] {
        let q = rec.column(q).unwrap();
        let lim = std::f64::consts::FRAC_PI_2;
        assert!(q.iter().all(|v| (0.0..=lim + 1e-12).contains(v)));
    }
    assert!(metric(&r, "activity.rms") > 0.1, "DEP left the arm at rest");
    // The hand moves over the table: its path spans centimetres (the arm is 2 × 20 cm).
    let major = metric(&r, "hand.major");
    assert!(
        (1.0..40.0).contains(&major),
        "hand path semi-axis {major} cm"
    );
}
