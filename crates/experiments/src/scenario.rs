//! Scenario files (docs/architecture.md, "One run of a scenario"): TOML with `[scenario]`, `[run]`,
//! `[body]`, `[brain]`, `[[event]]`, `[record]`, `[[analysis]]` and `[[figure]]`. Every key is
//! checked; an unknown one is an error that names the nearest valid key. `--set a.b=v`
//! overrides a key before checking.

use std::collections::BTreeMap;

use somalab_core::experiment::RecordSpec;
use somalab_core::suggest::nearest;
use somalab_core::{Action, Error, Event, Params, Registry, Snapshot, Target, Value};

pub use crate::config::{BridgeParams, RecordParams, RunParams, Scenario, Section};
use crate::kinds::{self, SectionParams};

fn run_registry() -> Registry {
    RunParams::registry()
}

fn record_registry() -> Registry {
    RecordParams::registry()
}

const SECTIONS: &[&str] = &[
    "scenario", "run", "body", "brain", "event", "record", "analysis", "figure", "task", "bridge",
];

/// Which side of a closed loop a scenario file configures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// Body and brain in one process (`somalab run`): both are needed.
    Whole,
    /// The brain of `somalab serve`: `[body]` may be missing (the robot brings it).
    Brain,
    /// The body of `somalab robot`: `[brain]` may be missing (the server brings it).
    Body,
}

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
    "objects",
    "tall",
    "low",
    "factors",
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

/// The TOML value of the right-hand side of `key=value`: a number, flag, list or quoted
/// string as TOML reads it, else the bare word as text.
fn raw_value(raw: &str) -> toml::Value {
    let raw = raw.trim();
    let value = match format!("v = {raw}").parse::<toml::Table>() {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or(toml::Value::String(raw.to_string())),
        Err(_) => toml::Value::String(raw.trim_matches('"').to_string()),
    };
    match value {
        v @ (toml::Value::Integer(_)
        | toml::Value::Float(_)
        | toml::Value::Boolean(_)
        | toml::Value::String(_)
        | toml::Value::Array(_)) => v,
        _ => toml::Value::String(raw.trim_matches('"').to_string()),
    }
}

/// A run-time change `brain.KEY=VALUE` (or `KEY=VALUE`) for a brain of `kind`, checked
/// against the kind's registry as a `set` event is: the canonical key and the checked value.
pub fn brain_assignment(kind: &str, text: &str) -> Result<(String, Value), Error> {
    let (path, raw) = text.split_once('=').ok_or_else(|| Error::BadValue {
        key: "param".into(),
        value: format!("\"{text}\""),
        expected: "KEY=VALUE, e.g. brain.kappa=0.3".into(),
    })?;
    let path = path.trim();
    let key = path.strip_prefix("brain.").unwrap_or(path);
    if let Some((section, _)) = key.split_once('.') {
        return Err(Error::BadValue {
            key: "param".into(),
            value: format!("\"{text}\""),
            expected: format!(
                "a brain parameter (brain.KEY=VALUE): [{section}] cannot change while the brain serves"
            ),
        });
    }
    let value = to_value(&format!("brain.{key}"), &raw_value(raw))?;
    let (canonical, value) = (kinds::brain(kind)?.params)().check(key, &value)?;
    Ok((canonical.to_string(), value))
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
    const SETTABLE: &[&str] = &[
        "scenario", "run", "body", "brain", "record", "task", "bridge",
    ];
    if !SETTABLE.contains(&section) {
        return Err(Error::UnknownKey {
            section: "--set".into(),
            key: section.into(),
            suggestion: nearest(section, SETTABLE.iter().copied()),
        });
    }
    let value = raw_value(raw);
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

/// Bounds of the number lists that size what a task allocates (issue 18, class 1): the
/// smallest and largest item, and whether items are counts. Checked when the scenario is
/// parsed, so `check` refuses what the task could not allocate.
const LIST_BOUNDS: &[(&str, f64, f64, bool, &str)] = &[
    (
        "grids",
        2.0,
        100.0,
        true,
        "nodes per axis of a PSOM grid (g³ support vectors)",
    ),
    (
        "sides",
        1.0,
        1000.0,
        true,
        "the side of a square map (side² nodes)",
    ),
    (
        "seeds",
        0.0,
        9_007_199_254_740_992.0,
        true,
        "seeds, whole numbers",
    ),
];

/// The most items a number list may hold.
const MAX_LIST_ITEMS: usize = 10_000;

fn check_number_list(key: &str, full: &str, values: &[f64]) -> Result<(), Error> {
    if values.len() > MAX_LIST_ITEMS {
        return Err(Error::BadValue {
            key: full.into(),
            value: format!("{} items", values.len()),
            expected: format!("at most {MAX_LIST_ITEMS} items"),
        });
    }
    if let Some(&(_, lo, hi, whole, what)) = LIST_BOUNDS.iter().find(|b| b.0 == key) {
        if let Some(v) = values
            .iter()
            .find(|v| **v < lo || **v > hi || (whole && v.fract() != 0.0))
        {
            return Err(Error::BadValue {
                key: full.into(),
                value: v.to_string(),
                expected: format!(
                    "{}numbers from {lo} to {hi}: {what}",
                    if whole { "whole " } else { "" }
                ),
            });
        }
    }
    Ok(())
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

/// A figure's `file` is a name inside the run directory's `figures/`: no directory part, no
/// `..`, nothing absolute, so a scenario cannot write outside the run.
fn plain_file_name(key: &str, name: &str) -> Result<(), Error> {
    let bad = name.is_empty()
        || name.contains(['/', '\\', ':'])
        || name.starts_with('.')
        || name.chars().any(char::is_control);
    if bad {
        return Err(Error::BadValue {
            key: key.into(),
            value: format!("\"{name}\""),
            expected:
                "a plain file name such as \"swing\" (written as figures/NAME.png inside the \
                       run directory; no directory, no leading dot)"
                    .into(),
        });
    }
    Ok(())
}

fn section(
    what: &str,
    t: &toml::Table,
    registry: impl Fn(&str) -> Result<SectionParams, Error>,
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
                let values = number_list(&full, v)?;
                check_number_list(k, &full, &values)?;
                numbers.insert(k.clone(), values);
            } else {
                let words = string_list(&full, v)?;
                if k == "file" {
                    for w in &words {
                        plain_file_name(&full, w)?;
                    }
                }
                lists.insert(k.clone(), words);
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
    // A span must run forwards (`to` = 0 means the end of the run where a kind allows it).
    if let (Ok(from), Ok(to)) = (params.get::<f64>("from"), params.get::<f64>("to")) {
        if to > 0.0 && from >= to {
            return Err(Error::BadValue {
                key: format!("{what}.from"),
                value: format!("{from} s with to = {to} s"),
                expected: "a start before the end: from < to".into(),
            });
        }
    }
    Ok(Section {
        kind,
        params,
        lists,
        numbers,
    })
}

/// Whether `name` is one plain path component that can name a run directory: not empty, not
/// `.`/`..`, no `/`, `\\`, NUL or control character, not hidden (a leading `.` is reserved for
/// partial directories), at most 200 bytes. `key` names where the name came from.
pub fn check_dir_name(key: &str, name: &str) -> Result<(), Error> {
    let bad = name.is_empty()
        || name.len() > 200
        || name.starts_with('.')
        || name.contains(['/', '\\'])
        || name.chars().any(char::is_control);
    if bad {
        return Err(Error::BadValue {
            key: key.into(),
            value: format!("{name:?}"),
            expected: "a plain name of at most 200 bytes without '/', '\\' or control \
                       characters, not starting with '.' (it names a directory under runs/)"
                .into(),
        });
    }
    Ok(())
}

/// Checks a snapshot name (`store`, `recall`, `load`): it becomes the file
/// `snapshots/NAME.json` of the run directory, so only letters, digits, `-`, `_` and inner `.`.
pub fn check_snapshot_name(key: &str, name: &str) -> Result<(), Error> {
    let ok = !name.is_empty()
        && name.len() <= 64
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'));
    if ok {
        Ok(())
    } else {
        Err(Error::BadValue {
            key: key.to_string(),
            value: format!("\"{name}\""),
            expected: "a snapshot name of letters, digits, '-', '_' and '.' (not first), at \
                       most 64 characters: it names the file snapshots/NAME.json"
                .into(),
        })
    }
}

fn event(
    t: &toml::Table,
    index: usize,
    base: &std::path::Path,
    preloaded: &[(String, Snapshot)],
) -> Result<Event, Error> {
    let key = |k: &str| format!("event[{index}].{k}");
    let allowed = [
        "at", "action", "key", "value", "part", "force", "duration", "name", "path",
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
    let name = || -> Result<String, Error> {
        let n = text("name")?;
        check_snapshot_name(&key("name"), &n)?;
        Ok(n)
    };
    let at = num("at")?;
    if at < 0.0 {
        return Err(Error::BadValue {
            key: key("at"),
            value: at.to_string(),
            expected: "a time ≥ 0 s".into(),
        });
    }
    let actions = [
        "freeze", "unfreeze", "set", "push", "store", "recall", "load",
    ];
    let action = match text("action")?.as_str() {
        "freeze" => Action::Freeze,
        "unfreeze" => Action::Unfreeze,
        "set" => {
            let path = text("key")?;
            let (target, k) = match path.split_once('.') {
                Some(("brain", k)) => (Target::Brain, k.to_string()),
                Some(("body", k)) => (Target::Body, k.to_string()),
                Some(("run", k)) if somalab_core::schedule::LIVE_RUN_KEYS.contains(&k) => {
                    (Target::Run, k.to_string())
                }
                Some(("run", _)) => {
                    return Err(Error::BadValue {
                        key: key("key"),
                        value: format!("\"{path}\""),
                        expected: format!(
                            "a run setting that may change during a run: {}",
                            somalab_core::schedule::LIVE_RUN_KEYS
                                .iter()
                                .map(|k| format!("run.{k}"))
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    })
                }
                _ => {
                    return Err(Error::BadValue {
                        key: key("key"),
                        value: format!("\"{path}\""),
                        expected: "brain.KEY, body.KEY or run.sensor_noise".into(),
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
        "store" => Action::Store { name: name()? },
        "recall" => Action::Recall { name: name()? },
        "load" => {
            let path = text("path")?;
            if let Some((_, snapshot)) = preloaded.iter().find(|(p, _)| *p == path) {
                return Ok(Event {
                    at,
                    action: Action::Load {
                        name: name()?,
                        path,
                        snapshot: Box::new(snapshot.clone()),
                    },
                });
            }
            let file = if std::path::Path::new(&path).is_absolute() {
                std::path::PathBuf::from(&path)
            } else {
                base.join(&path)
            };
            let json = std::fs::read_to_string(&file).map_err(|e| Error::BadValue {
                key: key("path"),
                value: format!("\"{path}\""),
                expected: format!(
                    "a snapshot file that can be read ({}: {e}); paths are relative to the \
                     scenario file's folder",
                    file.display()
                ),
            })?;
            Action::Load {
                name: name()?,
                path,
                snapshot: Box::new(somalab_core::Snapshot::from_json(
                    &json,
                    &file.display().to_string(),
                )?),
            }
        }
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
        Self::parse_side(text, file, sets, Side::Whole)
    }

    /// [`Scenario::parse`] for one side of a networked loop: the other side's table may be
    /// missing (its kind is then empty).
    pub fn parse_side(
        text: &str,
        file: &str,
        sets: &[String],
        side: Side,
    ) -> Result<Scenario, Error> {
        Self::parse_with(text, file, sets, side, &[])
    }

    /// [`Scenario::parse`] with snapshot files already read: a `load` event whose path is one
    /// of `preloaded`'s takes that state instead of reading the file (a live session replays
    /// the state it loaded, whatever has happened to the file since).
    pub fn parse_preloaded(
        text: &str,
        file: &str,
        sets: &[String],
        preloaded: &[(String, Snapshot)],
    ) -> Result<Scenario, Error> {
        Self::parse_with(text, file, sets, Side::Whole, preloaded)
    }

    fn parse_with(
        text: &str,
        file: &str,
        sets: &[String],
        side: Side,
        preloaded: &[(String, Snapshot)],
    ) -> Result<Scenario, Error> {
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
        // The name makes the default run directory runs/NAME-TIMESTAMP: one plain component.
        check_dir_name("scenario.name", &name)?;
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
            .map(|t| section("task", t, |k| Ok((kinds::task(k)?.params)(k))))
            .transpose()?;
        if let Some(t) = &task {
            // The task would ignore these: say so instead of running without them.
            for loop_only in ["body", "brain", "event", "record", "analysis", "figure"] {
                if doc.contains_key(loop_only) {
                    return Err(Error::BadFile {
                        file: file.into(),
                        reason: format!(
                            "[{loop_only}] belongs to the closed loop, but this scenario is a \
                             [task] (`{}`), which runs its own protocol and would ignore it; \
                             remove [{loop_only}] (or the [task] table, for a closed loop)",
                            t.kind
                        ),
                    });
                }
            }
        }
        let empty = |section: &str| Params {
            section: section.into(),
            values: BTreeMap::new(),
        };
        let (body_kind, body, body_resolved) = match (&task, table(&doc, "body")?) {
            (Some(_), None) => (String::new(), BTreeMap::new(), empty("body")),
            (None, None) if side == Side::Brain => (String::new(), BTreeMap::new(), empty("body")),
            (_, body_t) => {
                let body_kind = kind_of("body", body_t)?;
                let body = scalars("body", body_t.unwrap_or(&toml::Table::new()), &["kind"])?;
                let reg = (kinds::body(&body_kind)?.params)();
                let mut body = body;
                // A file a body reads (an MJCF model) is named relative to the scenario's folder
                // (or, given by `--set`, to the current one), and kept as an absolute path, so
                // that a run directory's copy names the same file.
                let folder = std::path::Path::new(file)
                    .parent()
                    .unwrap_or(std::path::Path::new(""));
                for spec in reg
                    .specs
                    .iter()
                    .filter(|s| s.kind == somalab_core::param::Kind::Path)
                {
                    let from_set = sets.iter().any(|s| {
                        s.split_once('=')
                            .is_some_and(|(k, _)| k.trim() == format!("body.{}", spec.name))
                    });
                    if let Some(Value::Text(rel)) = body.get(spec.name) {
                        if std::path::Path::new(rel).is_relative() {
                            let joined = if from_set {
                                std::path::PathBuf::from(rel)
                            } else {
                                folder.join(rel)
                            };
                            let at = std::fs::canonicalize(&joined).unwrap_or(joined);
                            body.insert(
                                spec.name.to_string(),
                                Value::Text(at.display().to_string()),
                            );
                        }
                    }
                }
                let mut body_given = body.clone();
                // A kind whose registry lists `kind` checks it too; the resolved table names it always.
                if reg.spec("kind").is_some() {
                    body_given.insert("kind".into(), Value::Text(body_kind.clone()));
                }
                let mut resolved = reg.resolve(&body_given)?;
                resolved
                    .values
                    .insert("kind".into(), Value::Text(body_kind.clone()));
                (body_kind, body, resolved)
            }
        };
        let (brain_kind, brain, brain_resolved) = match (&task, table(&doc, "brain")?) {
            (Some(_), None) => (String::new(), BTreeMap::new(), empty("brain")),
            (None, None) if side == Side::Body => (String::new(), BTreeMap::new(), empty("brain")),
            (_, brain_t) => {
                let brain_kind = kind_of("brain", brain_t)?;
                let brain = scalars("brain", brain_t.unwrap_or(&toml::Table::new()), &["kind"])?;
                let reg = (kinds::brain(&brain_kind)?.params)();
                let mut brain_given = brain.clone();
                // A kind whose registry lists `kind` checks it too; the resolved table names it always.
                if reg.spec("kind").is_some() {
                    brain_given.insert("kind".into(), Value::Text(brain_kind.clone()));
                }
                let mut resolved = reg.resolve(&brain_given)?;
                resolved
                    .values
                    .insert("kind".into(), Value::Text(brain_kind.clone()));
                (brain_kind, brain, resolved)
            }
        };

        let events = array_of_tables(&doc, "event")?
            .into_iter()
            .enumerate()
            .map(|(i, t)| {
                event(
                    t,
                    i,
                    std::path::Path::new(file)
                        .parent()
                        .unwrap_or(std::path::Path::new("")),
                    preloaded,
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
        for (i, e) in events.iter().enumerate() {
            if let Action::Set { target, key, value } = &e.action {
                let reg = match target {
                    // The wiring is every file's: a brain side and a robot side both have it.
                    Target::Run => crate::config::RunParams::registry(),
                    Target::Brain | Target::Body => {
                        let (section, kind) = if *target == Target::Brain {
                            ("brain", &brain_kind)
                        } else {
                            ("body", &body_kind)
                        };
                        if kind.is_empty() {
                            return Err(Error::BadFile {
                                file: file.into(),
                                reason: format!(
                                    "event[{i}] sets {section}.{key}, but this file has no \
                                     [{section}]: the other side of the bridge owns it; move the \
                                     event to that side's file"
                                ),
                            });
                        }
                        if *target == Target::Brain {
                            (kinds::brain(kind)?.params)()
                        } else {
                            (kinds::body(kind)?.params)()
                        }
                    }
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
        // What a brain records by default is the brain kind's to say.
        let (mut matrices, mut constants) = if brain_kind.is_empty() {
            (Vec::new(), Vec::new())
        } else {
            let k = kinds::brain(&brain_kind)?;
            let owned = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
            (owned(k.record_matrices), owned(k.record_constants))
        };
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
        let rec = RecordParams::from_params(&record_registry().resolve(&rec_given)?)?;
        let run_ticks = (run.get::<f64>("duration")? * run.get::<f64>("control_hz")?).round();
        if task.is_none() && rec.decimate as f64 > run_ticks {
            return Err(Error::BadValue {
                key: "record.decimate".into(),
                value: rec.decimate.to_string(),
                expected: format!(
                    "at most the run's {run_ticks} ticks (run.duration × run.control_hz): a \
                     coarser decimation records nothing"
                ),
            });
        }
        let record = RecordSpec {
            decimate: rec.decimate as usize,
            matrices,
            matrix_every: rec.matrix_every as usize,
            constants,
            memory_bytes: (rec.memory_mb * (1u64 << 20) as f64) as usize,
        };
        let bridge_given = table(&doc, "bridge")?
            .map(|t| scalars("bridge", t, &[]))
            .transpose()?;
        let bridge_resolved =
            BridgeParams::registry().resolve(&bridge_given.clone().unwrap_or_default())?;
        let bridge = BridgeParams::from_params(&bridge_resolved)?;
        let analyses = array_of_tables(&doc, "analysis")?
            .into_iter()
            .map(|t| section("analysis", t, |k| Ok((kinds::analysis(k)?.params)(k))))
            .collect::<Result<Vec<_>, _>>()?;
        let figures = array_of_tables(&doc, "figure")?
            .into_iter()
            .map(|t| section("figure", t, |k| Ok((kinds::figure(k)?.params)(k))))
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
        // [bridge] is written out where it matters: on the bridge, or where the file has it.
        if side != Side::Whole || bridge_given.is_some() {
            resolved.insert("bridge".into(), fill(&bridge_resolved));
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
        // A loaded snapshot is written with the run (snapshots/NAME.json), so the run
        // directory's scenario names that copy and replays from the directory alone.
        if let Some(toml::Value::Array(list)) = resolved.get_mut("event") {
            for (e, t) in events.iter().zip(list.iter_mut()) {
                if let (Action::Load { name, .. }, toml::Value::Table(t)) = (&e.action, t) {
                    t.insert(
                        "path".into(),
                        toml::Value::String(format!("snapshots/{name}.json")),
                    );
                }
            }
        }
        let resolved_toml = toml::to_string(&resolved).unwrap_or_default();

        Ok(Scenario {
            name,
            description: meta_text("description"),
            run_params: RunParams::from_params(&run)?,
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
            bridge,
            resolved_toml,
        })
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn what_a_task_or_a_short_run_would_ignore_is_refused() {
        // Issue 18, class 4: a [body] beside a [task] (also through --set), and a decimation
        // coarser than the run.
        let task = "[scenario]\nname = \"t\"\n[task]\nkind = \"som-path\"\n";
        assert!(Scenario::parse(task, "t.toml", &[]).is_ok());
        let e = Scenario::parse(task, "t.toml", &["body.kind=\"oscillators\"".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("[body]") && e.contains("som-path"), "{e}");
        let lp = "[scenario]\nname = \"l\"\n[run]\nduration = 1.0\ncontrol_hz = 100.0\n\
                  [body]\nkind = \"oscillators\"\n[brain]\nkind = \"dep\"\n";
        assert!(Scenario::parse(lp, "l.toml", &["task.kind=\"som-path\"".into()]).is_err());
        assert!(Scenario::parse(lp, "l.toml", &["record.decimate=100".into()]).is_ok());
        let e = Scenario::parse(lp, "l.toml", &["record.decimate=101".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("record.decimate"), "{e}");
    }

    #[test]
    fn a_figure_file_cannot_leave_the_run_directory() {
        for file in ["../../x", "/tmp/x", "a/b", ".hidden", "", "c:x", "a\\b"] {
            let text = format!(
                "[scenario]\nname = \"f\"\n[body]\nkind = \"oscillators\"\n[brain]\nkind = \"dep\"\n\
                 [[figure]]\nkind = \"timeseries\"\nfile = [{file:?}]\n"
            );
            let e = Scenario::parse(&text, "f.toml", &[]).unwrap_err();
            assert!(e.to_string().contains("figure.file"), "{file}: {e}");
        }
        let ok =
            "[scenario]\nname = \"f\"\n[body]\nkind = \"oscillators\"\n[brain]\nkind = \"dep\"\n\
                  [[figure]]\nkind = \"timeseries\"\nfile = [\"swing.png\"]\n";
        assert!(Scenario::parse(ok, "f.toml", &[]).is_ok());
    }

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
        assert_eq!(s.brain_resolved.get::<f64>("kappa").unwrap(), 0.5);
        assert_eq!(s.body_resolved.get::<f64>("gamma").unwrap(), 2.0);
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
        assert_eq!(s.brain_resolved.get::<f64>("kappa").unwrap(), 1.25);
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
