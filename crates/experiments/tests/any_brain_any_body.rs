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
    // 48 body sensors, 3 motors, 6 probes (tip, pressures), the 3 inner end plates' positions
    // (what the arm draws itself from), and the time column.
    assert_eq!(rec.columns.len(), 1 + 48 + 3 + 6 + 9);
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

#[test]
fn a_frozen_readout_keeps_the_soft_arm_circling() {
    let (r, sink) = run("readout-soft-arm", &[]);
    let Report::Loop(lr) = &r else {
        panic!("readout-soft-arm is a closed loop")
    };
    assert!(lr.failure.is_none(), "{:?}", lr.failure);
    // The free run keeps the teacher's period T = 7.5 s: the spectral peak lies within one
    // frequency bin (1/100 s over the analysed window) of 1/T.
    let f = metric(&r, "free_run.dominant_frequency_hz");
    assert!((f - 1.0 / 7.5).abs() <= 0.01, "free-run frequency {f} Hz");
    // The commands follow the target wave closely and keep its amplitude A/√2 = 0.42 rms.
    let nrmse = metric(&r, "free_run.nrmse");
    assert!(nrmse < 0.1, "normalised tracking error {nrmse}");
    let rms = metric(&r, "activity.rms");
    assert!((rms - 0.6 / 2f64.sqrt()).abs() < 0.05, "command rms {rms}");
    // A wave over three chambers at 120° is a circle of the tip.
    assert!(metric(&r, "tip.circularity") > 0.8);
    // The target is recorded beside the commands.
    let rec = &sink.outcome.as_ref().unwrap().recording;
    assert!(rec.matrix("target").is_some_and(|m| m.rows == 3));
}

#[test]
fn the_developmental_agent_lifts_its_contact_constraint_in_the_loop() {
    let (r, _) = run("dev-agent-arm", &[]);
    // A trial takes at most 4 s (2 s out, 2 s back) and many are shorter: 900 s hold > 200.
    assert!(metric(&r, "trials.late") > 200.0);
    assert_eq!(
        metric(&r, "contact_enabled.early"),
        0.0,
        "the agent starts blind to touch"
    );
    assert_eq!(
        metric(&r, "contact_enabled.late"),
        1.0,
        "the growth plateau lifts it"
    );
    // After that, touching the low object makes internal fields on the driving map.
    assert!(metric(&r, "internal_driving.late") >= 1.0);
    assert!(metric(&r, "fields_medium.late") > metric(&r, "fields_medium.early"));
}

#[test]
fn a_local_linear_map_learns_to_reach_in_the_loop() {
    let (r, _) = run("llm-reach-arm", &[]);
    // The 2R arm reaches 1.8 m; untrained, a coarse move misses by tens of centimetres.
    let (early, late) = (
        metric(&r, "error_coarse.early"),
        metric(&r, "error_coarse.late"),
    );
    assert!(
        early > 0.2,
        "the untrained map already reaches to {early} m"
    );
    assert!(
        late < 0.1 * early && late < 0.08,
        "coarse error {early} → {late} m"
    );
    // The fine move, with the learned local Jacobian, does better than the coarse one.
    assert!(metric(&r, "error_fine.late") < late);
}
