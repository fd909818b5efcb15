//! Local linear maps (Ritter 1991; review §4.3, eq. 10; docs/model/som.md §2.6a): each node holds an input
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
    /// Rank-based (neural-gas) cooperation instead of the lattice: `h_i = exp(−k_i/σ)` with
    /// `k_i` the distance rank of node i's input centre (review §5.3, Walter & Schulten 1993).
    ranks: bool,
    order: Vec<usize>,
    dist: Vec<f64>,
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
            ranks: false,
            order: (0..n).collect(),
            dist: vec![0.0; n],
            h: vec![0.0; n],
            scratch: Vec::new(),
            y_local: vec![0.0; cfg.dim_out],
            dx: vec![0.0; cfg.dim_in],
            cfg,
            lattice,
            w_in,
        }
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.lattice.len()
    }

    /// True for a map without nodes (a checked lattice has at least one).
    pub fn is_empty(&self) -> bool {
        self.lattice.is_empty()
    }

    /// Sets node `i`'s input centre (e.g. to a first data point).
    pub fn set_input_centre(&mut self, i: usize, w: &[f64]) {
        let n = self.cfg.dim_in;
        self.w_in[i * n..(i + 1) * n].copy_from_slice(w);
    }

    /// The input centres (`N × n`), outputs (`N × m`) and Jacobians (`N × m × n`), row-major.
    pub fn parts(&self) -> (&[f64], &[f64], &[f64]) {
        (&self.w_in, &self.w_out, &self.a)
    }

    /// Replaces the schedules by constant rates (for externally driven annealing such as
    /// [`super::arras::Arras`]).
    pub fn set_rates(&mut self, epsilon: f64, epsilon_out: f64, sigma: f64) {
        self.cfg.epsilon = (epsilon, Schedule::Constant);
        self.cfg.epsilon_out = (epsilon_out, Schedule::Constant);
        self.cfg.sigma = (sigma, Schedule::Constant);
    }

    /// The first-order output of node `s` for `x` and the node itself (`(ŷ, s)`).
    pub fn predict_with_winner(&self, x: &[f64]) -> (Vec<f64>, usize) {
        let s = self.winner(x);
        let mut y = vec![0.0; self.cfg.dim_out];
        self.local(s, x, &mut y);
        (y, s)
    }

    /// Uses neural-gas rank cooperation (`h = exp(−k/σ)`) instead of the lattice neighbourhood.
    pub fn use_ranks(&mut self, on: bool) {
        self.ranks = on;
    }

    /// Fills `h` with the cooperation weights around winner `c` for input `x`.
    fn neighbourhood(&mut self, x: &[f64], c: usize, sigma: f64) {
        if !self.ranks {
            Neighborhood::Gaussian.weights_fast(
                &self.lattice,
                c,
                sigma,
                &mut self.h,
                &mut self.scratch,
            );
            return;
        }
        let n = self.cfg.dim_in;
        for (i, w) in self.w_in.chunks_exact(n).enumerate() {
            self.dist[i] = w.iter().zip(x).map(|(a, b)| (a - b) * (a - b)).sum();
        }
        let dist = &self.dist;
        self.order.sort_by(|&a, &b| dist[a].total_cmp(&dist[b]));
        for (k, &i) in self.order.iter().enumerate() {
            self.h[i] = (-(k as f64) / sigma).exp();
        }
    }

    /// Sets every node's output and Jacobian, e.g. to random values before visuomotor learning
    /// (whose Jacobian update needs `A ≠ 0` to produce a corrective move at all).
    pub fn set_outputs(&mut self, w_out: &[f64], a: &[f64]) {
        self.w_out.copy_from_slice(w_out);
        self.a.copy_from_slice(a);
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
        self.neighbourhood(x, c, sigma);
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

/// One trial of the Ritter–Martinetz–Schulten visuomotor rule (review §5.3; docs/model/som.md §2.6b) on a
/// map whose nodes hold retinal centres `w`, joint vectors `θ` and inverse Jacobians `A`
/// (stored in an [`Llm`] with input = retina, output = joints).
///
/// The target `u` selects the winner `s`. The coarse move is `θ0 = θ_s + A_s (u − w_s)` and the
/// fine move `θ1 = θ0 + A_s (u − v0)`; `observe` maps joint angles to the retinal position of
/// the hand. Learning uses `Δv = v1 − v0` and `Δθ = θ1 − θ0`:
/// `θ* = θ_s + A_s (u − v0)`, `A* = A_s + (Δθ − A_s Δv) Δvᵀ/(‖Δv‖² + δ)` (δ of the config:
/// on a redundant arm, joint motion in the null space moves the hand little, and without δ the
/// rank-one step would blow up),
/// `w_i += ε h (u − w_i)`, `θ_i += ε' h (θ* − θ_i)`, `A_i += ε' h (A* − A_i)`.
/// The `A` update is skipped when `‖Δv‖ < min_dv` (below the camera noise), and each joint's
/// corrective step `A_s (u − v0)` is clipped to `±max_correction` (a servo's step limit: early
/// on, a wild `A_s` would otherwise throw the arm around and teach the map nonsense).
/// Returns the retinal errors `(‖u − v0‖, ‖u − v1‖)` after the coarse and the fine move.
pub fn visuomotor_trial(
    llm: &mut Llm,
    u: &[f64],
    observe: &mut dyn FnMut(&[f64]) -> Vec<f64>,
    t: f64,
    t_max: f64,
    min_dv: f64,
    max_correction: f64,
) -> (f64, f64) {
    let mut reach = Reach::coarse(llm, u);
    let v0 = observe(&reach.theta0);
    reach.fine(llm, v0, max_correction);
    let v1 = observe(&reach.theta1);
    reach.learn(llm, &v1, t, t_max, min_dv)
}

/// One trial of [`visuomotor_trial`] in its three steps, for callers that move a body between
/// them (a closed loop): [`Reach::coarse`], then [`Reach::fine`] with the hand seen after the
/// coarse move, then [`Reach::learn`] with the hand seen after the fine move.
#[derive(Debug, Clone, PartialEq)]
pub struct Reach {
    s: usize,
    u: Vec<f64>,
    /// The coarse move θ0.
    pub theta0: Vec<f64>,
    v0: Vec<f64>,
    corr: Vec<f64>,
    /// The fine move θ1 (θ0 until [`Reach::fine`]).
    pub theta1: Vec<f64>,
}

impl Reach {
    /// The winner for target `u` and its coarse move `θ0 = θ_s + A_s (u − w_s)`.
    pub fn coarse(llm: &Llm, u: &[f64]) -> Self {
        let m = llm.cfg.dim_out;
        let s = llm.winner(u);
        let mut theta0 = vec![0.0; m];
        llm.local(s, u, &mut theta0);
        Self {
            s,
            u: u.to_vec(),
            theta1: theta0.clone(),
            theta0,
            v0: Vec::new(),
            corr: Vec::new(),
        }
    }

    /// The fine move `θ1 = θ0 + clip(A_s (u − v0))` from the hand `v0` seen after θ0.
    pub fn fine(&mut self, llm: &Llm, v0: Vec<f64>, max_correction: f64) {
        let (n, m) = (llm.cfg.dim_in, llm.cfg.dim_out);
        let a_s = llm.jacobian(self.s);
        let e0: Vec<f64> = self.u.iter().zip(&v0).map(|(a, b)| a - b).collect();
        self.corr = (0..m)
            .map(|r| (0..n).map(|c| a_s[r * n + c] * e0[c]).sum::<f64>())
            .map(|c| c.clamp(-max_correction, max_correction))
            .collect();
        self.theta1 = self
            .theta0
            .iter()
            .zip(&self.corr)
            .map(|(a, b)| a + b)
            .collect();
        self.v0 = v0;
    }

    /// `(‖u − v0‖, ‖u − v1‖)` without learning.
    pub fn errors(&self, v1: &[f64]) -> (f64, f64) {
        let norm = |w: &[f64]| {
            self.u
                .iter()
                .zip(w)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt()
        };
        (norm(&self.v0), norm(v1))
    }

    /// Learns from the hand `v1` seen after θ1; returns `(‖u − v0‖, ‖u − v1‖)`.
    pub fn learn(self, llm: &mut Llm, v1: &[f64], t: f64, t_max: f64, min_dv: f64) -> (f64, f64) {
        let (n, m) = (llm.cfg.dim_in, llm.cfg.dim_out);
        let Reach {
            s,
            u,
            theta0,
            v0,
            corr,
            theta1,
        } = self;
        let a_s = llm.jacobian(s).to_vec();
        let mul = |a: &[f64], v: &[f64]| -> Vec<f64> {
            (0..m)
                .map(|r| (0..n).map(|c| a[r * n + c] * v[c]).sum())
                .collect()
        };
        let dv: Vec<f64> = v1.iter().zip(&v0).map(|(a, b)| a - b).collect();
        let dtheta: Vec<f64> = theta1.iter().zip(&theta0).map(|(a, b)| a - b).collect();
        let theta_star: Vec<f64> = (0..m).map(|r| llm.w_out[s * m + r] + corr[r]).collect();
        let dv2: f64 = dv.iter().map(|v| v * v).sum();
        let a_star: Option<Vec<f64>> = (dv2.sqrt() >= min_dv).then(|| {
            let adv = mul(&a_s, &dv);
            let mut a = a_s.clone();
            for r in 0..m {
                for c in 0..n {
                    a[r * n + c] += (dtheta[r] - adv[r]) * dv[c] / (dv2 + llm.cfg.delta);
                }
            }
            a
        });
        let eps = llm.cfg.epsilon.1.value(llm.cfg.epsilon.0, t, t_max);
        let eps_out = llm.cfg.epsilon_out.1.value(llm.cfg.epsilon_out.0, t, t_max);
        let sigma = llm.cfg.sigma.1.value(llm.cfg.sigma.0, t, t_max);
        llm.neighbourhood(&u, s, sigma);
        for i in 0..llm.lattice.len() {
            let h = llm.h[i];
            if h < 1e-12 {
                continue;
            }
            for k in 0..n {
                llm.w_in[i * n + k] += eps * h * (u[k] - llm.w_in[i * n + k]);
            }
            for r in 0..m {
                llm.w_out[i * m + r] += eps_out * h * (theta_star[r] - llm.w_out[i * m + r]);
            }
            if let Some(a) = &a_star {
                let k = n * m;
                for q in 0..k {
                    llm.a[i * k + q] += eps_out * h * (a[q] - llm.a[i * k + q]);
                }
            }
        }
        let norm = |v: &[f64], w: &[f64]| {
            v.iter()
                .zip(w)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt()
        };
        (norm(&u, &v0), norm(&u, v1))
    }
}
