//! Local linear maps (Ritter 1991; review §4.3, eq. 10; som.md §2.6a): each node holds an input
//! centre `w_in`, an output `w_out` and a local Jacobian `A`; the first-order output is
//! `ŷ = w_out_c + A_c (x − w_in_c)` with the winner from the input part. Training:
//! `w_in += ε h (x − w_in)`, `w_out += ε' h (y − ŷ_i)`,
//! `A += ε' h (y − ŷ_i)(x − w_in)ᵀ / (‖x − w_in‖² + δ)`.

use super::lattice::Lattice;
use super::neighborhood::Neighborhood;
use super::schedule::Schedule;

/// Schedules of an LLM.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LlmConfig {
    /// Input dimension n.
    pub dim_in: usize,
    /// Output dimension m.
    pub dim_out: usize,
    /// Input-centre rate ε₀ and its schedule.
    pub epsilon: (f64, Schedule),
    /// Output and Jacobian rate ε'₀ and its schedule.
    pub epsilon_out: (f64, Schedule),
    /// Neighbourhood width σ₀ and its schedule.
    pub sigma: (f64, Schedule),
    /// Regulariser δ of the Jacobian step.
    pub delta: f64,
}

/// A local linear map on a lattice.
#[derive(Debug, Clone)]
pub struct Llm {
    cfg: LlmConfig,
    lattice: Lattice,
    w_in: Vec<f64>,
    w_out: Vec<f64>,
    a: Vec<f64>,
    h: Vec<f64>,
    scratch: Vec<f64>,
    y_local: Vec<f64>,
    dx: Vec<f64>,
}

impl Llm {
    /// An LLM whose input centres start at `w_in` (`N × n`), outputs at 0 and Jacobians at 0.
    pub fn new(cfg: LlmConfig, lattice: Lattice, w_in: Vec<f64>) -> Self {
        let n = lattice.len();
        Self {
            w_out: vec![0.0; n * cfg.dim_out],
            a: vec![0.0; n * cfg.dim_out * cfg.dim_in],
            h: vec![0.0; n],
            scratch: Vec::new(),
            y_local: vec![0.0; cfg.dim_out],
            dx: vec![0.0; cfg.dim_in],
            cfg,
            lattice,
            w_in,
        }
    }

    fn winner(&self, x: &[f64]) -> usize {
        let d = self.cfg.dim_in;
        let mut best = (f64::INFINITY, 0);
        for (i, w) in self.w_in.chunks_exact(d).enumerate() {
            let dist: f64 = w.iter().zip(x).map(|(a, b)| (a - b) * (a - b)).sum();
            if dist < best.0 {
                best = (dist, i);
            }
        }
        best.1
    }

    /// `ŷ_i(x) = w_out_i + A_i (x − w_in_i)` into `out`.
    fn local(&self, i: usize, x: &[f64], out: &mut [f64]) {
        let (n, m) = (self.cfg.dim_in, self.cfg.dim_out);
        for r in 0..m {
            let mut y = self.w_out[i * m + r];
            for c in 0..n {
                y += self.a[(i * m + r) * n + c] * (x[c] - self.w_in[i * n + c]);
            }
            out[r] = y;
        }
    }

    /// First-order output for `x`.
    pub fn predict(&self, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; self.cfg.dim_out];
        self.local(self.winner(x), x, &mut y);
        y
    }

    /// Zero-order output (VQTAM-like): the winner's `w_out`.
    pub fn predict_zero_order(&self, x: &[f64]) -> Vec<f64> {
        let m = self.cfg.dim_out;
        let c = self.winner(x);
        self.w_out[c * m..(c + 1) * m].to_vec()
    }

    /// The local Jacobian of node `i` (`m × n` row-major).
    pub fn jacobian(&self, i: usize) -> &[f64] {
        let k = self.cfg.dim_out * self.cfg.dim_in;
        &self.a[i * k..(i + 1) * k]
    }

    /// One supervised step with the pair `(x, y)` at time `t` of `t_max`.
    pub fn step(&mut self, x: &[f64], y: &[f64], t: f64, t_max: f64) {
        let (n, m) = (self.cfg.dim_in, self.cfg.dim_out);
        let c = self.winner(x);
        let eps = self.cfg.epsilon.1.value(self.cfg.epsilon.0, t, t_max);
        let eps_out = self
            .cfg
            .epsilon_out
            .1
            .value(self.cfg.epsilon_out.0, t, t_max);
        let sigma = self.cfg.sigma.1.value(self.cfg.sigma.0, t, t_max);
        Neighborhood::Gaussian.weights_fast(
            &self.lattice,
            c,
            sigma,
            &mut self.h,
            &mut self.scratch,
        );
        let mut yi = std::mem::take(&mut self.y_local);
        let mut dx = std::mem::take(&mut self.dx);
        for i in 0..self.lattice.len() {
            let h = self.h[i];
            if h < 1e-12 {
                continue;
            }
            self.local(i, x, &mut yi);
            for k in 0..n {
                dx[k] = x[k] - self.w_in[i * n + k];
            }
            let nrm = dx.iter().map(|v| v * v).sum::<f64>() + self.cfg.delta;
            for r in 0..m {
                let e = y[r] - yi[r];
                self.w_out[i * m + r] += eps_out * h * e;
                for k in 0..n {
                    self.a[(i * m + r) * n + k] += eps_out * h * e * dx[k] / nrm;
                }
            }
            for k in 0..n {
                self.w_in[i * n + k] += eps * h * dx[k];
            }
        }
        self.y_local = yi;
        self.dx = dx;
    }
}
