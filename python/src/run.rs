//! `run_scenario`: a catalog scenario (or scenario file) run in memory, its products returned
//! as Python objects; nothing is written.

use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use somalab_core::{Cell, MemorySink, Quiet};
use somalab_experiments::{catalog, Report, Scenario};

use crate::convert::matrix;
use crate::errors::OrPy;

/// Parses a catalog name or scenario file with `--set` assignments and an optional seed.
pub fn scenario(name: &str, mut sets: Vec<String>, seed: Option<u64>) -> PyResult<Scenario> {
    if let Some(s) = seed {
        sets.push(format!("run.seed={s}"));
    }
    let (text, file) = catalog::load(name).or_py()?;
    Scenario::parse(&text, &file, &sets).or_py()
}

/// Runs a scenario in memory (the interpreter lock released) and returns a dict of its
/// products: `name`, `seed`, `scenario_toml`, `metrics_json`, `figures` (PNG bytes),
/// `tables`, `documents_json`, and for a closed loop `recording` (columns and rows),
/// `matrices` and `constants` (times and stacked snapshots), `events`, `failure`,
/// `snapshots` (JSON text), `ticks`.
#[pyfunction]
#[pyo3(signature = (name, set=None, seed=None))]
pub fn run_scenario<'py>(
    py: Python<'py>,
    name: &str,
    set: Option<Vec<String>>,
    seed: Option<u64>,
) -> PyResult<Bound<'py, PyDict>> {
    let sc = scenario(name, set.unwrap_or_default(), seed)?;
    let (report, sink) = py.detach(|| {
        let mut sink = MemorySink::default();
        let report = somalab_experiments::run(&sc, &mut sink, &mut Quiet);
        (report, sink)
    });
    let report = report.or_py()?;
    let out = PyDict::new(py);
    out.set_item("name", &sc.name)?;
    out.set_item("seed", sc.seed())?;
    out.set_item("scenario_toml", &sc.resolved_toml)?;
    out.set_item("metrics_json", report.metrics().to_json().to_string())?;
    let figures = PyDict::new(py);
    for (k, png) in &sink.figures {
        figures.set_item(k, PyBytes::new(py, png))?;
    }
    out.set_item("figures", figures)?;
    let tables = PyDict::new(py);
    for (k, t) in &sink.tables {
        let rows = PyList::empty(py);
        for r in &t.rows {
            let row = PyList::empty(py);
            for c in r {
                match c {
                    Cell::Num(v) => row.append(*v)?,
                    Cell::Text(s) => row.append(s)?,
                }
            }
            rows.append(row)?;
        }
        tables.set_item(k, (t.columns.clone(), rows))?;
    }
    out.set_item("tables", tables)?;
    out.set_item(
        "documents_json",
        serde_json::Value::Object(sink.documents.clone().into_iter().collect()).to_string(),
    )?;
    if let Report::Loop(lr) = &report {
        out.set_item("ticks", lr.ticks)?;
        out.set_item("simulated_s", lr.simulated_s)?;
        out.set_item("failure", lr.failure.as_ref().map(|f| f.to_string()))?;
        out.set_item(
            "analysis_error",
            lr.analysis_error.as_ref().map(|e| e.to_string()),
        )?;
    }
    if let Some(o) = sink.outcome {
        let rec = o.recording;
        let n = rec.columns.len();
        let rows = rec.rows();
        out.set_item("columns", rec.columns.clone())?;
        out.set_item("data", matrix(py, rows, n, rec.data.to_vec())?)?;
        let streams =
            |list: Vec<somalab_core::record::MatrixStream>| -> PyResult<Bound<'py, PyDict>> {
                let d = PyDict::new(py);
                for m in list {
                    let k = m.len();
                    let times = numpy::PyArray1::from_vec(py, m.times);
                    let stacked = numpy::ndarray::Array3::from_shape_vec(
                        (k, m.rows, m.cols),
                        m.data.to_vec(),
                    )
                    .map_err(|e| crate::errors::bad(format!("internal shape error: {e}")))?;
                    let stacked = numpy::PyArray3::from_owned_array(py, stacked);
                    d.set_item(&m.name, (times, stacked))?;
                }
                Ok(d)
            };
        out.set_item("matrices", streams(rec.matrices)?)?;
        out.set_item("constants", streams(rec.constants)?)?;
        let events = PyList::empty(py);
        for e in &o.events {
            events.append((e.t, &e.what, &e.detail))?;
        }
        out.set_item("events", events)?;
        let snaps = PyDict::new(py);
        for (k, s) in &o.snapshots {
            snaps.set_item(k, s.to_json())?;
        }
        out.set_item("snapshots", snaps)?;
    }
    Ok(out)
}
