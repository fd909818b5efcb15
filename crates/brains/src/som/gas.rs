//! Neural gas (Martinetz et al.; review §4.2; docs/model/som.md §2.3): every node moves towards the sample
//! with weight `exp(−k_i/λ(t))`, `k_i` its distance rank (winner 0), and the TRN extension
//! (docs/model/som.md §2.4): competitive Hebbian edges between the two nearest nodes, aged and removed
//! after a lifetime `T(t) = T_i (T_f/T_i)^(t/t_max)`.

use super::schedule::Schedule;

/// Neural-gas hyper-parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GasConfig {
    /// Input dimension.
    pub dim: usize,
    /// Start step size ε₀.
    pub epsilon: f64,
    /// Schedule of ε (e.g. exponential 0.5 → 0.005).
    pub epsilon_schedule: Schedule,
    /// Start rank width λ₀.
    pub lambda: f64,
    /// Schedule of λ (e.g. exponential 10 → 0.01).
    pub lambda_schedule: Schedule,
}

/// A neural gas with an optional topology-representing graph.
#[derive(Debug, Clone)]
pub struct NeuralGas {
    cfg: GasConfig,
    weights: Vec<f64>,
    dist: Vec<f64>,
    order: Vec<usize>,
    /// Edge ages, `n × n`, `NO_EDGE` where there is none (TRN).
    ages: Vec<u32>,
    /// Lifetime `(T_i, T_f)`; `None` = plain neural gas.
    lifetime: Option<(f64, f64)>,
}

/// Marks an absent edge.
pub const NO_EDGE: u32 = u32::MAX;

impl NeuralGas {
    /// A gas with the given initial codebook (`n × d` row-major).
    pub fn new(cfg: GasConfig, weights: Vec<f64>) -> Self {
        let n = weights.len() / cfg.dim;
        Self {
            cfg,
            weights,
            dist: vec![0.0; n],
            order: (0..n).collect(),
            ages: Vec::new(),
            lifetime: None,
        }
    }

    /// Turns on the TRN graph with lifetime `T_i → T_f` (review: `0.1 N → 2 N`).
    pub fn with_edges(mut self, t_initial: f64, t_final: f64) -> Self {
        let n = self.len();
        self.ages = vec![NO_EDGE; n * n];
        self.lifetime = Some((t_initial, t_final));
        self
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.weights.len() / self.cfg.dim
    }

    /// True without nodes.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The codebook.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Node `i`.
    pub fn node(&self, i: usize) -> &[f64] {
        &self.weights[i * self.cfg.dim..(i + 1) * self.cfg.dim]
    }

    /// Whether the TRN graph joins `i` and `j`.
    pub fn has_edge(&self, i: usize, j: usize) -> bool {
        !self.ages.is_empty() && self.ages[i * self.len() + j] != NO_EDGE
    }

    /// All edges `(i, j)`, `i < j`.
    pub fn edges(&self) -> Vec<(usize, usize)> {
        let n = self.len();
        let mut e = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                if self.has_edge(i, j) {
                    e.push((i, j));
                }
            }
        }
        e
    }

    /// Distance ranks of every node for `x` (winner first), in `self.order`.
    fn rank(&mut self, x: &[f64]) {
        let d = self.cfg.dim;
        for (i, w) in self.weights.chunks_exact(d).enumerate() {
            self.dist[i] = w.iter().zip(x).map(|(a, b)| (a - b) * (a - b)).sum();
        }
        let dist = &self.dist;
        // Stable sort: equal distances keep index order (ties → lowest index first).
        self.order.sort_by(|&a, &b| dist[a].total_cmp(&dist[b]));
    }

    /// The node ranks `k_i` for `x` (0 = nearest).
    pub fn ranks(&mut self, x: &[f64]) -> Vec<usize> {
        self.rank(x);
        let mut k = vec![0; self.len()];
        for (r, &i) in self.order.iter().enumerate() {
            k[i] = r;
        }
        k
    }

    /// One step: ranks from the codebook before the update, the NG update, then the edges.
    pub fn step(&mut self, x: &[f64], t: f64, t_max: f64) {
        self.rank(x);
        let eps = self.cfg.epsilon_schedule.value(self.cfg.epsilon, t, t_max);
        let lambda = self.cfg.lambda_schedule.value(self.cfg.lambda, t, t_max);
        let d = self.cfg.dim;
        let (mu1, mu2) = (
            self.order[0],
            self.order.get(1).copied().unwrap_or(self.order[0]),
        );
        for (k, &i) in self.order.iter().enumerate() {
            let g = eps * (-(k as f64) / lambda).exp();
            if g < 1e-300 {
                break;
            }
            for j in 0..d {
                self.weights[i * d + j] += g * (x[j] - self.weights[i * d + j]);
            }
        }
        if let Some((ti, tf)) = self.lifetime {
            let n = self.len();
            let life = ti * (tf / ti).powf(t / t_max);
            if mu1 != mu2 {
                self.ages[mu1 * n + mu2] = 0;
                self.ages[mu2 * n + mu1] = 0;
            }
            for j in 0..n {
                if j == mu2 || j == mu1 || self.ages[mu1 * n + j] == NO_EDGE {
                    continue;
                }
                let a = self.ages[mu1 * n + j] + 1;
                let a = if f64::from(a) > life { NO_EDGE } else { a };
                self.ages[mu1 * n + j] = a;
                self.ages[j * n + mu1] = a;
            }
        }
    }

    /// Quantization error `mean ‖x − w_c‖`.
    pub fn quantization_error(&self, data: &[f64]) -> f64 {
        let d = self.cfg.dim;
        let n = data.len() / d;
        data.chunks_exact(d)
            .map(|x| {
                self.weights
                    .chunks_exact(d)
                    .map(|w| w.iter().zip(x).map(|(a, b)| (a - b) * (a - b)).sum::<f64>())
                    .fold(f64::INFINITY, f64::min)
                    .sqrt()
            })
            .sum::<f64>()
            / n as f64
    }
}
