//! A linear readout of the body's sensors fed back as its motor commands, as a [`Brain`]: the
//! body is the reservoir and the readout `y_t = W r_t` with `r_t = [1, x_t]` is the only trained
//! part (Eder, Hisch & Hauser 2018; docs/model/reservoir.md §1, §7; docs/soft-arm.md, "The readout
//! as a brain").
//!
//! The target is a periodic motor pattern `y*(t)`: a travelling wave
//! `y*_i = A sin(2π t/T − 2π i/m)` over the `m` motors (for the soft arm's three chambers at
//! 120° this is a circle of the tip; two motors are a quarter period apart), or a figure-eight `(sin ωt, sin 2ωt)/…` projected onto `m`
//! directions at 2π/m. For the first `train` seconds the readout learns, then it drives alone:
//!
//! * `frozen`: teacher forcing (`y_t = y*_t`), the normal equations `Σ r rᵀ`, `Σ r y*ᵀ` summed
//!   after the washout, and at the end of training `W` by ridge regression
//!   (`(A + λ tr(A)/(n+1) I′) W = B`, the bias unpenalised); then frozen.
//! * `rls`: teacher forcing with recursive least squares (the update of [`super::Rls`]:
//!   `k = P r/(λ_f + rᵀ P r)`, `W ← W − e kᵀ`, `P ← (P − k rᵀ P)/λ_f`), then frozen. It fits
//!   what `frozen` fits (with the ridge α instead of λ) without storing or solving anything.
//! * `force`: FORCE learning (Sussillo & Abbott 2009, Neuron 63:544): the readout's own output
//!   drives the body from the start and RLS keeps its error small; learning stops at the end of
//!   training.
//!
//! Commands are clamped to [−1, 1].

use std::collections::BTreeMap;
use std::f64::consts::TAU;

use nalgebra::DMatrix;
use somalab_core::snapshot::Array;
use somalab_core::{Brain, Error, Inspect, Inspection, Params, Registry, Snapshot, Value};

/// How the readout learns (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReadoutMode {
    /// Teacher forcing, one ridge fit, then frozen.
    Frozen,
    /// Teacher forcing and recursive least squares, then frozen.
    Rls,
    /// FORCE: closed loop from the start, RLS during training, then frozen.
    Force,
}

/// The target pattern.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pattern {
    /// `A sin(2π t/T − 2π i/m)` on motor i.
    Wave,
    /// The figure-eight `(sin ωt, sin 2ωt)` projected onto m directions.
    Figure8,
}

/// The checked configuration of a [`ReadoutBrain`].
#[derive(Debug, Clone, PartialEq)]
pub struct ReadoutBrainConfig {
    /// Sensor values per tick.
    pub n_sensors: usize,
    /// Motor values per tick.
    pub n_motors: usize,
    /// Control period, s.
    pub dt: f64,
    /// Learning mode.
    pub mode: ReadoutMode,
    /// Target pattern.
    pub pattern: Pattern,
    /// Target period T, s.
    pub period: f64,
    /// Target amplitude A (command units).
    pub amplitude: f64,
    /// Training ticks.
    pub train: usize,
    /// Ticks at the start of training that are not learned from (the body settles).
    pub washout: usize,
    /// Relative ridge λ of the frozen fit.
    pub ridge: f64,
    /// RLS: `P₀ = I/α`.
    pub alpha: f64,
    /// RLS forgetting factor λ_f ∈ (0, 1].
    pub forgetting: f64,
    /// Learning at the start.
    pub learning: bool,
}

somalab_core::typed_params! {
    /// The parameters of `[brain] kind = "readout"`.
    pub struct ReadoutParams in "brain" {
        mode: String = choice("frozen", &["frozen", "rls", "force"]), "frozen: teacher forcing, one ridge fit, then frozen; rls: teacher forcing with recursive least squares, then frozen; force: FORCE learning in closed loop, then frozen";
        pattern: String = choice("wave", &["wave", "figure8"]), "the target: a travelling wave over the motors, or a figure-eight projected onto them";
        period: f64 = num(4.0, 1e-3, 1e4, "s"), "period T of the target";
        amplitude: f64 = num(0.6, 0.0, 1.0, "1"), "amplitude A of the target, in command units";
        train: f64 = num(60.0, 0.0, 1e7, "s"), "training time; after it the readout drives alone, frozen";
        washout: f64 = num(5.0, 0.0, 1e7, "s"), "time at the start of training not learned from, while the body settles";
        ridge: f64 = num(1e-8, 0.0, 1e3, "1"), "ridge λ of the frozen fit, relative to the mean diagonal of Σ r rᵀ";
        alpha: f64 = num(1e-4, 1e-12, 1e12, "1"), "RLS: P₀ = I/α; α acts as a ridge on the weights, so keep it well below Σ r rᵀ's weakest direction";
        forgetting: f64 = num(1.0, 0.5, 1.0, "1"), "RLS forgetting factor λ_f (1: remember everything)";
        motors: i64 = int(0, 0, 100_000, "1"), "motor count; 0 = the body's";
        learning: bool = flag(true), "learning on at the start";
    }
}

/// The parameters' registry (see [`ReadoutParams`]).
pub fn registry() -> Registry {
    ReadoutParams::registry()
}

impl ReadoutBrainConfig {
    /// Checks resolved [`registry`] parameters for `n_sensors` sensors and, unless
    /// `brain.motors` says otherwise, `body_motors` motors, at control period `dt`.
    pub fn from_params(
        p: &Params,
        n_sensors: usize,
        body_motors: Option<usize>,
        dt: f64,
    ) -> Result<Self, Error> {
        let raw = p;
        let p = &ReadoutParams::from_params(raw)?;
        let n_motors = match (p.motors, body_motors) {
            (m, _) if m > 0 => m as usize,
            (_, Some(m)) if m > 0 => m,
            _ => {
                return Err(raw.invalid(
                    "motors",
                    "a motor count ≥ 1 (without a body, brain.motors must say how many)",
                ))
            }
        };
        if n_sensors == 0 {
            return Err(Error::Shape {
                what: "sensor channels of a readout brain (at least one)".into(),
                expected: 1,
                found: 0,
            });
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::BadValue {
                key: "run.control_hz".into(),
                value: (1.0 / dt).to_string(),
                expected: "a positive control rate".into(),
            });
        }
        let ticks = |s: f64| (s / dt).round() as usize;
        let (train, washout) = (ticks(p.train), ticks(p.washout));
        let mode = match p.mode.as_str() {
            "rls" => ReadoutMode::Rls,
            "force" => ReadoutMode::Force,
            _ => ReadoutMode::Frozen,
        };
        if mode == ReadoutMode::Frozen && train <= washout + n_sensors {
            return Err(raw.invalid(
                "train",
                format!(
                    "more than washout + one tick per sensor ({} s) of training: the fit needs \
                     more rows than unknowns",
                    (washout + n_sensors + 1) as f64 * dt
                ),
            ));
        }
        if p.period < 4.0 * dt {
            return Err(raw.invalid(
                "period",
                format!("at least 4 control periods ({} s)", 4.0 * dt),
            ));
        }
        Ok(Self {
            n_sensors,
            n_motors,
            dt,
            mode,
            pattern: if p.pattern.as_str() == "figure8" {
                Pattern::Figure8
            } else {
                Pattern::Wave
            },
            period: p.period,
            amplitude: p.amplitude,
            train,
            washout,
            ridge: p.ridge,
            alpha: p.alpha,
            forgetting: p.forgetting,
            learning: p.learning,
        })
    }

    /// The target `y*` at tick `t`, into `out` (length `n_motors`).
    pub fn target(&self, t: usize, out: &mut [f64]) {
        let phase = TAU * t as f64 * self.dt / self.period;
        let m = self.n_motors as f64;
        for (i, o) in out.iter_mut().enumerate() {
            // Two motors a quarter period apart (a circle in their plane); m ≥ 3 evenly spread.
            let offset = if self.n_motors == 2 {
                TAU * i as f64 / 4.0
            } else {
                TAU * i as f64 / m
            };
            *o = self.amplitude
                * match self.pattern {
                    Pattern::Wave => (phase - offset).sin(),
                    // (sin ωt, sin 2ωt) onto the direction (cos φᵢ, sin φᵢ), scaled to peak ≤ 1.
                    Pattern::Figure8 => {
                        (phase.sin() * offset.cos() + (2.0 * phase).sin() * offset.sin())
                            / std::f64::consts::SQRT_2
                    }
                };
        }
    }
}

/// The readout brain (see the module docs).
pub struct ReadoutBrain {
    cfg: ReadoutBrainConfig,
    /// `m × (n+1)` weights, row-major; column 0 is the bias.
    w: Vec<f64>,
    /// RLS inverse correlation `(n+1) × (n+1)`, or the frozen fit's `Σ r rᵀ`.
    p: Vec<f64>,
    /// Frozen fit: `Σ r y*ᵀ`, `(n+1) × m`.
    b: Vec<f64>,
    r: Vec<f64>,
    pr: Vec<f64>,
    target: Vec<f64>,
    error: f64,
    t: usize,
    learning: bool,
    fitted: bool,
}

impl ReadoutBrain {
    /// A readout with zero weights.
    pub fn new(cfg: ReadoutBrainConfig) -> Self {
        let n = cfg.n_sensors + 1;
        let m = cfg.n_motors;
        let mut p = vec![0.0; n * n];
        if cfg.mode != ReadoutMode::Frozen {
            for k in 0..n {
                p[k * n + k] = 1.0 / cfg.alpha;
            }
        }
        Self {
            w: vec![0.0; m * n],
            p,
            b: vec![
                0.0;
                if cfg.mode == ReadoutMode::Frozen {
                    n * m
                } else {
                    0
                }
            ],
            r: vec![0.0; n],
            pr: vec![0.0; n],
            target: vec![0.0; m],
            error: 0.0,
            t: 0,
            learning: cfg.learning,
            fitted: false,
            cfg,
        }
    }

    /// Whether the tick `t` is in training.
    fn training(&self) -> bool {
        self.t < self.cfg.train
    }

    fn output(&self, y: &mut [f64]) {
        let n = self.r.len();
        for (i, yi) in y.iter_mut().enumerate() {
            let row = &self.w[i * n..(i + 1) * n];
            *yi = row.iter().zip(&self.r).map(|(a, b)| a * b).sum();
        }
    }

    /// One RLS step towards `self.target` given the a-priori output `y`.
    fn rls(&mut self, y: &[f64]) {
        let n = self.r.len();
        let lf = self.cfg.forgetting;
        for i in 0..n {
            let row = &self.p[i * n..(i + 1) * n];
            self.pr[i] = row.iter().zip(&self.r).map(|(a, b)| a * b).sum();
        }
        let denom = lf + self.r.iter().zip(&self.pr).map(|(a, b)| a * b).sum::<f64>();
        let mut e2 = 0.0;
        for (i, (yi, ti)) in y.iter().zip(&self.target).enumerate() {
            let e = yi - ti;
            e2 += e * e;
            for (wk, pk) in self.w[i * n..(i + 1) * n].iter_mut().zip(&self.pr) {
                *wk -= e * pk / denom;
            }
        }
        self.error = e2.sqrt();
        // P is symmetric, so rᵀP = (P r)ᵀ.
        for i in 0..n {
            for j in 0..n {
                let v = (self.p[i * n + j] - self.pr[i] * self.pr[j] / denom) / lf;
                self.p[i * n + j] = v;
            }
        }
    }

    fn accumulate(&mut self) {
        let n = self.r.len();
        let m = self.cfg.n_motors;
        for i in 0..n {
            let ri = self.r[i];
            for j in 0..n {
                self.p[i * n + j] += ri * self.r[j];
            }
            for k in 0..m {
                self.b[i * m + k] += ri * self.target[k];
            }
        }
    }

    /// The frozen fit, once, at the end of training (this one tick allocates).
    fn fit(&mut self) {
        let n = self.r.len();
        let m = self.cfg.n_motors;
        let mut a = DMatrix::from_row_slice(n, n, &self.p);
        let lambda = self.cfg.ridge * a.trace() / n as f64;
        for k in 1..n {
            a[(k, k)] += lambda;
        }
        let b = DMatrix::from_row_slice(n, m, &self.b);
        // Without ridge, a constant sensor makes A singular: LU then, and zeros if that fails too.
        let solved = a
            .clone()
            .cholesky()
            .map(|c| c.solve(&b))
            .or_else(|| a.lu().solve(&b));
        if let Some(w) = solved {
            if w.iter().all(|v| v.is_finite()) {
                for i in 0..m {
                    for k in 0..n {
                        self.w[i * n + k] = w[(k, i)];
                    }
                }
            }
        }
        self.fitted = true;
    }
}

impl Inspect for ReadoutBrain {
    fn inspectables(&self) -> Vec<&'static str> {
        vec!["W", "target", "error", "training"]
    }

    fn inspect(&self, name: &str) -> Option<Inspection<'_>> {
        match name {
            "W" => Some(Inspection::Matrix {
                rows: self.cfg.n_motors,
                cols: self.r.len(),
                data: &self.w,
            }),
            "target" => Some(Inspection::Vector(&self.target)),
            "error" => Some(Inspection::Scalar(self.error)),
            "training" => Some(Inspection::Scalar(if self.training() { 1.0 } else { 0.0 })),
            _ => None,
        }
    }
}

impl Brain for ReadoutBrain {
    fn kind(&self) -> &'static str {
        "readout"
    }

    fn n_inputs(&self) -> usize {
        self.cfg.n_sensors
    }

    fn n_outputs(&self) -> usize {
        self.cfg.n_motors
    }

    fn step(&mut self, x: &[f64], y: &mut [f64]) {
        self.r[0] = 1.0;
        self.r[1..].copy_from_slice(x);
        let mut target = std::mem::take(&mut self.target);
        self.cfg.target(self.t, &mut target);
        self.target = target;
        let training = self.training();
        let learn = self.learning && self.t >= self.cfg.washout;
        self.output(y);
        match self.cfg.mode {
            ReadoutMode::Frozen => {
                if training {
                    if learn {
                        self.accumulate();
                    }
                    y.copy_from_slice(&self.target);
                } else if !self.fitted {
                    self.fit();
                    self.output(y);
                }
            }
            ReadoutMode::Rls => {
                if training {
                    if learn {
                        self.rls(y);
                    }
                    y.copy_from_slice(&self.target);
                }
            }
            ReadoutMode::Force => {
                // The command is the output before the update, as in soft-online's O2.
                if learn && training {
                    self.rls(y);
                }
            }
        }
        if !training || self.cfg.mode == ReadoutMode::Force {
            self.error = y
                .iter()
                .zip(&self.target)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt();
        }
        for v in y.iter_mut() {
            *v = if v.is_finite() {
                v.clamp(-1.0, 1.0)
            } else {
                0.0
            };
        }
        self.t += 1;
    }

    fn set_learning(&mut self, on: bool) {
        self.learning = on;
    }

    fn learning(&self) -> bool {
        self.learning
    }

    fn set_param(&mut self, key: &str, value: &Value) -> Result<(), Error> {
        let (canonical, v) = registry().check(key, value)?;
        match (canonical, v) {
            ("learning", Value::Bool(b)) => self.learning = b,
            ("amplitude", Value::Num(a)) => self.cfg.amplitude = a,
            ("forgetting", Value::Num(f)) => self.cfg.forgetting = f,
            _ => {
                return Err(Error::BadValue {
                    key: format!("brain.{key}"),
                    value: value.to_string(),
                    expected: "a run-time change of learning, amplitude or forgetting".into(),
                })
            }
        }
        Ok(())
    }

    fn snapshot(&self) -> Snapshot {
        let n = self.r.len();
        let mut arrays = BTreeMap::new();
        arrays.insert(
            "W".into(),
            Array {
                rows: self.cfg.n_motors,
                cols: n,
                data: self.w.clone(),
            },
        );
        arrays.insert(
            "P".into(),
            Array {
                rows: n,
                cols: n,
                data: self.p.clone(),
            },
        );
        if !self.b.is_empty() {
            arrays.insert(
                "B".into(),
                Array {
                    rows: n,
                    cols: self.cfg.n_motors,
                    data: self.b.clone(),
                },
            );
        }
        let mut scalars = BTreeMap::new();
        scalars.insert("t".into(), self.t as f64);
        scalars.insert("fitted".into(), if self.fitted { 1.0 } else { 0.0 });
        Snapshot::new("readout", arrays, scalars)
    }

    fn restore(&mut self, s: &Snapshot) -> Result<(), Error> {
        if s.brain != "readout" {
            return Err(Error::BadFile {
                file: "snapshot".into(),
                reason: format!("it holds a `{}` brain, this is `readout`", s.brain),
            });
        }
        let n = self.r.len();
        let m = self.cfg.n_motors;
        let w = s.array("W", m, n)?.to_vec();
        let p = s.array("P", n, n)?.to_vec();
        let b = if self.b.is_empty() {
            Vec::new()
        } else {
            s.array("B", n, m)?.to_vec()
        };
        let t = s.scalar("t")?;
        let fitted = s.scalar("fitted")? != 0.0;
        self.w = w;
        self.p = p;
        self.b = b;
        self.t = t.max(0.0) as usize;
        self.fitted = fitted;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(mode: &str, n_sensors: usize, n_motors: usize) -> ReadoutBrainConfig {
        let mut given = BTreeMap::new();
        given.insert("mode".to_string(), Value::Text(mode.into()));
        given.insert("train".to_string(), Value::Num(20.0));
        given.insert("washout".to_string(), Value::Num(1.0));
        given.insert("period".to_string(), Value::Num(0.25));
        given.insert("ridge".to_string(), Value::Num(1e-12));
        given.insert("alpha".to_string(), Value::Num(1e-8));
        let p = registry().resolve(&given).unwrap();
        ReadoutBrainConfig::from_params(&p, n_sensors, Some(n_motors), 0.01).unwrap()
    }

    /// A body whose sensors are the last two commands: `y*_t = 2 cos(ωΔt) y*_{t−1} − y*_{t−2}`
    /// is an exact linear recurrence on them, so a trained readout continues the sinusoid.
    /// Returns the worst error over the last 100 training ticks and over 2000 ticks after.
    fn run(mode: &str) -> (f64, f64) {
        let cfg = config(mode, 2, 1);
        let mut brain = ReadoutBrain::new(cfg.clone());
        let (mut y, mut last, mut prev) = ([0.0], 0.0, 0.0);
        let (mut worst_after, mut worst_train_end) = (0.0f64, 0.0f64);
        let mut target = [0.0];
        for t in 0..4000 {
            brain.step(&[last, prev], &mut y);
            cfg.target(t, &mut target);
            let e = (y[0] - target[0]).abs();
            if (1900..2000).contains(&t) {
                worst_train_end = worst_train_end.max(e);
            }
            if t >= 2000 {
                worst_after = worst_after.max(e);
            }
            prev = last;
            last = y[0];
        }
        (worst_train_end, worst_after)
    }

    #[test]
    fn every_mode_continues_the_target_alone() {
        // Ridge λ and RLS's P₀ = I/α shrink the weights as a ridge of that size would: with
        // λ, α ≤ 1e-8 against Σ r rᵀ ≈ 1000·var, the recurrence's coefficients are off by
        // < 1e-9, a growth or decay of < 1e-6 over the 2000 ticks checked.
        for mode in ["frozen", "rls"] {
            let (_, after) = run(mode);
            assert!(
                after < 1e-3,
                "{mode}: the closed loop drifts from the target by {after}"
            );
        }
    }

    #[test]
    fn force_learns_from_a_reservoir_with_its_own_rhythm() {
        // FORCE needs a reservoir whose dynamics do not come from the output alone (Sussillo &
        // Abbott 2009): here two sensors carry the body's own oscillation at the target's
        // frequency, phase-shifted, and one the fed-back command. y* is an exact linear
        // combination of the first two, so the a-priori error must fall to round-off during
        // training and stay there, frozen, afterwards.
        let cfg = config("force", 3, 1);
        let mut brain = ReadoutBrain::new(cfg.clone());
        let w = TAU * cfg.dt / cfg.period;
        let (mut y, mut last) = ([0.0], 0.0);
        let (mut target, mut worst_train_end, mut worst_after) = ([0.0], 0.0f64, 0.0f64);
        for t in 0..4000 {
            let ph = w * t as f64 + 0.7;
            brain.step(&[ph.sin(), ph.cos(), last], &mut y);
            cfg.target(t, &mut target);
            let e = (y[0] - target[0]).abs();
            if (1900..2000).contains(&t) {
                worst_train_end = worst_train_end.max(e);
            }
            if t >= 2000 {
                worst_after = worst_after.max(e);
            }
            last = y[0];
        }
        assert!(worst_train_end < 1e-6, "training error {worst_train_end}");
        assert!(worst_after < 1e-6, "frozen error {worst_after}");
    }

    #[test]
    fn snapshot_round_trips() {
        let cfg = config("rls", 3, 2);
        let mut a = ReadoutBrain::new(cfg.clone());
        let mut y = [0.0; 2];
        for t in 0..300 {
            a.step(&[t as f64 * 0.01, 1.0, -0.5], &mut y);
        }
        let mut b = ReadoutBrain::new(cfg);
        b.restore(&a.snapshot()).unwrap();
        let (mut ya, mut yb) = ([0.0; 2], [0.0; 2]);
        a.step(&[0.3, 0.2, 0.1], &mut ya);
        b.step(&[0.3, 0.2, 0.1], &mut yb);
        assert_eq!(ya, yb);
    }

    #[test]
    fn a_frozen_fit_needs_more_rows_than_unknowns() {
        let mut given = BTreeMap::new();
        given.insert("train".to_string(), Value::Num(0.5));
        given.insert("washout".to_string(), Value::Num(0.0));
        let p = registry().resolve(&given).unwrap();
        let e = ReadoutBrainConfig::from_params(&p, 100, Some(2), 0.01)
            .unwrap_err()
            .to_string();
        assert!(e.contains("brain.train"), "{e}");
    }
}
