//! The soft-arm reservoir scenarios as a user runs them, shortened for CI (300–450 teacher
//! steps instead of 750, 300–450 closed-loop steps instead of 500): the paper's outcomes that
//! hold in the simulation (circle tracked, payload after learning spirals in, payload in both
//! phases tracked), every experiment kind running to its metrics, determinism, and bad input.

mod support;
use support::*;

const SHORT: &[&str] = &[
    "task.collect=450",
    "task.washout=150",
    "task.eval=450",
    "task.window_from=150",
    "task.seeds=[2]",
];

#[test]
fn soft_circle_is_tracked_in_closed_loop_and_deterministic() {
    let d = tmp("circle");
    let sets = SHORT.to_vec();
    let m = scenario("soft-circle", &d.join("a"), &sets);
    // E1: offline fit; E2: the limit-cycle criterion of docs/model/reservoir.md §6.3.
    assert!(metric(&m, "offline.nrmse_2d") < 0.1);
    assert_eq!(metric(&m, "closed_loop.success"), 1.0);
    assert!(metric(&m, "closed_loop.orbit_error") < 0.15);
    let period = metric(&m, "closed_loop.period_steps");
    assert!((period - 75.0).abs() < 7.5, "period {period}");
    assert_eq!(metric(&m, "seeds.successes"), 1.0);
    assert_eq!(metric(&m, "readout.columns"), 49.0);
    let trace = std::fs::read_to_string(d.join("a/trace.csv")).unwrap();
    assert_eq!(trace.lines().count(), 1 + 450 + 450);
    assert!(trace.lines().next().unwrap().ends_with(",f47"));
    for f in ["closed_loop", "offline", "tip_path"] {
        assert!(d.join(format!("a/figures/{f}.png")).is_file(), "{f}");
    }
    let again = scenario("soft-circle", &d.join("b"), &sets);
    assert_eq!(
        std::fs::read(d.join("a/metrics.json")).unwrap(),
        std::fs::read(d.join("b/metrics.json")).unwrap()
    );
    assert_eq!(m, again);
}

#[test]
fn a_payload_after_learning_spirals_in_and_one_learned_with_is_tracked() {
    let d = tmp("weight");
    let after = scenario("soft-weight-after", &d.join("after"), SHORT);
    // E4: the per-cycle radius falls, the fitted decay is negative, the last cycle is under
    // 0.7 of the first and the centre stays put.
    assert_eq!(metric(&after, "weight.spirals_in"), 1.0);
    assert!(metric(&after, "closed_loop.decay_rate") < 0.0);
    assert!(metric(&after, "closed_loop.last_first_radius_ratio") < 0.7);
    let both = scenario("soft-weight-both", &d.join("both"), SHORT);
    assert_eq!(metric(&both, "closed_loop.success"), 1.0);
    let removed = scenario("soft-weight-removed", &d.join("removed"), SHORT);
    assert_eq!(metric(&removed, "closed_loop.success"), 1.0);
}

#[test]
fn every_soft_experiment_runs_to_its_metrics() {
    let d = tmp("all");
    let tiny = [
        "task.collect=300",
        "task.washout=100",
        "task.eval=240",
        "task.window_from=90",
    ];
    let cases: &[(&str, &[&str], &[&str])] = &[
        (
            "soft-axial",
            &["task.seeds=[3]"],
            &[
                "axial.closed_loop_fails",
                "offline.nrmse_x",
                "seeds.chattering_index_median",
            ],
        ),
        (
            "soft-oval",
            &["task.ratios=[1.0, 0.0]", "task.seeds=[3]"],
            &[
                "oval.d_min",
                "oval.d_1.orbit_error",
                "oval.d_0.chattering_index",
                "seeds.successes",
            ],
        ),
        (
            "soft-spiral",
            &["task.seeds=[3]"],
            &[
                "spiral.scale",
                "spiral.residual_after",
                "spiral.criterion_met",
                "seeds.scale_median",
            ],
        ),
        (
            "soft-tip-path",
            &["task.seeds=[3]"],
            &[
                "tip.axis_ratio",
                "tip.procrustes_error",
                "seeds.procrustes_error_median",
            ],
        ),
        (
            "soft-clamp",
            &[
                "task.clamp_steps=100",
                "task.impulse_at=110",
                "task.impulses=[1.0]",
                "task.seeds=[3]",
            ],
            &[
                "clamp.mean_radius_during",
                "no_push.recovered",
                "push.recovered",
                "seeds.radius_during_median",
            ],
        ),
        (
            "soft-trio",
            &["task.tau_p=0.1", "task.heterogeneity=0"],
            &["trio.circle.orbit_error", "trio.axial.chattering_index"],
        ),
        (
            "soft-return-map",
            &["task.amplitudes=[0.5]"],
            &["return_map.a_0_5.final_mean_norm"],
        ),
        (
            "soft-online",
            &["task.force_steps=300", "task.adapt_steps=240"],
            &[
                "online.o1.offline_nrmse_2d",
                "online.force.orbit_error",
                "online.adapt.amplitude_ratio",
            ],
        ),
    ];
    for (name, sets, keys) in cases {
        let mut all: Vec<&str> = tiny.to_vec();
        all.extend_from_slice(sets);
        let m = scenario(name, &d.join(name), &all);
        for k in *keys {
            // `metric` panics on a missing or null value; JSON holds only finite numbers.
            metric(&m, k);
        }
        let manifest: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(d.join(name).join("manifest.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(manifest["complete"], true, "{name}");
        let figures = manifest["files"]["figures"]
            .as_array()
            .cloned()
            .unwrap_or_default();
        assert!(!figures.is_empty(), "{name} drew no figure");
        for f in figures {
            let f = f.as_str().unwrap();
            assert!(
                d.join(name).join(f).is_file(),
                "{name}: {f} listed but not written"
            );
        }
    }
}

#[test]
fn an_inverse_model_learned_in_hindsight_draws_a_rounder_physical_circle() {
    let d = tmp("inverse");
    let mut sets = SHORT.to_vec();
    sets.pop();
    sets.push("task.seeds=[2, 3]");
    let m = scenario("soft-inverse-model", &d.join("a"), &sets);
    // The forward readout's tip path carries the mapping's systematic distortion (Procrustes
    // error ≈ 0.042 over all ten seeds of the full protocol); the inverse model's floor is the
    // tracker's noise (0.5 mm over a 0.22 m radius ≈ 0.002) plus its own residual. Full runs
    // improve 2.7–3.7×; 1.5× leaves room for the shortened protocol.
    assert!(metric(&m, "inverse.improvement") > 1.5);
    assert_eq!(metric(&m, "seeds.successes"), 2.0);
    assert!(metric(&m, "seeds.improvement_min") > 1.5);
    // The desired circle is the forward loop's own size, and the inverse loop keeps it (5 %).
    let (r, want) = (
        metric(&m, "inverse.radius_mm"),
        metric(&m, "inverse.desired_radius_mm"),
    );
    assert!(
        (r / want - 1.0).abs() < 0.05,
        "radius {r} mm, desired {want} mm"
    );
    // Tracking without any fit: under a tenth of the 2π·R/75 ≈ 18 mm the tip moves per step.
    assert!(metric(&m, "inverse.tracking_rms_mm") < 10.0);
    for f in ["tip_paths", "inverse_loop"] {
        assert!(d.join(format!("a/figures/{f}.png")).is_file(), "{f}");
    }
    // The seed table's row for seed 2 is the headline of a run with seed 2: seeds run in
    // parallel but each is the serial computation.
    let mut one = SHORT.to_vec();
    one.pop();
    one.push("run.seed=2");
    let single = scenario("soft-inverse-model", &d.join("b"), &one);
    let table = std::fs::read_to_string(d.join("a/seeds.csv")).unwrap();
    let row: Vec<f64> = table
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(row[0], 2.0);
    assert_eq!(row[2], metric(&single, "inverse.improvement"));
    assert_eq!(row[3], metric(&single, "inverse.procrustes_error"));
}

#[test]
fn the_ablation_without_a_body_still_draws_the_circle() {
    // E11's strongest finding: three commanded pressures of one step before are enough to
    // carry the circle (the pressure lag is a linear memory of the commands; docs/model/reservoir.md §9).
    let d = tmp("ablation");
    let m = scenario(
        "soft-circle",
        &d,
        &[
            "task.collect=450",
            "task.washout=150",
            "task.eval=450",
            "task.window_from=150",
            "task.features=\"no_body\"",
            "task.seeds=[1]",
        ],
    );
    assert_eq!(metric(&m, "readout.columns"), 4.0);
    assert_eq!(metric(&m, "closed_loop.success"), 1.0);
}

#[test]
fn bad_soft_input_is_named() {
    let d = tmp("bad");
    let cases: &[(&[&str], &str)] = &[
        (&["task.trajectory=\"lemniscate\""], "task.trajectory"),
        (&["task.washout=750"], "task.washout"),
        (&["task.tau_p=-0.1"], "task.tau_p"),
        (&["task.features=\"elbow\""], "task.features"),
        (&["task.window_from=490"], "task.window_from"),
        (&["task.mapping=\"a9\""], "task.mapping"),
    ];
    for (sets, key) in cases {
        let mut args = vec![
            "run",
            "soft-circle",
            "--out",
            d.to_str().unwrap(),
            "--quiet",
        ];
        for s in *sets {
            args.push("--set");
            args.push(s);
        }
        let (code, _, err) = run(&args);
        assert_eq!(code, 2, "{sets:?}: {err}");
        assert!(err.contains(key), "{sets:?}: {err}");
        assert!(!d.join("metrics.json").exists());
    }
    // Singular data and nothing to regularise it: the three commanded pressures of mapping A1
    // sum to a constant, so with the bias column they are collinear.
    let (code, _, err) = run(&[
        "run",
        "soft-circle",
        "--out",
        d.to_str().unwrap(),
        "--quiet",
        "--set",
        "task.features=\"no_body\"",
        "--set",
        "task.rcond=0",
        "--set",
        "task.standardise=false",
        "--set",
        "task.collect=200",
        "--set",
        "task.washout=50",
        "--set",
        "task.seeds=[1]",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("numerical rank") && err.contains("ridge"),
        "{err}"
    );
}
