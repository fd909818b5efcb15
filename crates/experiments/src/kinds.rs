//! The registry of kinds: every body, brain, task, analysis and figure that a scenario can name,
//! each with its parameters and the code that builds or runs it. The scenario parser, the
//! catalog and the command line look kinds up here and know none of them by name.
//!
//! Adding a body is one new file in `somalab-bodies` (the body, its `registry()` of parameters,
//! its `Body` impl) plus one line in [`BODIES`]; a brain, task, analysis or figure likewise.

use std::collections::BTreeMap;

use somalab_bodies::{
    dev_arm, kinematic_arm, mass_spring, mjcf, muscle_arm, oscillators, pulse_arm, soft_arm,
};
use somalab_brains::{dep, develop, reservoir, som};
use somalab_core::suggest::nearest;
use somalab_core::{Body, Brain, Error, Metrics, Params, Registry, Sink, Value};

use crate::config::{Scenario, Section};
use crate::{analyses, figs, tasks};

/// Builds a body from resolved parameters and the run seed.
pub type MakeBody = fn(&Params, u64) -> Result<Box<dyn Body>, Error>;

/// What a brain is built for: the channels of the body it drives, the control period, the seed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrainContext {
    /// Sensor values per tick.
    pub n_sensors: usize,
    /// The body's motor count, when there is a body (`somalab brain run` on a CSV has none).
    pub n_motors: Option<usize>,
    /// Control period, s.
    pub dt: f64,
    /// The run seed.
    pub seed: u64,
}

/// Builds a brain from its table as written and its context.
pub type MakeBrain = fn(&BTreeMap<String, Value>, &BrainContext) -> Result<Box<dyn Brain>, Error>;

/// A body kind: its `[body] kind` name, one line on it, its parameters and its constructor.
pub struct BodyKind {
    /// The name a scenario writes as `[body] kind`.
    pub name: &'static str,
    /// One line for `somalab params` and the docs.
    pub about: &'static str,
    /// Its parameters, with units, bounds and help.
    pub params: fn() -> Registry,
    /// Builds it from resolved parameters and the run seed.
    pub make: MakeBody,
}

impl BodyKind {
    /// Resolves `given` against the parameters, then builds the body.
    pub fn build(
        &self,
        given: &BTreeMap<String, Value>,
        seed: u64,
    ) -> Result<Box<dyn Body>, Error> {
        let p = (self.params)().resolve(given)?;
        (self.make)(&p, seed)
    }
}

/// A brain kind.
pub struct BrainKind {
    /// The name a scenario writes as `[brain] kind`.
    pub name: &'static str,
    /// One line on it.
    pub about: &'static str,
    /// Its parameters.
    pub params: fn() -> Registry,
    /// Builds it from the table as written (the brain resolves and checks it once, into its
    /// typed config) for a context.
    pub make: MakeBrain,
    /// Inspectables recorded over time unless `[record] matrices` says otherwise.
    pub record_matrices: &'static [&'static str],
    /// Inspectables recorded once at the start unless `[record] constants` says otherwise.
    pub record_constants: &'static [&'static str],
}

impl BrainKind {
    /// Builds the brain.
    pub fn build(
        &self,
        given: &BTreeMap<String, Value>,
        context: &BrainContext,
    ) -> Result<Box<dyn Brain>, Error> {
        (self.make)(given, context)
    }
}

/// The parameters of a task, analysis or figure kind, and its list-valued keys.
pub type SectionParams = (Registry, &'static [&'static str]);

/// A task kind: an experiment with its own protocol, run instead of the closed loop.
pub struct TaskKind {
    /// The name a scenario writes as `[task] kind`.
    pub name: &'static str,
    /// One line on it.
    pub about: &'static str,
    /// Its parameters, given its name (families of tasks share one function).
    pub params: fn(&str) -> SectionParams,
    /// Runs it.
    pub run: fn(&Scenario, &Section, &mut dyn Sink) -> Result<Metrics, Error>,
}

/// An analysis or figure kind.
pub struct SectionKind {
    /// The name a scenario writes as `kind`.
    pub name: &'static str,
    /// One line on it.
    pub about: &'static str,
    /// Its parameters, given its name.
    pub params: fn(&str) -> SectionParams,
}

/// Every body kind.
pub const BODIES: &[BodyKind] = &[
    BodyKind {
        name: "muscle_arm",
        about: "Myorobotics-like muscle-tendon arm: 4 DOF, 9 active series-elastic muscles, optional objects",
        params: muscle_arm::registry,
        make: |p, seed| Ok(Box::new(muscle_arm::MuscleArm::new(p, seed)?)),
    },
    BodyKind {
        name: "mjcf",
        about: "any MuJoCo model (body.model = FILE): its actuators as motors, joint angles, tendon lengths or forces as sensors (a build with --features mujoco, docs/mujoco.md)",
        params: mjcf::registry,
        make: |p, _seed| mjcf::build(p),
    },
    BodyKind {
        name: "oscillators",
        about: "damped servo-oscillators q'' = ω²(y − q) − γq' (docs/model/dep.md §9.2), analytic threshold",
        params: oscillators::registry,
        make: |p, seed| Ok(Box::new(oscillators::Oscillators::new(p, seed)?)),
    },
    BodyKind {
        name: "soft_arm",
        about: "4-segment pneumatic soft arm (Eder, Hisch & Hauser 2018): 3 pressure motors, 48 body sensors",
        params: soft_arm::body::registry,
        make: |p, seed| Ok(Box::new(soft_arm::body::SoftArmBody::new(p, seed)?)),
    },
    BodyKind {
        name: "dev_arm",
        about: "planar 2-link arm above a table (Lee, Meng & Chao 2007): 2 joint drives, 2 joint-angle sensors and an optional touch sensor",
        params: dev_arm::body::registry,
        make: |p, seed| Ok(Box::new(dev_arm::body::DevArmBody::new(p, seed)?)),
    },
    BodyKind {
        name: "pulse_arm",
        about: "horizontal planar 3R arm in rapier (docs/som.md): 3 joint torque motors, angle and rate sensors, the tip's (x, y, φ) as probes",
        params: pulse_arm::body::registry,
        make: |p, seed| Ok(Box::new(pulse_arm::body::PulseArmBody::new(p, seed)?)),
    },
    BodyKind {
        name: "mass_spring",
        about: "a planar network of nonlinear mass-spring-dampers on a Delaunay triangulation (Hauser et al. 2011): input forces, spring lengths as sensors",
        params: mass_spring::registry,
        make: |p, seed| Ok(Box::new(mass_spring::MassSpring::new(p, seed)?)),
    },
    BodyKind {
        name: "kinematic_arm",
        about: "an analytic chain of the map experiments (planar 2R/3R, SCARA, PUMA 560 wrist) with position-servoed joints",
        params: kinematic_arm::registry,
        make: |p, seed| Ok(Box::new(kinematic_arm::KinematicArmBody::new(p, seed)?)),
    },
];

/// Every brain kind.
pub const BRAINS: &[BrainKind] = &[
    BrainKind {
        name: "dep",
        about: "differential extrinsic plasticity (Der & Martius 2017), with DEP-RL compatibility mode",
        params: dep::registry,
        make: |given, cx| {
            // `motors = 0` means the body's motor count when there is a body.
            let mut given = given.clone();
            if let Some(m) = cx.n_motors {
                let unset = matches!(given.get("motors"), None | Some(Value::Num(0.0)));
                if unset && m > 0 {
                    given.insert("motors".into(), Value::Num(m as f64));
                }
            }
            let config = dep::DepConfig::from_table(&given, cx.n_sensors, cx.dt)?;
            Ok(Box::new(dep::Dep::new(config)?))
        },
        record_matrices: &["C_hat"],
        record_constants: &["M"],
    },
    BrainKind {
        name: "readout",
        about: "a linear readout of the body's sensors fed back as its commands (physical reservoir computing): frozen ridge fit, RLS or FORCE",
        params: reservoir::brain::registry,
        make: |given, cx| {
            let p = reservoir::brain::registry().resolve(given)?;
            let config =
                reservoir::ReadoutBrainConfig::from_params(&p, cx.n_sensors, cx.n_motors, cx.dt)?;
            Ok(Box::new(reservoir::ReadoutBrain::new(config)))
        },
        record_matrices: &["target"],
        record_constants: &[],
    },
    BrainKind {
        name: "dev_agent",
        about: "the developmental agent of Lee, Meng & Chao 2007: novelty-driven trials from two joint angles and an optional touch sensor",
        params: develop::brain::registry,
        make: |given, cx| {
            let p = develop::brain::registry().resolve(given)?;
            if let Some(m) = cx.n_motors.filter(|m| *m != 2) {
                return Err(Error::Shape {
                    what: "motors of a body for the developmental agent (its two joint drives)"
                        .into(),
                    expected: 2,
                    found: m,
                });
            }
            Ok(Box::new(develop::DevAgentBrain::new(&p, cx.n_sensors, cx.dt, cx.seed)?))
        },
        record_matrices: &["trial", "phase", "stop", "contact_enabled"],
        record_constants: &[],
    },
    BrainKind {
        name: "llm_reach",
        about: "visuomotor reaching with a local linear map (Ritter, Martinetz & Schulten): babble a posture, reach for where the hand was seen, learn",
        params: som::reach_brain::registry,
        make: |given, cx| {
            let p = som::reach_brain::registry().resolve(given)?;
            let n_motors = cx.n_motors.ok_or_else(|| {
                Error::missing(
                    "brain `llm_reach`",
                    "a body",
                    "run it in a closed loop: its motor count is the body's",
                )
            })?;
            Ok(Box::new(som::LlmReachBrain::new(&p, cx.n_sensors, n_motors, cx.dt, cx.seed)?))
        },
        record_matrices: &["error_coarse", "error_fine"],
        record_constants: &[],
    },
];

/// Every analysis kind.
pub const ANALYSES: &[SectionKind] = analyses::KINDS;

/// Every figure kind.
pub const FIGURES: &[SectionKind] = figs::KINDS;

/// Every task kind.
pub const TASKS: &[TaskKind] = tasks::KINDS;

fn unknown(section: &str, kind: &str, names: &[&'static str]) -> Error {
    let mut expected = format!("one of {}", names.join(", "));
    if let Some(s) = nearest(kind, names.iter().copied()) {
        expected = format!("{expected} (did you mean \"{s}\"?)");
    }
    Error::BadValue {
        key: format!("{section}.kind"),
        value: format!("\"{kind}\""),
        expected,
    }
}

/// The body kind called `name`.
pub fn body(name: &str) -> Result<&'static BodyKind, Error> {
    BODIES.iter().find(|k| k.name == name).ok_or_else(|| {
        unknown(
            "body",
            name,
            &BODIES.iter().map(|k| k.name).collect::<Vec<_>>(),
        )
    })
}

/// The brain kind called `name`.
pub fn brain(name: &str) -> Result<&'static BrainKind, Error> {
    BRAINS.iter().find(|k| k.name == name).ok_or_else(|| {
        unknown(
            "brain",
            name,
            &BRAINS.iter().map(|k| k.name).collect::<Vec<_>>(),
        )
    })
}

/// The task kind called `name`.
pub fn task(name: &str) -> Result<&'static TaskKind, Error> {
    TASKS.iter().find(|k| k.name == name).ok_or_else(|| {
        unknown(
            "task",
            name,
            &TASKS.iter().map(|k| k.name).collect::<Vec<_>>(),
        )
    })
}

fn section_kind(
    section: &str,
    list: &'static [SectionKind],
    name: &str,
) -> Result<&'static SectionKind, Error> {
    list.iter().find(|k| k.name == name).ok_or_else(|| {
        unknown(
            section,
            name,
            &list.iter().map(|k| k.name).collect::<Vec<_>>(),
        )
    })
}

/// The analysis kind called `name`.
pub fn analysis(name: &str) -> Result<&'static SectionKind, Error> {
    section_kind("analysis", ANALYSES, name)
}

/// The figure kind called `name`.
pub fn figure(name: &str) -> Result<&'static SectionKind, Error> {
    section_kind("figure", FIGURES, name)
}

/// The parameters of `[section] kind = name`, for `somalab params SECTION KIND`: `section` is
/// one of body, brain, task, analysis, figure.
pub fn params(section: &str, name: &str) -> Result<Registry, Error> {
    match section {
        // The sections without kinds.
        "run" => Ok(crate::config::RunParams::registry()),
        "record" => Ok(crate::config::RecordParams::registry()),
        "bridge" => Ok(crate::config::BridgeParams::registry()),
        "body" => Ok((body(name)?.params)()),
        "brain" => Ok((brain(name)?.params)()),
        "task" => Ok((task(name)?.params)(name).0),
        "analysis" => Ok((analysis(name)?.params)(name).0),
        "figure" => Ok((figure(name)?.params)(name).0),
        other => Err(Error::BadValue {
            key: "section".into(),
            value: format!("\"{other}\""),
            expected: "one of body, brain, task, analysis, figure (each with a kind), or run, \
                       record, bridge"
                .into(),
        }),
    }
}

/// `(name, about)` of every kind of `section`.
pub fn list(section: &str) -> Vec<(&'static str, &'static str)> {
    match section {
        "body" => BODIES.iter().map(|k| (k.name, k.about)).collect(),
        "brain" => BRAINS.iter().map(|k| (k.name, k.about)).collect(),
        "task" => TASKS.iter().map(|k| (k.name, k.about)).collect(),
        "analysis" => ANALYSES.iter().map(|k| (k.name, k.about)).collect(),
        "figure" => FIGURES.iter().map(|k| (k.name, k.about)).collect(),
        _ => Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_in_every_section() {
        for section in ["body", "brain", "task", "analysis", "figure"] {
            let names: Vec<_> = list(section).into_iter().map(|k| k.0).collect();
            let mut sorted = names.clone();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(sorted.len(), names.len(), "{section}: {names:?}");
            assert!(!names.is_empty(), "{section} lists no kind");
        }
    }

    #[test]
    fn every_kind_has_parameters_and_help() {
        for section in ["body", "brain", "task", "analysis", "figure"] {
            for (name, about) in list(section) {
                assert!(!about.is_empty(), "{section} {name} has no description");
                let reg = params(section, name).unwrap();
                for s in &reg.specs {
                    assert!(
                        !s.help.is_empty(),
                        "{section} {name}: `{}` has no help",
                        s.name
                    );
                }
            }
        }
    }

    #[test]
    fn an_unknown_kind_names_the_nearest() {
        let e = body("muscle_ram").err().unwrap().to_string();
        assert!(e.contains("body.kind") && e.contains("muscle_arm"), "{e}");
    }
}
