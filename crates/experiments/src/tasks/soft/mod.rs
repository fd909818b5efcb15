//! The soft-arm reservoir experiments of Eder, Hisch & Hauser 2018 (docs/model/reservoir.md §5, E1–E13
//! and the online extension of §7): each `soft-*` task kind runs the protocol of
//! [`protocol`] on the arm of `somalab_bodies::soft_arm` with a readout of
//! `somalab_brains::reservoir`, and reports the scores of [`score`].

mod experiments;
mod inverse;
mod plots;
pub mod protocol;
pub mod score;
mod seeds;

use somalab_bodies::soft_arm::{Mount, SoftArmConfig};
use somalab_brains::reservoir::{CommandMap, MapKind, ReadoutFit, Trajectory};
use somalab_core::{Error, Registry, Sink, Value};

use crate::config::{Scenario, Section};
use protocol::{Features, Setup, FEATURE_NAMES};
use somalab_core::Metrics;

somalab_core::typed_params! {
    /// The keys every soft-arm task takes (the trajectory's default is the kind's).
    pub struct SoftTask in "task" {
        trajectory: String = choice("circle", &["circle", "axial", "oval", "spiral"]), "target of the teacher forcing (Table 1 of the paper; docs/model/reservoir.md §2)";
        oval_ratio: f64 = num(0.1, 0.0, 1.0, "1"), "minor/major axis ratio d of the oval";
        mapping: String = choice("a1", &["a1", "a2", "a3"]), "Cartesian → pressure mapping: a1 projection, a2 rectified, a3 min-shift (§3)";
        gain: f64 = num(1.0, 0.01, 10.0, "1"), "mapping gain g";
        preroll: i64 = int(50, 0, 100_000, "steps"), "settling steps at command (0, 0), not recorded";
        collect: i64 = int(750, 20, 1_000_000, "steps"), "teacher-forced steps k (phase A)";
        washout: i64 = int(250, 0, 1_000_000, "steps"), "steps l dropped before the fit";
        eval: i64 = int(500, 20, 1_000_000, "steps"), "closed-loop steps (phase B)";
        window_from: i64 = int(150, 0, 1_000_000, "steps"), "first closed-loop step the scores use";
        rcond: f64 = num(-1.0, -1.0, 1.0, "1"), "relative singular-value cut of the pseudoinverse; negative: max(rows, cols)·ε (numpy's default)";
        ridge: f64 = num(0.0, 0.0, 1e6, "1"), "ridge λ (not in the paper)";
        standardise: bool = flag(true), "z-score the sensor columns before the fit";
        features: String = choice("all", FEATURE_NAMES), "sensors the readout sees: all 48, pressure, stretch_imu, imu, or no_body (the last commanded pressures)";
        teacher_noise: f64 = num(0.0, 0.0, 1.0, "1"), "σ_u of noise on the teacher's command";
        extra_delay: i64 = int(0, 0, 50, "steps"), "extra command delay d in both phases";
        payload: f64 = num(0.25, 0.0, 1.2, "kg"), "the tip payload the weight experiments add";
        tau_p: f64 = num(0.3, 0.005, 5.0, "s"), "pressure time constant τ_p";
        heterogeneity: f64 = num(0.03, 0.0, 0.3, "1"), "relative spread of muscle gains, τ_p and spring stiffness";
        sensor_noise: f64 = num(1.0, 0.0, 100.0, "1"), "multiplier of the sensor noise of §4.6";
        volume_coupling: f64 = num(0.0, 0.0, 100.0, "1"), "β of the pressure rise when a muscle shortens";
        slew_limit: f64 = num(0.0, 0.0, 1000.0, "bar/s"), "pressure slew limit (0: none)";
        damping_bend: f64 = num(10.0, 0.0, 1000.0, "N·m·s/rad"), "bending damping of each segment";
        mount: String = choice("hanging", &["hanging", "upright"]), "base on top (hanging) or at the bottom";
        substeps: i64 = int(100, 25, 10_000, "1"), "integrator steps per 0.1 s control period";
    }
}

somalab_core::typed_params! {
    /// The own keys of `soft-clamp`.
    pub struct SoftClampTask in "task" {
        clamp_steps: i64 = int(250, 1, 100_000, "steps"), "closed-loop steps the tip is held at rest";
        impulse_at: i64 = int(260, 0, 100_000, "steps"), "step of the push (variant E3b)";
        impulse: f64 = num(1.0, 0.0, 100.0, "N·s"), "size of the push, tangent to the learned circle";
    }
}

somalab_core::typed_params! {
    /// The own keys of `soft-online`.
    pub struct SoftOnlineTask in "task" {
        force_steps: i64 = int(1500, 10, 1_000_000, "steps"), "FORCE training steps in closed loop (O2)";
        rls_alpha: f64 = num(1.0, 1e-6, 1e6, "1"), "RLS P₀ = I/α";
        forgetting: f64 = num(0.997, 0.9, 1.0, "1"), "RLS forgetting factor of the adaptation (O3)";
        adapt_steps: i64 = int(750, 10, 1_000_000, "steps"), "closed-loop steps of adaptation after the payload (O3)";
    }
}

/// The keys every soft-arm task takes, then the kind's own; and the kind's list keys.
pub fn params(kind: &str) -> (Registry, &'static [&'static str]) {
    let mut r = Registry::new("task");
    r.specs = SoftTask::specs();
    let trajectory = match kind {
        "soft-axial" => "axial",
        "soft-oval" => "oval",
        "soft-spiral" => "spiral",
        _ => "circle",
    };
    if let Some(spec) = r.specs.iter_mut().find(|s| s.name == "trajectory") {
        spec.default = Value::Text(trajectory.into());
    }
    match kind {
        "soft-clamp" => {
            r.specs.extend(SoftClampTask::specs());
            (r, &["impulses", "seeds"])
        }
        "soft-oval" => (r, &["ratios", "seeds"]),
        "soft-trio" | "soft-ablation" => (r, &[]),
        "soft-return-map" => (r, &["amplitudes"]),
        "soft-online" => {
            r.specs.extend(SoftOnlineTask::specs());
            (r, &[])
        }
        "soft-inverse-model" => {
            r.specs.extend(inverse::SoftInverseTask::specs());
            (r, &["seeds"])
        }
        _ => (r, &["seeds"]),
    }
}

/// The protocol set-up of a task table.
pub fn setup(task: &Section) -> Result<Setup, Error> {
    let p = &SoftTask::from_params(&task.params)?;
    let trajectory = Trajectory::from_name(p.trajectory.as_str(), p.oval_ratio)?;
    let map = CommandMap {
        kind: MapKind::from_name(p.mapping.as_str())?,
        gain: p.gain,
        ..Default::default()
    };
    let arm = SoftArmConfig {
        tau_p: p.tau_p,
        heterogeneity: p.heterogeneity,
        sensor_noise: p.sensor_noise,
        volume_coupling: p.volume_coupling,
        slew_limit: p.slew_limit,
        damping_bend: p.damping_bend,
        mount: if p.mount.as_str() == "upright" {
            Mount::Upright
        } else {
            Mount::Hanging
        },
        substeps: p.substeps as usize,
        p_min: map.p_min,
        p_max: map.p_max,
        ..Default::default()
    };
    let rcond = p.rcond;
    let s = Setup {
        arm,
        map,
        trajectory,
        preroll: p.preroll as usize,
        collect: p.collect as usize,
        washout: p.washout as usize,
        eval: p.eval as usize,
        fit: ReadoutFit {
            rcond: (rcond >= 0.0).then_some(rcond),
            ridge: p.ridge,
            standardise: p.standardise,
        },
        features: Features::from_name(p.features.as_str())?,
        teacher_noise: p.teacher_noise,
        extra_delay: p.extra_delay as usize,
        payload_learn: 0.0,
        payload_eval: 0.0,
    };
    s.validate()?;
    let from = p.window_from as usize;
    if from + 20 > s.eval {
        return Err(Error::BadValue {
            key: "task.window_from".into(),
            value: from.to_string(),
            expected: format!(
                "at most eval − 20 = {} so that a window is left to score",
                s.eval.saturating_sub(20)
            ),
        });
    }
    s.arm.validate()?;
    Ok(s)
}

/// The seeds of a `seeds` list, checked: at least one, each a whole number ≥ 0.
pub fn seed_list(list: &[f64]) -> Result<Vec<u64>, Error> {
    if list.is_empty() {
        return Err(Error::BadValue {
            key: "task.seeds".into(),
            value: "[]".into(),
            expected: "at least one seed, or no `seeds` key".into(),
        });
    }
    list.iter()
        .map(|&seed| {
            if seed >= 0.0 && seed.fract() == 0.0 && seed < 2f64.powi(53) {
                Ok(seed as u64)
            } else {
                Err(Error::BadValue {
                    key: "task.seeds".into(),
                    value: seed.to_string(),
                    expected: "whole numbers ≥ 0".into(),
                })
            }
        })
        .collect()
}

/// The median of the finite values (the mean of the middle two for an even count); NaN when
/// none is finite.
pub fn median(values: &[f64]) -> f64 {
    let finite: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    somalab_analysis::stats::median(&finite)
}

/// Runs a `soft-*` task.
pub fn run(sc: &Scenario, task: &Section, sink: &mut dyn Sink) -> Result<Metrics, Error> {
    experiments::run(sc, task, sink)
}
