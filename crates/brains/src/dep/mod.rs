//! DEP, differential extrinsic plasticity (Der & Martius 2017, Front. Neurorobot. 11:8, Eqs. 1–9;
//! implemented as docs/model/dep.md §2.2, the LpzRobots tick order).
//!
//! One tick, with raw sensors `s_t`:
//! 1. delay copies `x_t = [s_t; s_{t−d}]` (`s_0` before tick d);
//! 2. optional smoothing `xs ← xs + (x − xs)/s4avg`;
//! 3. learning, from tick θ+1 on: `χ = x_t − x_{t−1}`, `v = x_{t−θ} − x_{t−θ−1}`, `μ = M χ`,
//!    `C ← C + (μ vᵀ − C)/τ`, then `Ĉ` from `C` by the chosen normalisation, then the bias;
//! 4. action `y_t = tanh(Ĉ x_t + h)`.
//!
//! `M = [m_sign·I, −I]` on the channels that have a motor, zero columns elsewhere.

mod config;
pub mod deprl;
mod tanh;

pub use config::{
    registry, DepConfig, Memory, Normalization, Rule, VelocityNorm, MODES, NORMALIZATIONS,
};

use std::collections::BTreeMap;
use std::sync::OnceLock;

use nalgebra::DMatrix;
use somalab_core::snapshot::Array;
use somalab_core::{Brain, Error, Inspect, Inspection, ParamSpec, Snapshot, Value};

/// Bias step clip and leak (docs/model/dep.md §6).
const BIAS_CLIP: f64 = 0.05;
const BIAS_LEAK: f64 = 0.001;

/// A ring buffer of fixed-length vectors, allocated once.
#[derive(Debug, Clone)]
struct History {
    dim: usize,
    cap: usize,
    data: Vec<f64>,
    /// Index of the newest entry.
    head: usize,
    /// How many entries are real inputs, newest first; older ones are copies of the oldest.
    real: usize,
}

impl History {
    fn new(dim: usize, cap: usize) -> Self {
        Self {
            dim,
            cap,
            data: vec![0.0; dim * cap],
            head: 0,
            real: 0,
        }
    }

    fn fill(&mut self, v: &[f64]) {
        for k in 0..self.cap {
            self.data[k * self.dim..(k + 1) * self.dim].copy_from_slice(v);
        }
        self.head = 0;
        self.real = 1;
    }

    fn push(&mut self, v: &[f64]) {
        self.head = (self.head + 1) % self.cap;
        let h = self.head;
        self.data[h * self.dim..(h + 1) * self.dim].copy_from_slice(v);
        self.real = (self.real + 1).min(self.cap);
    }

    /// Room for at least `cap` entries, keeping every entry held; the new, older places hold
    /// copies of the oldest, as a fresh history holds copies of its first input.
    fn grow(&mut self, cap: usize) {
        if cap <= self.cap {
            return;
        }
        let mut data = vec![0.0; self.dim * cap];
        // The newest entry goes to place 0; `back` steps before it to place cap − back.
        for back in 0..cap {
            let place = (cap - back) % cap;
            let src = self.get(back.min(self.cap - 1));
            data[place * self.dim..(place + 1) * self.dim].copy_from_slice(src);
        }
        self.data = data;
        self.cap = cap;
        self.head = 0;
    }

    /// Entry `back` steps before the newest (0 = newest).
    fn get(&self, back: usize) -> &[f64] {
        debug_assert!(back < self.cap);
        let i = (self.head + self.cap - back) % self.cap;
        &self.data[i * self.dim..(i + 1) * self.dim]
    }
}

/// The DEP controller.
#[derive(Debug, Clone)]
pub struct Dep {
    cfg: DepConfig,
    n_s: usize,
    n_m: usize,
    /// Averaged correlation matrix in strips of rows, each strip column after column (see
    /// [`c_index`]), so that a pass streams through it in memory order, every row's sums in
    /// lanes side by side.
    c: Vec<f64>,
    /// C row-major, formed on first read after a change.
    c_rows: OnceLock<Vec<f64>>,
    /// The normalisation's gain of each row: `Ĉ_ij = (g_i w_j) C_ij`. The tick acts through
    /// C and g, so Ĉ is written out only when someone reads it.
    gain: Vec<f64>,
    /// Ĉ, formed from C and g on first read after a change.
    c_hat_cache: OnceLock<Vec<f64>>,
    /// A Ĉ restored from a snapshot acts as given until the next normalisation.
    restored_c_hat: Option<Vec<f64>>,
    /// Bias.
    h: Vec<f64>,
    /// Inverse model M, `n_m × n_s`.
    m: Vec<f64>,
    /// M's non-zero entries, row by row in column order: M χ and (C Mᵀ)ᵢ touch only these.
    m_rows: Vec<Vec<(usize, f64)>>,
    /// The weight of each column of Ĉ before the normalisation: `extra_gain` for sensors
    /// without a motor (and their delay copies), 1 otherwise.
    col_w: Vec<f64>,
    /// One sum per row, reused by the normalisation.
    row_acc: Vec<f64>,
    /// The column and row factors of the passes over C.
    pass: PassFactors,
    /// Smoothed input.
    xs: Vec<f64>,
    /// Raw input with delay copies.
    x_raw: Vec<f64>,
    /// History of smoothed inputs.
    xhist: History,
    /// History of raw sensors for the delay copies.
    shist: History,
    /// Last two outputs (for the bias and for DHL).
    yhist: History,
    chi: Vec<f64>,
    v: Vec<f64>,
    mu: Vec<f64>,
    /// Ĉ x, the motor neurons' input before the bias.
    q: Vec<f64>,
    /// Ticks since start or restore.
    t: usize,
    learning: bool,
    /// Eigenvalues of R = Ĉ Mᵀ (real parts, imaginary parts, ln|λ|), sorted by modulus,
    /// refreshed every `eigen_every` ticks.
    eig_re: Vec<f64>,
    eig_im: Vec<f64>,
    ln_abs_eig: Vec<f64>,
}

impl Dep {
    /// A DEP controller with `C = c0·I`, zero bias and empty history.
    pub fn new(cfg: DepConfig) -> Result<Self, Error> {
        let n_s = cfg.n_inputs();
        let n_m = cfg.n_motors;
        if n_m == 0 || n_m > cfg.n_raw {
            return Err(Error::BadValue {
                key: "brain.motors".into(),
                value: n_m.to_string(),
                expected: format!("1 to {} motors (one per raw sensor at most)", cfg.n_raw),
            });
        }
        let mut m = vec![0.0; n_m * n_s];
        for i in 0..n_m {
            m[i * n_s + i] = cfg.m_sign;
            if cfg.delay > 0 {
                m[i * n_s + cfg.n_raw + i] = -1.0;
            }
        }
        let xcap = match cfg.memory {
            Memory::Ema => cfg.theta.saturating_add(2),
            Memory::Window => cfg.tau.saturating_add(cfg.theta).saturating_add(2),
        };
        config::memory_check(
            cfg.n_raw,
            cfg.delay > 0,
            xcap as f64,
            cfg.delay as f64,
            "the number of sensors, brain.tau, brain.time_dist or brain.delay (in ticks)",
        )?;
        let col_w: Vec<f64> = (0..n_s)
            .map(|j| {
                if j % cfg.n_raw >= n_m {
                    cfg.extra_gain
                } else {
                    1.0
                }
            })
            .collect();
        let mut dep = Dep {
            n_s,
            n_m,
            c: vec![0.0; n_m * n_s],
            c_rows: OnceLock::new(),
            gain: vec![0.0; n_m],
            c_hat_cache: OnceLock::new(),
            restored_c_hat: None,
            h: vec![0.0; n_m],
            m_rows: sparse_rows(&m, n_m, n_s),
            row_acc: vec![0.0; n_m],
            pass: PassFactors::new(&col_w, n_m),
            col_w,
            m,
            xs: vec![0.0; n_s],
            x_raw: vec![0.0; n_s],
            xhist: History::new(n_s, xcap),
            shist: History::new(cfg.n_raw, cfg.delay + 1),
            yhist: History::new(n_m, 2),
            chi: vec![0.0; n_s],
            v: vec![0.0; n_s],
            mu: vec![0.0; n_m],
            q: vec![0.0; n_m],
            t: 0,
            learning: cfg.learning,
            eig_re: vec![0.0; n_m],
            eig_im: vec![0.0; n_m],
            ln_abs_eig: vec![f64::NEG_INFINITY; n_m],
            cfg,
        };
        for i in 0..n_m {
            dep.c[c_index(n_m, n_s, i, i)] = dep.cfg.c0;
        }
        dep.normalize();
        Ok(dep)
    }

    /// The configuration.
    pub fn config(&self) -> &DepConfig {
        &self.cfg
    }

    /// Averaged correlation matrix C, `n_m × n_s` row-major.
    pub fn c(&self) -> &[f64] {
        self.c_rows.get_or_init(|| {
            let (n_m, n_s) = (self.n_m, self.n_s);
            let mut out = vec![0.0; n_m * n_s];
            for i in 0..n_m {
                for j in 0..n_s {
                    out[i * n_s + j] = self.c[c_index(n_m, n_s, i, j)];
                }
            }
            out
        })
    }

    /// Acting matrix Ĉ, `n_m × n_s` row-major (formed on first read after a tick).
    pub fn c_hat(&self) -> &[f64] {
        if let Some(r) = &self.restored_c_hat {
            return r;
        }
        self.c_hat_cache.get_or_init(|| {
            let (n_m, n_s) = (self.n_m, self.n_s);
            let mut out = vec![0.0; n_m * n_s];
            for (i, g) in self.gain.iter().enumerate() {
                for (j, wj) in self.col_w.iter().enumerate() {
                    out[i * n_s + j] = g * wj * self.c[c_index(n_m, n_s, i, j)];
                }
            }
            out
        })
    }

    /// Inverse model M, `n_m × n_s` row-major.
    pub fn m(&self) -> &[f64] {
        &self.m
    }

    /// Bias h.
    pub fn h(&self) -> &[f64] {
        &self.h
    }

    /// Sets the acting gain κ.
    pub fn set_kappa(&mut self, kappa: f64) {
        self.cfg.kappa = kappa;
        self.normalize();
    }

    /// `R = Ĉ Mᵀ` (`n_m × n_m`), the controller's linear response in motor space (docs/model/dep.md §8.1).
    pub fn response_matrix(&self) -> DMatrix<f64> {
        response_matrix(self.c_hat(), &self.m, self.n_m, self.n_s)
    }

    /// Eigenvalues `(re, im)` of `R = Ĉ Mᵀ`, sorted by modulus, largest first.
    pub fn eigenvalues(&self) -> Vec<(f64, f64)> {
        eigenvalues(&self.response_matrix())
    }

    fn refresh_eigenvalues(&mut self) {
        for (k, (re, im)) in self.eigenvalues().into_iter().enumerate() {
            self.eig_re[k] = re;
            self.eig_im[k] = im;
            self.ln_abs_eig[k] = re.hypot(im).ln();
        }
    }

    /// The row gains g of the chosen normalisation from the current C (Ĉ = diag(g) C W, with
    /// W the column weights); Ĉ itself is formed only when read.
    fn normalize(&mut self) {
        let n_m = self.n_m;
        let kappa = self.cfg.kappa;
        let eps = self.cfg.epsilon;
        // Columns of sensors without a motor (vision, and their delay copies) weigh
        // `extra_gain` before the normalisation (paper §3.8: ×3): `pass.w2` holds their squares.
        match self.cfg.normalization {
            Normalization::PerNeuron => {
                let mut norms = std::mem::take(&mut self.row_acc);
                let mut unused = std::mem::take(&mut self.q);
                columns_pass::<false, true, false>(
                    &mut self.c,
                    &self.pass,
                    &mut norms,
                    &mut unused,
                );
                self.q = unused;
                for (g, n) in self.gain.iter_mut().zip(&norms) {
                    *g = kappa / (n.sqrt() + eps);
                }
                self.row_acc = norms;
            }
            Normalization::PerNeuronLpz => {
                for i in 0..n_m {
                    let norm = self.row_response_norm(i);
                    self.gain[i] = kappa / (norm + eps);
                }
            }
            Normalization::Global => {
                let mut f2 = 0.0;
                for i in 0..n_m {
                    let r = self.row_response_norm(i);
                    f2 += r * r;
                }
                let g = kappa / (f2.sqrt() + eps);
                self.gain.iter_mut().for_each(|x| *x = g);
            }
            Normalization::None => self.gain.iter_mut().for_each(|x| *x = kappa),
        }
        self.changed();
    }

    /// C or g changed: a C or Ĉ formed or restored before no longer holds.
    fn changed(&mut self) {
        self.c_rows.take();
        self.c_hat_cache.take();
        self.restored_c_hat = None;
    }

    /// ‖(C Mᵀ)_i‖ without forming C Mᵀ.
    fn row_response_norm(&self, i: usize) -> f64 {
        let n_m = self.n_m;
        let mut s = 0.0;
        for mk in &self.m_rows {
            let r: f64 = mk
                .iter()
                .map(|&(j, b)| self.c[c_index(n_m, self.n_s, i, j)] * b)
                .sum();
            s += r * r;
        }
        s.sqrt()
    }

    /// Velocities of the pair that ends `back` ticks before now: χ into `self.chi`, v into `self.v`.
    fn velocities(&mut self, back: usize) {
        let theta = self.cfg.theta;
        let (a, b) = (self.xhist.get(back), self.xhist.get(back + 1));
        let (c, d) = (
            self.xhist.get(back + theta),
            self.xhist.get(back + theta + 1),
        );
        for j in 0..self.n_s {
            self.chi[j] = a[j] - b[j];
            self.v[j] = c[j] - d[j];
        }
        match self.cfg.velocity_norm {
            VelocityNorm::None => {}
            VelocityNorm::Paper { r } => {
                let n2: f64 = self.v.iter().map(|x| x * x).sum();
                let f = 1.0 / (n2 + r);
                self.v.iter_mut().for_each(|x| *x *= f);
            }
            VelocityNorm::Chi { c } => {
                let n: f64 = self.chi.iter().map(|x| x * x).sum::<f64>().sqrt();
                let f = 1.0 / (n + c);
                self.chi.iter_mut().for_each(|x| *x *= f);
            }
        }
    }

    /// μ from the current χ (DEP) or from the last two outputs (DHL).
    fn virtual_motor_velocity(&mut self) {
        match self.cfg.rule {
            Rule::Dep => {
                for (mu, mi) in self.mu.iter_mut().zip(&self.m_rows) {
                    *mu = mi.iter().map(|&(j, a)| a * self.chi[j]).sum();
                }
            }
            Rule::Dhl => {
                for i in 0..self.n_m {
                    self.mu[i] = self.yhist.get(0)[i] - self.yhist.get(1)[i];
                }
            }
        }
    }

    /// Learns from the newest sample; true when it also computed Ĉ x into `q`.
    fn learn(&mut self) -> bool {
        let (n_m, n_s) = (self.n_m, self.n_s);
        let theta = self.cfg.theta;
        match self.cfg.memory {
            Memory::Ema => {
                // The pair θ ticks back must be real inputs: θ + 2 of them.
                if self.xhist.real < theta + 2 {
                    return false;
                }
                self.velocities(0);
                self.virtual_motor_velocity();
                let u = 1.0 / self.cfg.tau as f64;
                if self.cfg.normalization == Normalization::PerNeuron {
                    // One pass over C updates it, finds each row's gain and acts (Ĉ x).
                    self.ema_learn_and_act(u);
                    self.bias_step();
                    return true;
                }
                self.prepare_pass(Some(u));
                let (mut unused_n, mut unused_d) = (
                    std::mem::take(&mut self.row_acc),
                    std::mem::take(&mut self.q),
                );
                columns_pass::<true, false, false>(
                    &mut self.c,
                    &self.pass,
                    &mut unused_n,
                    &mut unused_d,
                );
                (self.row_acc, self.q) = (unused_n, unused_d);
            }
            Memory::Window => {
                // docs/model/dep.md §2.3: W = min(t − θ, τ) − 2 products, the newest pair skipped.
                let avail = self.t.saturating_sub(theta).min(self.cfg.tau);
                if avail < 3 {
                    return false;
                }
                let w = avail - 2;
                self.c.iter_mut().for_each(|c| *c = 0.0);
                for k in 1..=w {
                    self.velocities(k);
                    self.virtual_motor_velocity();
                    for i in 0..n_m {
                        for j in 0..n_s {
                            self.c[c_index(n_m, n_s, i, j)] += self.mu[i] * self.v[j];
                        }
                    }
                }
            }
        }
        self.normalize();
        self.bias_step();
        false
    }

    /// The bias's homeostatic step from the last output (docs/model/dep.md §6).
    fn bias_step(&mut self) {
        if self.cfg.bias_rate > 0.0 {
            let y_prev = self.yhist.get(0);
            for i in 0..self.n_m {
                let step = (self.cfg.bias_rate * y_prev[i]).clamp(-BIAS_CLIP, BIAS_CLIP);
                self.h[i] -= step + BIAS_LEAK * self.h[i];
            }
        }
    }

    /// The EMA update with each row's norm and raw response in one pass over C, then the gains
    /// and `q = g ∘ d` (see [`columns_pass`]).
    fn ema_learn_and_act(&mut self, u: f64) {
        let (kappa, eps) = (self.cfg.kappa, self.cfg.epsilon);
        self.prepare_pass(Some(u));
        let mut norms = std::mem::take(&mut self.row_acc);
        columns_pass::<true, true, true>(&mut self.c, &self.pass, &mut norms, &mut self.q);
        for ((g, n), q) in self.gain.iter_mut().zip(&norms).zip(&mut self.q) {
            *g = kappa / (n.sqrt() + eps);
            *q *= *g;
        }
        self.row_acc = norms;
        self.changed();
    }

    /// The column factors of the next pass: `w_j x_j`, and with an EMA step of rate `u` the
    /// rows' pulls `u μ_i`.
    fn prepare_pass(&mut self, ema: Option<f64>) {
        let p = &mut self.pass;
        for ((wx, w), x) in p.wx.iter_mut().zip(&self.col_w).zip(&self.xs) {
            *wx = w * x;
        }
        if let Some(u) = ema {
            p.keep = 1.0 - u;
            for (pull, mu) in p.pull.iter_mut().zip(&self.mu) {
                *pull = u * mu;
            }
            p.v.copy_from_slice(&self.v);
        }
    }

    /// Ĉ x into `q` from C and the gains (or from a restored Ĉ).
    fn act(&mut self) {
        if let Some(ch) = &self.restored_c_hat {
            let xs = &self.xs;
            row_sums(ch, self.n_s, &mut self.q, |j, a| a * xs[j]);
            return;
        }
        self.prepare_pass(None);
        let mut unused = std::mem::take(&mut self.row_acc);
        columns_pass::<false, false, true>(&mut self.c, &self.pass, &mut unused, &mut self.q);
        self.row_acc = unused;
        for (q, g) in self.q.iter_mut().zip(&self.gain) {
            *q *= g;
        }
    }

    /// Pure DEP step; see the module documentation.
    pub fn tick(&mut self, s: &[f64], y: &mut [f64]) {
        let n_raw = self.cfg.n_raw;
        let d = self.cfg.delay;
        if self.t == 0 {
            self.shist.fill(s);
        } else {
            self.shist.push(s);
        }
        self.x_raw[..n_raw].copy_from_slice(s);
        if d > 0 {
            // Before tick d the history holds s_0 (filled at t = 0).
            let old = self.shist.get(d.min(self.t));
            self.x_raw[n_raw..].copy_from_slice(old);
        }
        if self.cfg.s4avg > 1.0 && self.t > 0 {
            for (xs, x) in self.xs.iter_mut().zip(&self.x_raw) {
                *xs += (x - *xs) / self.cfg.s4avg;
            }
        } else {
            self.xs.copy_from_slice(&self.x_raw);
        }
        if self.t == 0 {
            self.xhist.fill(&self.xs);
        } else {
            self.xhist.push(&self.xs);
        }
        let acted = self.learning && self.learn();
        if !acted {
            self.act();
        }
        if self.cfg.output_l2 {
            // DEP-RL: q̂ = q/(‖q‖+ε), y = tanh(κ q̂ + h); κ is applied a second time.
            let n: f64 = self.q.iter().map(|q| q * q).sum::<f64>().sqrt();
            let g = self.cfg.kappa / (n + self.cfg.epsilon);
            for i in 0..self.n_m {
                y[i] = g * self.q[i] + self.h[i];
            }
        } else {
            for i in 0..self.n_m {
                y[i] = self.q[i] + self.h[i];
            }
        }
        tanh::tanh_in_place(&mut y[..self.n_m]);
        self.yhist.push(y);
        if self.cfg.eigen_every > 0 && self.t % self.cfg.eigen_every == 0 {
            self.refresh_eigenvalues();
        }
        self.t += 1;
    }
}

/// The strips of rows the passes over C take, widest first: [`STRIPS`]`[0]` rows at a time
/// while they last, then the next width.
const STRIPS: [usize; 3] = [16, 4, 1];

/// The strip holding row `i` of `n_m`: its first row and its width.
fn strip_of(n_m: usize, i: usize) -> (usize, usize) {
    let mut i0 = 0;
    for width in STRIPS {
        let end = i0 + (n_m - i0) / width * width;
        if i < end {
            return (i0 + (i - i0) / width * width, width);
        }
        i0 = end;
    }
    unreachable!("row {i} of {n_m}: the last strip width is 1")
}

/// Where `C_ij` of an `n_m × n_s` C lives: the strip of width S from row i0 holds its rows'
/// values column after column, S per column, from `i0 · n_s` on.
fn c_index(n_m: usize, n_s: usize, i: usize, j: usize) -> usize {
    let (i0, width) = strip_of(n_m, i);
    i0 * n_s + j * width + (i - i0)
}

/// The column factors of a pass over C: what [`columns_pass`] reads besides C.
#[derive(Debug, Clone)]
struct PassFactors {
    /// `1 − u` of the EMA step.
    keep: f64,
    /// `u μ_i`, one per row.
    pull: Vec<f64>,
    /// The older velocity v, one per column.
    v: Vec<f64>,
    /// `w_j²`, the column weights squared.
    w2: Vec<f64>,
    /// `w_j x_j`, one per column.
    wx: Vec<f64>,
}

impl PassFactors {
    fn new(col_w: &[f64], n_m: usize) -> Self {
        Self {
            keep: 1.0,
            pull: vec![0.0; n_m],
            v: vec![0.0; col_w.len()],
            w2: col_w.iter().map(|w| w * w).collect(),
            wx: vec![0.0; col_w.len()],
        }
    }
}

/// One pass over C, stored in strips ([`c_index`]), doing what its flags ask:
///
/// - `LEARN`: the EMA step `C_ij ← (1 − u) C_ij + (u μ_i) v_j` (docs/model/dep.md §2.2, the
///   Euler step of Eq. 5 written as a convex blend);
/// - `NORM`: each row's squared weighted norm `norms_i = Σ_j w_j² C_ij²` of the new C (§4);
/// - `ACT`: each row's raw response `d_i = Σ_j C_ij (w_j x_j)`, so that `Ĉ x = g ∘ d`.
///
/// Every product and its sum are one fused multiply-add (one rounding), and every row's sums
/// run in column order from −0.0, so the result is the plain loops' (tests.rs) bit for bit
/// whatever the CPU: with FMA hardware the rows go side by side in vector lanes; without it
/// `f64::mul_add` computes the same correctly rounded values in software.
fn columns_pass<const LEARN: bool, const NORM: bool, const ACT: bool>(
    c: &mut [f64],
    f: &PassFactors,
    norms: &mut [f64],
    d: &mut [f64],
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has AVX2 and FMA, checked just above.
        unsafe { fma::columns_pass::<LEARN, NORM, ACT>(c, f, norms, d) };
        return;
    }
    columns_pass_lanes::<LEARN, NORM, ACT>(c, f, norms, d);
}

/// [`columns_pass`] with AVX2 and FMA: strips of 16 rows in four 4-lane vectors per sum (enough
/// independent sums to hide a fused multiply-add's latency, few enough to stay in the 16
/// registers), the rows left over by the portable strips, all with the same operations per lane,
/// so both builds give the same bits.
#[cfg(target_arch = "x86_64")]
mod fma {
    use super::{pass_strip, PassFactors};
    use std::arch::x86_64::{
        __m256d, _mm256_fmadd_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_set1_pd, _mm256_storeu_pd,
    };

    #[target_feature(enable = "avx2,fma")]
    pub(super) fn columns_pass<const LEARN: bool, const NORM: bool, const ACT: bool>(
        c: &mut [f64],
        f: &PassFactors,
        norms: &mut [f64],
        d: &mut [f64],
    ) {
        let n_m = f.pull.len();
        let mut i0 = 0;
        while i0 + 16 <= n_m {
            strip16::<LEARN, NORM, ACT>(c, f, norms, d, i0);
            i0 += 16;
        }
        while i0 + 4 <= n_m {
            pass_strip::<4, LEARN, NORM, ACT>(c, f, norms, d, i0);
            i0 += 4;
        }
        while i0 < n_m {
            pass_strip::<1, LEARN, NORM, ACT>(c, f, norms, d, i0);
            i0 += 1;
        }
    }

    /// [`pass_strip`] for rows `i0..i0 + 16`, written in vector operations.
    #[target_feature(enable = "avx2,fma")]
    fn strip16<const LEARN: bool, const NORM: bool, const ACT: bool>(
        c: &mut [f64],
        f: &PassFactors,
        norms: &mut [f64],
        d: &mut [f64],
        i0: usize,
    ) {
        let (n_m, n_s) = (f.pull.len(), f.v.len());
        assert!(i0 + 16 <= n_m && c.len() >= n_m * n_s && f.wx.len() >= n_s && f.w2.len() >= n_s);
        debug_assert_eq!(super::strip_of(n_m, i0), (i0, 16));
        assert!(norms.len() >= i0 + 16 && d.len() >= i0 + 16);
        // SAFETY (every pointer access below): rows i0..i0 + 16 of column j < n_s lie within
        // `c`, and the strip's rows within `pull`, `norms` and `d`, as asserted above.
        let load = |p: *const f64| unsafe { _mm256_loadu_pd(p) };
        let pull: [__m256d; 4] = std::array::from_fn(|k| load(f.pull[i0 + 4 * k..].as_ptr()));
        let keep = _mm256_set1_pd(f.keep);
        let mut n = [_mm256_set1_pd(-0.0); 4];
        let mut r = [_mm256_set1_pd(-0.0); 4];
        for j in 0..n_s {
            let col = c[i0 * n_s + 16 * j..].as_mut_ptr();
            let vj = _mm256_set1_pd(f.v[j]);
            let wxj = _mm256_set1_pd(f.wx[j]);
            let w2j = f.w2[j];
            let w2 = _mm256_set1_pd(w2j);
            for k in 0..4 {
                // SAFETY: see above.
                let at = unsafe { col.add(4 * k) };
                let mut x = load(at);
                if LEARN {
                    x = _mm256_fmadd_pd(pull[k], vj, _mm256_mul_pd(keep, x));
                    // SAFETY: see above.
                    unsafe { _mm256_storeu_pd(at, x) };
                }
                if NORM {
                    let wx = if w2j == 1.0 { x } else { _mm256_mul_pd(w2, x) };
                    n[k] = _mm256_fmadd_pd(wx, x, n[k]);
                }
                if ACT {
                    r[k] = _mm256_fmadd_pd(x, wxj, r[k]);
                }
            }
        }
        for k in 0..4 {
            // SAFETY: see above.
            unsafe {
                if NORM {
                    _mm256_storeu_pd(norms[i0 + 4 * k..].as_mut_ptr(), n[k]);
                }
                if ACT {
                    _mm256_storeu_pd(d[i0 + 4 * k..].as_mut_ptr(), r[k]);
                }
            }
        }
    }
}

/// Portable strips of 16 rows, then 4, then 1 (the compiler vectorises the lanes).
#[inline(always)]
fn columns_pass_lanes<const LEARN: bool, const NORM: bool, const ACT: bool>(
    c: &mut [f64],
    f: &PassFactors,
    norms: &mut [f64],
    d: &mut [f64],
) {
    let n_m = f.pull.len();
    let mut i0 = 0;
    while i0 + 16 <= n_m {
        pass_strip::<16, LEARN, NORM, ACT>(c, f, norms, d, i0);
        i0 += 16;
    }
    while i0 + 4 <= n_m {
        pass_strip::<4, LEARN, NORM, ACT>(c, f, norms, d, i0);
        i0 += 4;
    }
    while i0 < n_m {
        pass_strip::<1, LEARN, NORM, ACT>(c, f, norms, d, i0);
        i0 += 1;
    }
}

#[inline(always)]
fn pass_strip<const S: usize, const LEARN: bool, const NORM: bool, const ACT: bool>(
    c: &mut [f64],
    f: &PassFactors,
    norms: &mut [f64],
    d: &mut [f64],
    i0: usize,
) {
    let n_s = f.v.len();
    let pull: [f64; S] = f.pull[i0..i0 + S].try_into().expect("a strip");
    let keep = f.keep;
    let mut n = [-0.0f64; S];
    let mut r = [-0.0f64; S];
    for (j, ((vj, w2j), wxj)) in f.v.iter().zip(&f.w2).zip(&f.wx).enumerate() {
        let at = i0 * n_s + j * S;
        let col: &mut [f64; S] = (&mut c[at..at + S]).try_into().expect("a strip");
        // w_j² = 1 on every column of a sensor with a motor: w_j² C_ij is C_ij exactly.
        let unit = *w2j == 1.0;
        for k in 0..S {
            if LEARN {
                col[k] = pull[k].mul_add(*vj, keep * col[k]);
            }
            let x = col[k];
            if NORM {
                let wx = if unit { x } else { w2j * x };
                n[k] = wx.mul_add(x, n[k]);
            }
            if ACT {
                r[k] = x.mul_add(*wxj, r[k]);
            }
        }
    }
    if NORM {
        norms[i0..i0 + S].copy_from_slice(&n);
    }
    if ACT {
        d[i0..i0 + S].copy_from_slice(&r);
    }
}

/// `out[i] = Σ_j f(j, a[i, j])` for every row of the row-major matrix `a` with `n` columns
/// (`out.len()` rows). Each row is summed from −0.0 in column order, as `Iterator::sum` does, so
/// the sums are bit for bit the plain loop's; four rows go side by side so that their
/// independent additions overlap instead of waiting on one another.
fn row_sums(a: &[f64], n: usize, out: &mut [f64], f: impl Fn(usize, f64) -> f64) {
    let rows = out.len();
    let mut i = 0;
    while i + 4 <= rows {
        let r = [
            &a[i * n..(i + 1) * n],
            &a[(i + 1) * n..(i + 2) * n],
            &a[(i + 2) * n..(i + 3) * n],
            &a[(i + 3) * n..(i + 4) * n],
        ];
        let mut s = [-0.0f64; 4];
        for j in 0..n {
            s[0] += f(j, r[0][j]);
            s[1] += f(j, r[1][j]);
            s[2] += f(j, r[2][j]);
            s[3] += f(j, r[3][j]);
        }
        out[i..i + 4].copy_from_slice(&s);
        i += 4;
    }
    for (k, o) in out.iter_mut().enumerate().skip(i) {
        *o = a[k * n..(k + 1) * n]
            .iter()
            .enumerate()
            .map(|(j, x)| f(j, *x))
            .sum();
    }
}

/// The non-zero entries of each row of the row-major `n_m × n_s` matrix `m`, in column order.
fn sparse_rows(m: &[f64], n_m: usize, n_s: usize) -> Vec<Vec<(usize, f64)>> {
    (0..n_m)
        .map(|i| {
            (0..n_s)
                .filter_map(|j| {
                    let v = m[i * n_s + j];
                    (v != 0.0).then_some((j, v))
                })
                .collect()
        })
        .collect()
}

/// `R = Ĉ Mᵀ` for row-major `Ĉ` and `M` of shape `n_m × n_s`.
pub fn response_matrix(c_hat: &[f64], m: &[f64], n_m: usize, n_s: usize) -> DMatrix<f64> {
    let ch = DMatrix::from_row_slice(n_m, n_s, c_hat);
    let mm = DMatrix::from_row_slice(n_m, n_s, m);
    ch * mm.transpose()
}

/// Eigenvalues `(re, im)` of a real square matrix, sorted by modulus, largest first; empty
/// when the matrix is not finite or its Schur decomposition does not converge within 90 QR
/// sweeps per eigenvalue (three times LAPACK's `dhseqr` allowance), so no tick waits on it.
pub fn eigenvalues(r: &DMatrix<f64>) -> Vec<(f64, f64)> {
    if r.iter().any(|v| !v.is_finite()) {
        return Vec::new();
    }
    let n = r.nrows().max(1);
    let Some(schur) = nalgebra::linalg::Schur::try_new(r.clone(), f64::EPSILON, 90 * n) else {
        return Vec::new();
    };
    let mut ev: Vec<(f64, f64)> = schur
        .complex_eigenvalues()
        .iter()
        .map(|z| (z.re, z.im))
        .collect();
    ev.sort_by(|a, b| {
        (b.0.hypot(b.1))
            .total_cmp(&a.0.hypot(a.1))
            .then(b.1.total_cmp(&a.1))
    });
    ev
}

impl Inspect for Dep {
    fn inspectables(&self) -> Vec<&'static str> {
        vec!["C", "C_hat", "h", "M", "eig_re", "eig_im", "ln_abs_eig"]
    }

    fn inspect(&self, name: &str) -> Option<Inspection<'_>> {
        let mat = |data| Inspection::Matrix {
            rows: self.n_m,
            cols: self.n_s,
            data,
        };
        match name {
            "C" => Some(mat(self.c())),
            "C_hat" => Some(mat(self.c_hat())),
            "M" => Some(mat(&self.m)),
            "h" => Some(Inspection::Vector(&self.h)),
            "eig_re" => Some(Inspection::Vector(&self.eig_re)),
            "eig_im" => Some(Inspection::Vector(&self.eig_im)),
            "ln_abs_eig" => Some(Inspection::Vector(&self.ln_abs_eig)),
            _ => None,
        }
    }
}

impl Brain for Dep {
    fn kind(&self) -> &'static str {
        "dep"
    }

    /// The EMA rule passes over C a few times a tick; DEP-RL's window rebuilds C from
    /// min(t − θ, τ) products every tick, on average over `ticks` ticks (docs/model/dep.md §2.3).
    fn work_per_tick(&self, ticks: f64) -> f64 {
        let matrix = (self.n_m * self.n_s) as f64;
        // The inspectables' eigen-decomposition, about 25 n³ every `eigen_every` ticks.
        let eigen = match self.cfg.eigen_every {
            0 => 0.0,
            k => 25.0 * (self.n_m as f64).powi(3) / k as f64,
        };
        eigen
            + match self.cfg.memory {
                Memory::Ema => 4.0 * matrix,
                Memory::Window => {
                    let tau = self.cfg.tau as f64;
                    let mean_window = if ticks <= tau {
                        0.5 * ticks
                    } else {
                        tau - tau * tau / (2.0 * ticks)
                    };
                    matrix * (mean_window + 4.0)
                }
            }
    }

    fn n_inputs(&self) -> usize {
        self.cfg.n_raw
    }

    fn n_outputs(&self) -> usize {
        self.n_m
    }

    fn step(&mut self, x: &[f64], y: &mut [f64]) {
        self.tick(x, y);
    }

    fn set_learning(&mut self, on: bool) {
        self.learning = on;
    }

    fn learning(&self) -> bool {
        self.learning
    }

    fn live_params(&self) -> Vec<ParamSpec> {
        let reg = registry();
        let mut now = vec![
            ("kappa", Value::Num(self.cfg.kappa)),
            ("bias_rate", Value::Num(self.cfg.bias_rate)),
        ];
        let dt = self.cfg.dt;
        if self.cfg.memory == Memory::Ema {
            now.push(("tau", Value::Num(self.cfg.tau as f64 * dt)));
            now.push(("time_dist", Value::Num(self.cfg.theta as f64 * dt)));
        }
        if self.cfg.delay > 0 {
            now.push(("delay", Value::Num(self.cfg.delay as f64 * dt)));
        }
        now.into_iter()
            .filter_map(|(k, v)| reg.spec(k).map(|s| s.clone().with_value(v)))
            .collect()
    }

    fn set_param(&mut self, key: &str, value: &Value) -> Result<(), Error> {
        let reg = registry();
        let (canonical, v) = reg.check(key, value)?;
        match (canonical, v) {
            ("kappa", Value::Num(k)) => self.set_kappa(k),
            ("bias_rate", Value::Num(b)) => self.cfg.bias_rate = b,
            ("learning", Value::Bool(b)) => self.learning = b,
            // The EMA's memory is only its rate 1/τ; a window's length sizes its buffer.
            ("tau", Value::Num(t)) if self.cfg.memory == Memory::Ema => {
                self.cfg.tau = ((t / self.cfg.dt).round() as usize).max(1);
            }
            // θ longer than the history holds: learning waits until it reaches back θ ticks.
            ("time_dist", Value::Num(s)) if self.cfg.memory == Memory::Ema => {
                let theta = (s / self.cfg.dt).round();
                config::memory_check(
                    self.cfg.n_raw,
                    self.cfg.delay > 0,
                    theta + 2.0,
                    self.cfg.delay as f64,
                    "brain.time_dist (× run.control_hz)",
                )?;
                let theta = theta as usize;
                self.xhist.grow(theta + 2);
                self.cfg.theta = theta;
            }
            // A longer lag reads the oldest sensor values held until the history reaches back
            // d ticks, as a run's first d ticks read s₀.
            ("delay", Value::Num(s)) if self.cfg.delay > 0 => {
                let d = (s / self.cfg.dt).round();
                config::memory_check(
                    self.cfg.n_raw,
                    true,
                    self.xhist.cap as f64,
                    d,
                    "brain.delay (× run.control_hz)",
                )?;
                let d = d as usize;
                if d == 0 {
                    return Err(Error::BadValue {
                        key: format!("brain.{key}"),
                        value: value.to_string(),
                        expected: format!(
                            "a lag of at least one control period ({} s): the delay copies stay \
                             in the sensor vector, and at 0 they would copy the present",
                            self.cfg.dt
                        ),
                    });
                }
                self.shist.grow(d + 1);
                self.cfg.delay = d;
            }
            ("delay", Value::Num(_)) => {
                return Err(Error::BadValue {
                    key: format!("brain.{key}"),
                    value: value.to_string(),
                    expected: "a value set before the run: this brain has no delay copies, and \
                               adding them doubles its sensors"
                        .into(),
                })
            }
            ("tau", Value::Num(_)) | ("time_dist", Value::Num(_)) => {
                return Err(Error::BadValue {
                    key: format!("brain.{key}"),
                    value: value.to_string(),
                    expected: "a value set before the run: the DEP-RL window's buffer size \
                               depends on it"
                        .into(),
                })
            }
            _ => {
                return Err(Error::BadValue {
                    key: format!("brain.{key}"),
                    value: value.to_string(),
                    expected: "a run-time change of kappa, bias_rate, learning, (with the EMA \
                               memory) tau and time_dist, or (with delay copies) delay"
                        .into(),
                })
            }
        }
        Ok(())
    }

    fn snapshot(&self) -> Snapshot {
        let arr = |rows, cols, data: &Vec<f64>| Array {
            rows,
            cols,
            data: data.clone(),
        };
        let mut arrays = BTreeMap::new();
        arrays.insert("C".into(), arr(self.n_m, self.n_s, &self.c().to_vec()));
        arrays.insert(
            "C_hat".into(),
            arr(self.n_m, self.n_s, &self.c_hat().to_vec()),
        );
        arrays.insert("M".into(), arr(self.n_m, self.n_s, &self.m));
        arrays.insert("h".into(), arr(self.n_m, 1, &self.h));
        let mut scalars = BTreeMap::new();
        scalars.insert("kappa".into(), self.cfg.kappa);
        scalars.insert("tau_ticks".into(), self.cfg.tau as f64);
        scalars.insert("theta_ticks".into(), self.cfg.theta as f64);
        scalars.insert("delay_ticks".into(), self.cfg.delay as f64);
        scalars.insert("t".into(), self.t as f64);
        Snapshot::new("dep", arrays, scalars)
    }

    fn restore(&mut self, s: &Snapshot) -> Result<(), Error> {
        if s.brain != "dep" {
            return Err(Error::BadFile {
                file: "snapshot".into(),
                reason: format!("it holds a `{}` brain, this is `dep`", s.brain),
            });
        }
        let c = s.array("C", self.n_m, self.n_s)?.to_vec();
        let c_hat = s.array("C_hat", self.n_m, self.n_s)?.to_vec();
        let m = s.array("M", self.n_m, self.n_s)?.to_vec();
        let h = s.array("h", self.n_m, 1)?.to_vec();
        for i in 0..self.n_m {
            for j in 0..self.n_s {
                self.c[c_index(self.n_m, self.n_s, i, j)] = c[i * self.n_s + j];
            }
        }
        // The gains from the restored C, as the stored brain had them: if they reproduce the
        // stored Ĉ, the restored brain acts through the same pass, bit for bit. A Ĉ made
        // otherwise (another κ or normalisation) is kept and acts as it was stored.
        self.normalize();
        let same = self
            .c_hat()
            .iter()
            .zip(&c_hat)
            .all(|(a, b)| (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1e-300));
        if !same {
            self.restored_c_hat = Some(c_hat);
        }
        self.m_rows = sparse_rows(&m, self.n_m, self.n_s);
        self.m = m;
        self.h = h;
        // LpzRobots restarts the tick count so the histories refill before learning resumes.
        self.t = 0;
        Ok(())
    }
}

#[cfg(test)]
mod tests;
