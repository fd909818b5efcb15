//! The musculoskeletal-arm experiments with objects (Der & Martius 2017, Table 1), shortened
//! for CI. dep-pendulum-released (Fig. 5): with the motors stopped, the tendon forces feel the
//! swinging weight at the pendulum's frequency and fall quiet when it is held.

mod support;
use support::*;

#[test]
fn with_the_motors_stopped_the_forces_feel_the_weight_until_it_is_held() {
    let d = tmp("dep-pendulum-released");
    let m = scenario("dep-pendulum-released", &d, &[]);
    assert_eq!(metric(&m, "motors.std"), 0.0, "the motors are stopped");
    // The pivot (the arm's tip) gives a little: the swing is slightly slower than the fixed-
    // pivot √(g/L)/2π = 0.91 Hz; the frequency resolution over 24 s is 0.04 Hz.
    let f = metric(&m, "swinging.dominant_frequency_hz");
    assert!((0.8..=0.95).contains(&f), "force frequency {f} Hz");
    let (swing, held) = (metric(&m, "swinging.std"), metric(&m, "held.std"));
    // Held, only sensor noise (1e-4 of the range, averaged) and the settling tail remain.
    assert!(swing > 100.0 * held, "swinging {swing}, held {held}");
    assert!(d.join("figures/forces.png").is_file());
}

#[test]
fn the_arm_keeps_the_hands_rhythm_after_the_handshake() {
    handshake("dep-handshake");
}

#[test]
fn a_controller_frozen_at_the_release_keeps_the_rhythm_too() {
    handshake("dep-handshake-frozen");
}

fn handshake(name: &str) {
    let m = run_scenario(name);
    // Driven, the arm's phase follows the hand's.
    assert!(metric(&m, "handshake.phase_locking") > 0.9);
    // Released, it keeps the rhythm for several periods (the paper: "continues").
    assert!(metric(&m, "handshake.periods_after_release") >= 5.0);
    let f = metric(&m, "handshake.frequency_after_release_hz");
    assert!((f - 0.8).abs() < 0.08, "after the release {f} Hz");
}

/// Runs a catalog scenario as it is into a directory of its own; returns its metrics.
fn run_scenario(name: &str) -> serde_json::Value {
    scenario(name, &tmp(name), &[])
}

#[test]
fn dep_turns_the_wheel_one_way_for_more_than_twenty_seconds() {
    for name in ["dep-wheel-frontal", "dep-wheel-parallel"] {
        let m = run_scenario(name);
        // The paper's claim (Fig. 8): after a push the wheel keeps turning in one direction.
        let s = metric(&m, "wheel.longest_one_way_rotation_s");
        assert!(s >= 20.0, "{name}: {s} s");
        // The largest local exponent is above zero (Fig. 8A: "slightly above"): the mode grows
        // tick by tick and the tanh holds it. It cannot exceed ln(κ √(2 n_m)) (R's Frobenius
        // norm with rows of Ĉ of norm κ and M = [I, −I]: 0.24 and 0.53 for these κ, 9 motors),
        // so "above zero" means the mode takes most of what the normalisation allows. The next
        // exponent lies a decade lower in |λ|.
        let (first, second) = (
            metric(&m, "lyapunov.largest_during_rotation"),
            metric(&m, "lyapunov.second_during_rotation"),
        );
        assert!(first > 0.0, "{name}: largest {first}");
        assert!(second < first - 10f64.ln(), "{name}: {first} vs {second}");
        // The rotation's sense is not stored in Ĉ: its largest eigenvalue is real, not one of a
        // complex pair (docs/dep-pendulum.md, the crank wheel).
        let share = metric(&m, "eigen.leading_complex_share_during_rotation");
        assert!(share < 0.5, "{name}: complex share {share}");
        if name == "dep-wheel-parallel" {
            // The documented outcome: after the torque hint the wheel does not go on turning
            // the other way (docs/dep-pendulum.md).
            assert_eq!(metric(&m, "wheel.reversed_by_torque"), 0.0, "{name}");
        }
    }
}

#[test]
fn a_bottle_on_the_tip_gives_a_standing_shake_with_locked_motor_pairs() {
    let mut axes = Vec::new();
    for name in ["dep-bottle-horizontal", "dep-bottle-vertical"] {
        let m = run_scenario(name);
        // DEP from C = 0 grows a mode: centimetres of tip motion, not sensor noise.
        let rms = metric(&m, "tip.rms_amplitude_m");
        assert!(rms > 0.01, "{name}: tip rms {rms} m");
        // One real eigenvalue of R dominates: a standing shake, the tip on a line and the
        // motor pairs in or against phase (the parametric plots are lines, Fig. 7C–F).
        assert!(metric(&m, "tip.principal_share") > 0.8, "{name}");
        for pair in ["y1_y3", "y6_y9"] {
            let sd = metric(&m, &format!("motor.phase_{pair}_std_deg"));
            assert!(sd < 5.0, "{name}: {pair} phase wanders by {sd}°");
        }
        let angle = metric(&m, "tip.principal_axis_angle_to_bottle_deg");
        assert!((0.0..=90.0).contains(&angle), "{name}: {angle}");
        let axis: Vec<f64> = m["tip"]["principal_axis"]["value"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        axes.push(axis);
    }
    // The two mounts pilot the arm into different shakes (Table 1), at least 20° apart.
    let dot: f64 = axes[0].iter().zip(&axes[1]).map(|(a, b)| a * b).sum();
    let between = dot.abs().min(1.0).acos().to_degrees();
    assert!(
        between > 20.0,
        "the two mounts shake the same way ({between}°)"
    );
}

#[test]
fn dep_wipes_the_table_in_its_plane() {
    let m = run_scenario("dep-wipe");
    // The brush travels centimetres over the table, and much more along it than across it.
    let (along, across) = (
        metric(&m, "tip.in_plane_rms_m"),
        metric(&m, "tip.normal_rms_m"),
    );
    assert!(along > 0.02, "in-plane rms {along} m");
    assert!(
        metric(&m, "tip.in_plane_variance_ratio") > 10.0,
        "{along} vs {across}"
    );
    assert!(
        metric(&m, "contact.share") > 0.1,
        "the brush never touches the table"
    );
}

#[test]
fn stored_wiping_controllers_come_back_as_distinct_patterns() {
    let m = run_scenario("dep-wipe-recall");
    // Two guided patterns were stored; recalled with learning off (a, b, a), each recall
    // reproduces its stored pattern and the two differ.
    assert_eq!(metric(&m, "recall.distinct_stored"), 2.0);
    assert_eq!(metric(&m, "recall.distinct_patterns"), 2.0);
    assert_eq!(metric(&m, "recall.matching_stored"), 3.0);
    let transients = m["recall"]["transient_s"]["value"]
        .as_array()
        .unwrap()
        .clone();
    assert_eq!(transients.len(), 3);
    for t in transients {
        let t = t.as_f64().unwrap();
        assert!((0.0..10.0).contains(&t), "transient {t} s");
    }
}

#[test]
fn the_vision_columns_carry_weight_and_a_new_mode_forms_after_each_camera_roll() {
    let m = run_scenario("dep-camera-rotate");
    // The vision columns (zero M columns, ×3 before normalisation) hold a large share of Ĉ.
    let share = metric(&m, "vision.weight_share");
    assert!(share > 0.3 && share < 1.0, "vision share {share}");
    // After each of the three rolls ‖ΔC‖ settles again within the phase (the paper: seconds,
    // about 15 s after the +90° roll).
    assert_eq!(metric(&m, "camera.reorganized"), 3.0);
    for t in m["camera"]["reorganize_s"]["value"].as_array().unwrap() {
        let t = t.as_f64().unwrap();
        assert!((0.0..40.0).contains(&t), "reorganisation took {t} s");
    }
}

#[test]
fn a_frozen_controller_follows_a_dummy_on_the_learned_path_only() {
    let d = tmp("dep-dummy-fist");
    let m = scenario("dep-dummy-fist", &d, &[]);
    let learned = metric(&m, "dummy.follow_learned_path");
    let unrelated = metric(&m, "dummy.follow_unrelated_path");
    assert!(learned > 0.9, "learned path: {learned}");
    assert!(
        unrelated < learned - 0.2,
        "unrelated {unrelated} vs learned {learned}"
    );
    let reversed = metric(&m, "dummy.follow_reversed_path");
    assert!((0.0..=1.0).contains(&reversed));
    // The record reads back: `report` recomputes the same metrics from it.
    let (code, _, err) = run(&["report", d.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let again: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(metric(&again, "dummy.follow_learned_path"), learned);
}

#[test]
fn fig4_protocol_keeps_the_rhythm_frozen_and_the_hold_stops_it() {
    let m = run_scenario("dep-handshake-protocol");
    assert!(metric(&m, "handshake.phase_locking") > 0.9);
    // Frozen and released, the arm keeps the rhythm until the hold comes 4.5 s later.
    assert!(metric(&m, "handshake.periods_after_release") >= 3.0);
    let (released, held) = (metric(&m, "released.std"), metric(&m, "held.std"));
    assert!(held < 0.1 * released, "held {held}, released {released}");
    // After the push the rhythm returns (smaller) at the hand's frequency; the resolution over
    // 20 s is 0.05 Hz.
    let f = metric(&m, "after_push.dominant_frequency_hz");
    assert!((f - 0.8).abs() < 0.08, "{f} Hz");
    assert!(metric(&m, "after_push.std") > held);
}

/// The wheel's mean speed between `a` and `b` seconds, from a run's record.csv.
fn wheel_speed_between(dir: &std::path::Path, a: f64, b: f64) -> f64 {
    let text = std::fs::read_to_string(dir.join("record.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (t, w) = (col("t"), col("wheel_speed"));
    let v: Vec<f64> = lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|r| (a..b).contains(&r[t].parse::<f64>().unwrap()))
        .map(|r| r[w].parse().unwrap())
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn a_hand_on_the_wheel_turns_it_the_other_way_while_it_holds() {
    // examples/wheel/hand-plus.toml: at its seed the wheel turns − (about −3.5 rad/s) when a
    // hand takes it at 60 s and turns it at +5.7 rad/s with a gain of 1 N·m·s/rad.
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/wheel/hand-plus.toml"
    );
    let d = tmp("wheel-hand");
    scenario(file, &d, &["run.duration=75"]);
    let before = wheel_speed_between(&d, 50.0, 60.0);
    assert!(before < -1.0, "before the hand: {before} rad/s");
    // The wheel lags the hand by the axle's load over the gain: under 0.5 N·m (the crank
    // spring's pull from the arm, a few newtons at 8 cm) over 1 N·m·s/rad.
    let held = wheel_speed_between(&d, 70.0, 75.0);
    assert!((held - 5.7).abs() < 0.5, "with the hand: {held} rad/s");
}

#[test]
fn the_handshake_analysis_follows_the_hands_frequency() {
    // A 0.9 Hz hand on the bare arm: the tip follows it mechanically, so its phase locks to
    // the hand's 0.9 Hz (the analysis takes the body's hand_frequency), and against the
    // scenario's 0.8 Hz it would drift by 2π every 10 s and average out.
    let d = tmp("handshake-0.9");
    let m = scenario(
        "dep-handshake",
        &d,
        &[
            "body.object=none",
            "body.hand_frequency=0.9",
            "brain.kappa=0.2",
            "run.duration=70",
        ],
    );
    let plv = metric(&m, "handshake.phase_locking");
    assert!(plv > 0.9, "locking to the 0.9 Hz hand: {plv}");
}
