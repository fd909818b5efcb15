//! DEP's configuration: the checked parameter struct and the scenario keys that build it.
//!
//! Time parameters are given in seconds in scenario files and rounded to control ticks here
//! (docs/model/dep.md: "every time parameter is given in ticks; convert with round(seconds / Δt)").
//!
//! Accepted aliases (docs/model/dep.md §7, §11), with their meaning where it differs from ours:
//! * `synboost` (LpzRobots): per-neuron gain `0.3·synboost` under `per_neuron_lpz`, so
//!   `kappa = 0.3·synboost`; under `global` LpzRobots uses `synboost` itself as the gain.
//! * `urate` (LpzRobots): EMA rate per tick, `tau = Δt / urate`.
//! * `timedist` (LpzRobots) for `time_dist`: LpzRobots and DEP-RL count θ in ticks; here
//!   both spellings are in seconds, like every time in a scenario file.
//! * `epsh` (LpzRobots), `bias_rate` (DEP-RL): the bias rate ε_h, same formula (docs/model/dep.md §6).
//! * `indnorm` (LpzRobots): 1 → `per_neuron_lpz`, 0 → `global`, 2 → `none`.
//! * `regularization` (both): gain regularizer ε = 10^−regularization.
//! * `mode = "deprl"`: `tau` is DEP-RL's window length (in seconds here); DEP-RL's κ is applied twice and followed by an l2
//!   normalisation of the motor pre-activations (docs/model/dep.md §4.4): there, κ is an amplitude knob
//!   and there is no rest regime. Never copy κ values between modes.

use std::collections::BTreeMap;

use somalab_core::param::FromValue;
use somalab_core::{Error, ParamSpec, Params, Registry, Value};

/// How `C` is turned into the acting matrix `Ĉ` (docs/model/dep.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Normalization {
    /// §4.1 (paper, default): `Ĉ_i = κ C_i / (‖C_i‖ + ε)`.
    PerNeuron,
    /// §4.2 (LpzRobots `indnorm = 1`, DEP-RL `independent`): `Ĉ_i = κ C_i / (‖(C Mᵀ)_i‖ + ε)`.
    PerNeuronLpz,
    /// §4.3: `Ĉ = κ C / (‖C Mᵀ‖_F + ε)`.
    Global,
    /// §4.5: `Ĉ = κ C` (for tests).
    None,
}

/// Optional normalisation of the velocities (docs/model/dep.md §3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VelocityNorm {
    /// Canonical rule: no velocity normalisation.
    None,
    /// Paper form: `v ← v / (‖v‖² + r)`.
    Paper {
        /// Regularizer r.
        r: f64,
    },
    /// LpzRobots DEPNormRule: `χ ← χ / (‖χ‖ + c)`.
    Chi {
        /// Regularizer c.
        c: f64,
    },
}

/// How `C` remembers the past (docs/model/dep.md §2.2 and §2.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Memory {
    /// Exponential moving average with rate `1/τ` (paper, LpzRobots).
    Ema,
    /// DEP-RL's window sum of `min(t−θ, τ) − 2` products, rebuilt every tick.
    Window,
}

/// Which learning rule forms the virtual motor velocity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rule {
    /// DEP: `μ = M χ` (extrinsic: from the sensors' response).
    Dep,
    /// Plain differential Hebbian learning: `μ = y_{t−1} − y_{t−2}` (intrinsic).
    Dhl,
}

/// A checked DEP configuration; sizes and times in ticks.
#[derive(Debug, Clone, PartialEq)]
pub struct DepConfig {
    /// Raw sensor channels (before delay copies).
    pub n_raw: usize,
    /// Motor channels.
    pub n_motors: usize,
    /// Gain κ.
    pub kappa: f64,
    /// Memory τ in ticks (EMA rate `1/τ`, or window length).
    pub tau: usize,
    /// The control period, s: how a run-time change of τ (in s) becomes ticks.
    pub dt: f64,
    /// Time distance θ in ticks between `v` and `χ`.
    pub theta: usize,
    /// Delay-copy lag d in ticks; 0 = no delay copies.
    pub delay: usize,
    /// Normalisation of `Ĉ`.
    pub normalization: Normalization,
    /// Gain regularizer ε.
    pub epsilon: f64,
    /// Velocity normalisation.
    pub velocity_norm: VelocityNorm,
    /// Bias rate ε_h (0 = no bias).
    pub bias_rate: f64,
    /// Sensor smoothing length (1 = none).
    pub s4avg: f64,
    /// Memory form.
    pub memory: Memory,
    /// DEP-RL's l2 output normalisation with κ applied twice (compatibility mode).
    pub output_l2: bool,
    /// Learning rule.
    pub rule: Rule,
    /// Sign of the direct block of M (+1 for position targets, −1 for muscle activation).
    pub m_sign: f64,
    /// Initial `C = c0 · I` on the direct block.
    pub c0: f64,
    /// Weight of the columns of sensors without a motor of their own, before normalisation.
    pub extra_gain: f64,
    /// Learning on at start.
    pub learning: bool,
    /// Refresh the eigenvalue inspectables every this many ticks (0 = never; costs an
    /// eigen-decomposition, which allocates, so it is off in the steady loop by default).
    pub eigen_every: usize,
}

/// Modes of the `mode` key.
pub const MODES: &[&str] = &["paper", "deprl"];
/// Normalisation names of the `normalization` key.
pub const NORMALIZATIONS: &[&str] = &["per_neuron", "per_neuron_lpz", "global", "none"];

somalab_core::typed_params! {
    /// DEP's canonical keys (docs/model/dep.md §7).
    pub struct DepParams in "brain" {
        kind: String = choice("dep", &["dep"]), "brain kind";
        mode: String = choice("paper", MODES), "paper: EMA rule of docs/model/dep.md §2.2; deprl: DEP-RL compatibility (window sum, κ twice, l2 output norm)";
        kappa: f64 = num(0.5, 0.0, 1e4, "1"), "feedback gain κ per motor neuron";
        tau: f64 = num(1.0, 1e-3, 1e4, "s"), "memory of C (EMA time constant, or DEP-RL window)";
        time_dist: f64 = num(0.08, 0.0, 100.0, "s"), "time distance θ between the two velocities";
        delay: f64 = num(0.0, 0.0, 100.0, "s"), "lag of the delay copies [s_t; s_{t−d}]; 0 = none";
        normalization: String = choice("per_neuron", NORMALIZATIONS), "how Ĉ is normalised (docs/model/dep.md §4)";
        epsilon: f64 = num(1e-12, 1e-300, 1.0, "1"), "gain regularizer ε in κ/(‖·‖+ε), above 0 (at 0, Ĉ = 0/0 while C = 0)";
        velocity_norm: String = choice("none", &["none", "paper", "chi"]), "velocity normalisation (docs/model/dep.md §3)";
        r: f64 = num(1e-5, 0.0, 1.0, "1"), "regularizer of the paper's v/(‖v‖²+r)";
        chi_c: f64 = num(1e-3, 0.0, 1.0, "1"), "regularizer of LpzRobots' χ/(‖χ‖+c)";
        bias_rate: f64 = num(0.0, 0.0, 10.0, "1"), "bias integrator rate ε_h (0 = no bias)";
        s4avg: f64 = num(1.0, 1.0, 1000.0, "ticks"), "sensor smoothing length (1 = none)";
        rule: String = choice("dep", &["dep", "dhl"]), "dep: μ = Mχ; dhl: μ = y_{t−1} − y_{t−2} (plain differential Hebbian)";
        motors: i64 = int(0, 0, 100_000, "1"), "motor count; 0 = the body's (without a body, one per raw sensor)";
        m_sign: f64 = num(1.0, -1.0, 1.0, "1"), "sign of M's direct block: +1 position targets, −1 muscle activation";
        c0: f64 = num(0.0, -10.0, 10.0, "1"), "initial C = c0·I";
        extra_gain: f64 = num(1.0, 0.0, 1e3, "1"), "weight on the C columns of sensors without a motor (raw index ≥ motors, e.g. vision, and their delay copies) before normalisation; the paper's camera used 3 (§3.8)";
        learning: bool = flag(true), "learning on at start";
        eigen_every: i64 = int(0, 0, 1_000_000, "ticks"), "refresh the inspectables eig_re, eig_im, ln_abs_eig of R = Ĉ Mᵀ every N ticks (0 = never)";
    }
}

/// The DEP parameter registry: the canonical keys of [`DepParams`], same-meaning aliases, and
/// LpzRobots' and DEP-RL's keys that translate into canonical ones.
pub fn registry() -> Registry {
    DepParams::registry()
        .alias(
            "timedist",
            "time_dist",
            "LpzRobots spelling; here in seconds",
        )
        .alias("epsh", "bias_rate", "LpzRobots name, same formula")
        .with(
            ParamSpec::num(
                "synboost",
                0.0,
                0.0,
                1e4,
                "1",
                "LpzRobots gain: κ = 0.3·synboost (per neuron) or synboost (global)",
            )
            .translated(),
        )
        .with(
            ParamSpec::num(
                "urate",
                0.0,
                0.0,
                1.0,
                "1/tick",
                "LpzRobots EMA rate per tick: τ = Δt/urate",
            )
            .translated(),
        )
        .with(
            ParamSpec::int(
                "indnorm",
                -1,
                -1,
                2,
                "1",
                "LpzRobots: 1 per_neuron_lpz, 0 global, 2 none",
            )
            .translated(),
        )
        .with(
            ParamSpec::num(
                "regularization",
                0.0,
                0.0,
                64.0,
                "1",
                "LpzRobots/DEP-RL: ε = 10^−regularization",
            )
            .translated(),
        )
}

/// Refuses DEP buffers past the memory bound ([`somalab_core::limits`]): `hist` ticks of the
/// smoothed inputs, `delay` ticks of raw sensors and the matrices C, Ĉ and M, for `n_raw` raw
/// sensors (doubled by delay copies). `keys` set the sizes.
pub(crate) fn memory_check(
    n_raw: usize,
    delayed: bool,
    hist: f64,
    delay: f64,
    keys: &str,
) -> Result<(), Error> {
    let n_raw = n_raw as f64;
    let n_s = if delayed { 2.0 * n_raw } else { n_raw };
    let bytes = 8.0 * (n_s * hist + n_raw * (delay + 1.0) + 6.0 * n_raw * n_s);
    somalab_core::limits::check(
        "DEP's histories and matrices",
        keys,
        somalab_core::limits::Measure::Memory,
        bytes,
        somalab_core::limits::MEMORY_BYTES,
    )
}

fn ticks(seconds: f64, dt: f64) -> usize {
    (seconds / dt).round().max(0.0) as usize
}

impl DepConfig {
    /// Reads a `[brain]` table for `n_raw` sensors at control period `dt`.
    pub fn from_table(
        given: &BTreeMap<String, Value>,
        n_raw: usize,
        dt: f64,
    ) -> Result<Self, Error> {
        let reg = registry();
        let p = reg.resolve(given)?;
        Self::from_params(&p, given, n_raw, dt)
    }

    fn from_params(
        p: &Params,
        given: &BTreeMap<String, Value>,
        n_raw: usize,
        dt: f64,
    ) -> Result<Self, Error> {
        let v = DepParams::from_params(p)?;
        let has = |k: &str| given.contains_key(k);
        let conflict = |a: &str, b: &str| Error::BadValue {
            key: format!("brain.{b}"),
            value: p.values.get(b).map(|v| v.to_string()).unwrap_or_default(),
            expected: format!("either `{a}` or `{b}`, not both: they set the same thing"),
        };
        let mut normalization = match v.normalization.as_str() {
            "per_neuron_lpz" => Normalization::PerNeuronLpz,
            "global" => Normalization::Global,
            "none" => Normalization::None,
            _ => Normalization::PerNeuron,
        };
        if has("indnorm") {
            if has("normalization") {
                return Err(conflict("normalization", "indnorm"));
            }
            normalization = match i64::from_param(p, "indnorm")? {
                0 => Normalization::Global,
                2 => Normalization::None,
                _ => Normalization::PerNeuronLpz,
            };
        }
        let mut kappa = v.kappa;
        if has("synboost") {
            if has("kappa") {
                return Err(conflict("kappa", "synboost"));
            }
            let s = f64::from_param(p, "synboost")?;
            kappa = if normalization == Normalization::PerNeuronLpz
                || normalization == Normalization::PerNeuron
            {
                0.3 * s
            } else {
                s
            };
        }
        let mut tau_s = v.tau;
        if has("urate") {
            if has("tau") {
                return Err(conflict("tau", "urate"));
            }
            let u = f64::from_param(p, "urate")?;
            if u <= 0.0 {
                return Err(p.invalid("urate", "a rate in (0, 1]"));
            }
            tau_s = dt / u;
        }
        let mut epsilon = v.epsilon;
        if has("regularization") {
            if has("epsilon") {
                return Err(conflict("epsilon", "regularization"));
            }
            epsilon = 10f64.powf(-f64::from_param(p, "regularization")?);
        }
        let deprl = v.mode.as_str() == "deprl";
        // The buffers' sizes before they are rounded to ticks (which would saturate).
        let keys = if deprl {
            "the number of sensors, brain.tau, brain.time_dist or brain.delay (× run.control_hz)"
        } else {
            "the number of sensors, brain.time_dist or brain.delay (× run.control_hz)"
        };
        let hist =
            (v.time_dist / dt).round() + 2.0 + if deprl { (tau_s / dt).round() } else { 0.0 };
        memory_check(n_raw, v.delay > 0.0, hist, (v.delay / dt).round(), keys)?;
        let tau = ticks(tau_s, dt).max(1);
        let theta = ticks(v.time_dist, dt);
        let delay = ticks(v.delay, dt);
        let n_motors = match v.motors {
            0 => n_raw,
            m => m as usize,
        };
        if n_motors > n_raw {
            return Err(p.invalid(
                "motors",
                format!("at most the number of raw sensors ({n_raw}): DEP maps sensors to motors one to one"),
            ));
        }
        if n_raw == 0 {
            return Err(Error::Shape {
                what: "sensor channels for DEP (at least one)".into(),
                expected: 1,
                found: 0,
            });
        }
        let velocity_norm = match v.velocity_norm.as_str() {
            "paper" => VelocityNorm::Paper { r: v.r },
            "chi" => VelocityNorm::Chi { c: v.chi_c },
            _ => VelocityNorm::None,
        };
        let m_sign = v.m_sign;
        if m_sign == 0.0 {
            return Err(p.invalid("m_sign", "+1 or −1 (0 would switch DEP off)"));
        }
        Ok(DepConfig {
            n_raw,
            n_motors,
            kappa,
            tau,
            dt,
            theta,
            delay,
            normalization,
            epsilon,
            velocity_norm,
            bias_rate: v.bias_rate,
            s4avg: v.s4avg,
            memory: if deprl { Memory::Window } else { Memory::Ema },
            output_l2: deprl,
            rule: if v.rule.as_str() == "dhl" {
                Rule::Dhl
            } else {
                Rule::Dep
            },
            m_sign,
            c0: v.c0,
            extra_gain: v.extra_gain,
            learning: v.learning,
            eigen_every: v.eigen_every.max(0) as usize,
        })
    }

    /// The canonical configuration of docs/model/dep.md §2.2 for tests: EMA, per-neuron norm,
    /// no extras, a 10 ms control period.
    pub fn canonical(n: usize, kappa: f64, tau: usize, theta: usize) -> Self {
        DepConfig {
            n_raw: n,
            n_motors: n,
            kappa,
            tau,
            dt: 0.01,
            theta,
            delay: 0,
            normalization: Normalization::PerNeuron,
            epsilon: 1e-12,
            velocity_norm: VelocityNorm::None,
            bias_rate: 0.0,
            s4avg: 1.0,
            memory: Memory::Ema,
            output_l2: false,
            rule: Rule::Dep,
            m_sign: 1.0,
            c0: 0.0,
            extra_gain: 1.0,
            learning: true,
            eigen_every: 0,
        }
    }

    /// Sensor inputs after delay copies.
    pub fn n_inputs(&self) -> usize {
        if self.delay > 0 {
            2 * self.n_raw
        } else {
            self.n_raw
        }
    }
}
