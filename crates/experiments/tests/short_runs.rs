//! Issue 18, class 3: a run far shorter than its analyses expect writes no unexplained gap.
//! Every closed-loop catalog scenario, cut to 0.3 s and to 3 s, is either refused before it
//! starts (an analysis window or event after the run's end, named by its key) or runs to the end
//! with every metric a finite number or without a value and the reason for it.

use somalab_core::{Error, NullSink, Quiet};
use somalab_experiments::catalog;
use somalab_experiments::scenario::Scenario;
use somalab_experiments::Report;

fn names_an_analysis(e: &Error) -> bool {
    match e {
        Error::BadValue { key, .. } => key.starts_with("analysis."),
        Error::Missing { needed_by, .. } => needed_by.starts_with("analysis"),
        _ => false,
    }
}

#[test]
fn class_3_short_runs_say_why_a_metric_has_no_value() {
    let mut ran = 0;
    for (name, _) in catalog::list() {
        let (text, file) = catalog::load(&name).unwrap();
        if Scenario::parse(&text, &file, &[]).unwrap().task.is_some() {
            continue;
        }
        for d in ["0.3", "3"] {
            let sets = vec![format!("run.duration={d}")];
            let sc = Scenario::parse(&text, &file, &sets).unwrap();
            let report = match somalab_experiments::run(&sc, &mut NullSink, &mut Quiet) {
                Ok(r) => r,
                Err(e) => {
                    assert!(
                        e.is_input_error() && names_an_analysis(&e),
                        "{name} at {d} s: refused, but not for an analysis: {e}"
                    );
                    continue;
                }
            };
            let Report::Loop(r) = report else {
                panic!("{name}: a closed loop")
            };
            assert!(r.failure.is_none(), "{name} at {d} s: {:?}", r.failure);
            assert!(
                r.analysis_error.is_none(),
                "{name} at {d} s: the analysis failed after the run: {:?}",
                r.analysis_error
            );
            for (metric, why) in r.metrics.undefined() {
                assert!(
                    why.is_some(),
                    "{name} at {d} s: {metric} has no value and no reason"
                );
            }
            ran += 1;
        }
    }
    assert!(ran >= 20, "only {ran} short runs completed");
}

/// The reason is the analysis's own: the lag search states the data it needs and what it got.
#[test]
fn class_3_the_reason_names_what_the_analysis_needs() {
    let (text, file) = catalog::load("dep-pendulum").unwrap();
    let sc = Scenario::parse(&text, &file, &["run.duration=3".into()]).unwrap();
    let Report::Loop(r) = somalab_experiments::run(&sc, &mut NullSink, &mut Quiet).unwrap() else {
        panic!("a closed loop")
    };
    let undefined = r.metrics.undefined();
    let lag = undefined
        .iter()
        .find(|(n, _)| n == "lag.force_motor_median_s")
        .and_then(|(_, w)| w.clone())
        .expect("3 s is too short for the lag search of 2 s windows and ±0.5 s lags");
    assert!(
        lag.contains("needs 3.00 s") && lag.contains("2.99 s"),
        "{lag}"
    );
    // What 3 s can measure, it does.
    assert!(r.metrics.get("pendulum.swing_amplitude_deg").is_some());
    assert!(r.metrics.get("delta_c.mean_per_s").is_some());

    // A window set after the run's end is refused before the run, by its key.
    let (text, file) = catalog::load("dep-wheel-frontal").unwrap();
    let wheel = Scenario::parse(&text, &file, &["run.duration=3".into()]).unwrap();
    let e = somalab_experiments::closed_loop::build(&wheel)
        .err()
        .expect("the rotation window starts at 20 s");
    assert!(e.to_string().contains("analysis.wheel.from"), "{e}");
}
