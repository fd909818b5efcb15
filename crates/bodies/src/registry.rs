//! Which bodies exist, and how a `[body]` table becomes one.

use std::collections::BTreeMap;

use somalab_core::{Body, Error, Registry, Value};

use crate::{muscle_arm, oscillators};

/// Body kinds and one line on each.
pub const BODY_KINDS: &[(&str, &str)] = &[
    (
        "muscle_arm",
        "Myorobotics-like muscle-tendon arm: 4 DOF, 9 active series-elastic muscles, optional pendulum",
    ),
    (
        "oscillators",
        "damped servo-oscillators q'' = ω²(y − q) − γq' (dep.md §9.2), analytic threshold",
    ),
];

/// The parameter registry of a body kind.
pub fn body_registry(kind: &str) -> Result<Registry, Error> {
    match kind {
        "muscle_arm" => Ok(muscle_arm::registry()),
        "oscillators" => Ok(oscillators::registry()),
        other => Err(unknown_kind(other)),
    }
}

fn unknown_kind(kind: &str) -> Error {
    Error::BadValue {
        key: "body.kind".into(),
        value: format!("\"{kind}\""),
        expected: format!(
            "one of {}",
            BODY_KINDS
                .iter()
                .map(|k| k.0)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Builds a body of `kind` from its `[body]` table and the run seed.
pub fn build_body(
    kind: &str,
    given: &BTreeMap<String, Value>,
    seed: u64,
) -> Result<Box<dyn Body>, Error> {
    let reg = body_registry(kind)?;
    let p = reg.resolve(given)?;
    match kind {
        "muscle_arm" => Ok(Box::new(muscle_arm::MuscleArm::new(&p, seed)?)),
        "oscillators" => Ok(Box::new(oscillators::Oscillators::new(&p, seed)?)),
        other => Err(unknown_kind(other)),
    }
}
