//! The registry of kinds: every body, brain, task, analysis and figure that a scenario can name,
//! each with its parameters and the code that builds or runs it. The scenario parser, the
//! catalog and the command line look kinds up here and know none of them by name.
//!
//! Adding a body is one new file in `somalab-bodies` (the body, its `registry()` of parameters,
//! its `Body` impl) plus one line in [`BODIES`]; a brain, task, analysis or figure likewise.

use std::collections::BTreeMap;

use somalab_bodies::{dev_arm, muscle_arm, oscillators, soft_arm};
use somalab_brains::dep;
use somalab_core::suggest::nearest;
use somalab_core::{Body, Brain, Error, Metrics, Params, Registry, Sink, Value};

use crate::config::{Scenario, Section};
use crate::{analyses, figs, tasks};

/// Builds a body from resolved parameters and the run seed.
pub type MakeBody = fn(&Params, u64) -> Result<Box<dyn Body>, Error>;

/// Builds a brain from its table as written, the number of sensors and the control period.
pub type MakeBrain = fn(&BTreeMap<String, Value>, usize, f64) -> Result<Box<dyn Brain>, Error>;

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
    /// Builds it for `n_sensors` sensor channels at control period `dt` s from the table as
    /// written (the brain resolves and checks it once, into its typed config).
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
        n_sensors: usize,
        dt: f64,
    ) -> Result<Box<dyn Brain>, Error> {
        (self.make)(given, n_sensors, dt)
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
        name: "oscillators",
        about: "damped servo-oscillators q'' = ω²(y − q) − γq' (docs/dep.md), analytic threshold",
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
        about: "planar 2-link arm above a table (Lee, Meng & Chao 2007): 2 joint motors, angle and velocity sensors",
        params: dev_arm::body::registry,
        make: |p, seed| Ok(Box::new(dev_arm::body::DevArmBody::new(p, seed)?)),
    },
];

/// Every brain kind.
pub const BRAINS: &[BrainKind] = &[BrainKind {
    name: "dep",
    about: "differential extrinsic plasticity (Der & Martius 2017), with DEP-RL compatibility mode",
    params: dep::registry,
    make: |given, n_sensors, dt| {
        let config = dep::DepConfig::from_table(given, n_sensors, dt)?;
        Ok(Box::new(dep::Dep::new(config)?))
    },
    record_matrices: &["C_hat"],
    record_constants: &["M"],
}];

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
        "body" => Ok((body(name)?.params)()),
        "brain" => Ok((brain(name)?.params)()),
        "task" => Ok((task(name)?.params)(name).0),
        "analysis" => Ok((analysis(name)?.params)(name).0),
        "figure" => Ok((figure(name)?.params)(name).0),
        other => Err(Error::BadValue {
            key: "section".into(),
            value: format!("\"{other}\""),
            expected: "one of body, brain, task, analysis, figure".into(),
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
