//! The developmental-learning experiments of Lee, Meng & Chao 2007 (docs/model/developmental.md §6): the
//! agent of `somalab_brains::develop` on the arm and table of `somalab_bodies::dev_arm`.
//! `dev-stages` (D1–D5), `dev-scales` (D9), `dev-encodings` (D7) and `dev-spindle` (D10–D11).

mod experiments;
mod trial;

use somalab_brains::develop::params::with_agent_params;
use somalab_core::{ParamSpec, Registry, Sink};

use crate::config::{Scenario, Section};
use somalab_core::Metrics;

/// The keys of a developmental task kind and its list keys.
pub fn params(kind: &str) -> (Registry, &'static [&'static str]) {
    let r = Registry::new("task");
    if kind == "dev-spindle" {
        return (
            r.with(ParamSpec::num(
                "segment",
                20.0,
                1.0,
                1000.0,
                "unit",
                "limb segment length",
            ))
            .with(ParamSpec::num(
                "insertion",
                1.0,
                0.01,
                100.0,
                "unit",
                "spindle insertion distance from the joint",
            )),
            &[],
        );
    }
    let r = with_agent_params(r.with(ParamSpec::int(
            "trials",
            match kind {
                "dev-scales" => 150,
                "dev-encodings" => 150,
                _ => 500,
            },
            1,
            1_000_000,
            "1",
            "trials (one outward action and the return to rest)",
        )))
        .with(ParamSpec::flag("tall_object", true, "a tall object (pushed when met blind) placed on the table during the blind phase"))
        .with(ParamSpec::int("tall_object_trial", 30, 1, 1_000_000, "trial", "trial at which the tall object is placed"))
        .with(ParamSpec::num("object_radius", 1.5, 0.1, 20.0, "unit", "radius of the objects"))
        .with(ParamSpec::num("object_height", 0.5, 0.01, 100.0, "unit", "height of the low objects (below the gap)"))
        .with(ParamSpec::num("gap", 1.0, 0.01, 100.0, "unit", "arm–table gap"))
        .with(ParamSpec::choice(
            "table",
            "rapier",
            &["rapier", "geometric"],
            "table physics: rapier (slab, friction, gravity, a fingertip rod) or geometric (a pushed object stays touching the probe)",
        ))
        .with(ParamSpec::num("table_margin", 1.0, 0.0, 100.0, "unit", "how far the table reaches beyond the reachable hand area"))
        .with(ParamSpec::choice(
            "schedule",
            "paper",
            &["paper", "plateau"],
            "objects at trials 106, 180 and 400 (paper), or 6, 80 and 300 trials after contact is lifted (plateau)",
        ));
    (r, &["objects"])
}

/// Runs a `dev-*` task.
pub fn run(
    sc: &Scenario,
    task: &Section,
    sink: &mut dyn Sink,
) -> Result<Metrics, somalab_core::Error> {
    experiments::run(sc, task, sink)
}
