//! The checked configuration of one scenario: what the parser in [`crate::scenario`] makes of
//! a TOML file, and what experiments read. Values are resolved against their kind's parameter
//! registry, so every key an experiment reads exists and lies within its bounds.

use std::collections::BTreeMap;

use somalab_core::experiment::RecordSpec;
use somalab_core::{Event, Params, Value};

/// A parsed, checked scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Catalog name.
    pub name: String,
    /// One line for `somalab list`.
    pub description: String,
    /// `[run]` values.
    pub run: Params,
    /// Body kind.
    pub body_kind: String,
    /// `[body]` as written (kind removed).
    pub body: BTreeMap<String, Value>,
    /// `[body]` resolved against its registry.
    pub body_resolved: Params,
    /// Brain kind.
    pub brain_kind: String,
    /// `[brain]` as written (kind removed).
    pub brain: BTreeMap<String, Value>,
    /// `[brain]` resolved.
    pub brain_resolved: Params,
    /// Events in file order.
    pub events: Vec<Event>,
    /// What to record.
    pub record: RecordSpec,
    /// `[[analysis]]` tables.
    pub analyses: Vec<Section>,
    /// `[[figure]]` tables.
    pub figures: Vec<Section>,
    /// `[task]`: an offline experiment run instead of the closed loop.
    pub task: Option<Section>,
    /// The whole scenario with every default filled in, as TOML text.
    pub resolved_toml: String,
}

/// A checked `[[analysis]]` or `[[figure]]` table.
#[derive(Debug, Clone)]
pub struct Section {
    /// Its kind.
    pub kind: String,
    /// Resolved values.
    pub params: Params,
    /// List values (channel names …).
    pub lists: BTreeMap<String, Vec<String>>,
    /// Number lists (times …).
    pub numbers: BTreeMap<String, Vec<f64>>,
}

impl Section {
    /// The first word of list key `key`, or `default`.
    pub fn word(&self, key: &str, default: &str) -> String {
        self.lists
            .get(key)
            .and_then(|v| v.first())
            .cloned()
            .unwrap_or_else(|| default.to_string())
    }
}

impl Scenario {
    /// Simulated duration, s.
    pub fn duration(&self) -> f64 {
        self.run.num("duration")
    }

    /// Control period, s.
    pub fn dt(&self) -> f64 {
        1.0 / self.run.num("control_hz")
    }

    /// Seed.
    pub fn seed(&self) -> u64 {
        self.run.int("seed").max(0) as u64
    }
}
