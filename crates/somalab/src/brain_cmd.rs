//! `somalab brain run`: a brain open loop over recorded sensor data, as from a real robot. Row t
//! of the input CSV (header line, one column per raw sensor) is the sensor vector at tick t; row
//! t of the output (header `y0,y1,…`) is the motor vector emitted at tick t.

use std::collections::BTreeMap;
use std::path::Path;

use crate::csvio::{read_numeric, NonFinite};
use somalab_core::suggest::nearest;
use somalab_core::{Error, Snapshot, Value};
use somalab_experiments::kinds;

fn read(path: &Path) -> Result<String, Error> {
    somalab_core::limits::read_text(path, somalab_core::limits::FILE_BYTES)
}

/// Runs the brain of `brain_file` over `sensors`, writing motor commands to `out`.
/// Returns the number of ticks.
pub fn run(
    brain_file: &Path,
    sensors: &Path,
    out: &Path,
    restore: Option<&Path>,
    save: Option<&Path>,
) -> Result<usize, Error> {
    let file = brain_file.display().to_string();
    let doc: toml::Table =
        read(brain_file)?
            .parse()
            .map_err(|e: toml::de::Error| Error::BadFile {
                file: file.clone(),
                reason: format!("not valid TOML: {}", e.to_string().trim()),
            })?;
    for k in doc.keys() {
        if !["run", "brain", "scenario"].contains(&k.as_str()) {
            return Err(Error::UnknownKey {
                section: file.clone(),
                key: k.clone(),
                suggestion: nearest(k, ["run", "brain"]),
            });
        }
    }
    let control_hz = match doc.get("run").and_then(|r| r.get("control_hz")) {
        Some(toml::Value::Integer(i)) if *i > 0 => *i as f64,
        Some(toml::Value::Float(f)) if *f > 0.0 && f.is_finite() => *f,
        Some(other) => {
            return Err(Error::BadValue {
                key: "run.control_hz".into(),
                value: other.to_string(),
                expected: "a rate > 0 in Hz".into(),
            })
        }
        None => 100.0,
    };
    let brain_t = doc
        .get("brain")
        .and_then(|b| b.as_table())
        .ok_or_else(|| Error::BadFile {
            file: file.clone(),
            reason: "it needs a [brain] table, e.g. kind = \"dep\"".into(),
        })?;
    let kind = brain_t
        .get("kind")
        .and_then(|k| k.as_str())
        .ok_or_else(|| Error::BadValue {
            key: "brain.kind".into(),
            value: "(missing)".into(),
            expected: format!(
                "a brain kind in quotes, one of {}",
                kinds::list("brain")
                    .iter()
                    .map(|k| k.0)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        })?
        .to_string();
    let brain_kind = kinds::brain(&kind)?;
    let mut given = BTreeMap::new();
    for (k, v) in brain_t {
        if k == "kind" {
            continue;
        }
        let value = match v {
            toml::Value::Integer(i) => Value::Num(*i as f64),
            toml::Value::Float(f) => Value::Num(*f),
            toml::Value::Boolean(b) => Value::Bool(*b),
            toml::Value::String(s) => Value::Text(s.clone()),
            other => {
                return Err(Error::BadValue {
                    key: format!("brain.{k}"),
                    value: other.to_string(),
                    expected: "a number, a flag or a word".into(),
                })
            }
        };
        given.insert(k.clone(), value);
    }
    let (columns, data) = read_numeric(
        &read(sensors)?,
        &sensors.display().to_string(),
        NonFinite::Refuse,
    )?;
    let n = columns.len();
    let context = kinds::BrainContext {
        n_sensors: n,
        n_motors: None,
        dt: 1.0 / control_hz,
        seed: 1,
    };
    let mut brain = brain_kind.build(&given, &context)?;
    if let Some(path) = restore {
        let s = Snapshot::from_json(&read(path)?, &path.display().to_string())?;
        brain.restore(&s)?;
    }
    let m = brain.n_outputs();
    let mut y = vec![0.0; m];
    let mut motors = Vec::with_capacity(data.len() / n.max(1) * m);
    let rows = data.len() / n.max(1);
    for (r, row) in data.chunks(n).enumerate() {
        brain.step(row, &mut y);
        // A non-finite command is no result: stop before anything is written.
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            return Err(Error::Numerical {
                what: "brain run".into(),
                reason: format!(
                    "motor y{i} is {} at data row {} (the brain's state went non-finite; are \
                     the sensor values scaled to about [−1, 1]?); nothing was written",
                    y[i],
                    r + 2
                ),
            });
        }
        motors.extend_from_slice(&y);
    }
    let columns: Vec<String> = (0..m).map(|i| format!("y{i}")).collect();
    let text = crate::csvio::numeric_csv(&out.display().to_string(), &columns, &motors)?;
    let snapshot = save.map(|_| brain.snapshot());
    if let Some(s) = &snapshot {
        if let Some((name, _)) = s
            .arrays
            .iter()
            .find(|(_, a)| a.data.iter().any(|v| !v.is_finite()))
        {
            return Err(Error::Numerical {
                what: "brain run".into(),
                reason: format!("the brain's `{name}` is not finite; no snapshot was written"),
            });
        }
    }
    crate::rundir::write_atomic(out, &text)?;
    if let (Some(path), Some(s)) = (save, snapshot) {
        crate::rundir::write_atomic(path, s.to_json().as_bytes())?;
    }
    Ok(rows)
}
