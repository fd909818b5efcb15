//! DEP-RL's DEP controller (Schumacher et al. 2023, "DEP-RL: Embodied exploration for
//! reinforcement learning in overactuated and musculoskeletal systems", ICLR; the `deprl` 0.3
//! package's `dep_controller.py`), operation for operation, for any number of environments
//! stepped together (docs/model/dep.md §4.6).
//!
//! One step, with observations `o` of shape (n_env, n):
//! 1. smoothing `s ← s + (o − s)/s4avg` once `s4avg > 1` and `t > 0`, else `s ← o`;
//!    `s` goes into a buffer of `buffer_size` entries;
//! 2. learning once the buffer holds more than `2 + θ` entries:
//!    `C = Σ_{k=2}^{min(t−θ, τ)−1} μ_k v_kᵀ` with `χ_k = s_{−k} − s_{−k−1}`,
//!    `v_k = s_{−k−θ} − s_{−k−1−θ}`, `μ_k = M χ_k`, `M = −I` (a window sum, rebuilt every step);
//!    then `C_norm` from `R = C Mᵀ` (below), then the bias `Cb ← Cb − clip(ε_h y_{t−1}, ±0.05) −
//!    0.001 Cb` when `bias_rate ≥ 0`, else `Cb = 0`;
//! 3. action `q = C_norm s`, `q ← q·qn(q)`, `y = clip(tanh(κ q + Cb), −1, 1)`.
//!
//! What DEP-RL's code does, kept here on purpose because users compare against it:
//! * `independent` normalisation is `einsum("ijk,ik->ijk", C, κ/(‖R_i‖ + reg))`: column k is
//!   scaled by the norm of **row k** of R (rows and columns have the same count);
//! * `global` normalisation takes ‖R‖ over every environment together;
//! * κ acts twice (in `C_norm` and in the action), so it is an amplitude knob, not a threshold.
//!
//! DEP-RL computes in float32; this rule computes the same operations in f64.

use somalab_core::Error;

/// How `C_norm` is formed from `C` (DEP-RL's `normalization`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DepRlNorm {
    /// `C_norm_ijk = C_ijk · κ / (‖R_ik·‖ + reg)` (DEP-RL's `independent`, see the module doc).
    Independent,
    /// `C_norm = C · κ / (‖R‖_F over all environments + reg)`.
    Global,
    /// `C_norm = C`.
    None,
}

/// How the pre-activation `q = C_norm s` is normalised (DEP-RL's `q_norm_selector`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QNorm {
    /// `q / (‖q‖₂ + reg)`.
    L2,
    /// `q / (max_j |q_j| + reg)` (DEP-RL names it but its code fails on it; here it works).
    Max,
    /// `q` unchanged.
    None,
}

/// DEP-RL's controller parameters, in DEP-RL's units (ticks).
#[derive(Debug, Clone, PartialEq)]
pub struct DepRlParams {
    /// κ.
    pub kappa: f64,
    /// Window length τ in ticks.
    pub tau: usize,
    /// Time distance θ in ticks.
    pub time_dist: usize,
    /// Buffer length; at least `tau + time_dist` so that the window fits.
    pub buffer_size: usize,
    /// Smoothing length (≤ 1: none).
    pub s4avg: f64,
    /// Bias rate ε_h; negative switches the bias off.
    pub bias_rate: f64,
    /// Normalisation of `C`.
    pub normalization: DepRlNorm,
    /// Normalisation of `q`.
    pub q_norm: QNorm,
    /// `reg = 10^−regularization`.
    pub regularization: f64,
    /// Learning on.
    pub with_learning: bool,
}

impl Default for DepRlParams {
    /// DEP-RL 0.3's `default_agents.json` `DEP` entry.
    fn default() -> Self {
        DepRlParams {
            kappa: 10_000.0,
            tau: 80,
            time_dist: 60,
            buffer_size: 600,
            s4avg: 6.0,
            bias_rate: 0.00002,
            normalization: DepRlNorm::Independent,
            q_norm: QNorm::L2,
            regularization: 32.0,
            with_learning: true,
        }
    }
}

impl DepRlParams {
    /// Checks the values once (a window that does not fit the buffer would index past it).
    pub fn check(&self) -> Result<(), Error> {
        let bad = |key: &str, value: String, expected: String| Error::BadValue {
            key: key.into(),
            value,
            expected,
        };
        if !self.kappa.is_finite() {
            return Err(bad("kappa", self.kappa.to_string(), "a finite gain".into()));
        }
        if self.buffer_size == 0 {
            return Err(bad("buffer_size", "0".into(), "at least 1 entry".into()));
        }
        if self.tau.saturating_add(self.time_dist) > self.buffer_size {
            return Err(bad(
                "buffer_size",
                self.buffer_size.to_string(),
                format!(
                    "at least tau + time_dist = {} + {} = {}: the learning window reaches that \
                     far back (raise buffer_size or lower tau)",
                    self.tau,
                    self.time_dist,
                    self.tau + self.time_dist
                ),
            ));
        }
        if !self.s4avg.is_finite() || !self.bias_rate.is_finite() {
            return Err(bad(
                "s4avg / bias_rate",
                format!("{} / {}", self.s4avg, self.bias_rate),
                "finite numbers".into(),
            ));
        }
        if !self.regularization.is_finite() {
            return Err(bad(
                "regularization",
                self.regularization.to_string(),
                "a finite exponent (reg = 10^−regularization)".into(),
            ));
        }
        Ok(())
    }
}

/// DEP-RL's DEP for `n_env` environments with `n` motors each (one sensor per motor).
#[derive(Debug, Clone)]
pub struct DepRl {
    params: DepRlParams,
    n_env: usize,
    n: usize,
    /// `C`, `(n_env, n, n)` row-major.
    c: Vec<f64>,
    /// `C_norm`, same shape.
    c_norm: Vec<f64>,
    /// Biases `Cb`, `(n_env, n)`.
    cb: Vec<f64>,
    /// Smoothed observation, `(n_env, n)`.
    smoothed: Vec<f64>,
    /// Ring of `(s, y)` pairs, oldest first from `head`.
    obs_buf: Vec<f64>,
    act_buf: Vec<f64>,
    len: usize,
    head: usize,
    t: u64,
    q: Vec<f64>,
}

impl DepRl {
    /// A fresh controller (`C = 0`, empty buffer).
    pub fn new(params: DepRlParams, n_motors: usize, n_env: usize) -> Result<Self, Error> {
        params.check()?;
        if n_motors == 0 || n_env == 0 {
            return Err(Error::Shape {
                what: "DEP-RL motors × environments".into(),
                expected: 1,
                found: n_motors * n_env,
            });
        }
        let per = n_env as f64 * n_motors as f64;
        somalab_core::limits::check(
            "DEP-RL's buffers and matrices",
            "buffer_size, the motors and the environments",
            somalab_core::limits::Measure::Memory,
            8.0 * per * (2.0 * params.buffer_size as f64 + 2.0 * n_motors as f64 + 4.0),
            somalab_core::limits::MEMORY_BYTES,
        )?;
        let per = n_env * n_motors;
        Ok(DepRl {
            n_env,
            n: n_motors,
            c: vec![0.0; per * n_motors],
            c_norm: vec![0.0; per * n_motors],
            cb: vec![0.0; per],
            smoothed: vec![0.0; per],
            obs_buf: vec![0.0; params.buffer_size * per],
            act_buf: vec![0.0; params.buffer_size * per],
            len: 0,
            head: 0,
            t: 0,
            q: vec![0.0; per],
            params,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &DepRlParams {
        &self.params
    }

    /// Environments stepped together.
    pub fn n_env(&self) -> usize {
        self.n_env
    }

    /// Motors (and sensors) per environment.
    pub fn n_motors(&self) -> usize {
        self.n
    }

    /// Steps taken since the last reset.
    pub fn t(&self) -> u64 {
        self.t
    }

    /// `C`, `(n_env, n, n)` row-major.
    pub fn c(&self) -> &[f64] {
        &self.c
    }

    /// `C_norm`, `(n_env, n, n)` row-major.
    pub fn c_norm(&self) -> &[f64] {
        &self.c_norm
    }

    /// The biases `Cb`, `(n_env, n)`.
    pub fn cb(&self) -> &[f64] {
        &self.cb
    }

    /// The smoothed observation, `(n_env, n)`.
    pub fn smoothed(&self) -> &[f64] {
        &self.smoothed
    }

    /// Turns learning on or off (DEP-RL's `with_learning`); the state is kept.
    pub fn set_learning(&mut self, on: bool) {
        self.params.with_learning = on;
    }

    /// Changes κ, which acts from the next step (the normalised `C` is rebuilt then).
    pub fn set_kappa(&mut self, kappa: f64) {
        self.params.kappa = kappa;
    }

    /// Changes every parameter but the buffer's length mid-run, keeping the buffer, the
    /// matrices and the step count, as an assignment to a DEP-RL controller's attribute does
    /// (DEP-RL reads them on every step; its deque keeps its length until a reset). The new
    /// values are checked as at construction; on a refusal nothing changes.
    pub fn set_live(&mut self, mut params: DepRlParams) -> Result<(), Error> {
        if params.buffer_size != self.params.buffer_size {
            return Err(Error::BadValue {
                key: "buffer_size".into(),
                value: params.buffer_size.to_string(),
                expected: format!(
                    "{} while the controller runs: the buffer's length changes at a reset                      (set_params)",
                    self.params.buffer_size
                ),
            });
        }
        params.buffer_size = self.params.buffer_size;
        params.check()?;
        self.params = params;
        Ok(())
    }

    /// The buffer entry `k` steps back (1 = newest), as DEP-RL's `buffer[-k]`.
    fn back(&self, k: usize) -> usize {
        let cap = self.params.buffer_size;
        (self.head + self.len - k) % cap
    }

    fn obs_at(&self, k: usize) -> &[f64] {
        let per = self.n_env * self.n;
        let i = self.back(k);
        &self.obs_buf[i * per..(i + 1) * per]
    }

    /// One step for every environment: `obs` is `(n_env, n)` row-major, `y` likewise.
    pub fn step(&mut self, obs: &[f64], y: &mut [f64]) -> Result<(), Error> {
        let per = self.n_env * self.n;
        if obs.len() != per || y.len() != per {
            return Err(Error::Shape {
                what: format!(
                    "DEP-RL observations ({} envs × {} motors)",
                    self.n_env, self.n
                ),
                expected: per,
                found: if obs.len() != per { obs.len() } else { y.len() },
            });
        }
        if self.params.s4avg > 1.0 && self.t > 0 {
            for (s, o) in self.smoothed.iter_mut().zip(obs) {
                *s += (o - *s) / self.params.s4avg;
            }
        } else {
            self.smoothed.copy_from_slice(obs);
        }
        let cap = self.params.buffer_size;
        let slot = if self.len < cap {
            self.len += 1;
            (self.head + self.len - 1) % cap
        } else {
            let s = self.head;
            self.head = (self.head + 1) % cap;
            s
        };
        self.obs_buf[slot * per..(slot + 1) * per].copy_from_slice(&self.smoothed);
        if self.params.with_learning && self.len > 2 + self.params.time_dist {
            self.learn();
        }
        self.act(y);
        self.act_buf[slot * per..(slot + 1) * per].copy_from_slice(y);
        self.t += 1;
        Ok(())
    }

    fn reg(&self) -> f64 {
        10f64.powf(-self.params.regularization)
    }

    fn learn(&mut self) {
        let n = self.n;
        let td = self.params.time_dist;
        let end = (self.t as i64 - td as i64).min(self.params.tau as i64);
        self.c.fill(0.0);
        let mut chi = vec![0.0; n];
        let mut v = vec![0.0; n];
        for s in 2..end.max(2) as usize {
            for e in 0..self.n_env {
                let r = e * n..(e + 1) * n;
                let (x, xx) = (&self.obs_at(s)[r.clone()], &self.obs_at(s + 1)[r.clone()]);
                let xx_t = &self.obs_at(s + td)[r.clone()];
                let xxx_t = &self.obs_at(s + 1 + td)[r.clone()];
                for k in 0..n {
                    chi[k] = x[k] - xx[k];
                    v[k] = xx_t[k] - xxx_t[k];
                }
                let c = &mut self.c[e * n * n..(e + 1) * n * n];
                for j in 0..n {
                    // μ = M χ with M = −I.
                    let mu = -chi[j];
                    for k in 0..n {
                        c[j * n + k] += mu * v[k];
                    }
                }
            }
        }
        let kappa = self.params.kappa;
        let reg = self.reg();
        match self.params.normalization {
            DepRlNorm::None => self.c_norm.copy_from_slice(&self.c),
            DepRlNorm::Independent => {
                for e in 0..self.n_env {
                    let c = &self.c[e * n * n..(e + 1) * n * n];
                    // R = C Mᵀ = −C: its row norms are C's.
                    let factor: Vec<f64> = (0..n)
                        .map(|j| {
                            let norm = c[j * n..(j + 1) * n]
                                .iter()
                                .map(|x| x * x)
                                .sum::<f64>()
                                .sqrt();
                            kappa / (norm + reg)
                        })
                        .collect();
                    let cn = &mut self.c_norm[e * n * n..(e + 1) * n * n];
                    for j in 0..n {
                        for k in 0..n {
                            cn[j * n + k] = c[j * n + k] * factor[k];
                        }
                    }
                }
            }
            DepRlNorm::Global => {
                let norm = self.c.iter().map(|x| x * x).sum::<f64>().sqrt();
                for (cn, c) in self.c_norm.iter_mut().zip(&self.c) {
                    *cn = c * kappa / (norm + reg);
                }
            }
        }
        if self.params.bias_rate >= 0.0 {
            let per = self.n_env * n;
            let i = self.back(2);
            let yy = &self.act_buf[i * per..(i + 1) * per];
            for (b, y) in self.cb.iter_mut().zip(yy) {
                *b -= (y * self.params.bias_rate).clamp(-0.05, 0.05) + *b * 0.001;
            }
        } else {
            self.cb.fill(0.0);
        }
    }

    fn act(&mut self, y: &mut [f64]) {
        let n = self.n;
        let reg = self.reg();
        for e in 0..self.n_env {
            let cn = &self.c_norm[e * n * n..(e + 1) * n * n];
            let s = &self.smoothed[e * n..(e + 1) * n];
            let q = &mut self.q[e * n..(e + 1) * n];
            for j in 0..n {
                q[j] = cn[j * n..(j + 1) * n]
                    .iter()
                    .zip(s)
                    .map(|(c, x)| c * x)
                    .sum();
            }
            let scale = match self.params.q_norm {
                QNorm::L2 => 1.0 / (q.iter().map(|x| x * x).sum::<f64>().sqrt() + reg),
                QNorm::Max => 1.0 / (q.iter().fold(0.0f64, |m, x| m.max(x.abs())) + reg),
                QNorm::None => 1.0,
            };
            for j in 0..n {
                let a = (q[j] * scale) * self.params.kappa + self.cb[e * n + j];
                y[e * n + j] = a.tanh().clamp(-1.0, 1.0);
            }
        }
    }

    /// The whole state as named arrays, for snapshots: `C`, `C_norm`, `Cb`, `smoothed`, the
    /// buffer (`obs_buffer`, `act_buffer`, oldest first) and the counters.
    pub fn state(&self) -> DepRlState {
        let per = self.n_env * self.n;
        let mut obs = Vec::with_capacity(self.len * per);
        let mut act = Vec::with_capacity(self.len * per);
        for k in (1..=self.len).rev() {
            let i = self.back(k);
            obs.extend_from_slice(&self.obs_buf[i * per..(i + 1) * per]);
            act.extend_from_slice(&self.act_buf[i * per..(i + 1) * per]);
        }
        DepRlState {
            c: self.c.clone(),
            c_norm: self.c_norm.clone(),
            cb: self.cb.clone(),
            smoothed: self.smoothed.clone(),
            obs_buffer: obs,
            act_buffer: act,
            t: self.t,
        }
    }

    /// Restores a state taken by [`DepRl::state`] from a controller of the same shape.
    pub fn set_state(&mut self, s: &DepRlState) -> Result<(), Error> {
        let per = self.n_env * self.n;
        let shape = |what: &str, expected: usize, found: usize| {
            if expected == found {
                Ok(())
            } else {
                Err(Error::Shape {
                    what: format!("DEP-RL snapshot {what}"),
                    expected,
                    found,
                })
            }
        };
        shape("C", per * self.n, s.c.len())?;
        shape("C_norm", per * self.n, s.c_norm.len())?;
        shape("Cb", per, s.cb.len())?;
        shape("smoothed", per, s.smoothed.len())?;
        let entries = s.obs_buffer.len() / per;
        if s.obs_buffer.len() % per != 0
            || s.act_buffer.len() != s.obs_buffer.len()
            || entries > self.params.buffer_size
        {
            return Err(Error::Shape {
                what: format!(
                    "DEP-RL snapshot buffer (entries of {per} values, at most buffer_size = {})",
                    self.params.buffer_size
                ),
                expected: per * entries.min(self.params.buffer_size),
                found: s.obs_buffer.len(),
            });
        }
        self.c.copy_from_slice(&s.c);
        self.c_norm.copy_from_slice(&s.c_norm);
        self.cb.copy_from_slice(&s.cb);
        self.smoothed.copy_from_slice(&s.smoothed);
        self.head = 0;
        self.len = entries;
        self.obs_buf[..entries * per].copy_from_slice(&s.obs_buffer);
        self.act_buf[..entries * per].copy_from_slice(&s.act_buffer);
        self.t = s.t;
        Ok(())
    }
}

/// A [`DepRl`]'s state (see [`DepRl::state`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DepRlState {
    /// `C`.
    pub c: Vec<f64>,
    /// `C_norm`.
    pub c_norm: Vec<f64>,
    /// `Cb`.
    pub cb: Vec<f64>,
    /// The smoothed observation.
    pub smoothed: Vec<f64>,
    /// Buffered smoothed observations, oldest first.
    pub obs_buffer: Vec<f64>,
    /// Buffered actions, oldest first.
    pub act_buffer: Vec<f64>,
    /// Step counter.
    pub t: u64,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> DepRlParams {
        DepRlParams {
            kappa: 20.0,
            tau: 8,
            time_dist: 5,
            buffer_size: 90,
            s4avg: 1.0,
            bias_rate: 0.03,
            ..DepRlParams::default()
        }
    }

    fn signal(t: usize, e: usize, n: usize) -> Vec<f64> {
        (0..n)
            .map(|k| (0.3 * t as f64 + k as f64 + 0.7 * e as f64).sin())
            .collect()
    }

    #[test]
    fn silent_until_the_window_has_two_products() {
        // C_norm is 0 until learning starts at len > 2 + θ, and the first window is empty
        // (range 2..min(t−θ, τ) = 2..2), so y = tanh(Cb) = 0 up to t = θ + 2.
        let p = params();
        let mut d = DepRl::new(p.clone(), 3, 1).unwrap();
        let mut y = vec![0.0; 3];
        for t in 0..=p.time_dist + 3 {
            d.step(&signal(t, 0, 3), &mut y).unwrap();
            if t <= p.time_dist + 2 {
                assert!(y.iter().all(|v| *v == 0.0), "t = {t}: {y:?}");
            }
        }
        assert!(y.iter().any(|v| *v != 0.0), "learning never started");
    }

    #[test]
    fn a_live_change_keeps_the_buffer_and_acts_from_the_next_step() {
        // Two controllers fed alike; one's τ changes at t = 60, keeping its buffer and step
        // count: up to then they agree, from the next step on they differ.
        let (n, p) = (3, params());
        let (mut a, mut b) = (
            DepRl::new(p.clone(), n, 1).unwrap(),
            DepRl::new(p.clone(), n, 1).unwrap(),
        );
        let (mut ya, mut yb) = (vec![0.0; n], vec![0.0; n]);
        for t in 0..60 {
            a.step(&signal(t, 0, n), &mut ya).unwrap();
            b.step(&signal(t, 0, n), &mut yb).unwrap();
        }
        assert_eq!(ya, yb);
        let before = b.state();
        b.set_live(DepRlParams {
            tau: 20,
            ..p.clone()
        })
        .unwrap();
        assert_eq!(b.t(), 60);
        assert_eq!(b.state().obs_buffer, before.obs_buffer);
        a.step(&signal(60, 0, n), &mut ya).unwrap();
        b.step(&signal(60, 0, n), &mut yb).unwrap();
        assert_ne!(ya, yb);
        // A refused change (the window past the buffer) leaves everything as it was.
        let err = b
            .set_live(DepRlParams {
                tau: 90,
                ..p.clone()
            })
            .unwrap_err()
            .to_string();
        assert!(err.contains("buffer_size"), "{err}");
        assert_eq!(b.params().tau, 20);
        let err = b
            .set_live(DepRlParams {
                buffer_size: 120,
                ..p
            })
            .unwrap_err()
            .to_string();
        assert!(err.contains("reset"), "{err}");
    }

    #[test]
    fn batched_environments_equal_separate_controllers_without_global_norm() {
        let n = 4;
        let mut batch = DepRl::new(params(), n, 3).unwrap();
        let mut single: Vec<DepRl> = (0..3)
            .map(|_| DepRl::new(params(), n, 1).unwrap())
            .collect();
        let (mut yb, mut ys) = (vec![0.0; 3 * n], vec![0.0; n]);
        for t in 0..200 {
            let obs: Vec<f64> = (0..3).flat_map(|e| signal(t, e, n)).collect();
            batch.step(&obs, &mut yb).unwrap();
            for (e, d) in single.iter_mut().enumerate() {
                d.step(&signal(t, e, n), &mut ys).unwrap();
                assert_eq!(&yb[e * n..(e + 1) * n], &ys[..], "t = {t}, env {e}");
            }
        }
    }

    #[test]
    fn independent_norm_scales_columns_by_row_norms() {
        let n = 3;
        let mut d = DepRl::new(params(), n, 1).unwrap();
        let mut y = vec![0.0; n];
        for t in 0..50 {
            d.step(&signal(t, 0, n), &mut y).unwrap();
        }
        let (c, cn) = (d.c(), d.c_norm());
        for k in 0..n {
            let row_k = c[k * n..(k + 1) * n]
                .iter()
                .map(|x| x * x)
                .sum::<f64>()
                .sqrt();
            for j in 0..n {
                let want = c[j * n + k] * 20.0 / (row_k + 1e-32);
                assert!((cn[j * n + k] - want).abs() <= 1e-12 * want.abs().max(1.0));
            }
        }
    }

    #[test]
    fn state_round_trip_continues_identically() {
        let n = 3;
        let mut a = DepRl::new(params(), n, 2).unwrap();
        let mut y = vec![0.0; 2 * n];
        for t in 0..120 {
            let obs: Vec<f64> = (0..2).flat_map(|e| signal(t, e, n)).collect();
            a.step(&obs, &mut y).unwrap();
        }
        let mut b = DepRl::new(params(), n, 2).unwrap();
        b.set_state(&a.state()).unwrap();
        let mut y2 = vec![0.0; 2 * n];
        for t in 120..200 {
            let obs: Vec<f64> = (0..2).flat_map(|e| signal(t, e, n)).collect();
            a.step(&obs, &mut y).unwrap();
            b.step(&obs, &mut y2).unwrap();
            assert_eq!(y, y2, "t = {t}");
        }
    }

    #[test]
    fn a_window_longer_than_the_buffer_is_refused() {
        let p = DepRlParams {
            tau: 80,
            time_dist: 60,
            buffer_size: 100,
            ..DepRlParams::default()
        };
        let e = DepRl::new(p, 2, 1).unwrap_err().to_string();
        assert!(e.contains("buffer_size") && e.contains("140"), "{e}");
    }
}
