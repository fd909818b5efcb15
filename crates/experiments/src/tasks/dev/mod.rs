//! The developmental-learning experiments of Lee, Meng & Chao 2007 (docs/model/developmental.md §6): the
//! agent of `somalab_brains::develop` on the arm and table of `somalab_bodies::dev_arm`.
//! `dev-stages` (D1–D5), `dev-scales` (D9), `dev-encodings` (D7) and `dev-spindle` (D10–D11).

mod distortion;
mod experiments;
mod field_size;
mod robustness;
mod tall;
mod trial;

use somalab_brains::develop::params::with_agent_params;
use somalab_core::{Registry, Sink, Value};

use crate::config::{Scenario, Section};
use somalab_core::Metrics;

somalab_core::typed_params! {
    /// The keys of `dev-spindle`.
    pub struct DevSpindleTask in "task" {
        segment: f64 = num(20.0, 1.0, 1000.0, "unit"), "limb segment length";
        insertion: f64 = num(1.0, 0.01, 100.0, "unit"), "spindle insertion distance from the joint";
    }
}

somalab_core::typed_params! {
    /// The trial count of the trial experiments (its default is the kind's).
    pub struct DevTrials in "task" {
        trials: i64 = int(500, 1, 1_000_000, "1"), "trials (one outward action and the return to rest)";
    }
}

somalab_core::typed_params! {
    /// The table and its objects' size.
    pub struct DevTable in "task" {
        object_radius: f64 = num(1.5, 0.1, 20.0, "unit"), "radius of the objects";
        object_height: f64 = num(0.5, 0.01, 100.0, "unit"), "height of the low objects (below the gap)";
        gap: f64 = num(1.0, 0.01, 100.0, "unit"), "arm–table gap";
        table: String = choice("rapier", &["rapier", "geometric"]), "table physics: rapier (slab, friction, gravity, a fingertip rod) or geometric (a pushed object stays touching the probe)";
        table_margin: f64 = num(1.0, 0.0, 100.0, "unit"), "how far the table reaches beyond the reachable hand area";
    }
}

somalab_core::typed_params! {
    /// When the trial experiments put their objects on the table.
    pub struct DevSchedule in "task" {
        tall_object: bool = flag(true), "a tall object (pushed when met blind) placed on the table during the blind phase";
        tall_object_trial: i64 = int(30, 1, 1_000_000, "trial"), "trial at which the tall object is placed";
        schedule: String = choice("paper", &["paper", "plateau"]), "objects at trials 106, 180 and 400 (paper), or 6, 80 and 300 trials after contact is lifted (plateau)";
    }
}

/// The keys of a developmental task kind and its list keys: for the trial experiments the
/// trial count, the agent's keys and the world's.
pub fn params(kind: &str) -> (Registry, &'static [&'static str]) {
    let mut r = Registry::new("task");
    if kind == "dev-spindle" {
        r.specs = DevSpindleTask::specs();
        return (r, &[]);
    }
    r.specs = DevTrials::specs();
    let trials = match kind {
        "dev-scales" | "dev-encodings" => 150.0,
        "dev-field-size" => 300.0,
        _ => 500.0,
    };
    r.specs[0].default = Value::Num(trials);
    let mut r = with_agent_params(r);
    r.specs.extend(DevTable::specs());
    if kind == "dev-tall-objects" {
        return (r, &["tall", "low"]);
    }
    r.specs.extend(DevSchedule::specs());
    if kind == "dev-robustness" {
        return (r, &["objects", "seeds", "vary", "factors"]);
    }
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
