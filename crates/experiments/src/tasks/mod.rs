//! Experiments run from a scenario's `[task]` table instead of the closed sensorimotor loop: a
//! learner (`somalab-brains`) is trained on a body (`somalab-bodies`) and evaluated against the
//! paper's numbers. The `som-*` kinds are the self-organizing-map review's (Barreto, Araújo &
//! Ritter 2003, §5; metrics under `paper.*`); the `soft-*` kinds are the soft-arm reservoir
//! experiments of Eder, Hisch & Hauser 2018 ([`soft`]).

mod contact;
mod dev;
mod dynamics;
mod mass_spring;
mod path;
mod psom_ik;
mod redundant;
mod servo;
mod servo3d;
mod soft;
mod vqtam_ik;

use somalab_core::{Error, ParamSpec, Registry};

use crate::kinds::{SectionParams, TaskKind};

/// Every task kind, for the registry of kinds.
pub const KINDS: &[TaskKind] = &[
    TaskKind {
        name: "som-ik-psom",
        about: "PSOM inverse kinematics of a PUMA 560 wrist against support-grid size",
        params,
        run: psom_ik::run,
    },
    TaskKind {
        name: "som-ik-vqtam",
        about: "VQTAM inverse kinematics of a 2R arm against map size",
        params,
        run: vqtam_ik::run,
    },
    TaskKind {
        name: "som-path",
        about: "greedy, diffusion and VITE path planning on a SOM of the 2R workspace",
        params,
        run: path::run,
    },
    TaskKind {
        name: "som-servo-repeat",
        about: "visuomotor LLM reaching: one-shot error against repeated corrective moves",
        params,
        run: servo::run,
    },
    TaskKind {
        name: "som-adapt",
        about: "visuomotor LLM recovery after a link elongation, constant rate and Arras annealing",
        params,
        run: servo::run,
    },
    TaskKind {
        name: "som-redundant",
        about: "a chain of local linear maps resolving a 5-DOF planar arm's redundancy",
        params,
        run: redundant::run,
    },
    TaskKind {
        name: "som-dynamics",
        about: "torque pulses for desired hand accelerations, learned by a map of matrices",
        params,
        run: dynamics::run,
    },
    TaskKind {
        name: "som-contact",
        about: "contact-state labels and novelty detection on peg-in-hole wrist wrenches",
        params,
        run: contact::run,
    },
    TaskKind {
        name: "som-servo-llm",
        about: "visual servoing of a PUMA wrist with two cameras and a 3-D LLM lattice",
        params,
        run: servo3d::run,
    },
    TaskKind {
        name: "soft-circle",
        about:
            "soft arm as reservoir: a circle learned by a linear readout, then drawn in closed loop",
        params: soft::params,
        run: soft::run,
    },
    TaskKind {
        name: "soft-clamp",
        about: "soft arm: the tip held, released, with and without a push",
        params: soft::params,
        run: soft::run,
    },
    TaskKind {
        name: "soft-weight-after",
        about: "soft arm: a payload added after learning",
        params: soft::params,
        run: soft::run,
    },
    TaskKind {
        name: "soft-weight-both",
        about: "soft arm: a payload during learning and closed loop",
        params: soft::params,
        run: soft::run,
    },
    TaskKind {
        name: "soft-weight-removed",
        about: "soft arm: a payload during learning, removed for the closed loop",
        params: soft::params,
        run: soft::run,
    },
    TaskKind {
        name: "soft-axial",
        about: "soft arm: a line along x",
        params: soft::params,
        run: soft::run,
    },
    TaskKind {
        name: "soft-oval",
        about: "soft arm: ovals of falling axis ratio",
        params: soft::params,
        run: soft::run,
    },
    TaskKind {
        name: "soft-spiral",
        about: "soft arm: a logarithmic spiral",
        params: soft::params,
        run: soft::run,
    },
    TaskKind {
        name: "soft-tip-path",
        about: "soft arm: the physical tip path of the closed-loop circle",
        params: soft::params,
        run: soft::run,
    },
    TaskKind {
        name: "soft-ablation",
        about: "soft arm: which sensors do the work",
        params: soft::params,
        run: soft::run,
    },
    TaskKind {
        name: "soft-trio",
        about: "soft arm: E2, E4 and E7 of one set-up (one cell of the τ_p × heterogeneity sweep)",
        params: soft::params,
        run: soft::run,
    },
    TaskKind {
        name: "soft-inverse-model",
        about: "soft arm: an inverse model learned online in hindsight corrects the tip path to a physical circle",
        params: soft::params,
        run: soft::run,
    },
    TaskKind {
        name: "mass-spring-filter",
        about: "a mass-spring network as reservoir: NARMA-2 and NARMA-10 from a linear readout of its spring lengths",
        params: mass_spring::params,
        run: mass_spring::run,
    },
    TaskKind {
        name: "mass-spring-limit-cycle",
        about: "a mass-spring network with its readout fed back: a stable Van der Pol limit cycle",
        params: mass_spring::params,
        run: mass_spring::run,
    },
    TaskKind {
        name: "soft-return-map",
        about: "soft arm: the cycle-radius return map of the closed loop",
        params: soft::params,
        run: soft::run,
    },
    TaskKind {
        name: "soft-online",
        about: "soft arm: streaming RLS, FORCE in closed loop, adaptation to a payload",
        params: soft::params,
        run: soft::run,
    },
    TaskKind {
        name: "dev-stages",
        about: "developmental arm: reflex, exploration, contact, touching, the six stages",
        params: dev::params,
        run: dev::run,
    },
    TaskKind {
        name: "dev-scales",
        about: "developmental arm: driving map switches coarse to fine",
        params: dev::params,
        run: dev::run,
    },
    TaskKind {
        name: "dev-encodings",
        about: "developmental arm: one experience in four encodings",
        params: dev::params,
        run: dev::run,
    },
    TaskKind {
        name: "dev-tall-objects",
        about: "developmental arm: tall objects present from trial 1 are pushed off blind, low ones never touched (stage 3)",
        params: dev::params,
        run: dev::run,
    },
    TaskKind {
        name: "dev-field-size",
        about: "developmental arm driven from one map at a time: trials to saturation against reach accuracy, small to large fields",
        params: dev::params,
        run: dev::run,
    },
    TaskKind {
        name: "dev-robustness",
        about: "developmental arm: the stage and growth numbers of dev-stages and dev-scales over 20 seeds and scaled constants",
        params: dev::params,
        run: dev::run,
    },
    TaskKind {
        name: "dev-spindle",
        about: "developmental arm: spindle length as a linear signal of hand distance",
        params: dev::params,
        run: dev::run,
    },
];

somalab_core::typed_params! {
    /// The keys of `[task] kind = som-ik-psom`.
    pub struct SomIkPsomTask in "task" {
        tests: i64 = int(200, 1, 1_000_000, "1"), "random test positions";
        box_deg: f64 = num(90.0, 1.0, 180.0, "deg"), "width of the joint box per joint";
    }
}

somalab_core::typed_params! {
    /// The keys of `[task] kind = som-ik-vqtam`.
    pub struct SomIkVqtamTask in "task" {
        samples: i64 = int(5000, 10, 10_000_000, "1"), "training samples of the 2R arm";
        tests: i64 = int(1000, 1, 1_000_000, "1"), "held-out test targets";
        updates_per_node: i64 = int(60, 1, 100_000, "1"), "training updates per map node";
        sigma_end: f64 = num(0.5, 0.01, 100.0, "1"), "final neighbourhood width (exponential schedule)";
    }
}

somalab_core::typed_params! {
    /// The keys of `[task] kind = som-servo-repeat | som-adapt`.
    pub struct SomServoRepeatTask in "task" {
        side: i64 = int(8, 2, 100, "1"), "LLM lattice side";
        trials: i64 = int(6000, 10, 10_000_000, "1"), "learning trials";
        camera_noise: f64 = num(0.001, 0.0, 0.1, "1"), "image noise σ in workspace units";
        corrections: i64 = int(5, 1, 100, "1"), "corrective moves (som-servo-repeat)";
        after_trials: i64 = int(4000, 1, 10_000_000, "1"), "trials after the elongation (som-adapt)";
    }
}

somalab_core::typed_params! {
    /// The keys of `[task] kind = som-redundant`.
    pub struct SomRedundantTask in "task" {
        nodes: i64 = int(20, 3, 10_000, "1"), "nodes of the chain along the line";
        trials: i64 = int(6000, 10, 10_000_000, "1"), "learning trials";
        corrections: i64 = int(3, 0, 100, "1"), "corrective moves in the evaluation";
        delta: f64 = num(1e-4, 0.0, 1.0, "length²"), "regulariser δ of the Jacobian step";
    }
}

somalab_core::typed_params! {
    /// The keys of `[task] kind = som-dynamics`.
    pub struct SomDynamicsTask in "task" {
        arm: String = choice("analytic2r", &["analytic2r", "rapier3r"]), "analytic 2R point-mass arm (task x, y), or the rapier 3R arm (task x, y, 0.15 m·φ; wants side ≈ 20, see docs/som-robots.md)";
        side: i64 = int(10, 2, 100, "1"), "map side";
        trials: i64 = int(20_000, 10, 10_000_000, "1"), "learning pulses";
        pulse_width: f64 = num(0.01, 1e-4, 0.1, "s"), "torque pulse width Δt";
    }
}

somalab_core::typed_params! {
    /// The keys of `[task] kind = som-contact`.
    pub struct SomContactTask in "task" {
        side: i64 = int(10, 2, 100, "1"), "map side";
        steps: i64 = int(15_000, 10, 10_000_000, "1"), "training updates";
        samples_per_state: i64 = int(200, 2, 1_000_000, "1"), "training samples per contact state";
    }
}

somalab_core::typed_params! {
    /// The keys of `[task] kind = som-servo-llm`.
    pub struct SomServoLlmTask in "task" {
        side: i64 = int(7, 2, 50, "1"), "lattice side (rows and columns)";
        layers: i64 = int(4, 1, 50, "1"), "lattice layers";
        trials: i64 = int(30_000, 10, 10_000_000, "1"), "learning trials";
        pixel_noise: f64 = num(0.5, 0.0, 10.0, "px"), "camera noise σ";
    }
}

somalab_core::typed_params! {
    /// The keys of `[task] kind = som-path`.
    pub struct SomPathTask in "task" {
        side: i64 = int(20, 3, 200, "1"), "map side (nodes)";
        obstacle_x: f64 = num(1.0, -2.0, 2.0, "1"), "obstacle centre x";
        obstacle_y: f64 = num(0.0, -2.0, 2.0, "1"), "obstacle centre y";
        obstacle_r: f64 = num(0.3, 0.0, 2.0, "1"), "obstacle radius";
        start_x: f64 = num(0.6, -2.0, 2.0, "1"), "start x";
        start_y: f64 = num(-0.6, -2.0, 2.0, "1"), "start y";
        goal_x: f64 = num(1.3, -2.0, 2.0, "1"), "goal x";
        goal_y: f64 = num(0.5, -2.0, 2.0, "1"), "goal y";
    }
}

/// The parameters and list keys of a `som-*` task kind.
fn params(kind: &str) -> SectionParams {
    let registry = |own: Vec<ParamSpec>| {
        let mut r = Registry::new("task");
        r.specs = own;
        r
    };
    match kind {
        "som-ik-psom" => (registry(SomIkPsomTask::specs()), &["grids"]),
        "som-ik-vqtam" => (registry(SomIkVqtamTask::specs()), &["sides"]),
        "som-servo-repeat" | "som-adapt" => (registry(SomServoRepeatTask::specs()), &[]),
        "som-redundant" => (registry(SomRedundantTask::specs()), &[]),
        "som-dynamics" => (registry(SomDynamicsTask::specs()), &[]),
        "som-contact" => (registry(SomContactTask::specs()), &[]),
        "som-servo-llm" => (registry(SomServoLlmTask::specs()), &[]),
        "som-path" => (registry(SomPathTask::specs()), &[]),
        _ => (registry(Vec::new()), &[]),
    }
}

/// The square map the tasks train: Gaussian kernel, η 0.5 → 0.01 and σ side/2 → `sigma_end`,
/// both exponential (docs/model/som.md §2.1's recommended defaults for robot maps).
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
