//! `Som`: somalab's Kohonen map (docs/model/som.md §2.1) with MiniSom's conventions (node
//! `i·cols + j`, kernels and schedules by MiniSom's names); `somalab.som.MiniSom` wraps it with
//! MiniSom's interface.

use numpy::{
    PyArray1, PyReadonlyArray1, PyReadonlyArray2, PyReadwriteArray3, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use somalab_brains::som::minisom::{self, Distance};
use somalab_brains::som::{metrics, Lattice, Neighborhood, Schedule, Som, SomConfig, Topology};

use crate::convert::{self, vector};
use crate::errors::{bad, OrPy};

/// A self-organizing map on a rectangular or hexagonal lattice.
///
/// `Som(rows, cols, dim, sigma=1.0, learning_rate=0.5, neighborhood="gaussian",
/// topology="rectangular", decay="asymptotic_decay", sigma_decay="asymptotic_decay",
/// toroidal=False)`.
#[pyclass(module = "somalab._native", name = "Som")]
pub struct PySom {
    som: Som,
}

#[pymethods]
impl PySom {
    #[new]
    #[pyo3(signature = (rows, cols, dim, sigma=1.0, learning_rate=0.5, neighborhood="gaussian",
        topology="rectangular", decay="asymptotic_decay", sigma_decay="asymptotic_decay", toroidal=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        rows: usize,
        cols: usize,
        dim: usize,
        sigma: f64,
        learning_rate: f64,
        neighborhood: &str,
        topology: &str,
        decay: &str,
        sigma_decay: &str,
        toroidal: bool,
    ) -> PyResult<Self> {
        let topo = match topology {
            "rectangular" => Topology::Rectangular,
            "hexagonal" => Topology::Hexagonal,
            other => {
                return Err(bad(format!(
                    "bad value for `topology`: \"{other}\"; expected rectangular or hexagonal"
                )))
            }
        };
        let cfg = SomConfig {
            lattice: Lattice::new(rows, cols, topo, toroidal).or_py()?,
            dim,
            learning_rate,
            sigma,
            neighborhood: Neighborhood::from_name(neighborhood).or_py()?,
            eta_schedule: Schedule::from_name(decay).or_py()?,
            sigma_schedule: Schedule::from_name(sigma_decay).or_py()?,
        };
        Ok(PySom {
            som: Som::new(cfg).or_py()?,
        })
    }

    /// Input dimension.
    #[getter]
    fn dim(&self) -> usize {
        self.som.config().dim
    }

    /// `(rows, cols)`.
    #[getter]
    fn shape(&self) -> (usize, usize) {
        let l = self.som.config().lattice;
        (l.rows, l.cols)
    }

    /// The codebook, `(rows·cols, dim)`, node `i·cols + j` in row `i·cols + j` (a copy).
    fn weights<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let l = self.som.config().lattice;
        Ok(convert::matrix(
            py,
            l.len(),
            self.som.config().dim,
            self.som.weights().to_vec(),
        )?
        .into_any())
    }

    /// Replaces the codebook with a `(rows·cols, dim)` array.
    fn set_weights(&mut self, w: &Bound<'_, PyAny>) -> PyResult<()> {
        let (_, data) = convert::rows("weights", w, self.som.config().dim)?;
        if let Some((i, v)) = convert::first_non_finite(&data) {
            return Err(bad(format!(
                "weights: value {i} is {v}; weights must be finite"
            )));
        }
        self.som.set_weights(&data).or_py()
    }

    /// The winning node's flat index for sample `x` (ties to the lowest index).
    fn winner(&self, x: PyReadonlyArray1<'_, f64>) -> PyResult<usize> {
        let xs = vector("x", &x, self.som.config().dim)?;
        Ok(self.som.winner(xs))
    }

    /// The winner of every row of `data`, as flat indices.
    fn winners<'py>(
        &self,
        py: Python<'py>,
        data: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<u64>>> {
        let d = self.som.config().dim;
        let (_, x) = convert::rows("data", data, d)?;
        let w: Vec<u64> = x
            .chunks_exact(d)
            .map(|r| self.som.winner(r) as u64)
            .collect();
        Ok(PyArray1::from_vec(py, w))
    }

    /// One update with sample `x` at time `t` of `t_max`; returns the winner.
    fn update(&mut self, x: PyReadonlyArray1<'_, f64>, t: f64, t_max: f64) -> PyResult<usize> {
        let xs = vector("x", &x, self.som.config().dim)?.to_vec();
        Ok(self.som.update(&xs, t, t_max))
    }

    /// Trains on rows `order[k]` of `data` at decay times `times[k]` of `t_max` (MiniSom's
    /// `train` with its iteration indexes and decay rates); the interpreter lock is released.
    fn train(
        &mut self,
        py: Python<'_>,
        data: &Bound<'_, PyAny>,
        order: PyReadonlyArray1<'_, i64>,
        times: PyReadonlyArray1<'_, f64>,
        t_max: f64,
    ) -> PyResult<()> {
        let d = self.som.config().dim;
        let (rows, x) = convert::rows("data", data, d)?;
        if let Some((i, v)) = convert::first_non_finite(&x) {
            return Err(bad(format!(
                "data[{}, {}] is {v}: training data must be finite",
                i / d,
                i % d
            )));
        }
        let order = order
            .as_slice()
            .map_err(|_| bad("order: must be contiguous"))?
            .to_vec();
        let times = times
            .as_slice()
            .map_err(|_| bad("times: must be contiguous"))?
            .to_vec();
        if order.len() != times.len() {
            return Err(bad(format!(
                "order and times must have one entry per update ({} and {})",
                order.len(),
                times.len()
            )));
        }
        if let Some((k, &i)) = order
            .iter()
            .enumerate()
            .find(|(_, &i)| i < 0 || i as usize >= rows)
        {
            return Err(bad(format!(
                "order[{k}] = {i}: expected a row index in 0 … {}",
                rows.saturating_sub(1)
            )));
        }
        let som = &mut self.som;
        py.detach(|| {
            for (&i, &t) in order.iter().zip(&times) {
                let i = i as usize;
                som.update(&x[i * d..(i + 1) * d], t, t_max);
            }
        });
        Ok(())
    }

    /// MiniSom's quantization error: the mean distance of each row to its winner.
    fn quantization_error(&self, data: &Bound<'_, PyAny>) -> PyResult<f64> {
        let (n, x) = convert::rows("data", data, self.som.config().dim)?;
        if n == 0 {
            return Err(bad("data: at least one row is needed"));
        }
        Ok(metrics::quantization_error(&self.som, &x))
    }

    /// MiniSom's topographic error: the share of rows whose two best nodes are not neighbours
    /// (8-neighbourhood on rectangular lattices, 6 on hexagonal ones).
    fn topographic_error(&self, data: &Bound<'_, PyAny>) -> PyResult<f64> {
        let (n, x) = convert::rows("data", data, self.som.config().dim)?;
        if n == 0 {
            return Err(bad("data: at least one row is needed"));
        }
        if self.som.config().lattice.len() < 2 {
            return Err(bad("topographic error: the map needs at least two nodes"));
        }
        let adj = self.som.config().lattice.default_adjacency();
        Ok(metrics::topographic_error(&self.som, &x, adj))
    }

    /// How many rows of `data` each node wins, `(rows·cols,)`.
    fn hits<'py>(
        &self,
        py: Python<'py>,
        data: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<u64>>> {
        let (_, x) = convert::rows("data", data, self.som.config().dim)?;
        let h: Vec<u64> = metrics::hits(&self.som, &x)
            .into_iter()
            .map(|v| v as u64)
            .collect();
        Ok(PyArray1::from_vec(py, h))
    }
}

/// The map MiniSom's arguments describe, holding `weights` (`(x, y, d)` C-ordered).
#[allow(clippy::too_many_arguments)]
fn minisom_map(
    weights: &[f64],
    shape: &[usize],
    sigma: f64,
    learning_rate: f64,
    neighborhood: &str,
    topology: &str,
    decay: &str,
    sigma_decay: &str,
) -> PyResult<Som> {
    let topo = match topology {
        "rectangular" => Topology::Rectangular,
        "hexagonal" => Topology::Hexagonal,
        other => {
            return Err(bad(format!(
                "bad value for `topology`: \"{other}\"; expected rectangular or hexagonal"
            )))
        }
    };
    let mut som = Som::new(SomConfig {
        lattice: Lattice::new(shape[0], shape[1], topo, false).or_py()?,
        dim: shape[2],
        learning_rate,
        sigma,
        neighborhood: Neighborhood::from_name(neighborhood).or_py()?,
        eta_schedule: Schedule::from_name(decay).or_py()?,
        sigma_schedule: Schedule::from_name(sigma_decay).or_py()?,
    })
    .or_py()?;
    som.set_weights(weights).or_py()?;
    Ok(som)
}

fn finite_rows(what: &str, data: &PyReadonlyArray2<'_, f64>, dim: usize) -> PyResult<Vec<f64>> {
    let shape = data.shape();
    if shape[1] != dim {
        return Err(bad(format!(
            "Received {} features, expected {dim}.",
            shape[1]
        )));
    }
    let x: Vec<f64> = data.as_array().iter().copied().collect();
    if let Some((i, v)) = convert::first_non_finite(&x) {
        return Err(bad(format!(
            "{what}[{}, {}] is {v}: training data must be finite",
            i / dim,
            i % dim
        )));
    }
    Ok(x)
}

/// The codebook of `weights` as a mutable slice, the map it describes under MiniSom's named
/// functions, the training rows (finite, `input_len` columns) and the distance: what both
/// training paths start from.
#[allow(clippy::too_many_arguments)]
fn minisom_setup<'a>(
    weights: &'a mut PyReadwriteArray3<'_, f64>,
    data: &PyReadonlyArray2<'_, f64>,
    sigma: f64,
    learning_rate: f64,
    neighborhood: &str,
    topology: &str,
    decay: &str,
    sigma_decay: &str,
    distance: &str,
) -> PyResult<(&'a mut [f64], Som, Vec<f64>, Distance)> {
    let shape = weights.shape().to_vec();
    let w = weights
        .as_slice_mut()
        .map_err(|_| bad("weights: expected a C-ordered float64 array"))?;
    let som = minisom_map(
        w,
        &shape,
        sigma,
        learning_rate,
        neighborhood,
        topology,
        decay,
        sigma_decay,
    )?;
    let distance = Distance::from_name(distance).or_py()?;
    let x = finite_rows("data", data, shape[2])?;
    Ok((w, som, x, distance))
}

/// MiniSom's `train` on the codebook `weights` (`(x, y, d)` float64, C-ordered, changed in
/// place): update `k` uses row `order[k]` of `data` at decay time `times[k]` of `t_max`, its
/// winner the flat node `fixed[row]` where that is ≥ 0. The interpreter lock is released.
#[pyfunction]
#[pyo3(signature = (weights, data, order, times, t_max, fixed, sigma, learning_rate,
    neighborhood, topology, decay, sigma_decay, distance))]
#[allow(clippy::too_many_arguments)]
pub fn minisom_train(
    py: Python<'_>,
    mut weights: PyReadwriteArray3<'_, f64>,
    data: PyReadonlyArray2<'_, f64>,
    order: PyReadonlyArray1<'_, i64>,
    times: PyReadonlyArray1<'_, f64>,
    t_max: f64,
    fixed: PyReadonlyArray1<'_, i64>,
    sigma: f64,
    learning_rate: f64,
    neighborhood: &str,
    topology: &str,
    decay: &str,
    sigma_decay: &str,
    distance: &str,
) -> PyResult<()> {
    let shape = weights.shape().to_vec();
    let (w, mut som, x, distance) = minisom_setup(
        &mut weights,
        &data,
        sigma,
        learning_rate,
        neighborhood,
        topology,
        decay,
        sigma_decay,
        distance,
    )?;
    let rows = x.len() / shape[2];
    let order: Vec<usize> = order
        .as_array()
        .iter()
        .enumerate()
        .map(|(k, &i)| {
            usize::try_from(i)
                .ok()
                .filter(|&i| i < rows)
                .ok_or_else(|| {
                    bad(format!(
                        "order[{k}] = {i}: expected a row index in 0 … {}",
                        rows.saturating_sub(1)
                    ))
                })
        })
        .collect::<PyResult<_>>()?;
    let times: Vec<f64> = times.as_array().iter().copied().collect();
    if times.len() != order.len() {
        return Err(bad(format!(
            "order and times must have one entry per update ({} and {})",
            order.len(),
            times.len()
        )));
    }
    let nodes = shape[0] * shape[1];
    let fixed: Vec<Option<usize>> = fixed
        .as_array()
        .iter()
        .map(|&c| usize::try_from(c).ok().filter(|&c| c < nodes))
        .collect();
    py.detach(|| minisom::train(&mut som, &x, &order, &times, t_max, &fixed, distance));
    w.copy_from_slice(som.weights());
    Ok(())
}

/// MiniSom's `train_batch_offline` on the codebook `weights` (changed in place).
#[pyfunction]
#[pyo3(signature = (weights, data, iterations, sigma, learning_rate, neighborhood, topology,
    decay, sigma_decay, distance))]
#[allow(clippy::too_many_arguments)]
pub fn minisom_train_batch_offline(
    py: Python<'_>,
    mut weights: PyReadwriteArray3<'_, f64>,
    data: PyReadonlyArray2<'_, f64>,
    iterations: usize,
    sigma: f64,
    learning_rate: f64,
    neighborhood: &str,
    topology: &str,
    decay: &str,
    sigma_decay: &str,
    distance: &str,
) -> PyResult<()> {
    let (w, mut som, x, distance) = minisom_setup(
        &mut weights,
        &data,
        sigma,
        learning_rate,
        neighborhood,
        topology,
        decay,
        sigma_decay,
        distance,
    )?;
    py.detach(|| minisom::train_batch_offline(&mut som, &x, iterations, distance));
    w.copy_from_slice(som.weights());
    Ok(())
}
