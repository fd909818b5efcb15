//! `somalab._native`: somalab's library for Python (docs/python.md). Brains, bodies, scenarios,
//! maps and DEP-RL's controller over numpy arrays; the pure-Python package `somalab` wraps it
//! with Gymnasium environments, MiniSom's and DEP-RL's interfaces and the readouts.

use pyo3::prelude::*;

mod body;
mod brain;
mod convert;
mod deprl;
mod errors;
mod registry;
mod run;
mod som;

/// The extension module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("__git_revision__", env!("SOMALAB_GIT_REV"))?;
    errors::register(m)?;
    registry::register(m)?;
    m.add_class::<brain::PyBrain>()?;
    m.add_class::<body::PyBody>()?;
    m.add_class::<som::PySom>()?;
    m.add_function(wrap_pyfunction!(som::minisom_train, m)?)?;
    m.add_function(wrap_pyfunction!(som::minisom_train_batch_offline, m)?)?;
    m.add_class::<deprl::PyDepRl>()?;
    m.add_function(wrap_pyfunction!(run::run_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(allow_large, m)?)?;
    Ok(())
}

/// Raises every resource bound 64× (or restores them), as `--allow-large` does for the command
/// line (README.md, "Reliability"): memory, work per simulated minute, output, sweep points,
/// video frames. Returns the previous setting.
#[pyfunction]
#[pyo3(signature = (on=true))]
fn allow_large(on: bool) -> bool {
    let was = somalab_core::limits::allow_large();
    somalab_core::limits::set_allow_large(on);
    was
}
