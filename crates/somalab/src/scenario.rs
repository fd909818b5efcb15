//! Scenario files (DESIGN.md, "Scenarios and the catalog"): TOML with `[scenario]`, `[run]`,
//! `[body]`, `[brain]`, `[[event]]`, `[record]`, `[[analysis]]` and `[[figure]]`. Every key is
//! checked; an unknown one is an error that names the nearest valid key. `--set a.b=v`
//! overrides a key before checking.

use std::collections::BTreeMap;

use somalab_bodies::body_registry;
use somalab_brains::brain_registry;
use somalab_core::experiment::RecordSpec;
use somalab_core::suggest::nearest;
use somalab_core::{Action, Error, Event, ParamSpec, Params, Registry, Target, Value};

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

fn run_registry() -> Registry {
    Registry::new("run")
        .with(ParamSpec::num(
            "duration",
            60.0,
            1e-3,
            1e6,
            "s",
            "simulated time",
        ))
        .with(ParamSpec::num(
            "control_hz",
            100.0,
            1.0,
            1e4,
            "Hz",
            "control rate",
        ))
        .with(ParamSpec::int(
            "seed",
            1,
            0,
            i64::MAX,
            "1",
            "seed of the ChaCha8 generator",
        ))
        .with(ParamSpec::num(
            "sensor_noise",
            1e-4,
            0.0,
            1.0,
            "1",
            "Gaussian sensor noise σ added by the wiring",
        ))
}

fn record_registry() -> Registry {
    Registry::new("record")
        .with(ParamSpec::int(
            "decimate",
            1,
            1,
            1_000_000,
            "ticks",
            "record channels every N ticks",
        ))
        .with(ParamSpec::int(
            "matrix_every",
            10,
            1,
            1_000_000,
            "ticks",
            "record matrices every N ticks",
        ))
}

/// The `[[analysis]]` kinds, their keys and their meaning.
pub fn analysis_registry(kind: &str) -> Result<(Registry, &'static [&'static str]), Error> {
    let base = |r: Registry| {
        r.with(ParamSpec::choice(
            "kind",
            "",
            ANALYSIS_KINDS,
            "analysis kind",
        ))
        .with(ParamSpec::num(
            "last",
            30.0,
            0.1,
            1e6,
            "s",
            "analyse the last N seconds",
        ))
    };
    let r = Registry::new(format!("analysis.{kind}"));
    Ok(match kind {
        "pendulum" => (base(r), &[]),
        "frequency" => (
            base(r)
                .with(ParamSpec::num(
                    "f_min",
                    0.1,
                    0.0,
                    1e3,
                    "Hz",
                    "lowest frequency searched",
                ))
                .with(ParamSpec::num(
                    "f_max",
                    10.0,
                    0.0,
                    1e3,
                    "Hz",
                    "highest frequency searched",
                )),
            &["name", "channels"],
        ),
        "lag" => (
            base(r)
                .with(ParamSpec::num(
                    "window",
                    2.0,
                    0.1,
                    100.0,
                    "s",
                    "correlation window W",
                ))
                .with(ParamSpec::num(
                    "max_lag",
                    1.0,
                    0.01,
                    50.0,
                    "s",
                    "lags searched: ±max_lag",
                )),
            &["force", "motor"],
        ),
        "eigen" => (
            base(r).with(ParamSpec::num(
                "window",
                1.0,
                0.01,
                100.0,
                "s",
                "averaging window of spectra",
            )),
            &[],
        ),
        "activity" => (base(r), &["channels"]),
        "phase" => (base(r), &["channels"]),
        "delta_c" => (base(r), &[]),
        "slack" => (base(r), &[]),
        "wheel" => (
            base(r)
                .with(ParamSpec::num(
                    "from",
                    20.0,
                    0.0,
                    1e9,
                    "s",
                    "start of the rotation window",
                ))
                .with(ParamSpec::num(
                    "hint_at",
                    -1.0,
                    -1.0,
                    1e9,
                    "s",
                    "start of the torque hint (−1: none)",
                ))
                .with(ParamSpec::num(
                    "hint_duration",
                    0.0,
                    0.0,
                    1e9,
                    "s",
                    "length of the torque hint",
                )),
            &[],
        ),
        "handshake" => (
            base(r)
                .with(ParamSpec::num(
                    "from",
                    10.0,
                    0.0,
                    1e9,
                    "s",
                    "start of the driven window",
                ))
                .with(ParamSpec::num(
                    "release",
                    60.0,
                    0.0,
                    1e9,
                    "s",
                    "time the hand lets go",
                ))
                .with(ParamSpec::num(
                    "frequency",
                    0.8,
                    0.01,
                    100.0,
                    "Hz",
                    "the hand's frequency",
                )),
            &["channels"],
        ),
        "wipe" => (base(r), &[]),
        "dummy" => (
            base(r)
                .with(ParamSpec::num(
                    "settle",
                    5.0,
                    0.0,
                    1e4,
                    "s",
                    "time left out after each dummy starts",
                ))
                .with(ParamSpec::num(
                    "max_lag",
                    0.25,
                    0.0,
                    10.0,
                    "s",
                    "largest lag searched between arm and dummy",
                )),
            &[],
        ),
        "camera" => (
            base(r)
                .with(ParamSpec::num(
                    "from",
                    30.0,
                    0.0,
                    1e9,
                    "s",
                    "start of the window for the vision weight share",
                ))
                .with(ParamSpec::num(
                    "settle",
                    10.0,
                    1.0,
                    1e4,
                    "s",
                    "how long ‖ΔC‖ must stay low for a mode to count as consistent",
                )),
            &[],
        ),
        "recall" => (
            base(r)
                .with(ParamSpec::num(
                    "window",
                    10.0,
                    1.0,
                    1e4,
                    "s",
                    "length of the window a pattern's signature is taken over",
                ))
                .with(ParamSpec::num(
                    "tolerance_deg",
                    20.0,
                    0.1,
                    180.0,
                    "deg",
                    "largest phase difference within one pattern",
                )),
            &["channels"],
        ),
        "bottle" => (
            base(r).with(ParamSpec::choice(
                "bottle_axis",
                "forearm",
                &["forearm", "vertical"],
                "the bottle's axis at rest: along the forearm (world x) or upright",
            )),
            &[],
        ),
        "window" => (
            base(r)
                .with(ParamSpec::num(
                    "from",
                    0.0,
                    0.0,
                    1e9,
                    "s",
                    "start of the window",
                ))
                .with(ParamSpec::num(
                    "to",
                    1e9,
                    0.0,
                    1e9,
                    "s",
                    "end of the window (clipped to the run)",
                ))
                .with(ParamSpec::num(
                    "f_min",
                    0.1,
                    0.0,
                    1e3,
                    "Hz",
                    "lowest frequency searched",
                ))
                .with(ParamSpec::num(
                    "f_max",
                    10.0,
                    0.0,
                    1e3,
                    "Hz",
                    "highest frequency searched",
                )),
            &["name", "channels"],
        ),
        other => {
            return Err(Error::BadValue {
                key: "analysis.kind".into(),
                value: format!("\"{other}\""),
                expected: format!("one of {}", ANALYSIS_KINDS.join(", ")),
            })
        }
    })
}

/// Analysis kinds.
pub const ANALYSIS_KINDS: &[&str] = &[
    "pendulum",
    "frequency",
    "lag",
    "eigen",
    "activity",
    "phase",
    "delta_c",
    "slack",
    "window",
    "handshake",
    "wheel",
    "bottle",
    "wipe",
    "recall",
    "camera",
    "dummy",
];
/// Figure kinds.
pub const FIGURE_KINDS: &[&str] = &[
    "timeseries",
    "c_heatmap",
    "eigen_cumulative",
    "lyapunov",
    "lag",
    "bob_path",
    "parametric",
    "delta_c",
    "phase",
    "c_row",
];

/// The `[[figure]]` kinds and their keys.
pub fn figure_registry(kind: &str) -> Result<(Registry, &'static [&'static str]), Error> {
    let base = |r: Registry| {
        r.with(ParamSpec::choice("kind", "", FIGURE_KINDS, "figure kind"))
            .with(ParamSpec::num(
                "from",
                0.0,
                0.0,
                1e6,
                "s",
                "start of the plotted time span",
            ))
            .with(ParamSpec::num(
                "to",
                0.0,
                0.0,
                1e6,
                "s",
                "end of the plotted span (0 = end of run)",
            ))
            .with(ParamSpec::num(
                "last",
                0.0,
                0.0,
                1e6,
                "s",
                "plot only the last N seconds (0 = use from/to)",
            ))
    };
    let r = Registry::new(format!("figure.{kind}"));
    Ok(match kind {
        "timeseries" => (base(r), &["file", "channels", "title"]),
        "c_heatmap" => (base(r), &["file", "times", "title"]),
        "eigen_cumulative" | "lyapunov" | "delta_c" | "bob_path" => (base(r), &["file", "title"]),
        "lag" => (
            base(r)
                .with(ParamSpec::num(
                    "window",
                    2.0,
                    0.1,
                    100.0,
                    "s",
                    "correlation window W",
                ))
                .with(ParamSpec::num(
                    "max_lag",
                    1.0,
                    0.01,
                    50.0,
                    "s",
                    "lags searched",
                )),
            &["file", "force", "motor", "title"],
        ),
        "parametric" => (base(r), &["file", "channels", "title"]),
        "c_row" => (
            base(r).with(ParamSpec::int(
                "row",
                0,
                0,
                10_000,
                "1",
                "motor row of Ĉ to draw (0-based)",
            )),
            &["file", "title"],
        ),
        "phase" => (
            base(r)
                .with(ParamSpec::num(
                    "window",
                    10.0,
                    0.1,
                    1e4,
                    "s",
                    "sliding-median window",
                ))
                .with(ParamSpec::num(
                    "step",
                    1.0,
                    0.01,
                    1e4,
                    "s",
                    "time between medians",
                )),
            &["file", "channels", "title"],
        ),
        other => {
            return Err(Error::BadValue {
                key: "figure.kind".into(),
                value: format!("\"{other}\""),
                expected: format!("one of {}", FIGURE_KINDS.join(", ")),
            })
        }
    })
}

const SECTIONS: &[&str] = &[
    "scenario", "run", "body", "brain", "event", "record", "analysis", "figure", "task",
];

/// List keys whose items are numbers.
const NUMBER_LISTS: &[&str] = &[
    "times",
    "grids",
    "sides",
    "seeds",
    "ratios",
    "impulses",
    "tau_ps",
    "heterogeneities",
    "amplitudes",
];

fn to_value(key: &str, v: &toml::Value) -> Result<Value, Error> {
    match v {
        toml::Value::Integer(i) => Ok(Value::Num(*i as f64)),
        toml::Value::Float(f) => Ok(Value::Num(*f)),
        toml::Value::Boolean(b) => Ok(Value::Bool(*b)),
        toml::Value::String(s) => Ok(Value::Text(s.clone())),
        other => Err(Error::BadValue {
            key: key.into(),
            value: other.to_string(),
            expected: "a number, a flag or a word".into(),
        }),
    }
}

fn from_value(v: &Value) -> toml::Value {
    match v {
        Value::Num(x) if x.fract() == 0.0 && x.abs() < 9e15 => toml::Value::Integer(*x as i64),
        Value::Num(x) => toml::Value::Float(*x),
        Value::Bool(b) => toml::Value::Boolean(*b),
        Value::Text(s) => toml::Value::String(s.clone()),
    }
}

fn table<'a>(doc: &'a toml::Table, name: &str) -> Result<Option<&'a toml::Table>, Error> {
    match doc.get(name) {
        None => Ok(None),
        Some(toml::Value::Table(t)) => Ok(Some(t)),
        Some(other) => Err(Error::BadValue {
            key: name.into(),
            value: other.type_str().into(),
            expected: format!("a table [{name}]"),
        }),
    }
}

fn array_of_tables<'a>(doc: &'a toml::Table, name: &str) -> Result<Vec<&'a toml::Table>, Error> {
    match doc.get(name) {
        None => Ok(Vec::new()),
        Some(toml::Value::Array(a)) => a
            .iter()
            .map(|v| match v {
                toml::Value::Table(t) => Ok(t),
                other => Err(Error::BadValue {
                    key: name.into(),
                    value: other.type_str().into(),
                    expected: format!("tables [[{name}]]"),
                }),
            })
            .collect(),
        Some(other) => Err(Error::BadValue {
            key: name.into(),
            value: other.type_str().into(),
            expected: format!("an array of tables [[{name}]]"),
        }),
    }
}

fn scalars(
    section: &str,
    t: &toml::Table,
    skip: &[&str],
) -> Result<BTreeMap<String, Value>, Error> {
    let mut out = BTreeMap::new();
    for (k, v) in t {
        if skip.contains(&k.as_str()) {
            continue;
        }
        out.insert(k.clone(), to_value(&format!("{section}.{k}"), v)?);
    }
    Ok(out)
}

/// Applies one `--set section.key=value` override to a parsed document.
pub fn apply_set(doc: &mut toml::Table, assignment: &str) -> Result<(), Error> {
    let bad = |why: &str| Error::BadValue {
        key: "--set".into(),
        value: format!("\"{assignment}\""),
        expected: why.into(),
    };
    let (path, raw) = assignment
        .split_once('=')
        .ok_or_else(|| bad("section.key=value, e.g. brain.kappa=0.3"))?;
    let (section, key) = path
        .trim()
        .split_once('.')
        .ok_or_else(|| bad("a key with its section, e.g. brain.kappa=0.3 or run.duration=30"))?;
    const SETTABLE: &[&str] = &["scenario", "run", "body", "brain", "record", "task"];
    if !SETTABLE.contains(&section) {
        return Err(Error::UnknownKey {
            section: "--set".into(),
            key: section.into(),
            suggestion: nearest(section, SETTABLE.iter().copied()),
        });
    }
    let raw = raw.trim();
    let value = match format!("v = {raw}").parse::<toml::Table>() {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or(toml::Value::String(raw.to_string())),
        Err(_) => toml::Value::String(raw.trim_matches('"').to_string()),
    };
    let value = match value {
        v @ (toml::Value::Integer(_)
        | toml::Value::Float(_)
        | toml::Value::Boolean(_)
        | toml::Value::String(_)
        | toml::Value::Array(_)) => v,
        _ => toml::Value::String(raw.trim_matches('"').to_string()),
    };
    let entry = doc
        .entry(section.to_string())
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    match entry {
        toml::Value::Table(t) => {
            t.insert(key.trim().to_string(), value);
            Ok(())
        }
        _ => Err(bad("a section that is a table")),
    }
}

fn parse_toml(text: &str, file: &str) -> Result<toml::Table, Error> {
    text.parse::<toml::Table>().map_err(|e| Error::BadFile {
        file: file.into(),
        reason: format!("not valid TOML: {}", e.to_string().trim()),
    })
}

fn kind_of(section: &str, t: Option<&toml::Table>) -> Result<String, Error> {
    match t.and_then(|t| t.get("kind")) {
        Some(toml::Value::String(s)) => Ok(s.clone()),
        Some(other) => Err(Error::BadValue {
            key: format!("{section}.kind"),
            value: other.to_string(),
            expected: "a kind name in quotes".into(),
        }),
        None => Err(Error::BadValue {
            key: format!("{section}.kind"),
            value: "(missing)".into(),
            expected: format!("a [{section}] table with a kind, e.g. kind = \"dep\""),
        }),
    }
}

fn string_list(key: &str, v: &toml::Value) -> Result<Vec<String>, Error> {
    let bad = || Error::BadValue {
        key: key.into(),
        value: v.to_string(),
        expected: "a word or a list of words, e.g. [\"x\", \"y\"]".into(),
    };
    match v {
        toml::Value::String(s) => Ok(vec![s.clone()]),
        toml::Value::Array(a) => a
            .iter()
            .map(|x| x.as_str().map(str::to_string).ok_or_else(bad))
            .collect(),
        _ => Err(bad()),
    }
}

fn number_list(key: &str, v: &toml::Value) -> Result<Vec<f64>, Error> {
    let bad = || Error::BadValue {
        key: key.into(),
        value: v.to_string(),
        expected: "a list of numbers".into(),
    };
    match v {
        toml::Value::Array(a) => a
            .iter()
            .map(|x| match x {
                toml::Value::Integer(i) => Ok(*i as f64),
                toml::Value::Float(f) if f.is_finite() => Ok(*f),
                _ => Err(bad()),
            })
            .collect(),
        _ => Err(bad()),
    }
}

fn section(
    what: &str,
    t: &toml::Table,
    registry: impl Fn(&str) -> Result<(Registry, &'static [&'static str]), Error>,
) -> Result<Section, Error> {
    let kind = kind_of(what, Some(t))?;
    let (reg, list_keys) = registry(&kind)?;
    let mut given = BTreeMap::new();
    let mut lists = BTreeMap::new();
    let mut numbers = BTreeMap::new();
    for (k, v) in t {
        let full = format!("{what}.{k}");
        if k == "kind" {
            continue;
        }
        if list_keys.contains(&k.as_str()) {
            if NUMBER_LISTS.contains(&k.as_str()) {
                numbers.insert(k.clone(), number_list(&full, v)?);
            } else {
                lists.insert(k.clone(), string_list(&full, v)?);
            }
            continue;
        }
        if reg.spec(k).is_none() {
            let names = reg
                .specs
                .iter()
                .map(|s| s.name)
                .chain(list_keys.iter().copied());
            return Err(Error::UnknownKey {
                section: format!("{what} kind = \"{kind}\""),
                key: k.clone(),
                suggestion: nearest(k, names),
            });
        }
        given.insert(k.clone(), to_value(&full, v)?);
    }
    let params = reg.resolve(&given)?;
    Ok(Section {
        kind,
        params,
        lists,
        numbers,
    })
}

fn event(t: &toml::Table, index: usize) -> Result<Event, Error> {
    let key = |k: &str| format!("event[{index}].{k}");
    let allowed = [
        "at", "action", "key", "value", "part", "force", "duration", "name",
    ];
    for k in t.keys() {
        if !allowed.contains(&k.as_str()) {
            return Err(Error::UnknownKey {
                section: format!("event[{index}]"),
                key: k.clone(),
                suggestion: nearest(k, allowed.iter().copied()),
            });
        }
    }
    let num = |k: &str| -> Result<f64, Error> {
        match t.get(k) {
            Some(toml::Value::Integer(i)) => Ok(*i as f64),
            Some(toml::Value::Float(f)) if f.is_finite() => Ok(*f),
            Some(other) => Err(Error::BadValue {
                key: key(k),
                value: other.to_string(),
                expected: "a number".into(),
            }),
            None => Err(Error::BadValue {
                key: key(k),
                value: "(missing)".into(),
                expected: "a number".into(),
            }),
        }
    };
    let text = |k: &str| -> Result<String, Error> {
        match t.get(k) {
            Some(toml::Value::String(s)) => Ok(s.clone()),
            other => Err(Error::BadValue {
                key: key(k),
                value: other.map_or("(missing)".into(), |v| v.to_string()),
                expected: "a word in quotes".into(),
            }),
        }
    };
    let at = num("at")?;
    if at < 0.0 {
        return Err(Error::BadValue {
            key: key("at"),
            value: at.to_string(),
            expected: "a time ≥ 0 s".into(),
        });
    }
    let actions = ["freeze", "unfreeze", "set", "push", "store", "recall"];
    let action = match text("action")?.as_str() {
        "freeze" => Action::Freeze,
        "unfreeze" => Action::Unfreeze,
        "set" => {
            let path = text("key")?;
            let (target, k) = match path.split_once('.') {
                Some(("brain", k)) => (Target::Brain, k.to_string()),
                Some(("body", k)) => (Target::Body, k.to_string()),
                _ => {
                    return Err(Error::BadValue {
                        key: key("key"),
                        value: format!("\"{path}\""),
                        expected: "brain.KEY or body.KEY".into(),
                    })
                }
            };
            let v = t.get("value").ok_or_else(|| Error::BadValue {
                key: key("value"),
                value: "(missing)".into(),
                expected: "the new value".into(),
            })?;
            Action::Set {
                target,
                key: k,
                value: to_value(&key("value"), v)?,
            }
        }
        "push" => {
            let f = t
                .get("force")
                .map(|v| number_list(&key("force"), v))
                .transpose()?
                .unwrap_or_default();
            if f.len() != 3 {
                return Err(Error::BadValue {
                    key: key("force"),
                    value: format!("{f:?}"),
                    expected: "three numbers [Fx, Fy, Fz] in N".into(),
                });
            }
            let duration = num("duration")?;
            if duration <= 0.0 {
                return Err(Error::BadValue {
                    key: key("duration"),
                    value: duration.to_string(),
                    expected: "a duration > 0 s".into(),
                });
            }
            Action::Push {
                part: text("part")?,
                force: [f[0], f[1], f[2]],
                duration,
            }
        }
        "store" => Action::Store {
            name: text("name")?,
        },
        "recall" => Action::Recall {
            name: text("name")?,
        },
        other => {
            return Err(Error::BadValue {
                key: key("action"),
                value: format!("\"{other}\""),
                expected: format!("one of {}", actions.join(", ")),
            })
        }
    };
    Ok(Event { at, action })
}

impl Scenario {
    /// Parses scenario text (from `file`), applies `--set` overrides, and checks everything.
    pub fn parse(text: &str, file: &str, sets: &[String]) -> Result<Scenario, Error> {
        let mut doc = parse_toml(text, file)?;
        for s in sets {
            apply_set(&mut doc, s)?;
        }
        for k in doc.keys() {
            if !SECTIONS.contains(&k.as_str()) {
                return Err(Error::UnknownKey {
                    section: file.into(),
                    key: k.clone(),
                    suggestion: nearest(k, SECTIONS.iter().copied()),
                });
            }
        }
        let meta = table(&doc, "scenario")?;
        let meta_text = |k: &str| {
            meta.and_then(|m| m.get(k))
                .and_then(|v| v.as_str())
                .unwrap_or_default()
                .to_string()
        };
        if let Some(m) = meta {
            for k in m.keys() {
                if !["name", "description", "paper", "notes"].contains(&k.as_str()) {
                    return Err(Error::UnknownKey {
                        section: "scenario".into(),
                        key: k.clone(),
                        suggestion: nearest(k, ["name", "description", "paper", "notes"]),
                    });
                }
            }
        }
        let name = match meta_text("name") {
            n if n.is_empty() => std::path::Path::new(file)
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("scenario")
                .to_string(),
            n => n,
        };
        let run_t = table(&doc, "run")?;
        let run = run_registry().resolve(
            &run_t
                .map(|t| scalars("run", t, &[]))
                .transpose()?
                .unwrap_or_default(),
        )?;

        // A [task] scenario (an offline experiment such as PSOM inverse kinematics) brings its
        // own body and learner; the closed loop needs [body] and [brain].
        let task = table(&doc, "task")?
            .map(|t| section("task", t, crate::tasks::task_registry))
            .transpose()?;
        let empty = |section: &str| Params {
            section: section.into(),
            values: BTreeMap::new(),
        };
        let (body_kind, body, body_resolved) = match (&task, table(&doc, "body")?) {
            (Some(_), None) => (String::new(), BTreeMap::new(), empty("body")),
            (_, body_t) => {
                let body_kind = kind_of("body", body_t)?;
                let body = scalars("body", body_t.unwrap_or(&toml::Table::new()), &["kind"])?;
                let mut body_given = body.clone();
                body_given.insert("kind".into(), Value::Text(body_kind.clone()));
                let resolved = body_registry(&body_kind)?.resolve(&body_given)?;
                (body_kind, body, resolved)
            }
        };
        let (brain_kind, brain, brain_resolved) = match (&task, table(&doc, "brain")?) {
            (Some(_), None) => (String::new(), BTreeMap::new(), empty("brain")),
            (_, brain_t) => {
                let brain_kind = kind_of("brain", brain_t)?;
                let brain = scalars("brain", brain_t.unwrap_or(&toml::Table::new()), &["kind"])?;
                let mut brain_given = brain.clone();
                brain_given.insert("kind".into(), Value::Text(brain_kind.clone()));
                let resolved = brain_registry(&brain_kind)?.resolve(&brain_given)?;
                (brain_kind, brain, resolved)
            }
        };

        let events = array_of_tables(&doc, "event")?
            .into_iter()
            .enumerate()
            .map(|(i, t)| event(t, i))
            .collect::<Result<Vec<_>, _>>()?;
        for (i, e) in events.iter().enumerate() {
            if let Action::Set { target, key, value } = &e.action {
                let reg = match target {
                    Target::Brain => brain_registry(&brain_kind)?,
                    Target::Body => body_registry(&body_kind)?,
                };
                reg.check(key, value).map_err(|err| match err {
                    Error::UnknownKey {
                        key, suggestion, ..
                    } => Error::UnknownKey {
                        section: format!("event[{i}].key"),
                        key,
                        suggestion,
                    },
                    other => other,
                })?;
            }
        }
        let rec_t = table(&doc, "record")?;
        let mut rec_given = BTreeMap::new();
        let mut matrices = vec!["C_hat".to_string()];
        let mut constants = vec!["M".to_string()];
        if let Some(t) = rec_t {
            for (k, v) in t {
                match k.as_str() {
                    "matrices" => matrices = string_list("record.matrices", v)?,
                    "constants" => constants = string_list("record.constants", v)?,
                    _ => {
                        rec_given.insert(k.clone(), to_value(&format!("record.{k}"), v)?);
                    }
                }
            }
        }
        let rec = record_registry().resolve(&rec_given)?;
        let record = RecordSpec {
            decimate: rec.int("decimate") as usize,
            matrices,
            matrix_every: rec.int("matrix_every") as usize,
            constants,
        };
        let analyses = array_of_tables(&doc, "analysis")?
            .into_iter()
            .map(|t| section("analysis", t, analysis_registry))
            .collect::<Result<Vec<_>, _>>()?;
        let figures = array_of_tables(&doc, "figure")?
            .into_iter()
            .map(|t| section("figure", t, figure_registry))
            .collect::<Result<Vec<_>, _>>()?;

        // The resolved document: every default written out.
        let mut resolved = doc.clone();
        let fill = |p: &Params| {
            let mut t = toml::Table::new();
            for (k, v) in &p.values {
                t.insert(k.clone(), from_value(v));
            }
            toml::Value::Table(t)
        };
        resolved.insert("run".into(), fill(&run));
        if !body_kind.is_empty() {
            resolved.insert("body".into(), fill(&body_resolved));
        }
        if !brain_kind.is_empty() {
            resolved.insert("brain".into(), fill(&brain_resolved));
        }
        if let Some(t) = &task {
            let mut table = match fill(&t.params) {
                toml::Value::Table(table) => table,
                _ => toml::Table::new(),
            };
            table.insert("kind".into(), toml::Value::String(t.kind.clone()));
            for (k, v) in &t.numbers {
                table.insert(
                    k.clone(),
                    toml::Value::Array(v.iter().map(|x| toml::Value::Float(*x)).collect()),
                );
            }
            resolved.insert("task".into(), toml::Value::Table(table));
        }
        let resolved_toml = toml::to_string(&resolved).unwrap_or_default();

        Ok(Scenario {
            name,
            description: meta_text("description"),
            run,
            body_kind,
            body,
            body_resolved,
            brain_kind,
            brain,
            brain_resolved,
            events,
            record,
            analyses,
            figures,
            task,
            resolved_toml,
        })
    }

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

#[cfg(test)]
mod tests {
    use super::*;

    const MINI: &str = r#"
[scenario]
name = "mini"
[run]
duration = 1.0
[body]
kind = "oscillators"
[brain]
kind = "dep"
kappa = 0.5
[[event]]
at = 0.5
action = "freeze"
"#;

    #[test]
    fn parses_and_fills_defaults() {
        let s = Scenario::parse(MINI, "mini.toml", &[]).unwrap();
        assert_eq!(s.brain_resolved.num("kappa"), 0.5);
        assert_eq!(s.body_resolved.num("gamma"), 2.0);
        assert_eq!(s.events.len(), 1);
        assert!(s.resolved_toml.contains("time_dist"));
    }

    #[test]
    fn unknown_brain_key_names_nearest() {
        let text = MINI.replace("kappa = 0.5", "kapa = 0.5");
        let e = Scenario::parse(&text, "mini.toml", &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("`kapa`") && e.contains("`kappa`"), "{e}");
    }

    #[test]
    fn out_of_range_value_names_bounds() {
        let e = Scenario::parse(MINI, "mini.toml", &["brain.kappa=-3".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("brain.kappa") && e.contains("[0, 10000]"), "{e}");
    }

    #[test]
    fn set_overrides() {
        let s = Scenario::parse(
            MINI,
            "mini.toml",
            &["brain.kappa=1.25".into(), "run.duration=2".into()],
        )
        .unwrap();
        assert_eq!(s.brain_resolved.num("kappa"), 1.25);
        assert_eq!(s.duration(), 2.0);
        let e = Scenario::parse(MINI, "mini.toml", &["brian.kappa=1".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("brain"), "{e}");
    }

    #[test]
    fn set_event_keys_are_checked_before_the_run() {
        let text = format!(
            "{MINI}\n[[event]]\nat = 1\naction = \"set\"\nkey = \"brain.kapa\"\nvalue = 0.2\n"
        );
        let e = Scenario::parse(&text, "m.toml", &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("event[1].key") && e.contains("`kappa`"), "{e}");
    }

    #[test]
    fn unknown_section_and_bad_event() {
        let e = Scenario::parse(&format!("{MINI}\n[recrod]\ndecimate = 2\n"), "m.toml", &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("`record`"), "{e}");
        let e = Scenario::parse(
            &format!("{MINI}\n[[event]]\nat = 1\naction = \"froze\"\n"),
            "m.toml",
            &[],
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("freeze"), "{e}");
    }
}
