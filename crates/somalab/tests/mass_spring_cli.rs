//! The mass-spring network scenarios as a user runs them (Hauser et al. 2011, 2012): the body
//! computes a nonlinear filter that linear regressions on its input cannot, and with its readout
//! fed back it holds a stable limit cycle that neither the body alone nor the readout alone makes.

mod support;
use support::*;

#[test]
fn the_network_emulates_narma2_better_than_linear_memory_of_the_same_size() {
    let d = tmp("ms-filter");
    for seed in ["1", "2"] {
        let set = format!("run.seed={seed}");
        let m = scenario("mass-spring-filter", &d.join(seed), &[&set]);
        // NARMA-2 is driven by u_t³ and y_t·y_{t−1}: a delay line with as many taps as the body
        // has springs (47 for seed 1) holds the memory but none of the products, and scores
        // about 0.41; the body scores 0.10–0.22 over seeds 1–5 (at most 0.53 of the delay
        // line's). Under 0.6 of the delay line's error is the claim, with room for the seed.
        let body = metric(&m, "narma2.nrmse_body");
        assert!(
            body < 0.6 * metric(&m, "narma2.nrmse_delay_line"),
            "seed {seed}: {body}"
        );
        assert!(body < 0.5 * metric(&m, "narma2.nrmse_input"), "seed {seed}");
        // NARMA-10 needs ten steps of memory, more than this damped body keeps: it still beats
        // the raw input (0.54–0.72 against 0.86–0.88 over seeds 1–5), by 10 % at least.
        assert!(
            metric(&m, "narma10.nrmse_body") < 0.9 * metric(&m, "narma10.nrmse_input"),
            "seed {seed}"
        );
        // Euler's count for a Delaunay triangulation: 3n − 3 − h springs for h hull nodes.
        let (n, h) = (metric(&m, "network.nodes"), metric(&m, "network.fixed"));
        assert_eq!(metric(&m, "network.springs"), 3.0 * n - 3.0 - h);
        let series = std::fs::read_to_string(d.join(seed).join("series.csv")).unwrap();
        assert_eq!(series.lines().count(), 1 + 200 + 3000 + 2000);
        for f in ["narma_test", "network"] {
            assert!(
                d.join(seed).join(format!("figures/{f}.png")).is_file(),
                "{f}"
            );
        }
    }
    let again = scenario("mass-spring-filter", &d.join("again"), &["run.seed=1"]);
    assert_eq!(
        std::fs::read(d.join("1/metrics.json")).unwrap(),
        std::fs::read(d.join("again/metrics.json")).unwrap()
    );
    drop(again);
}

#[test]
fn fed_back_the_network_holds_a_limit_cycle_that_neither_part_makes_alone() {
    let d = tmp("ms-cycle");
    let m = scenario("mass-spring-limit-cycle", &d, &[]);
    // On the cycle: period within 5 % of 4 s, amplitude within 10 %, delay-embedding orbit
    // error under 0.1 (measured 0.029 before and after the perturbation).
    assert_eq!(metric(&m, "closed_loop.on_cycle"), 1.0);
    // The feedback cut for one period: the loop falls towards the fixed point, then grows back
    // onto the same cycle, as a stable limit cycle around an unstable fixed point does.
    assert_eq!(metric(&m, "recovered.on_cycle"), 1.0);
    // The body alone is a damped passive network: with the input held its output is constant
    // after the transient. A readout of the input alone is a first-order linear map: it settles
    // on its fixed point. Neither oscillates (amplitude under 1 % of the target's).
    assert!(metric(&m, "no_feedback.amplitude_ratio") < 0.01);
    assert!(metric(&m, "no_body.amplitude_ratio") < 0.01);
    for f in ["closed_loop", "controls", "phase_portrait", "network"] {
        assert!(d.join(format!("figures/{f}.png")).is_file(), "{f}");
    }
}

#[test]
fn bad_mass_spring_input_is_named() {
    let d = tmp("ms-bad");
    let cases: &[(&str, &[&str], &str)] = &[
        ("mass-spring-filter", &["task.k1_min=90"], "task.k1_max"),
        (
            "mass-spring-filter",
            &["task.input_high=0"],
            "task.input_high",
        ),
        ("mass-spring-filter", &["task.nodes=3"], "task.nodes"),
        ("mass-spring-filter", &["task.inputs=30"], "task.nodes"),
        (
            "mass-spring-limit-cycle",
            &["task.perturb_at=10"],
            "task.perturb_at",
        ),
        (
            "mass-spring-limit-cycle",
            &["task.period=0.5"],
            "task.period",
        ),
    ];
    for (name, sets, key) in cases {
        let mut args = vec!["run", name, "--out", d.to_str().unwrap(), "--quiet"];
        for s in *sets {
            args.push("--set");
            args.push(s);
        }
        let (code, _, err) = run(&args);
        assert_eq!(code, 2, "{name} {sets:?}: {err}");
        assert!(err.contains(key), "{name} {sets:?}: {err}");
    }
}
