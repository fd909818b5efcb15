//! The soft-arm reservoir experiments of Eder, Hisch & Hauser 2018 (docs/model/reservoir.md §5, E1–E13
//! and the online extension of §7): each `soft-*` task kind runs the protocol of
//! [`protocol`] on the arm of `somalab_bodies::soft_arm` with a readout of
//! `somalab_brains::reservoir`, and reports the scores of [`score`].

mod experiments;
mod plots;
pub mod protocol;
pub mod score;

use somalab_bodies::soft_arm::{Mount, SoftArmConfig};
use somalab_brains::reservoir::{CommandMap, MapKind, ReadoutFit, Trajectory};
use somalab_core::{Error, ParamSpec, Registry, Sink};

use crate::config::{Scenario, Section};
use protocol::{Features, Setup, FEATURE_NAMES};
use somalab_core::Metrics;

/// The keys every soft-arm task takes, then the kind's own; and the kind's list keys.
pub fn params(kind: &str) -> (Registry, &'static [&'static str]) {
    let r = Registry::new("task")
        .with(ParamSpec::choice(
            "trajectory",
            match kind {
                "soft-axial" => "axial",
                "soft-oval" => "oval",
                "soft-spiral" => "spiral",
                _ => "circle",
            },
            &["circle", "axial", "oval", "spiral"],
            "target of the teacher forcing (Table 1 of the paper; docs/model/reservoir.md §2)",
        ))
        .with(ParamSpec::num("oval_ratio", 0.1, 0.0, 1.0, "1", "minor/major axis ratio d of the oval"))
        .with(ParamSpec::choice(
            "mapping",
            "a1",
            &["a1", "a2", "a3"],
            "Cartesian → pressure mapping: a1 projection, a2 rectified, a3 min-shift (§3)",
        ))
        .with(ParamSpec::num("gain", 1.0, 0.01, 10.0, "1", "mapping gain g"))
        .with(ParamSpec::int("preroll", 50, 0, 100_000, "steps", "settling steps at command (0, 0), not recorded"))
        .with(ParamSpec::int("collect", 750, 20, 1_000_000, "steps", "teacher-forced steps k (phase A)"))
        .with(ParamSpec::int("washout", 250, 0, 1_000_000, "steps", "steps l dropped before the fit"))
        .with(ParamSpec::int("eval", 500, 20, 1_000_000, "steps", "closed-loop steps (phase B)"))
        .with(ParamSpec::int("window_from", 150, 0, 1_000_000, "steps", "first closed-loop step the scores use"))
        .with(ParamSpec::num(
            "rcond",
            -1.0,
            -1.0,
            1.0,
            "1",
            "relative singular-value cut of the pseudoinverse; negative: max(rows, cols)·ε (numpy's default)",
        ))
        .with(ParamSpec::num("ridge", 0.0, 0.0, 1e6, "1", "ridge λ (not in the paper)"))
        .with(ParamSpec::flag("standardise", true, "z-score the sensor columns before the fit"))
        .with(ParamSpec::choice(
            "features",
            "all",
            FEATURE_NAMES,
            "sensors the readout sees: all 48, pressure, stretch_imu, imu, or no_body (the last commanded pressures)",
        ))
        .with(ParamSpec::num("teacher_noise", 0.0, 0.0, 1.0, "1", "σ_u of noise on the teacher's command"))
        .with(ParamSpec::int("extra_delay", 0, 0, 50, "steps", "extra command delay d in both phases"))
        .with(ParamSpec::num("payload", 0.25, 0.0, 1.2, "kg", "the tip payload the weight experiments add"))
        .with(ParamSpec::num("tau_p", 0.3, 0.005, 5.0, "s", "pressure time constant τ_p"))
        .with(ParamSpec::num("heterogeneity", 0.03, 0.0, 0.3, "1", "relative spread of muscle gains, τ_p and spring stiffness"))
        .with(ParamSpec::num("sensor_noise", 1.0, 0.0, 100.0, "1", "multiplier of the sensor noise of §4.6"))
        .with(ParamSpec::num("volume_coupling", 0.0, 0.0, 100.0, "1", "β of the pressure rise when a muscle shortens"))
        .with(ParamSpec::num("slew_limit", 0.0, 0.0, 1000.0, "bar/s", "pressure slew limit (0: none)"))
        .with(ParamSpec::num("damping_bend", 10.0, 0.0, 1000.0, "N·m·s/rad", "bending damping of each segment"))
        .with(ParamSpec::choice("mount", "hanging", &["hanging", "upright"], "base on top (hanging) or at the bottom"))
        .with(ParamSpec::int("substeps", 100, 25, 10_000, "1", "integrator steps per 0.1 s control period"));
    match kind {
        "soft-clamp" => (
            r.with(ParamSpec::int(
                "clamp_steps",
                250,
                1,
                100_000,
                "steps",
                "closed-loop steps the tip is held at rest",
            ))
            .with(ParamSpec::int(
                "impulse_at",
                260,
                0,
                100_000,
                "steps",
                "step of the push (variant E3b)",
            ))
            .with(ParamSpec::num(
                "impulse",
                1.0,
                0.0,
                100.0,
                "N·s",
                "size of the push, tangent to the learned circle",
            )),
            &["impulses"],
        ),
        "soft-oval" => (r, &["ratios"]),
        "soft-sweep" => (r, &["tau_ps", "heterogeneities"]),
        "soft-return-map" => (r, &["amplitudes"]),
        "soft-online" => (
            r.with(ParamSpec::int(
                "force_steps",
                1500,
                10,
                1_000_000,
                "steps",
                "FORCE training steps in closed loop (O2)",
            ))
            .with(ParamSpec::num(
                "rls_alpha",
                1.0,
                1e-6,
                1e6,
                "1",
                "RLS P₀ = I/α",
            ))
            .with(ParamSpec::num(
                "forgetting",
                0.997,
                0.9,
                1.0,
                "1",
                "RLS forgetting factor of the adaptation (O3)",
            ))
            .with(ParamSpec::int(
                "adapt_steps",
                750,
                10,
                1_000_000,
                "steps",
                "closed-loop steps of adaptation after the payload (O3)",
            )),
            &[],
        ),
        _ => (r, &["seeds"]),
    }
}

/// The protocol set-up of a task table.
pub fn setup(task: &Section) -> Result<Setup, Error> {
    let p = &task.params;
    let trajectory = Trajectory::from_name(p.text("trajectory"), p.num("oval_ratio"))?;
    let map = CommandMap {
        kind: MapKind::from_name(p.text("mapping"))?,
        gain: p.num("gain"),
        ..Default::default()
    };
    let arm = SoftArmConfig {
        tau_p: p.num("tau_p"),
        heterogeneity: p.num("heterogeneity"),
        sensor_noise: p.num("sensor_noise"),
        volume_coupling: p.num("volume_coupling"),
        slew_limit: p.num("slew_limit"),
        damping_bend: p.num("damping_bend"),
        mount: if p.text("mount") == "upright" {
            Mount::Upright
        } else {
            Mount::Hanging
        },
        substeps: p.int("substeps") as usize,
        p_min: map.p_min,
        p_max: map.p_max,
        ..Default::default()
    };
    let rcond = p.num("rcond");
    let s = Setup {
        arm,
        map,
        trajectory,
        preroll: p.int("preroll") as usize,
        collect: p.int("collect") as usize,
        washout: p.int("washout") as usize,
        eval: p.int("eval") as usize,
        fit: ReadoutFit {
            rcond: (rcond >= 0.0).then_some(rcond),
            ridge: p.num("ridge"),
            standardise: p.flag("standardise"),
        },
        features: Features::from_name(p.text("features"))?,
        teacher_noise: p.num("teacher_noise"),
        extra_delay: p.int("extra_delay") as usize,
        payload_learn: 0.0,
        payload_eval: 0.0,
    };
    s.validate()?;
    let from = p.int("window_from") as usize;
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

/// Runs a `soft-*` task.
pub fn run(sc: &Scenario, task: &Section, sink: &mut dyn Sink) -> Result<Metrics, Error> {
    experiments::run(sc, task, sink)
}
