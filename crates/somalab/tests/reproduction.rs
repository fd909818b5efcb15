//! Paper-level claims, with tolerances from the analysis in docs/model/dep.md §9 and docs/model/muscle-arm.md §7.

use std::path::PathBuf;

use somalab::run::{run, RunOptions};
use somalab_core::Metrics;
use somalab_experiments::catalog;
use somalab_experiments::scenario::Scenario;

fn metrics(name: &str, sets: &[&str]) -> Metrics {
    let (text, file) = catalog::load(name).unwrap();
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let sc = Scenario::parse(&text, &file, &sets).unwrap();
    let tag: String = sets
        .join("_")
        .chars()
        .filter(|c| c.is_ascii_alphanumeric())
        .collect();
    let out =
        std::env::temp_dir().join(format!("somalab-repro-{}-{name}-{tag}", std::process::id()));
    let opts = RunOptions {
        out: Some(PathBuf::from(&out)),
        progress: false,
        quiet: true,
    };
    let s = run(&sc, &opts, "test").unwrap();
    assert!(s.complete, "{name}: {:?}", s.failure);
    let _ = std::fs::remove_dir_all(out);
    s.metrics
}

fn get(m: &Metrics, k: &str) -> f64 {
    m.get(k).unwrap_or_else(|| panic!("metric {k} missing"))
}

/// docs/model/dep.md §9.2 R1: rest well below κ_c = 0.315.
#[test]
fn oscillators_rest_below_threshold() {
    let m = metrics("dep-oscillators", &["brain.kappa=0.2"]);
    assert!(
        get(&m, "activity.rms") < 1e-3,
        "y_rms {}",
        get(&m, "activity.rms")
    );
}

/// docs/model/dep.md §9.2 R1 pass criteria at κ = 0.5 and 1.0: f within ±3 % of 0.985 Hz, |Δφ| = 90° ± 5°,
/// |λ_max|/κ ∈ [0.97, 1.03], |arg λ| = 2π f θ Δt ± 2° (θ Δt = 0.25 s).
#[test]
fn oscillators_circular_mode_above_threshold() {
    for kappa in [0.5, 1.0] {
        let m = metrics("dep-oscillators", &[&format!("brain.kappa={kappa}")]);
        let f = get(&m, "osc.dominant_frequency_hz");
        assert!((f / 0.985 - 1.0).abs() < 0.03, "κ {kappa}: f {f}");
        let dphi = get(&m, "phase.difference_deg").abs();
        assert!((dphi - 90.0).abs() < 5.0, "κ {kappa}: Δφ {dphi}");
        let lam = get(&m, "eigen.max_modulus") / kappa;
        assert!((0.97..=1.03).contains(&lam), "κ {kappa}: |λ|/κ {lam}");
        let arg = get(&m, "eigen.max_arg_deg");
        let expect = 360.0 * f * 0.25;
        assert!(
            (arg - expect).abs() < 2.0,
            "κ {kappa}: arg {arg} vs {expect}"
        );
        assert!(get(&m, "eigen.dominant_pair_share") > 0.99);
    }
}

/// docs/model/dep.md §9.4 R2: with delay copies the mode is a standing one at 0.738 Hz (rest at κ = 0.3,
/// below the measured threshold 0.38–0.40), with a real leading eigenvalue.
#[test]
fn delay_copies_select_a_standing_mode() {
    let rest = metrics("dep-delay-oscillators", &["brain.kappa=0.3"]);
    assert!(get(&rest, "activity.rms") < 1e-3);
    let m = metrics("dep-delay-oscillators", &[]);
    let f = get(&m, "osc.dominant_frequency_hz");
    assert!((f / 0.738 - 1.0).abs() < 0.03, "f {f}");
    let dphi = get(&m, "phase.difference_deg").abs();
    assert!(
        dphi < 5.0 || (dphi - 180.0).abs() < 5.0,
        "standing: Δφ {dphi}"
    );
    assert_eq!(get(&m, "eigen.leading_complex_share"), 0.0);
}

/// The planar variant (paper §3.2, Figs. 5–6, with the paper's 0.5 s delay): the pendulum
/// pilots the arm into a self-excited swing at the pendulum's frequency. Thresholds: an
/// amplitude above 5°, the arm's dominant frequency within 20 % of √(g/L)/2π (a 30° swing on a
/// compliant arm runs ≈ 11 % slow), a steady force–motor lag (std below two control ticks),
/// taut tendons, and one dominant mode of R. The mode is a standing (planar) swing, so its leading eigenvalue is
/// real (docs/model/dep.md §9.4); see docs/dep-pendulum.md.
#[test]
fn the_planar_variant_locks_to_the_pendulum() {
    let m = metrics("dep-pendulum-planar", &[]);
    let amp = get(&m, "pendulum.swing_amplitude_deg");
    assert!(amp > 5.0 && amp < 60.0, "amplitude {amp}");
    let f = get(&m, "arm.dominant_frequency_hz");
    let f0 = get(&m, "pendulum.natural_frequency_hz");
    assert!((f / f0 - 1.0).abs() < 0.2, "arm {f} Hz vs pendulum {f0} Hz");
    assert!(
        get(&m, "lag.force_motor_std_s") < 0.02,
        "lag std {}",
        get(&m, "lag.force_motor_std_s")
    );
    assert!(get(&m, "slack.share") < 0.01);
    assert!(
        get(&m, "eigen.leading_share") > 0.5,
        "leading share {}",
        get(&m, "eigen.leading_share")
    );
}

/// The flagship: the paper's circular mode (§3.2: "an attached pendulum pilots the arm into a
/// circular motion") on every seed 1–5, with dep-pendulum's delay of 0.45 s. The thresholds:
/// the bob's path from above rounder than 0.6 (minor over major semi-axis) both over the last
/// 30 s and orbit by orbit (a precessing thin ellipse fills out the first, not the second), one
/// complex pair carrying over half of R's |Im λ| (a rotation stored in Ĉ), taut tendons (under
/// 2 % slack tendon-ticks), a moderate swing (10°–60°), the arm within 20 % of √(g/L)/2π, and
/// a steady force–motor lag (std below two control ticks).
#[test]
fn pendulum_pilots_the_arm_into_a_circle_on_every_seed() {
    let runs: Vec<(u64, Metrics)> = std::thread::scope(|s| {
        let handles: Vec<_> = (1..=5u64)
            .map(|seed| {
                s.spawn(move || {
                    let set = format!("run.seed={seed}");
                    (seed, metrics("dep-pendulum", &[set.as_str()]))
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (seed, m) in &runs {
        let circ = get(m, "pendulum.circularity");
        assert!(circ > 0.6, "seed {seed}: circularity {circ}");
        let orbit = get(m, "pendulum.orbit_circularity");
        assert!(orbit > 0.6, "seed {seed}: each orbit's circularity {orbit}");
        let lag = get(m, "lag.force_motor_std_s");
        assert!(lag < 0.02, "seed {seed}: lag std {lag} s");
        let pair = get(m, "eigen.dominant_pair_share");
        assert!(pair > 0.5, "seed {seed}: pair share {pair}");
        let slack = get(m, "slack.share");
        assert!(slack < 0.02, "seed {seed}: slack {slack}");
        let swing = get(m, "pendulum.swing_amplitude_deg");
        assert!(
            (10.0..=60.0).contains(&swing),
            "seed {seed}: swing {swing}°"
        );
        let (f, f0) = (
            get(m, "arm.dominant_frequency_hz"),
            get(m, "pendulum.natural_frequency_hz"),
        );
        assert!(
            (f / f0 - 1.0).abs() < 0.2,
            "seed {seed}: arm {f} Hz vs {f0} Hz"
        );
    }
}

/// Piloting proper: the emergent frequency follows the string (docs/model/muscle-arm.md §8: 0.3 m against
/// 0.5 m, nominal 0.91 and 0.70 Hz). The planar variant, whose 0.5 s delay is not tuned to the
/// string; the flagship's 0.34 s is, and a 0.5 m string does not follow it (docs/dep-pendulum.md).
#[test]
fn frequency_follows_the_string() {
    let short = get(
        &metrics("dep-pendulum-planar", &["run.duration=120"]),
        "arm.dominant_frequency_hz",
    );
    let long_m = metrics(
        "dep-pendulum-planar",
        &["run.duration=120", "body.pendulum_length=0.5"],
    );
    let long = get(&long_m, "arm.dominant_frequency_hz");
    let f0 = get(&long_m, "pendulum.natural_frequency_hz");
    assert!((long / f0 - 1.0).abs() < 0.1, "0.5 m: {long} Hz vs {f0}");
    assert!(get(&long_m, "pendulum.swing_amplitude_deg") > 5.0);
    assert!(
        long < 0.9 * short,
        "0.5 m {long} Hz should be well below 0.3 m {short} Hz"
    );
}

/// κ well below critical: the push dies away and the arm stays at rest.
#[test]
fn rest_below_critical_gain() {
    let m = metrics("dep-rest", &[]);
    assert!(
        get(&m, "activity.rms") < 0.01,
        "y_rms {}",
        get(&m, "activity.rms")
    );
    assert!(
        get(&m, "pendulum.swing_amplitude_deg") < 2.0,
        "{}",
        get(&m, "pendulum.swing_amplitude_deg")
    );
}

/// Store, lower κ below threshold (the mode dies), then recall the stored Ĉ with learning
/// frozen: the same circular mode comes back (docs/model/dep.md §9.8, "frozen recall").
#[test]
fn store_and_frozen_recall_restore_the_mode() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/recall.toml"
    ))
    .unwrap();
    let sc = Scenario::parse(&text, "recall.toml", &[]).unwrap();
    let out = std::env::temp_dir().join(format!("somalab-recall-{}", std::process::id()));
    let s = run(
        &sc,
        &RunOptions {
            out: Some(out.clone()),
            progress: false,
            quiet: true,
        },
        "test",
    )
    .unwrap();
    let rec = somalab::csvio::read_record(
        &std::fs::read_to_string(out.join("record.csv")).unwrap(),
        "record.csv",
    )
    .unwrap();
    let y0 = |a: f64, b: f64| {
        let w = rec.window(a, b);
        let y = w.column("y0").unwrap();
        (y.iter().map(|v| v * v).sum::<f64>() / y.len() as f64).sqrt()
    };
    assert!(y0(40.0, 60.0) > 0.5, "mode before the store");
    assert!(y0(100.0, 120.0) < 1e-3, "rest after lowering κ");
    assert!(y0(170.0, 200.0) > 0.5, "mode after the recall");
    let dphi = s.metrics.get("phase.difference_deg").unwrap();
    assert!((dphi.abs() - 90.0).abs() < 5.0, "{dphi}");
    assert!(out.join("snapshots/circle.json").exists());
    let _ = std::fs::remove_dir_all(out);
}

/// Review §5.2 (Walter 1996): PSOM IK of the PUMA wrist, mean deviation within a factor of 1.5 of
/// 17 / 2.4 / 0.11 mm at 3³ / 4³ / 5³ support nodes (the acceptance band).
#[test]
fn psom_ik_matches_the_review_table() {
    let m = metrics("som-ik-psom", &[]);
    for g in ["3x3x3", "4x4x4", "5x5x5"] {
        let ours = get(&m, &format!("psom.mean_error_mm.{g}"));
        let paper = get(&m, &format!("paper.psom.mean_error_mm.{g}"));
        assert!(
            ours / paper < 1.5 && paper / ours < 1.5,
            "{g}: {ours} mm vs {paper} mm"
        );
    }
}

/// Zero-order VQTAM IK: the error falls with map size, and matches MiniSom-trained maps of the
/// same arm (docs/model/som.md §7: 6.3 / 3.0 / 2.0 % of reach) within ±25 % (seed-to-seed spread ≈ 3 %).
#[test]
fn vqtam_ik_error_falls_with_map_size() {
    let m = metrics("som-ik-vqtam", &["task.updates_per_node=40"]);
    let e: Vec<f64> = ["5x5", "10x10", "20x20", "30x30"]
        .iter()
        .map(|k| get(&m, &format!("vqtam.error_pct_reach.{k}")))
        .collect();
    assert!(e.windows(2).all(|w| w[1] < w[0]), "{e:?}");
    for (k, ours) in [("10x10", e[1]), ("20x20", e[2]), ("30x30", e[3])] {
        let reference = get(&m, &format!("reference.minisom.error_pct_reach.{k}"));
        assert!(
            (ours / reference - 1.0).abs() < 0.25,
            "{k}: {ours} % vs {reference} %"
        );
    }
}

/// Path planning on a learned map (docs/model/som.md §2.10): diffusion finds a shortest open path around
/// the obstacle; both detours are longer than the blocked straight line.
#[test]
fn planners_go_around_the_obstacle() {
    let m = metrics("som-path", &[]);
    assert_eq!(get(&m, "path.found.diffusion"), 1.0);
    assert_eq!(
        get(&m, "path.hops.diffusion"),
        get(&m, "path.shortest_hops")
    );
    assert!(get(&m, "path.length_ratio.diffusion") > 1.0);
    if get(&m, "path.found.greedy") == 1.0 {
        assert!(get(&m, "path.length_ratio.greedy") > 1.0);
    }
    // SO-BoS/VITE executes the diffusion path with a learned forward map: the hand stays clear
    // of the obstacle and ends near the goal (the forward map's accuracy, ≈ 1 %, bounds it).
    assert!(get(&m, "path.vite_clearance") > 0.0);
    assert!(
        get(&m, "path.vite_final_error") < 0.05,
        "{}",
        get(&m, "path.vite_final_error")
    );
}

/// Visuomotor learning reaches sub-percent error, and repeated corrective moves cut it further
/// (review row #5: 12 % → 0.3 %; here the camera noise sets the floor).
#[test]
fn servo_reaches_and_repeated_practice_helps() {
    let m = metrics("som-servo-repeat", &[]);
    let (one, rep) = (
        get(&m, "servo.error_pct_one_shot"),
        get(&m, "servo.error_pct_repeated"),
    );
    assert!(one < 1.0, "one-shot {one} % of reach");
    assert!(rep < one / 4.0, "repeated {rep} % vs one-shot {one} %");
}

/// After a 10 % elongation the error jumps and then recovers, with a constant rate and with
/// Arras annealing (review rows #15–#17).
#[test]
fn adaptation_recovers_after_elongation() {
    let m = metrics("som-adapt", &[]);
    for v in ["constant", "arras"] {
        let before = get(&m, &format!("adapt.error_before.{v}"));
        let jump = get(&m, &format!("adapt.error_after_elongation.{v}"));
        let rec = get(&m, &format!("adapt.error_recovered.{v}"));
        assert!(jump > 5.0 * before, "{v}: {before} → {jump}");
        assert!(rec < 0.25 * jump, "{v}: recovered {rec} of {jump}");
    }
}

/// A redundant 5R arm follows the line to the review's order of accuracy (0.0004 length units
/// after 6000 steps; seeds 1–5 gave 0.0000–0.0009 here), with joint changes between neighbouring
/// points of the line that stay small (no jumps between solution branches).
#[test]
fn redundancy_is_resolved_smoothly() {
    let m = metrics("som-redundant", &[]);
    assert!(
        get(&m, "redundant.error_after_6000") < 0.002,
        "{}",
        get(&m, "redundant.error_after_6000")
    );
    assert!(
        get(&m, "redundant.max_joint_step_rad") < 0.3,
        "{}",
        get(&m, "redundant.max_joint_step_rad")
    );
}

/// Torque pulses (docs/model/som.md §2.9): the relative response error on held-out configurations falls
/// from ≈ 1 (an uninformed guess) to below 15 % (the residual is the map's discretisation).
#[test]
fn torque_pulses_are_learned() {
    let m = metrics("som-dynamics", &[]);
    let (before, after) = (
        get(&m, "dynamics.response_error_before"),
        get(&m, "dynamics.response_error_after"),
    );
    assert!(after < 0.15 && after < before / 5.0, "{before} → {after}");
}

/// Contact states from the wrist wrench (docs/model/som.md §2.11): most held-out samples get their state,
/// and the unseen side-obstacle state is flagged while known states rarely are. Surface and
/// bottom contacts give nearly the same wrench, which bounds the accuracy (docs/som-robots.md).
#[test]
fn contact_states_are_recognised_and_the_unknown_flagged() {
    let m = metrics("som-contact", &[]);
    assert!(
        get(&m, "contact.accuracy") > 0.75,
        "{}",
        get(&m, "contact.accuracy")
    );
    assert_eq!(get(&m, "contact.unknown_detected"), 1.0);
    assert!(get(&m, "contact.false_alarm_rate") < 0.05);
}

/// Visual servoing with two cameras reaches sub-percent-of-workspace error after a few
/// corrective moves (seeds 1–4 gave 0.56–0.79 %; the depth resolution of a 12° stereo pair
/// with whole-pixel images sets the floor).
#[test]
fn stereo_servoing_reaches_sub_percent_error() {
    let m = metrics("som-servo-llm", &[]);
    let (fin, coarse) = (
        get(&m, "servo.final_error_pct_workspace"),
        get(&m, "servo.coarse_error_pct_workspace"),
    );
    assert!(
        fin < 1.0 && fin < coarse / 3.0,
        "final {fin} %, coarse {coarse} %"
    );
    assert!(get(&m, "servo.corrective_steps_final") < 10.0);
    // Neural-gas cooperation in place of the lattice does about as well (review row #10: both
    // networks reached the same accuracy; seeds 1–3 gave 0.66–0.90 % here).
    assert!(
        get(&m, "servo.ng.final_error_pct_workspace") < 1.0,
        "{}",
        get(&m, "servo.ng.final_error_pct_workspace")
    );
}
