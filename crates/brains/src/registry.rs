//! Which brains exist, and how a `[brain]` table becomes one.

use std::collections::BTreeMap;

use somalab_core::{Brain, Error, Registry, Value};

use crate::dep::{self, Dep};

/// Brain kinds and one line on each.
pub const BRAIN_KINDS: &[(&str, &str)] = &[(
    "dep",
    "differential extrinsic plasticity (Der & Martius 2017), with DEP-RL compatibility mode",
)];

/// The parameter registry of a brain kind.
pub fn brain_registry(kind: &str) -> Result<Registry, Error> {
    match kind {
        "dep" => Ok(dep::registry()),
        other => Err(unknown_kind(other)),
    }
}

fn unknown_kind(kind: &str) -> Error {
    Error::BadValue {
        key: "brain.kind".into(),
        value: format!("\"{kind}\""),
        expected: format!(
            "one of {}",
            BRAIN_KINDS
                .iter()
                .map(|k| k.0)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Builds a brain of `kind` for `n_sensors` raw sensor channels at control period `dt` seconds.
pub fn build_brain(
    kind: &str,
    given: &BTreeMap<String, Value>,
    n_sensors: usize,
    dt: f64,
) -> Result<Box<dyn Brain>, Error> {
    match kind {
        "dep" => {
            let config = dep::DepConfig::from_table(given, n_sensors, dt)?;
            Ok(Box::new(Dep::new(config)?))
        }
        other => Err(unknown_kind(other)),
    }
}
