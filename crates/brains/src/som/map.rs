//! The online Kohonen map (docs/model/som.md §2.1): `c = argmin_i ‖x − w_i‖²` (ties to the lowest index),
//! then `w_i ← w_i + η(t)·h(i, c; σ(t))·(x − w_i)` for every node, with MiniSom's operation
//! order (`g = h·η`, then `w += g·(x − w)`), so that given MiniSom's data, start codebook and
//! sample order the final codebook agrees to rounding.

use nalgebra::{DMatrix, SymmetricEigen};
use somalab_core::{Error, Rng};

use super::lattice::Lattice;
use super::neighborhood::Neighborhood;
use super::schedule::Schedule;

/// The largest codebook a map may allocate: 4 GiB of f64 weights.
pub const MAX_CODEBOOK_BYTES: u64 = 4 << 30;

/// Hyper-parameters of a map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SomConfig {
    /// The lattice.
    pub lattice: Lattice,
    /// Input dimension d.
    pub dim: usize,
    /// Start learning rate η₀.
    pub learning_rate: f64,
    /// Start width σ₀ (lattice units).
    pub sigma: f64,
    /// Kernel.
    pub neighborhood: Neighborhood,
    /// Schedule of η.
    pub eta_schedule: Schedule,
    /// Schedule of σ.
    pub sigma_schedule: Schedule,
}

/// A self-organizing map: a contiguous `N × d` codebook on a lattice.
#[derive(Debug, Clone)]
pub struct Som {
    cfg: SomConfig,
    weights: Vec<f64>,
    h: Vec<f64>,
    scratch: Vec<f64>,
}

impl Som {
    /// A map with a zero codebook (initialise it before training).
    pub fn new(cfg: SomConfig) -> Result<Self, Error> {
        if cfg.dim == 0 {
            return Err(Error::BadValue {
                key: "dim".into(),
                value: "0".into(),
                expected: "at least one input column".into(),
            });
        }
        if !(cfg.sigma.is_finite() && cfg.sigma > 0.0) {
            return Err(Error::BadValue {
                key: "sigma".into(),
                value: cfg.sigma.to_string(),
                expected: "a width > 0".into(),
            });
        }
        if !(cfg.learning_rate.is_finite() && cfg.learning_rate > 0.0) {
            return Err(Error::BadValue {
                key: "learning_rate".into(),
                value: cfg.learning_rate.to_string(),
                expected: "a rate > 0".into(),
            });
        }
        let n = cfg.lattice.len();
        // The codebook is estimated before it is allocated (issue 18, class 1).
        let bytes = (n as u128) * (cfg.dim as u128) * 8;
        if bytes > MAX_CODEBOOK_BYTES as u128 {
            return Err(Error::BadValue {
                key: "nodes × dim".into(),
                value: format!("{n} × {}", cfg.dim),
                expected: format!(
                    "a codebook of at most {} GiB (this one needs {:.1} GiB): a smaller map, \
                     or fewer input columns",
                    MAX_CODEBOOK_BYTES >> 30,
                    bytes as f64 / (1u64 << 30) as f64
                ),
            });
        }
        Ok(Self {
            weights: vec![0.0; n * cfg.dim],
            h: vec![0.0; n],
            scratch: Vec::with_capacity(2 * cfg.lattice.rows + cfg.lattice.cols),
            cfg,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SomConfig {
        &self.cfg
    }

    /// The codebook, node after node (`N × d` row-major).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Codebook vector of node `i`.
    pub fn node(&self, i: usize) -> &[f64] {
        &self.weights[i * self.cfg.dim..(i + 1) * self.cfg.dim]
    }

    /// Replaces the codebook; its length must be `N·d`.
    pub fn set_weights(&mut self, w: &[f64]) -> Result<(), Error> {
        if w.len() != self.weights.len() {
            return Err(Error::BadValue {
                key: "codebook".into(),
                value: format!("{} values", w.len()),
                expected: format!(
                    "{} nodes × {} columns = {} values",
                    self.cfg.lattice.len(),
                    self.cfg.dim,
                    self.weights.len()
                ),
            });
        }
        self.weights.copy_from_slice(w);
        Ok(())
    }

    /// Initialises every node with a data row drawn uniformly (with replacement) from `data`.
    pub fn init_random_samples(&mut self, data: &[f64], rng: &mut Rng) {
        let d = self.cfg.dim;
        let n = data.len() / d;
        if n == 0 {
            return;
        }
        for i in 0..self.cfg.lattice.len() {
            let k = ((rng.uniform() * n as f64) as usize).min(n - 1);
            self.weights[i * d..(i + 1) * d].copy_from_slice(&data[k * d..(k + 1) * d]);
        }
    }

    /// Linear (PCA) initialisation as MiniSom 2.3.6: `mean + c1·pc1 + c2·pc2` with `c1`, `c2`
    /// spread over `linspace(−1, 1, rows)` and `linspace(−1, 1, cols)`, unit eigenvectors of
    /// the covariance, not scaled by the eigenvalues. Needs d ≥ 2.
    pub fn init_pca(&mut self, data: &[f64]) -> Result<(), Error> {
        let d = self.cfg.dim;
        let n = data.len() / d;
        if d < 2 || n < 2 {
            return Err(Error::Shape {
                what: "rows and columns of data for a PCA initialisation (at least 2 each)".into(),
                expected: 2,
                found: d.min(n),
            });
        }
        let x = DMatrix::from_row_slice(n, d, data);
        let mean = x.row_mean();
        let centred = DMatrix::from_fn(n, d, |r, c| x[(r, c)] - mean[c]);
        let cov = centred.transpose() * &centred / (n as f64 - 1.0);
        let eig = SymmetricEigen::new(cov);
        let mut order: Vec<usize> = (0..d).collect();
        order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
        let pc1 = eig.eigenvectors.column(order[0]);
        let pc2 = eig.eigenvectors.column(order[1]);
        let (rows, cols) = (self.cfg.lattice.rows, self.cfg.lattice.cols);
        let lin = |k: usize, n: usize| {
            if n == 1 {
                -1.0
            } else {
                -1.0 + 2.0 * k as f64 / (n - 1) as f64
            }
        };
        for a in 0..rows {
            for b in 0..cols {
                let (c1, c2) = (lin(a, rows), lin(b, cols));
                let i = a * cols + b;
                for j in 0..d {
                    self.weights[i * d + j] = mean[j] + c1 * pc1[j] + c2 * pc2[j];
                }
            }
        }
        Ok(())
    }

    /// Best-matching node (ties to the lowest index).
    pub fn winner(&self, x: &[f64]) -> usize {
        let d = self.cfg.dim;
        let mut best = (f64::INFINITY, 0);
        for (i, w) in self.weights.chunks_exact(d).enumerate() {
            let dist: f64 = w.iter().zip(x).map(|(a, b)| (a - b) * (a - b)).sum();
            if dist < best.0 {
                best = (dist, i);
            }
        }
        best.1
    }

    /// Best-matching node under a per-component weight mask `m` (VQTAM's projection P,
    /// docs/model/som.md §2.2): `argmin_i Σ_j m_j (x_j − w_ij)²`; masked-out components are never read.
    pub fn winner_masked(&self, x: &[f64], mask: &[f64]) -> usize {
        let d = self.cfg.dim;
        let mut best = (f64::INFINITY, 0);
        for (i, w) in self.weights.chunks_exact(d).enumerate() {
            let mut dist = 0.0;
            for j in 0..d {
                if mask[j] != 0.0 {
                    dist += mask[j] * (x[j] - w[j]) * (x[j] - w[j]);
                }
            }
            if dist < best.0 {
                best = (dist, i);
            }
        }
        best.1
    }

    /// One update whose winner is chosen under `mask`; every component is then adapted.
    pub fn update_masked(&mut self, x: &[f64], mask: &[f64], t: f64, t_max: f64) -> usize {
        let c = self.winner_masked(x, mask);
        self.adapt(x, c, t, t_max);
        c
    }

    /// Best and second-best nodes.
    pub fn two_winners(&self, x: &[f64]) -> (usize, usize) {
        let d = self.cfg.dim;
        let mut best = [(f64::INFINITY, 0usize); 2];
        for (i, w) in self.weights.chunks_exact(d).enumerate() {
            let dist: f64 = w.iter().zip(x).map(|(a, b)| (a - b) * (a - b)).sum();
            if dist < best[0].0 {
                best[1] = best[0];
                best[0] = (dist, i);
            } else if dist < best[1].0 {
                best[1] = (dist, i);
            }
        }
        (best[0].1, best[1].1)
    }

    /// One update with sample `x` at time `t` of `t_max`; returns the winner.
    pub fn update(&mut self, x: &[f64], t: f64, t_max: f64) -> usize {
        let c = self.winner(x);
        self.adapt(x, c, t, t_max);
        c
    }

    /// The SOM step towards `x` around a winner `c` chosen by the caller (MiniSom's `update`
    /// with its `win`): `w_i += η(t) h(i, c; σ(t)) (x − w_i)`.
    pub fn update_at(&mut self, x: &[f64], c: usize, t: f64, t_max: f64) {
        self.adapt(x, c, t, t_max);
    }

    /// The SOM step towards `x` around winner `c`.
    fn adapt(&mut self, x: &[f64], c: usize, t: f64, t_max: f64) {
        let eta = self
            .cfg
            .eta_schedule
            .value(self.cfg.learning_rate, t, t_max);
        let sigma = self.cfg.sigma_schedule.value(self.cfg.sigma, t, t_max);
        self.cfg.neighborhood.weights_fast(
            &self.cfg.lattice,
            c,
            sigma,
            &mut self.h,
            &mut self.scratch,
        );
        let d = self.cfg.dim;
        for (w, h) in self.weights.chunks_exact_mut(d).zip(&self.h) {
            let g = h * eta;
            if g != 0.0 {
                for (wj, xj) in w.iter_mut().zip(x) {
                    *wj += g * (xj - *wj);
                }
            }
        }
    }

    /// Trains on the rows of `data` (`n × d`) in the given order: update `t` uses row
    /// `order[t]`, with `t_max = order.len()`. An index past the data is an error (nothing is
    /// trained then).
    pub fn train(&mut self, data: &[f64], order: &[usize]) -> Result<(), Error> {
        let d = self.cfg.dim;
        let rows = data.len() / d;
        if let Some((t, &k)) = order.iter().enumerate().find(|(_, &k)| k >= rows) {
            return Err(Error::BadValue {
                key: format!("order[{t}]"),
                value: k.to_string(),
                expected: format!("a row index below {rows}"),
            });
        }
        let t_max = order.len() as f64;
        for (t, &k) in order.iter().enumerate() {
            let x = &data[k * d..(k + 1) * d];
            self.update_row(x, t as f64, t_max);
        }
        Ok(())
    }

    /// One epoch of Kohonen's batch map (no learning rate; docs/model/som.md §2.1):
    /// `w_i ← Σ_k h(i, c_k) x_k / Σ_k h(i, c_k)` with every winner `c_k` taken from the codebook
    /// before the epoch and the width σ of epoch `epoch` of `epochs`. Nodes with no weight left
    /// keep their vector. Needs the whole data set, so it is not for streams.
    pub fn batch_epoch(&mut self, data: &[f64], epoch: usize, epochs: usize) {
        let d = self.cfg.dim;
        let n_nodes = self.cfg.lattice.len();
        let sigma = self
            .cfg
            .sigma_schedule
            .value(self.cfg.sigma, epoch as f64, epochs as f64);
        let winners: Vec<usize> = data.chunks_exact(d).map(|x| self.winner(x)).collect();
        let mut num = vec![0.0; n_nodes * d];
        let mut den = vec![0.0; n_nodes];
        for (x, &c) in data.chunks_exact(d).zip(&winners) {
            self.cfg.neighborhood.weights_fast(
                &self.cfg.lattice,
                c,
                sigma,
                &mut self.h,
                &mut self.scratch,
            );
            for i in 0..n_nodes {
                let h = self.h[i];
                den[i] += h;
                for j in 0..d {
                    num[i * d + j] += h * x[j];
                }
            }
        }
        for i in 0..n_nodes {
            if den[i] > 1e-300 {
                for j in 0..d {
                    self.weights[i * d + j] = num[i * d + j] / den[i];
                }
            }
        }
    }

    fn update_row(&mut self, x: &[f64], t: f64, t_max: f64) {
        // `x` borrows the data, not the codebook, so no copy is needed.
        self.update(x, t, t_max);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::som::lattice::Topology;

    fn cfg(rows: usize, cols: usize, dim: usize) -> SomConfig {
        SomConfig {
            lattice: Lattice::new(rows, cols, Topology::Rectangular, false).unwrap(),
            dim,
            learning_rate: 0.5,
            sigma: 1.0,
            neighborhood: Neighborhood::Gaussian,
            eta_schedule: Schedule::Constant,
            sigma_schedule: Schedule::Constant,
        }
    }

    #[test]
    fn winner_is_brute_force_with_lowest_index_ties() {
        let mut som = Som::new(cfg(2, 2, 1)).unwrap();
        som.set_weights(&[0.0, 1.0, 1.0, 3.0]).unwrap();
        assert_eq!(som.winner(&[1.0]), 1);
        assert_eq!(
            som.winner(&[2.0]),
            1,
            "tie between 1 and 3 goes to the lower index"
        );
        assert_eq!(som.two_winners(&[2.9]), (3, 1));
    }

    #[test]
    fn tiny_sigma_moves_only_the_winner_by_eta() {
        let mut c = cfg(3, 3, 2);
        c.sigma = 1e-3;
        let mut som = Som::new(c).unwrap();
        let w: Vec<f64> = (0..18).map(|k| k as f64).collect();
        som.set_weights(&w).unwrap();
        let x = [4.2, 5.1];
        let win = som.update(&x, 0.0, 1.0);
        assert_eq!(win, 2);
        for i in 0..9 {
            for j in 0..2 {
                let expect = if i == win {
                    w[i * 2 + j] + 0.5 * (x[j] - w[i * 2 + j])
                } else {
                    w[i * 2 + j]
                };
                assert!((som.node(i)[j] - expect).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn one_d_chain_orders_on_uniform_data() {
        let mut c = cfg(1, 10, 1);
        c.sigma = 3.0;
        c.eta_schedule = Schedule::Exponential { end: 0.01 };
        c.sigma_schedule = Schedule::Exponential { end: 0.3 };
        let mut som = Som::new(c).unwrap();
        let mut rng = Rng::new(3);
        let data: Vec<f64> = (0..2000).map(|_| rng.uniform()).collect();
        som.init_random_samples(&data, &mut rng);
        let order: Vec<usize> = (0..10_000)
            .map(|_| (rng.uniform() * 2000.0) as usize)
            .collect();
        som.train(&data, &order).unwrap();
        let w = som.weights();
        let up = w.windows(2).all(|p| p[1] > p[0]);
        let down = w.windows(2).all(|p| p[1] < p[0]);
        assert!(up || down, "{w:?}");
    }

    #[test]
    fn pca_init_spans_the_leading_components() {
        // Data on a line along (1, 1)/√2 with small noise across: the map's corners sit at
        // mean ± pc1 ± pc2, so node (0,0) and node (rows−1, cols−1) differ by 2(pc1 + pc2).
        let mut rng = Rng::new(5);
        let mut data = Vec::new();
        for _ in 0..500 {
            let s = 4.0 * rng.normal();
            let e = 0.1 * rng.normal();
            data.extend([s + e + 1.0, s - e - 2.0]);
        }
        let mut som = Som::new(cfg(4, 3, 2)).unwrap();
        som.init_pca(&data).unwrap();
        let a = som.node(0).to_vec();
        let b = som.node(2).to_vec(); // (0, cols−1): differs by 2·pc2
        let c = som.node(9).to_vec(); // (rows−1, 0): differs by 2·pc1
        let pc1 = [(c[0] - a[0]) / 2.0, (c[1] - a[1]) / 2.0];
        let pc2 = [(b[0] - a[0]) / 2.0, (b[1] - a[1]) / 2.0];
        let s = std::f64::consts::FRAC_1_SQRT_2;
        // Sampling correlation of the along- and across-line noise (≈ 1/√500 · 0.1/4 ≈ 1e-3)
        // tilts the sample's principal axis by about that much.
        assert!((pc1[0].abs() - s).abs() < 5e-3 && (pc1[1].abs() - s).abs() < 5e-3);
        assert!(
            (pc1[0] * pc2[0] + pc1[1] * pc2[1]).abs() < 1e-12,
            "orthogonal"
        );
        assert!(
            (pc1[0] - pc1[1]).abs() < 5e-3,
            "pc1 along (1, 1): {pc1:?} {pc2:?}"
        );
    }
}
