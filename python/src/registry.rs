//! What a scenario can name, for Python: the catalog, the kinds of each section and their
//! parameters with units, bounds and help (the registry any front-end lists).

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use somalab_core::Kind;
use somalab_experiments::{catalog, kinds};

use crate::convert::to_object;
use crate::errors::OrPy;

/// `(name, description)` of every catalog scenario.
#[pyfunction]
fn catalog_list() -> Vec<(String, String)> {
    catalog::list()
}

/// The TOML text of a catalog scenario or a scenario file.
#[pyfunction]
fn scenario_text(name: &str) -> PyResult<String> {
    Ok(catalog::load(name).or_py()?.0)
}

/// `(name, about)` of every kind of a section (body, brain, task, analysis, figure).
#[pyfunction]
fn kinds_list(section: &str) -> PyResult<Vec<(String, String)>> {
    if !["body", "brain", "task", "analysis", "figure"].contains(&section) {
        return Err(crate::errors::bad(format!(
            "bad value for `section`: \"{section}\"; expected one of body, brain, task, analysis, figure"
        )));
    }
    Ok(kinds::list(section)
        .into_iter()
        .map(|(n, a)| (n.to_string(), a.to_string()))
        .collect())
}

/// Every parameter of `[section] kind = kind`, one dict each: name, type, default, min, max,
/// choices, unit, help.
#[pyfunction]
fn params<'py>(py: Python<'py>, section: &str, kind: &str) -> PyResult<Bound<'py, PyList>> {
    let reg = kinds::params(section, kind).or_py()?;
    let out = PyList::empty(py);
    for s in &reg.specs {
        let d = PyDict::new(py);
        d.set_item("name", s.name)?;
        d.set_item("unit", s.unit)?;
        d.set_item("help", s.help)?;
        d.set_item("translated", s.translated)?;
        if !s.translated {
            d.set_item("default", to_object(py, &s.default)?)?;
        } else {
            d.set_item("default", py.None())?;
        }
        match &s.kind {
            Kind::Num { min, max } => {
                d.set_item("type", "float")?;
                d.set_item("min", *min)?;
                d.set_item("max", *max)?;
            }
            Kind::Int { min, max } => {
                d.set_item("type", "int")?;
                d.set_item("min", *min)?;
                d.set_item("max", *max)?;
            }
            Kind::Bool => d.set_item("type", "bool")?,
            Kind::Choice(c) => {
                d.set_item("type", "choice")?;
                d.set_item("choices", c.to_vec())?;
            }
            Kind::Path => d.set_item("type", "path")?,
        }
        out.append(d)?;
    }
    for a in &reg.aliases {
        let d = PyDict::new(py);
        d.set_item("name", a.alias)?;
        d.set_item("alias_of", a.canonical)?;
        d.set_item("help", a.note)?;
        out.append(d)?;
    }
    Ok(out)
}

/// Adds the functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(catalog_list, m)?)?;
    m.add_function(wrap_pyfunction!(scenario_text, m)?)?;
    m.add_function(wrap_pyfunction!(kinds_list, m)?)?;
    m.add_function(wrap_pyfunction!(params, m)?)?;
    Ok(())
}
