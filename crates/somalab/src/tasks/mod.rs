//! Experiments run from a scenario's `[task]` table instead of the closed sensorimotor loop: a
//! learner (`somalab-brains`) is trained on a body (`somalab-bodies`) and evaluated against the
//! paper's numbers. The `som-*` kinds are the self-organizing-map review's (Barreto, Araújo &
//! Ritter 2003, §5; metrics under `paper.*`); the `soft-*` kinds are the soft-arm reservoir
//! experiments of Eder, Hisch & Hauser 2018 ([`soft`]).

mod contact;
mod dev;
mod dynamics;
mod path;
mod psom_ik;
mod redundant;
mod servo;
mod servo3d;
mod soft;
mod vqtam_ik;

use std::path::Path;

use somalab_core::{Error, ParamSpec, Registry};

use crate::analyses::Metrics;
use crate::scenario::{Scenario, Section};

/// Task kinds and one line on each.
pub const TASK_KINDS: &[&str] = &[
    "som-ik-psom",
    "som-ik-vqtam",
    "som-path",
    "som-servo-repeat",
    "som-adapt",
    "som-redundant",
    "som-dynamics",
    "som-contact",
    "som-servo-llm",
    "soft-circle",
    "soft-clamp",
    "soft-weight-after",
    "soft-weight-both",
    "soft-weight-removed",
    "soft-axial",
    "soft-oval",
    "soft-spiral",
    "soft-tip-path",
    "soft-ablation",
    "soft-sweep",
    "soft-return-map",
    "soft-online",
    "dev-stages",
    "dev-scales",
    "dev-encodings",
    "dev-spindle",
];

/// The keys of a task kind: its registry and its list keys.
pub fn task_registry(kind: &str) -> Result<(Registry, &'static [&'static str]), Error> {
    let base = |r: Registry| r.with(ParamSpec::choice("kind", "", TASK_KINDS, "task kind"));
    let r = Registry::new("task");
    if soft::SOFT_KINDS.contains(&kind) {
        return Ok(soft::registry(base(r), kind));
    }
    if dev::DEV_KINDS.contains(&kind) {
        return Ok(dev::registry(base(r), kind));
    }
    Ok(match kind {
        "som-ik-psom" => (
            base(r)
                .with(ParamSpec::int(
                    "tests",
                    200,
                    1,
                    1_000_000,
                    "1",
                    "random test positions",
                ))
                .with(ParamSpec::num(
                    "box_deg",
                    90.0,
                    1.0,
                    180.0,
                    "deg",
                    "width of the joint box per joint",
                )),
            &["grids"],
        ),
        "som-ik-vqtam" => (
            base(r)
                .with(ParamSpec::int(
                    "samples",
                    5000,
                    10,
                    10_000_000,
                    "1",
                    "training samples of the 2R arm",
                ))
                .with(ParamSpec::int(
                    "tests",
                    1000,
                    1,
                    1_000_000,
                    "1",
                    "held-out test targets",
                ))
                .with(ParamSpec::int(
                    "updates_per_node",
                    60,
                    1,
                    100_000,
                    "1",
                    "training updates per map node",
                ))
                .with(ParamSpec::num(
                    "sigma_end",
                    0.5,
                    0.01,
                    100.0,
                    "1",
                    "final neighbourhood width (exponential schedule)",
                )),
            &["sides"],
        ),
        "som-servo-repeat" | "som-adapt" => (
            base(r)
                .with(ParamSpec::int("side", 8, 2, 100, "1", "LLM lattice side"))
                .with(ParamSpec::int(
                    "trials",
                    6000,
                    10,
                    10_000_000,
                    "1",
                    "learning trials",
                ))
                .with(ParamSpec::num(
                    "camera_noise",
                    0.001,
                    0.0,
                    0.1,
                    "1",
                    "image noise σ in workspace units",
                ))
                .with(ParamSpec::int(
                    "corrections",
                    5,
                    1,
                    100,
                    "1",
                    "corrective moves (som-servo-repeat)",
                ))
                .with(ParamSpec::int(
                    "after_trials",
                    4000,
                    1,
                    10_000_000,
                    "1",
                    "trials after the elongation (som-adapt)",
                )),
            &[],
        ),
        "som-redundant" => (
            base(r)
                .with(ParamSpec::int(
                    "nodes",
                    20,
                    3,
                    10_000,
                    "1",
                    "nodes of the chain along the line",
                ))
                .with(ParamSpec::int(
                    "trials",
                    6000,
                    10,
                    10_000_000,
                    "1",
                    "learning trials",
                ))
                .with(ParamSpec::int(
                    "corrections",
                    3,
                    0,
                    100,
                    "1",
                    "corrective moves in the evaluation",
                ))
                .with(ParamSpec::num(
                    "delta",
                    1e-4,
                    0.0,
                    1.0,
                    "length²",
                    "regulariser δ of the Jacobian step",
                )),
            &[],
        ),
        "som-dynamics" => (
            base(r)
                .with(ParamSpec::choice(
                    "arm",
                    "analytic2r",
                    &["analytic2r", "rapier3r"],
                    "analytic 2R point-mass arm (task x, y), or the rapier 3R arm (task x, y, 0.15 m·φ; wants side ≈ 20, see docs/som-robots.md)",
                ))
                .with(ParamSpec::int("side", 10, 2, 100, "1", "map side"))
                .with(ParamSpec::int(
                    "trials",
                    20_000,
                    10,
                    10_000_000,
                    "1",
                    "learning pulses",
                ))
                .with(ParamSpec::num(
                    "pulse_width",
                    0.01,
                    1e-4,
                    0.1,
                    "s",
                    "torque pulse width Δt",
                )),
            &[],
        ),
        "som-contact" => (
            base(r)
                .with(ParamSpec::int("side", 10, 2, 100, "1", "map side"))
                .with(ParamSpec::int(
                    "steps",
                    15_000,
                    10,
                    10_000_000,
                    "1",
                    "training updates",
                ))
                .with(ParamSpec::int(
                    "samples_per_state",
                    200,
                    2,
                    1_000_000,
                    "1",
                    "training samples per contact state",
                )),
            &[],
        ),
        "som-servo-llm" => (
            base(r)
                .with(ParamSpec::int(
                    "side",
                    7,
                    2,
                    50,
                    "1",
                    "lattice side (rows and columns)",
                ))
                .with(ParamSpec::int("layers", 4, 1, 50, "1", "lattice layers"))
                .with(ParamSpec::int(
                    "trials",
                    30_000,
                    10,
                    10_000_000,
                    "1",
                    "learning trials",
                ))
                .with(ParamSpec::num(
                    "pixel_noise",
                    0.5,
                    0.0,
                    10.0,
                    "px",
                    "camera noise σ",
                )),
            &[],
        ),
        "som-path" => (
            base(r)
                .with(ParamSpec::int("side", 20, 3, 200, "1", "map side (nodes)"))
                .with(ParamSpec::num(
                    "obstacle_x",
                    1.0,
                    -2.0,
                    2.0,
                    "1",
                    "obstacle centre x",
                ))
                .with(ParamSpec::num(
                    "obstacle_y",
                    0.0,
                    -2.0,
                    2.0,
                    "1",
                    "obstacle centre y",
                ))
                .with(ParamSpec::num(
                    "obstacle_r",
                    0.3,
                    0.0,
                    2.0,
                    "1",
                    "obstacle radius",
                ))
                .with(ParamSpec::num("start_x", 0.6, -2.0, 2.0, "1", "start x"))
                .with(ParamSpec::num("start_y", -0.6, -2.0, 2.0, "1", "start y"))
                .with(ParamSpec::num("goal_x", 1.3, -2.0, 2.0, "1", "goal x"))
                .with(ParamSpec::num("goal_y", 0.5, -2.0, 2.0, "1", "goal y")),
            &[],
        ),
        other => {
            return Err(Error::BadValue {
                key: "task.kind".into(),
                value: format!("\"{other}\""),
                expected: format!("one of {}", TASK_KINDS.join(", ")),
            })
        }
    })
}

/// The square map the tasks train: Gaussian kernel, η 0.5 → 0.01 and σ side/2 → `sigma_end`,
/// both exponential (som.md §2.1's recommended defaults for robot maps).
fn square_map(side: usize, dim: usize, sigma_end: f64) -> Result<somalab_brains::som::Som, Error> {
    use somalab_brains::som::{Lattice, Neighborhood, Schedule, Som, SomConfig, Topology};
    Som::new(SomConfig {
        lattice: Lattice::new(side, side, Topology::Rectangular, false)?,
        dim,
        learning_rate: 0.5,
        sigma: (side as f64 / 2.0).max(1.0),
        neighborhood: Neighborhood::Gaussian,
        eta_schedule: Schedule::Exponential { end: 0.01 },
        sigma_schedule: Schedule::Exponential { end: sigma_end },
    })
}

/// Runs the task of a scenario, writing figures into `dir/figures`.
pub fn run(sc: &Scenario, task: &Section, dir: &Path) -> Result<(Metrics, Vec<String>), Error> {
    let figs = dir.join("figures");
    std::fs::create_dir_all(&figs).map_err(|e| Error::Other(format!("{}: {e}", figs.display())))?;
    match task.kind.as_str() {
        "som-ik-psom" => psom_ik::run(sc, task, &figs),
        "som-ik-vqtam" => vqtam_ik::run(sc, task, &figs),
        "som-path" => path::run(sc, task, &figs),
        "som-servo-llm" => servo3d::run(sc, task, &figs),
        "som-contact" => contact::run(sc, task, &figs),
        "som-dynamics" => dynamics::run(sc, task, &figs),
        "som-redundant" => redundant::run(sc, task, &figs),
        "som-servo-repeat" | "som-adapt" => servo::run(sc, task, &figs),
        k if soft::SOFT_KINDS.contains(&k) => soft::run(sc, task, &figs),
        k if dev::DEV_KINDS.contains(&k) => dev::run(sc, task, &figs),
        other => Err(Error::Other(format!("unknown task `{other}`"))),
    }
}
