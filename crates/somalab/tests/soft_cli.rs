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
];

#[test]
fn soft_circle_is_tracked_in_closed_loop_and_deterministic() {
    let d = tmp("circle");
    let mut sets = SHORT.to_vec();
    sets.push("task.seeds=[2]");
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
            &[],
            &["axial.closed_loop_fails", "offline.nrmse_x"],
        ),
        (
            "soft-oval",
            &["task.ratios=[1.0, 0.0]"],
            &[
                "oval.d_min",
                "oval.d_1.orbit_error",
                "oval.d_0.chattering_index",
            ],
        ),
        (
            "soft-spiral",
            &[],
            &[
                "spiral.scale",
                "spiral.residual_after",
                "spiral.criterion_met",
            ],
        ),
        (
            "soft-tip-path",
            &[],
            &["tip.axis_ratio", "tip.procrustes_error"],
        ),
        (
            "soft-clamp",
            &[
                "task.clamp_steps=100",
                "task.impulse_at=110",
                "task.impulses=[1.0]",
            ],
            &[
                "clamp.mean_radius_during",
                "no_push.recovered",
                "push.recovered",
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
