//! The developmental-learning experiments of Lee, Meng & Chao 2007 (developmental.md §6): the
//! agent of `somalab_brains::develop` on the arm and table of `somalab_bodies::dev_arm`.
//! `dev-stages` (D1–D5), `dev-scales` (D9), `dev-encodings` (D7) and `dev-spindle` (D10–D11).

mod experiments;
mod trial;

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
    let r = r
        .with(ParamSpec::int(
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
        ))
        .with(ParamSpec::choice(
            "encoding",
            "joint",
            somalab_brains::develop::encoding::ENCODING_NAMES,
            "proprioceptive encoding of the sensory maps (dev-encodings runs all four)",
        ))
        .with(ParamSpec::choice("driving", "medium", &["small", "medium", "large"], "map that drives the actions (dev-scales starts from large)"))
        .with(ParamSpec::num("sheet", 320.0, 10.0, 100_000.0, "1", "side of the map sheets"))
        .with(ParamSpec::num("small", 10.0, 0.01, 1e6, "1", "field diameter of the small map"))
        .with(ParamSpec::num("medium", 20.0, 0.01, 1e6, "1", "field diameter of the medium map"))
        .with(ParamSpec::num("large", 40.0, 0.01, 1e6, "1", "field diameter of the large map"))
        .with(ParamSpec::num("spacing_ratio", 0.5, 1e-3, 1e6, "1", "lattice spacing in field diameters"))
        .with(ParamSpec::choice("replay", "field_centre", &["field_centre", "stored_value"], "what a directed action aims at"))
        .with(ParamSpec::int("contact_window", 10, 1, 10_000, "trials", "plateau window that lifts contact sensing"))
        .with(ParamSpec::int("scale_window", 5, 1, 10_000, "trials", "plateau window that switches to a finer map (dev-scales)"))
        .with(ParamSpec::num("eta", 0.5, 0.0, 1.0, "1", "habituation η of an attended or revisited field"))
        .with(ParamSpec::num("eta_neighbour", 0.25, 0.0, 1.0, "1", "habituation of the support set"))
        .with(ParamSpec::num("novelty_decay", 0.35, 0.0, 1.0, "1", "novelty decay λ_ν per trial"))
        .with(ParamSpec::num("recovery", 0.9, 0.0, 1.0, "1", "habituation recovery ρ per trial"))
        .with(ParamSpec::num("sigma_touch", 0.6, 0.0, 10.0, "1", "salience σ of a touch"))
        .with(ParamSpec::num("sigma_decay", 0.85, 0.0, 1.0, "1", "salience decay γ_σ per familiar touch"))
        .with(ParamSpec::num("attention_threshold", 0.4, 0.0, 10.0, "1", "excitation θ_act that attracts a directed action"))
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
