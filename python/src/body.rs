//! `Body`: any body kind of the registry (the muscle arm and its objects, the soft arm, the
//! developmental arm, the oscillators …) stepped from Python.

use std::collections::BTreeMap;
use std::sync::Mutex;

use numpy::{PyArray1, PyArray3, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use somalab_analysis::render::{frame, Camera, Overlay};
use somalab_core::{Body, Channel, Scene, Value};
use somalab_experiments::kinds;

use crate::convert::{self, first_non_finite, table, to_object, vector};
use crate::errors::{bad, OrPy};

/// A robot body (`somalab_core::Body`): sensors, motors in [−1, 1], probes, time.
///
/// `Body(kind, seed=1, params=None)`: the body of `[body] kind = KIND` with the keys of
/// `somalab.params("body", KIND)`.
#[pyclass(module = "somalab._native", name = "Body")]
pub struct PyBody {
    inner: Mutex<Box<dyn Body>>,
    kind: String,
    given: BTreeMap<String, Value>,
    seed: u64,
    dt: f64,
    /// The camera of `render`, fixed at the first frame after a build or reset.
    camera: Mutex<Option<Camera>>,
}

fn lock(m: &Mutex<Box<dyn Body>>) -> std::sync::MutexGuard<'_, Box<dyn Body>> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

fn channels<'py>(py: Python<'py>, list: &[Channel]) -> PyResult<Bound<'py, PyList>> {
    let out = PyList::empty(py);
    for c in list {
        let d = PyDict::new(py);
        d.set_item("name", &c.name)?;
        d.set_item("unit", &c.unit)?;
        d.set_item("range", (c.range.0, c.range.1))?;
        out.append(d)?;
    }
    Ok(out)
}

impl PyBody {
    fn build(kind: &str, given: BTreeMap<String, Value>, seed: u64, dt: f64) -> PyResult<Self> {
        let body = kinds::body(kind).or_py()?.build(&given, seed).or_py()?;
        Ok(PyBody {
            inner: Mutex::new(body),
            kind: kind.to_string(),
            given,
            seed,
            dt,
            camera: Mutex::new(None),
        })
    }
}

#[pymethods]
impl PyBody {
    #[new]
    #[pyo3(signature = (kind, seed=1, params=None, dt=0.01))]
    fn new(kind: &str, seed: u64, params: Option<&Bound<'_, PyDict>>, dt: f64) -> PyResult<Self> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(bad(format!(
                "bad value for `dt`: {dt}; expected a control period > 0 in seconds"
            )));
        }
        Self::build(kind, table(params)?, seed, dt)
    }

    /// The body of a catalog scenario (or scenario file) with `set` applied as `--set` would;
    /// its `dt` is the scenario's control period.
    #[staticmethod]
    #[pyo3(signature = (name, set=None, seed=None))]
    fn from_scenario(name: &str, set: Option<Vec<String>>, seed: Option<u64>) -> PyResult<Self> {
        let sc = crate::run::scenario(name, set.unwrap_or_default(), seed)?;
        Self::build(&sc.body_kind, sc.body.clone(), sc.seed(), sc.dt())
    }

    /// The body kind.
    #[getter]
    fn kind(&self) -> &str {
        &self.kind
    }

    /// The seed it was built with.
    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }

    /// The control period this body is meant to be stepped with (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.dt
    }

    /// The parameters as given (defaults left out).
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in &self.given {
            d.set_item(k, to_object(py, v)?)?;
        }
        Ok(d)
    }

    /// Sensor channels: dicts of name, unit and nominal range.
    fn sensors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        channels(py, lock(&self.inner).sensors())
    }

    /// Motor channels (commands lie in [−1, 1]).
    fn motors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        channels(py, lock(&self.inner).motors())
    }

    /// Probe channels: recorded state that is no sensor (tensions, positions …).
    fn probes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        channels(py, lock(&self.inner).probes())
    }

    /// Number of sensors.
    #[getter]
    fn n_sensors(&self) -> usize {
        lock(&self.inner).sensors().len()
    }

    /// Number of motors.
    #[getter]
    fn n_motors(&self) -> usize {
        lock(&self.inner).motors().len()
    }

    /// The current sensor values.
    fn read_sensors<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let b = lock(&self.inner);
        let mut x = vec![0.0; b.sensors().len()];
        b.read_sensors(&mut x);
        PyArray1::from_vec(py, x)
    }

    /// The current probe values.
    fn read_probes<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let b = lock(&self.inner);
        let mut x = vec![0.0; b.probes().len()];
        b.read_probes(&mut x);
        PyArray1::from_vec(py, x)
    }

    /// Sets the motor commands (each in [−1, 1]), held until the next call.
    fn set_motors(&self, y: PyReadonlyArray1<'_, f64>) -> PyResult<()> {
        let mut b = lock(&self.inner);
        let ys = vector("motor commands", &y, b.motors().len())?;
        if let Some((i, v)) = first_non_finite(ys) {
            return Err(bad(format!(
                "motor command {i} is {v}: commands must be finite, in [−1, 1]"
            )));
        }
        b.set_motors(ys);
        Ok(())
    }

    /// The command that keeps the body safe and still.
    fn safe_command<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let b = lock(&self.inner);
        let mut y = vec![0.0; b.motors().len()];
        b.safe_command(&mut y);
        PyArray1::from_vec(py, y)
    }

    /// Advances the body by `dt` seconds (its control period when omitted); the interpreter
    /// lock is released meanwhile. A simulation that fails raises `SimulationError`.
    #[pyo3(signature = (dt=None))]
    fn step(&self, py: Python<'_>, dt: Option<f64>) -> PyResult<()> {
        let dt = dt.unwrap_or(self.dt);
        if !(dt.is_finite() && dt > 0.0) {
            return Err(bad(format!(
                "bad value for `dt`: {dt}; expected a step > 0 in seconds"
            )));
        }
        let inner = &self.inner;
        py.detach(|| lock(inner).step(dt))
            .map_err(|f| crate::errors::to_py(somalab_core::Error::Sim(f)))
    }

    /// Simulated time in seconds.
    #[getter]
    fn time(&self) -> f64 {
        lock(&self.inner).time()
    }

    /// Applies `force` (N, world frame) to the named part for `duration` seconds.
    fn push(&self, part: &str, force: [f64; 3], duration: f64) -> PyResult<()> {
        lock(&self.inner).push(part, force, duration).or_py()
    }

    /// Changes a parameter while running.
    fn set_param(&self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = convert::value(key, value)?;
        lock(&self.inner).set_param(key, &v).or_py()
    }

    /// Names of the body's inspectables.
    fn inspectables<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(py, lock(&self.inner).inspectables())
    }

    /// The current value of an inspectable.
    fn inspect<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        let b = lock(&self.inner);
        let what = format!("the {} body", self.kind);
        convert::inspect_named(py, b.as_ref(), name, &what)
    }

    /// Builds the body anew from its parameters (a new `seed`, or the same), at time 0.
    #[pyo3(signature = (seed=None))]
    fn reset(&mut self, seed: Option<u64>) -> PyResult<()> {
        let seed = seed.unwrap_or(self.seed);
        let body = kinds::body(&self.kind)
            .or_py()?
            .build(&self.given, seed)
            .or_py()?;
        *lock(&self.inner) = body;
        self.seed = seed;
        *self.camera.lock().unwrap_or_else(|p| p.into_inner()) = None;
        Ok(())
    }

    /// The body drawn now as an RGB image, `(height, width, 3)` uint8, without a GPU (the
    /// renderer of `somalab render`). The camera frames the body at the first call after a build
    /// or `reset` and then stays. Raises for a body kind that does not draw itself yet.
    #[pyo3(signature = (width=640, height=480, caption=None))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        width: u32,
        height: u32,
        caption: Option<String>,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        if !(64..=4096).contains(&width) || !(64..=4096).contains(&height) {
            return Err(bad(format!(
                "bad value for `width × height`: {width} × {height}; expected 64 … 4096 pixels each"
            )));
        }
        let b = lock(&self.inner);
        let mut probes = vec![0.0; b.probes().len()];
        b.read_probes(&mut probes);
        let mut scene = Scene::default();
        b.scene(&probes, &mut scene);
        let t = b.time();
        drop(b);
        let mut cam = self.camera.lock().unwrap_or_else(|p| p.into_inner());
        let camera = match *cam {
            Some(c) => c,
            None => {
                let bounds = scene.bounds().ok_or_else(|| {
                    bad(format!(
                        "the {} body does not draw itself yet (Body::scene); the muscle arm, soft arm, developmental arm and oscillators do",
                        self.kind
                    ))
                })?;
                let mut c = Camera::framing(bounds);
                c.span *= 1.6; // room for the motion to come
                *cam = Some(c);
                c
            }
        };
        drop(cam);
        let overlay = Overlay {
            caption: caption.unwrap_or_else(|| format!("{}   t = {t:.2} s", self.kind)),
            ..Overlay::default()
        };
        let rgb =
            frame(&scene, &camera, &overlay, width, height).map_err(|e| bad(e.to_string()))?;
        let a = numpy::ndarray::Array3::from_shape_vec((height as usize, width as usize, 3), rgb)
            .map_err(|e| bad(format!("internal shape error: {e}")))?;
        Ok(PyArray3::from_owned_array(py, a))
    }

    fn __repr__(&self) -> String {
        let b = lock(&self.inner);
        format!(
            "Body(kind={:?}, sensors={}, motors={}, probes={}, t={})",
            self.kind,
            b.sensors().len(),
            b.motors().len(),
            b.probes().len(),
            b.time()
        )
    }
}
