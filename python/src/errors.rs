//! somalab's one error enum as Python exceptions: `SomalabError` (a `ValueError`), and
//! `SimulationError` below it for a simulation that went non-finite.

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use somalab_core::Error;

create_exception!(
    _native,
    SomalabError,
    PyValueError,
    "Bad input or a failed computation in somalab; the message names the key, the value and the fix."
);
create_exception!(
    _native,
    SimulationError,
    SomalabError,
    "A simulation that went non-finite or left its physical range; the message names the time and the channel."
);

/// Adds the exception types to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("SomalabError", m.py().get_type::<SomalabError>())?;
    m.add("SimulationError", m.py().get_type::<SimulationError>())?;
    Ok(())
}

/// The Python exception for a somalab error.
pub fn to_py(e: Error) -> PyErr {
    match e {
        Error::Sim(_) => SimulationError::new_err(e.to_string()),
        other => SomalabError::new_err(other.to_string()),
    }
}

/// `?`-friendly conversion.
pub trait OrPy<T> {
    /// Converts the error into its Python exception.
    fn or_py(self) -> PyResult<T>;
}

impl<T> OrPy<T> for Result<T, Error> {
    fn or_py(self) -> PyResult<T> {
        self.map_err(to_py)
    }
}

/// A `SomalabError` with a message.
pub fn bad(msg: impl Into<String>) -> PyErr {
    SomalabError::new_err(msg.into())
}
