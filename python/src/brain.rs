//! `Brain`: any brain kind of the registry (DEP, the readout, the developmental agent, LLM
//! reaching) stepped from Python over numpy arrays.

use std::collections::BTreeMap;
use std::sync::Mutex;

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use somalab_core::{Brain, Snapshot, Value};
use somalab_experiments::kinds::{self, BrainContext};
use somalab_experiments::Scenario;

use crate::convert::{self, first_non_finite, table, to_object, vector};
use crate::errors::{bad, OrPy};

/// A learning controller from sensor values to motor values (`somalab_core::Brain`).
///
/// `Brain(kind, n_sensors, n_motors=None, dt=0.01, seed=1, params=None)`: the brain of
/// `[brain] kind = KIND` with the keys of `somalab.params("brain", KIND)`, for a body with
/// `n_sensors` sensors and `n_motors` motors (None: as `somalab brain run`, without a body),
/// controlled every `dt` seconds.
#[pyclass(subclass, module = "somalab._native", name = "Brain")]
pub struct PyBrain {
    inner: Mutex<Box<dyn Brain>>,
    kind: String,
    given: Mutex<BTreeMap<String, Value>>,
    context: BrainContext,
}

fn lock<T: ?Sized>(m: &Mutex<Box<T>>) -> std::sync::MutexGuard<'_, Box<T>> {
    // A panic elsewhere never leaves the brain half-written: the state is plain numbers.
    m.lock().unwrap_or_else(|p| p.into_inner())
}

impl PyBrain {
    fn build(kind: &str, given: BTreeMap<String, Value>, context: BrainContext) -> PyResult<Self> {
        let brain = kinds::brain(kind)
            .or_py()?
            .build(&given, &context)
            .or_py()?;
        Ok(PyBrain {
            inner: Mutex::new(brain),
            kind: kind.to_string(),
            given: Mutex::new(given),
            context,
        })
    }

    fn check_output(&self, y: &[f64], tick: Option<usize>) -> PyResult<()> {
        if let Some((i, v)) = first_non_finite(y) {
            let at = tick.map(|t| format!(" at row {t}")).unwrap_or_default();
            return Err(bad(format!(
                "motor y{i} is {v}{at}: the brain's state went non-finite (are the sensor \
                 values scaled to about [−1, 1]?)"
            )));
        }
        Ok(())
    }
}

#[pymethods]
impl PyBrain {
    #[new]
    #[pyo3(signature = (kind, n_sensors, n_motors=None, dt=0.01, seed=1, params=None))]
    fn new(
        kind: &str,
        n_sensors: usize,
        n_motors: Option<usize>,
        dt: f64,
        seed: u64,
        params: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(bad(format!(
                "bad value for `dt`: {dt}; expected a control period > 0 in seconds"
            )));
        }
        let context = BrainContext {
            n_sensors,
            n_motors,
            dt,
            seed,
        };
        Self::build(kind, table(params)?, context)
    }

    /// The brain of a catalog scenario (or scenario file), built for its body, with `set`
    /// applied as `--set` would (`["brain.kappa=0.3"]`).
    #[staticmethod]
    #[pyo3(signature = (name, set=None, seed=None))]
    fn from_scenario(name: &str, set: Option<Vec<String>>, seed: Option<u64>) -> PyResult<Self> {
        let sc = crate::run::scenario(name, set.unwrap_or_default(), seed)?;
        Self::for_scenario(&sc)
    }

    /// The brain kind (`dep` …).
    #[getter]
    fn kind(&self) -> &str {
        &self.kind
    }

    /// Sensor values per step.
    #[getter]
    fn n_inputs(&self) -> usize {
        lock(&self.inner).n_inputs()
    }

    /// Motor values per step.
    #[getter]
    fn n_outputs(&self) -> usize {
        lock(&self.inner).n_outputs()
    }

    /// The control period in seconds.
    #[getter]
    fn dt(&self) -> f64 {
        self.context.dt
    }

    /// One control tick: learn from the sensors `x` (learning on), then return the motor
    /// values. With `out`, they are written into that float64 array, which is returned.
    #[pyo3(signature = (x, out=None))]
    fn step<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray1<'py, f64>,
        out: Option<Bound<'py, PyArray1<f64>>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let mut b = lock(&self.inner);
        let xs = vector("x", &x, b.n_inputs())?;
        if let Some((i, v)) = first_non_finite(xs) {
            return Err(bad(format!(
                "sensor x{i} is {v}: a brain takes finite values"
            )));
        }
        let m = b.n_outputs();
        match out {
            Some(o) => {
                {
                    let mut rw = o
                        .try_readwrite()
                        .map_err(|_| bad("out: the array is borrowed"))?;
                    let ys = rw
                        .as_slice_mut()
                        .map_err(|_| bad("out: must be contiguous"))?;
                    if ys.len() != m {
                        return Err(bad(format!("out: expected {m} values, found {}", ys.len())));
                    }
                    b.step(xs, ys);
                    self.check_output(ys, None)?;
                }
                Ok(o.into_any())
            }
            None => {
                let mut y = vec![0.0; m];
                b.step(xs, &mut y);
                self.check_output(&y, None)?;
                Ok(PyArray1::from_vec(py, y).into_any())
            }
        }
    }

    /// Steps over every row of `X` (shape `(T, n_inputs)`) and returns the motor rows
    /// `(T, n_outputs)`; the interpreter lock is released meanwhile.
    fn run<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.n_inputs();
        let (t, data) = convert::rows("X", x, n)?;
        if let Some((i, v)) = first_non_finite(&data) {
            return Err(bad(format!(
                "X[{}, {}] is {v}: a brain takes finite values",
                i / n.max(1),
                i % n.max(1)
            )));
        }
        let inner = &self.inner;
        let result = py.detach(|| {
            let mut b = lock(inner);
            let m = b.n_outputs();
            let mut y = vec![0.0; t * m];
            for (row, ys) in data.chunks(n.max(1)).zip(y.chunks_mut(m.max(1))) {
                b.step(row, ys);
            }
            (m, y)
        });
        let (m, y) = result;
        if let Some((i, _)) = first_non_finite(&y) {
            self.check_output(&y[i / m * m..(i / m + 1) * m], Some(i / m))?;
        }
        Ok(convert::matrix(py, t, m, y)?.into_any())
    }

    /// Whether learning is on; set it to freeze or unfreeze the acting weights.
    #[getter]
    fn get_learning(&self) -> bool {
        lock(&self.inner).learning()
    }

    #[setter]
    fn set_learning(&self, on: bool) {
        lock(&self.inner).set_learning(on)
    }

    /// Changes a parameter while running (`kappa`, `tau` … for DEP).
    fn set_param(&self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = convert::value(key, value)?;
        lock(&self.inner).set_param(key, &v).or_py()?;
        self.given
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .insert(key.to_string(), v);
        Ok(())
    }

    /// The current value of a parameter: as given or last set, else its default.
    fn get_param<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        let reg = kinds::params("brain", &self.kind).or_py()?;
        let given = self.given.lock().unwrap_or_else(|p| p.into_inner()).clone();
        let canonical = reg.spec(key).map(|s| s.name).ok_or_else(|| {
            crate::errors::to_py(
                reg.check(key, &Value::Num(0.0))
                    .err()
                    .unwrap_or(somalab_core::Error::Other(format!("unknown key `{key}`"))),
            )
        })?;
        let resolved = reg.resolve(&given).or_py()?;
        match given.get(key).or_else(|| resolved.values.get(canonical)) {
            Some(v) => to_object(py, v),
            None => Ok(py.None().into_bound(py)),
        }
    }

    /// The parameters as given or set (defaults left out).
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in self.given.lock().unwrap_or_else(|p| p.into_inner()).iter() {
            d.set_item(k, to_object(py, v)?)?;
        }
        Ok(d)
    }

    /// Names of the inspectables (`C`, `C_hat`, `M`, `h` … for DEP).
    fn inspectables<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(py, lock(&self.inner).inspectables())
    }

    /// The current value of an inspectable: a float, a 1-D or a 2-D array (a copy).
    fn inspect<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        let b = lock(&self.inner);
        let what = format!("the {} brain", self.kind);
        convert::inspect_named(py, b.as_ref(), name, &what)
    }

    /// The whole learned state as a snapshot (JSON text, versioned and checksummed).
    fn snapshot(&self) -> String {
        lock(&self.inner).snapshot().to_json()
    }

    /// Restores a state from `snapshot()` text; kind and shapes must match.
    fn restore(&self, snapshot: &str) -> PyResult<()> {
        let s = Snapshot::from_json(snapshot, "snapshot").or_py()?;
        lock(&self.inner).restore(&s).or_py()
    }

    /// Writes the snapshot to `path` (atomically).
    fn save(&self, path: std::path::PathBuf) -> PyResult<()> {
        convert::write_atomic(&path.to_string_lossy(), &self.snapshot())
    }

    /// Restores the state saved at `path`.
    fn load(&self, path: std::path::PathBuf) -> PyResult<()> {
        let file = path.to_string_lossy().to_string();
        let text = std::fs::read_to_string(&path).map_err(|e| {
            pyo3::exceptions::PyOSError::new_err(format!("{file}: cannot read it ({e})"))
        })?;
        let s = Snapshot::from_json(&text, &file).or_py()?;
        lock(&self.inner).restore(&s).or_py()
    }

    fn __repr__(&self) -> String {
        format!(
            "Brain(kind={:?}, n_inputs={}, n_outputs={}, dt={})",
            self.kind,
            self.n_inputs(),
            self.n_outputs(),
            self.context.dt
        )
    }
}

impl PyBrain {
    /// The brain of a parsed scenario, built for its body's channels.
    pub fn for_scenario(sc: &Scenario) -> PyResult<Self> {
        let body = kinds::body(&sc.body_kind)
            .or_py()?
            .build(&sc.body, sc.seed())
            .or_py()?;
        let context = BrainContext {
            n_sensors: body.sensors().len(),
            n_motors: Some(body.motors().len()),
            dt: sc.dt(),
            seed: sc.seed(),
        };
        Self::build(&sc.brain_kind, sc.brain.clone(), context)
    }
}
