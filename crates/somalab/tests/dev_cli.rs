//! The developmental-learning scenarios as a user runs them: the paper's shape in dev-stages
//! (boundary first, internal fields only after contact sensing, the stages in order), the two
//! coarse-to-fine switches, the spindle numbers of docs/model/developmental.md §7, determinism, bad input.

mod support;
use support::*;

#[test]
fn dev_stages_grows_boundary_first_and_passes_the_stages_in_order() {
    let d = tmp("stages");
    let m = scenario("dev-stages", &d.join("a"), &[]);
    // D1: boundary fields saturate first (docs/model/developmental.md D1 accepts 0.70–0.90; paper 0.85).
    let f = metric(&m, "fields.boundary_fraction_at_trial_100");
    assert!((0.70..=0.90).contains(&f), "{f}");
    assert!(metric(&m, "actions.reflex_at_start") >= 3.0);
    // No internal field before contact sensing; internal growth after the objects.
    assert_eq!(metric(&m, "fields.internal_before_contact"), 0.0);
    assert!(metric(&m, "fields.internal_final") > 20.0);
    assert!(metric(&m, "constraint.contact_enabled_trial") < 106.0);
    let seq: Vec<f64> = m["stages"]["sequence"]["value"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(seq, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    // Attention moves among several objects once four are on the table.
    assert!(metric(&m, "attention.objects_after_400") >= 2.0);
    assert!(d.join("a/trials.csv").is_file() && d.join("a/figures/growth.png").is_file());
    let again = scenario("dev-stages", &d.join("b"), &[]);
    assert_eq!(m, again);
}

#[test]
fn dev_scales_switches_twice_coarse_to_fine() {
    let d = tmp("scales");
    let m = scenario("dev-scales", &d, &[]);
    let s: Vec<f64> = m["scales"]["switch_trials"]["value"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(s.len(), 2);
    // docs/model/developmental.md D9's acceptance (paper: 34 and 68).
    assert!(
        (20.0..=60.0).contains(&s[0]) && (45.0..=110.0).contains(&s[1]),
        "{s:?}"
    );
    assert!(metric(&m, "scales.switch_1.small_filled") > 0.0);
}

#[test]
fn dev_spindle_reproduces_the_linearity_table() {
    let d = tmp("spindle");
    let m = scenario("dev-spindle", &d, &[]);
    // docs/model/developmental.md §7, tolerance 1e-3 on R².
    for (k, want) in [
        ("spindle.joint_0_60.r2", 0.9397),
        ("spindle.spindle_0_60.r2", 0.9998),
        ("spindle.composite_0_60.r2", 0.9785),
        ("spindle.joint_120_180.r2", 0.9997),
        ("spindle.spindle_120_180.r2", 0.9400),
        ("spindle.joint_0_180.r2", 0.9584),
        ("spindle.spindle_0_180.r2", 0.9555),
        ("body.joint.r2", 0.970),
        ("body.stretch.r2", 0.987),
    ] {
        let got = metric(&m, k);
        assert!((got - want).abs() < 1e-3, "{k}: {got} against {want}");
    }
}

#[test]
fn dev_encodings_maps_all_four_continuously() {
    let d = tmp("enc");
    let m = scenario("dev-encodings", &d, &["task.trials=80"]);
    for e in ["joint", "shoulder", "body", "cartesian"] {
        assert_eq!(metric(&m, &format!("encodings.{e}.continuity")), 1.0, "{e}");
        assert!(d.join(format!("figures/map_{e}.png")).is_file());
    }
    // The paper: the body-centred and Cartesian maps are the most alike. Field by field, the
    // body–Cartesian map between sheets is locally the closest to a similarity of the six
    // pairs (local Procrustes median 0.12; the next, joint–shoulder, 0.35). The lattice of
    // postures is fixed, so these numbers do not depend on the trials.
    let pairs = [
        "joint_shoulder",
        "joint_body",
        "joint_cartesian",
        "shoulder_body",
        "shoulder_cartesian",
        "body_cartesian",
    ];
    let local = |p: &str| metric(&m, &format!("distortion.{p}.local_procrustes_median"));
    for p in &pairs[..5] {
        assert!(local("body_cartesian") < 0.5 * local(p), "{p}");
    }
    for p in pairs {
        assert!(metric(&m, &format!("distortion.{p}.sigma_ratio_median")) >= 1.0);
        assert!(
            metric(&m, &format!("distortion.{p}.sigma_ratio_p90"))
                >= metric(&m, &format!("distortion.{p}.sigma_ratio_median"))
        );
    }
    for f in ["sensory_motor", "distortion"] {
        assert!(d.join(format!("figures/{f}.png")).is_file(), "{f}");
    }
}

#[test]
fn dev_tall_objects_pushes_the_tall_ones_off_and_never_touches_the_low_ones() {
    // Stage 3 with §1.5's pushing rule: contact sensing stays off for the whole run, so every
    // object the hand meets is pushed, never felt. Tall objects (twice the clearance) are met
    // and leave the table; low ones (half the clearance) are passed over. Seeds 1–5 remove all
    // three tall objects by trial 77 of 150 and leave both low ones where they were.
    let d = tmp("tall");
    for seed in ["1", "2"] {
        let set = format!("run.seed={seed}");
        let m = scenario("dev-tall-objects", &d.join(seed), &[&set]);
        assert_eq!(
            metric(&m, "tall.removed"),
            metric(&m, "tall.count"),
            "seed {seed}"
        );
        assert_eq!(
            metric(&m, "low.untouched"),
            metric(&m, "low.count"),
            "seed {seed}"
        );
        assert_eq!(metric(&m, "low.largest_move"), 0.0);
        assert!(
            metric(&m, "stages.s3_trials") >= 3.0,
            "one stage-3 trial per removal at least"
        );
        // Blind, nothing the objects do reaches the maps: boundary fields only.
        assert_eq!(metric(&m, "fields.internal_final"), 0.0);
        assert!(m["constraint"]["contact_enabled_trial"]["value"].is_null());
        let objects = std::fs::read_to_string(d.join(seed).join("objects.csv")).unwrap();
        assert_eq!(objects.lines().count(), 1 + 5);
    }
}

#[test]
fn dev_field_size_trades_trials_to_saturation_for_reach_accuracy() {
    let d = tmp("field-size");
    let m = scenario("dev-field-size", &d, &[]);
    // D8: larger fields saturate sooner and replay less accurately. Over seeds 1–5 both orders
    // hold strictly; the reach error roughly doubles with the diameter (0.15–0.17, 0.28–0.32,
    // 0.54–0.63 units for d = 10, 20, 40), so each step is asked to be at least 1.3×.
    assert_eq!(metric(&m, "tradeoff.faster_with_larger_fields"), 1.0);
    assert_eq!(metric(&m, "tradeoff.less_accurate_with_larger_fields"), 1.0);
    let e = |s: &str| metric(&m, &format!("size.{s}.reach_error"));
    assert!(e("medium") > 1.3 * e("small") && e("large") > 1.3 * e("medium"));
    // Every field of each map was replayed.
    for s in ["small", "medium", "large"] {
        assert_eq!(
            metric(&m, &format!("size.{s}.replayed_fields")),
            metric(&m, &format!("size.{s}.fields_final"))
        );
    }
    assert!(d.join("figures/tradeoff.png").is_file());
}

#[test]
fn dev_robustness_reports_spreads_that_contain_the_single_runs() {
    let d = tmp("robustness");
    let m = scenario(
        "dev-robustness",
        &d.join("r"),
        &["task.vary=[\"eta\"]", "task.factors=[1.5]"],
    );
    assert_eq!(metric(&m, "seeds.count"), 20.0);
    // The medians over 20 seeds lie in docs/model/developmental.md's accepted ranges (D1:
    // boundary share at trial 100 in [0.70, 0.90]; D9: switches in [20, 60] and [45, 110]);
    // single seeds may leave them, and the spread says how far.
    let b = metric(&m, "base.boundary_fraction_100_median");
    assert!((0.70..=0.90).contains(&b), "{b}");
    assert!((20.0..=60.0).contains(&metric(&m, "base.first_switch_median")));
    assert!((45.0..=110.0).contains(&metric(&m, "base.second_switch_median")));
    // D4 over seeds: 16 of 20 show the six stages in order; most seeds is the claim.
    assert!(metric(&m, "base.stages_in_order") >= 14.0);
    assert!(metric(&m, "base.boundary_fraction_100_min") <= b);
    assert!(b <= metric(&m, "base.boundary_fraction_100_max"));
    // Seed 1's row is dev-stages' and dev-scales' seed 1 on the same table.
    let single = scenario("dev-stages", &d.join("s"), &["task.table=\"geometric\""]);
    let table = std::fs::read_to_string(d.join("r/robustness.csv")).unwrap();
    let row: Vec<&str> = table.lines().nth(1).unwrap().split(',').collect();
    assert_eq!((row[0], row[1]), ("base", "1"));
    let num = |k: usize| row[k].parse::<f64>().unwrap();
    assert_eq!(
        num(3),
        metric(&single, "fields.boundary_fraction_at_trial_100")
    );
    assert_eq!(num(4), metric(&single, "constraint.contact_enabled_trial"));
    assert_eq!(num(5), metric(&single, "fields.internal_final"));
    // 20 seeds × (base + η × 1.5) rows.
    assert_eq!(table.lines().count(), 1 + 40);
    // Its spreads drawn: six panels (five quantities and the stage order) of two columns.
    let png = image::open(d.join("r/figures/spreads.png")).unwrap();
    assert_eq!(png.height(), 60 + 6 * 240);
    assert!(metric(&m, "eta_x1_5.stages_in_order") >= 0.0);
}

#[test]
fn bad_developmental_values_are_named() {
    let d = tmp("bad");
    for (name, sets, key) in [
        ("dev-stages", vec!["task.medium=-20"], "task.medium"),
        (
            "dev-stages",
            vec!["task.spacing_ratio=5"],
            "task.spacing_ratio",
        ),
        (
            "dev-stages",
            vec!["task.objects=[55, 40, 30, 170, 70, 25, 20, 50, 45, 60, 80, 60]"],
            "task.objects",
        ),
        (
            "dev-stages",
            vec!["task.encoding=\"polar\""],
            "task.encoding",
        ),
        (
            "dev-tall-objects",
            vec!["task.tall=[5, 5, 10]"],
            "task.tall",
        ),
        ("dev-tall-objects", vec!["task.low=[5, 95]"], "task.objects"),
        (
            "dev-tall-objects",
            vec!["task.schedule=\"paper\""],
            "unknown key `schedule`",
        ),
        (
            "dev-robustness",
            vec!["task.vary=[\"encoding\"]"],
            "task.vary",
        ),
        ("dev-robustness", vec!["task.factors=[3]"], "task.factors"),
    ] {
        let mut args = vec!["run", name, "--out", d.to_str().unwrap(), "--quiet"];
        for s in &sets {
            args.push("--set");
            args.push(s);
        }
        let (code, _, err) = run(&args);
        assert_eq!(code, 2, "{name} {sets:?}: {err}");
        assert!(err.contains(key), "{name} {sets:?}: {err}");
    }
}
