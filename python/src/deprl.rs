//! `DepRl`: DEP-RL's DEP controller (`somalab_brains::dep::deprl`) for batched environments;
//! `somalab.deprl.DEP` wraps it with DEP-RL's interface.

use std::collections::BTreeMap;

use numpy::PyArray1;
use pyo3::prelude::*;
use somalab_brains::dep::deprl::{DepRl, DepRlNorm, DepRlParams, DepRlState, QNorm};
use somalab_core::snapshot::Array;
use somalab_core::Snapshot;

use crate::convert::{self, first_non_finite};
use crate::errors::{bad, OrPy};

/// DEP-RL's controller for `n_env` environments of `n_motors` motors.
///
/// `DepRl(n_motors, n_env, kappa, tau, time_dist, buffer_size, s4avg, bias_rate,
/// normalization, q_norm_selector, regularization, with_learning)`, times in ticks.
#[pyclass(module = "somalab._native", name = "DepRl")]
pub struct PyDepRl {
    inner: DepRl,
}

fn count(key: &str, v: i64) -> PyResult<usize> {
    if v < 0 {
        return Err(bad(format!(
            "bad value for `{key}`: {v}; expected a count of ticks ≥ 0"
        )));
    }
    Ok(v as usize)
}

/// DEP-RL's parameters by its keys, checked for their names.
#[allow(clippy::too_many_arguments)]
fn deprl_params(
    kappa: f64,
    tau: i64,
    time_dist: i64,
    buffer_size: i64,
    s4avg: f64,
    bias_rate: f64,
    normalization: &str,
    q_norm_selector: &str,
    regularization: f64,
    with_learning: bool,
) -> PyResult<DepRlParams> {
    let normalization = match normalization {
        "independent" => DepRlNorm::Independent,
        "global" => DepRlNorm::Global,
        "none" => DepRlNorm::None,
        other => {
            return Err(bad(format!(
                "bad value for `normalization`: \"{other}\"; expected independent, global or none"
            )))
        }
    };
    let q_norm = match q_norm_selector {
        "l2" => QNorm::L2,
        "max" => QNorm::Max,
        "none" => QNorm::None,
        other => {
            return Err(bad(format!(
                "bad value for `q_norm_selector`: \"{other}\"; expected l2, max or none"
            )))
        }
    };
    Ok(DepRlParams {
        kappa,
        tau: count("tau", tau)?,
        time_dist: count("time_dist", time_dist)?,
        buffer_size: count("buffer_size", buffer_size)?,
        s4avg,
        bias_rate,
        normalization,
        q_norm,
        regularization,
        with_learning,
    })
}

#[pymethods]
impl PyDepRl {
    #[new]
    #[pyo3(signature = (n_motors, n_env=1, kappa=10000.0, tau=80, time_dist=60, buffer_size=600,
        s4avg=6.0, bias_rate=0.00002, normalization="independent", q_norm_selector="l2",
        regularization=32.0, with_learning=true))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        n_motors: usize,
        n_env: usize,
        kappa: f64,
        tau: i64,
        time_dist: i64,
        buffer_size: i64,
        s4avg: f64,
        bias_rate: f64,
        normalization: &str,
        q_norm_selector: &str,
        regularization: f64,
        with_learning: bool,
    ) -> PyResult<Self> {
        let params = deprl_params(
            kappa,
            tau,
            time_dist,
            buffer_size,
            s4avg,
            bias_rate,
            normalization,
            q_norm_selector,
            regularization,
            with_learning,
        )?;
        Ok(PyDepRl {
            inner: DepRl::new(params, n_motors, n_env).or_py()?,
        })
    }

    /// Environments stepped together.
    #[getter]
    fn n_env(&self) -> usize {
        self.inner.n_env()
    }

    /// Motors per environment.
    #[getter]
    fn n_motors(&self) -> usize {
        self.inner.n_motors()
    }

    /// Steps since the last reset.
    #[getter]
    fn t(&self) -> u64 {
        self.inner.t()
    }

    /// One step: observations `(n_env, n_motors)` in, actions `(n_env, n_motors)` out.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        obs: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.inner.n_motors();
        let (rows, x) = convert::rows("observations", obs, n)?;
        if rows != self.inner.n_env() {
            return Err(bad(format!(
                "observations: expected {} rows (one per environment), found {rows}",
                self.inner.n_env()
            )));
        }
        if let Some((i, v)) = first_non_finite(&x) {
            return Err(bad(format!(
                "observation [{}, {}] is {v}: DEP takes finite observations",
                i / n,
                i % n
            )));
        }
        let mut y = vec![0.0; x.len()];
        self.inner.step(&x, &mut y).or_py()?;
        Ok(convert::matrix(py, rows, n, y)?.into_any())
    }

    /// Steps over a whole sequence `(T, n_env, n_motors)` given as `(T·n_env, n_motors)` rows,
    /// with the interpreter lock released; returns the actions in the same layout.
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        obs: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.inner.n_motors();
        let per = n * self.inner.n_env();
        let (rows, x) = convert::rows("observations", obs, n)?;
        if rows % self.inner.n_env() != 0 {
            return Err(bad(format!(
                "observations: {rows} rows is no whole number of steps of {} environments",
                self.inner.n_env()
            )));
        }
        if let Some((i, v)) = first_non_finite(&x) {
            return Err(bad(format!(
                "observation value {i} is {v}: DEP takes finite observations"
            )));
        }
        let inner = &mut self.inner;
        let y = py.detach(|| {
            let mut y = vec![0.0; x.len()];
            for (o, a) in x.chunks(per).zip(y.chunks_mut(per)) {
                inner.step(o, a)?;
            }
            Ok::<_, somalab_core::Error>(y)
        });
        Ok(convert::matrix(py, rows, n, y.or_py()?)?.into_any())
    }

    /// Learning on or off (DEP-RL's `with_learning`).
    fn set_learning(&mut self, on: bool) {
        self.inner.set_learning(on)
    }

    /// Changes κ from the next step on.
    fn set_kappa(&mut self, kappa: f64) -> PyResult<()> {
        if !kappa.is_finite() {
            return Err(bad(format!(
                "bad value for `kappa`: {kappa}; expected a finite gain"
            )));
        }
        self.inner.set_kappa(kappa);
        Ok(())
    }

    /// Every parameter but `buffer_size` (which must stay as it is) changed mid-run, the
    /// buffer, matrices and step count kept, as DEP-RL's attribute assignments act.
    #[pyo3(signature = (kappa, tau, time_dist, buffer_size, s4avg, bias_rate, normalization,
        q_norm_selector, regularization, with_learning))]
    #[allow(clippy::too_many_arguments)]
    fn set_live(
        &mut self,
        kappa: f64,
        tau: i64,
        time_dist: i64,
        buffer_size: i64,
        s4avg: f64,
        bias_rate: f64,
        normalization: &str,
        q_norm_selector: &str,
        regularization: f64,
        with_learning: bool,
    ) -> PyResult<()> {
        let params = deprl_params(
            kappa,
            tau,
            time_dist,
            buffer_size,
            s4avg,
            bias_rate,
            normalization,
            q_norm_selector,
            regularization,
            with_learning,
        )?;
        self.inner.set_live(params).or_py()
    }

    /// `C`, flat `(n_env·n·n,)`.
    fn c<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.c())
    }

    /// `C_norm`, flat.
    fn c_norm<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.c_norm())
    }

    /// The biases `Cb`, flat `(n_env·n,)`.
    fn cb<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.cb())
    }

    /// The smoothed observation, flat `(n_env·n,)`.
    fn smoothed<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.smoothed())
    }

    /// The whole state as snapshot JSON (brain kind `deprl`).
    fn snapshot(&self) -> String {
        let s = self.inner.state();
        let (e, n) = (self.inner.n_env(), self.inner.n_motors());
        let per = e * n;
        let arr = |rows: usize, cols: usize, data: Vec<f64>| Array { rows, cols, data };
        let mut arrays = BTreeMap::new();
        arrays.insert("C".to_string(), arr(per, n, s.c));
        arrays.insert("C_norm".to_string(), arr(per, n, s.c_norm));
        arrays.insert("Cb".to_string(), arr(e, n, s.cb));
        arrays.insert("smoothed".to_string(), arr(e, n, s.smoothed));
        let entries = s.obs_buffer.len() / per;
        arrays.insert("obs_buffer".to_string(), arr(entries, per, s.obs_buffer));
        arrays.insert("act_buffer".to_string(), arr(entries, per, s.act_buffer));
        let mut scalars = BTreeMap::new();
        scalars.insert("t".to_string(), s.t as f64);
        scalars.insert("n_env".to_string(), e as f64);
        scalars.insert("n_motors".to_string(), n as f64);
        Snapshot::new("deprl", arrays, scalars).to_json()
    }

    /// Restores a state from `snapshot()` text of a controller of the same shape.
    fn restore(&mut self, snapshot: &str) -> PyResult<()> {
        let s = Snapshot::from_json(snapshot, "snapshot").or_py()?;
        if s.brain != "deprl" {
            return Err(bad(format!(
                "the snapshot is of a `{}` brain; a DEP-RL controller restores `deprl` snapshots",
                s.brain
            )));
        }
        let (e, n) = (self.inner.n_env(), self.inner.n_motors());
        if s.scalar("n_env").or_py()? != e as f64 || s.scalar("n_motors").or_py()? != n as f64 {
            return Err(bad(format!(
                "the snapshot is of {} environments × {} motors; this controller has {e} × {n}",
                s.scalar("n_env").or_py()?,
                s.scalar("n_motors").or_py()?
            )));
        }
        let get = |name: &str| -> PyResult<Vec<f64>> {
            s.arrays
                .get(name)
                .map(|a| a.data.clone())
                .ok_or_else(|| bad(format!("the snapshot has no `{name}`")))
        };
        let state = DepRlState {
            c: get("C")?,
            c_norm: get("C_norm")?,
            cb: get("Cb")?,
            smoothed: get("smoothed")?,
            obs_buffer: get("obs_buffer")?,
            act_buffer: get("act_buffer")?,
            t: s.scalar("t").or_py()? as u64,
        };
        self.inner.set_state(&state).or_py()
    }
}
