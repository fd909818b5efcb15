//! The checked configuration of one scenario: what the parser in [`crate::scenario`] makes of
//! a TOML file, and what experiments read. Values are resolved against their kind's parameter
//! registry, so every key an experiment reads exists and lies within its bounds.

use std::collections::BTreeMap;

use somalab_core::experiment::RecordSpec;
use somalab_core::{Event, Params, Value};

somalab_core::typed_params! {
    /// `[run]`: how long, how fast, which seed, how noisy.
    pub struct RunParams in "run" {
        duration: f64 = num(60.0, 1e-3, 1e6, "s"), "simulated time";
        control_hz: f64 = num(100.0, somalab_core::limits::CONTROL_HZ_MIN, somalab_core::limits::CONTROL_HZ_MAX, "Hz"), "control rate";
        seed: i64 = int(1, 0, i64::MAX, "1"), "seed of the ChaCha8 generator";
        sensor_noise: f64 = num(1e-4, 0.0, 1.0, "1"), "Gaussian sensor noise σ added by the wiring";
    }
}

somalab_core::typed_params! {
    /// `[record]`: how often the channels and the matrices are recorded.
    pub struct RecordParams in "record" {
        decimate: i64 = int(1, 1, 1_000_000, "ticks"), "record channels every N ticks";
        matrix_every: i64 = int(10, 1, 1_000_000, "ticks"), "record matrices every N ticks";
        memory_mb: f64 = num(32.0, 1.0, 1e6, "MiB"), "recorded values kept in memory; older ones move to a temporary file and are read back when analysed";
    }
}

somalab_core::typed_params! {
    /// `[bridge]`: how `somalab serve` and `somalab robot` treat a network between brain and
    /// body (docs/protocol.md §5). `somalab run` ignores it.
    pub struct BridgeParams in "bridge" {
        watchdog_ms: f64 = num(100.0, 1.0, 60_000.0, "ms"), "robot side: no motor packet for this long → the body's safe command and a logged event";
        silence_ms: f64 = num(250.0, 1.0, 600_000.0, "ms"), "brain side: no sensor packet for this long → the robot is reported silent and learning pauses";
        hole: f64 = num(0.05, 0.0, 3600.0, "s"), "brain side: packets lost over more than this much robot time make a hole; learning pauses";
        refill: f64 = num(1.0, 0.0, 3600.0, "s"), "brain side: after a hole, learning resumes once this much fresh data has arrived";
        non_finite: String = choice("hold", &["hold", "drop"]), "a non-finite sensor value: hold the channel's last good value, or drop the packet";
        out_of_range: String = choice("mark", &["mark", "hold", "clamp", "drop"]), "a sensor outside the range the robot declared: mark (keep and log), hold the last value, clamp, or drop the packet";
        motor_rate: f64 = num(0.0, 0.0, 1e6, "1/s"), "largest change of a motor command per second (0: no limit)";
        retry_ms: f64 = num(50.0, 1.0, 60_000.0, "ms"), "lock-step robot: resend the sensor packet after this long without an answer";
        give_up_s: f64 = num(10.0, 0.1, 86_400.0, "s"), "either side: give up after this long without hearing from the other";
        log_cap: i64 = int(200, 0, 1_000_000, "events"), "events.csv lists at most this many anomalies of each kind; the summary counts all";
    }
}

/// A parsed, checked scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Catalog name.
    pub name: String,
    /// One line for `somalab list`.
    pub description: String,
    /// `[run]` values, as resolved (for manifests).
    pub run: Params,
    /// `[run]`, typed.
    pub run_params: RunParams,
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
    /// `[bridge]`, for `somalab serve` and `somalab robot`.
    pub bridge: BridgeParams,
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
        self.run_params.duration
    }

    /// Control period, s.
    pub fn dt(&self) -> f64 {
        1.0 / self.run_params.control_hz
    }

    /// Seed.
    pub fn seed(&self) -> u64 {
        self.run_params.seed.max(0) as u64
    }
}
