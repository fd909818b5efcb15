//! `soft-inverse-model`: task-space correction of the physical tip path by an inverse model
//! learned online (after Waegeman, Wyffels & Schrauwen 2012, "Feedback control by online learning
//! an inverse model", IEEE TNNLS 23(10)). The forward readout of E2 draws the commanded circle in
//! the readout's own space; the tip's physical path is a distorted copy of it (E10). The inverse
//! model instead takes the body's sensors at τ and the tip position wanted at τ + h and returns
//! the command to issue at τ. Its training pairs are labelled in hindsight: once the tip reached
//! at τ + h is measured, (sensors at τ, tip at τ + h) → command issued at τ is one exact example of
//! the body's inverse, whatever command was issued. Driven with the desired physical circle it
//! should trace that circle, not the forward readout's distorted copy.

use std::collections::VecDeque;

use somalab_analysis::orbit::{ellipse_fit, similarity_fit};
use somalab_brains::reservoir::{Rls, Scaler};
use somalab_core::{Error, Metrics, Rng};

use super::protocol::{self, Loop, Sample, Setup};
use crate::config::{Scenario, Section};

/// The target's period in steps, the span of the phase search.
const PERIOD: usize = somalab_brains::reservoir::Trajectory::PERIOD as usize;

somalab_core::typed_params! {
    /// The own keys of `soft-inverse-model`.
    pub struct SoftInverseTask in "task" {
        horizon: i64 = int(3, 1, 20, "steps"), "h: the inverse model is given the tip wanted at τ + h and labelled with the tip reached at τ + h (3 = τ_p / Δ: a command moves the tip little within one step)";
        explore: f64 = num(0.15, 0.0, 1.0, "1"), "σ of the exploration noise on the teacher's command while the inverse model first learns (phase A)";
        radius: f64 = num(0.0, 0.0, 1.0, "m"), "radius of the desired physical circle (0: the forward closed loop's mean tip radius, so both paths have the same size)";
        rls_alpha: f64 = num(1.0, 1e-6, 1e6, "1"), "RLS P₀ = I/α";
        forgetting: f64 = num(1.0, 0.9, 1.0, "1"), "RLS forgetting factor";
        learn_in_loop: bool = flag(true), "keep learning from hindsight pairs while the inverse model drives the arm (phase B)";
    }
}

/// Where a tip path stands against a reference path sampled at the same steps.
#[derive(Debug, Clone, Copy)]
pub struct TipFit {
    /// Residual of the best similarity map from reference onto path, over phase shifts of one
    /// period, in units of the fitted radius.
    pub procrustes: f64,
    /// Minor over major axis of the path's moment ellipse.
    pub axis_ratio: f64,
    /// Mean distance from the path's centroid, m.
    pub mean_radius: f64,
}

/// The tip path's Procrustes error against `reference(k)` (the reference at window step k),
/// searched over shifts of 0 … `period − 1` steps, and its ellipse.
pub fn tip_fit(tip: &[[f64; 2]], period: usize, reference: &dyn Fn(usize) -> [f64; 2]) -> TipFit {
    let mut best = f64::INFINITY;
    for lag in 0..period.max(1) {
        let r: Vec<[f64; 2]> = (0..tip.len()).map(|k| reference(k + lag)).collect();
        let f = similarity_fit(tip, &r, true);
        if f.scale > 0.0 {
            best = best.min(f.residual_after / f.scale);
        }
    }
    let n = tip.len().max(1) as f64;
    let c = tip
        .iter()
        .fold([0.0, 0.0], |a, p| [a[0] + p[0] / n, a[1] + p[1] / n]);
    let mean_radius = tip
        .iter()
        .map(|p| (p[0] - c[0]).hypot(p[1] - c[1]))
        .sum::<f64>()
        / n;
    let e = ellipse_fit(tip);
    TipFit {
        procrustes: best,
        axis_ratio: e.minor / e.major,
        mean_radius,
    }
}

/// The inverse model's input: the readout features, then the wanted tip offset from rest in
/// units of the desired radius.
fn input(features: &[f64], tip: [f64; 2], rest: [f64; 2], radius: f64) -> Vec<f64> {
    let mut z = features.to_vec();
    z.push((tip[0] - rest[0]) / radius);
    z.push((tip[1] - rest[1]) / radius);
    z
}

/// The runs of the experiment: the forward readout's closed loop, then the inverse model's.
pub struct InverseRuns {
    /// The forward readout's closed loop (soft-tip-path).
    pub forward: Vec<Sample>,
    /// The inverse model's closed loop, its targets the desired tip positions.
    pub inverse: Vec<Sample>,
    /// Tip at rest, m.
    pub rest: [f64; 2],
    /// Radius of the desired circle, m.
    pub radius: f64,
    /// The inverse model's a-priori command error over the last `eval / 2` steps of learning in
    /// the loop (RMS, command units); NaN when it does not learn in the loop.
    pub late_error: f64,
}

/// Runs both loops for one seed.
pub fn runs(
    s: &Setup,
    p: &SoftInverseTask,
    seed: u64,
    window_from: usize,
) -> Result<InverseRuns, Error> {
    let (_, _, forward) = protocol::standard(s, seed, &mut |_, _| Ok(()))?;
    let forward_tip: Vec<[f64; 2]> = forward[window_from..].iter().map(|x| x.tip).collect();
    let period = PERIOD;
    let radius = if p.radius > 0.0 {
        p.radius
    } else {
        tip_fit(&forward_tip, period, &|_| [0.0, 0.0]).mean_radius
    };
    if radius.is_nan() || radius <= 1e-3 {
        return Err(Error::Numerical {
            what: "soft-inverse-model".into(),
            reason: format!(
                "the forward loop's tip moved {:.2} mm about its centre, too little to set the desired circle; set task.radius",
                1e3 * radius
            ),
        });
    }
    let h = p.horizon as usize;
    let mut lp = Loop::start(s, seed)?;
    let rest = lp.rest_tip;
    let desired = |t: usize| {
        let c = s.trajectory.at(t as f64);
        [rest[0] + radius * c[0], rest[1] + radius * c[1]]
    };
    let mut noise = Rng::derive(seed, 601);
    // (features, command value) of the last h steps, waiting for their tip at τ + h.
    let mut pending: VecDeque<(Vec<f64>, [f64; 2])> = VecDeque::with_capacity(h + 1);
    let mut early: Vec<(Vec<f64>, [f64; 2])> = Vec::new();
    let mut rls: Option<Rls> = None;
    let learn = |rls: &mut Option<Rls>,
                 early: &mut Vec<(Vec<f64>, [f64; 2])>,
                 z: Vec<f64>,
                 u: [f64; 2]|
     -> Result<Option<[f64; 2]>, Error> {
        if let Some(r) = rls.as_mut() {
            return Ok(Some(r.partial_fit(&z, u)));
        }
        early.push((z, u));
        if early.len() >= s.washout.max(10) {
            let rows: Vec<Vec<f64>> = early.iter().map(|(z, _)| z.clone()).collect();
            let mut r = Rls::new(Scaler::fit(&rows), p.rls_alpha, p.forgetting)?;
            for (z, u) in early.drain(..) {
                r.partial_fit(&z, u);
            }
            *rls = Some(r);
        }
        Ok(None)
    };
    // Phase A: the teacher's circle with exploration noise; every pair learned once labelled.
    for t in 0..s.collect {
        let target = s.trajectory.at(t as f64);
        let value = [
            target[0] + p.explore * noise.normal(),
            target[1] + p.explore * noise.normal(),
        ];
        let (sample, _) = lp.step(target, &mut |_| value, false)?;
        if pending.len() == h {
            let (f, u) = pending.pop_front().unwrap_or_default();
            learn(&mut rls, &mut early, input(&f, sample.tip, rest, radius), u)?;
        }
        pending.push_back((sample.features, value));
        lp.advance()?;
    }
    let Some(mut model) = rls else {
        return Err(Error::BadValue {
            key: "task.collect".into(),
            value: s.collect.to_string(),
            expected: format!(
                "more than task.washout + task.horizon = {} steps so that the inverse model starts learning",
                s.washout.max(10) + h
            ),
        });
    };
    // Phase B: the inverse model drives the arm along the desired circle.
    lp.arm.set_payload(s.payload_eval)?;
    let mut inverse = Vec::with_capacity(s.eval);
    let mut late = (0.0, 0usize);
    for tau in 0..s.eval {
        let t = s.collect + tau;
        let wanted = desired(t + h);
        let mut issued = [0.0, 0.0];
        let (sample, _) = lp.step(
            desired(t),
            &mut |f| {
                issued = model.readout.predict(&input(f, wanted, rest, radius));
                issued
            },
            false,
        )?;
        if let Some(k) = issued.iter().position(|v| !v.is_finite() || v.abs() > 1e6) {
            return Err(Error::Numerical {
                what: "soft-inverse-model".into(),
                reason: format!(
                    "the inverse model's command {} = {} at τ = {tau}; lower task.rls_alpha or task.explore",
                    ["x", "y"][k],
                    issued[k]
                ),
            });
        }
        if p.learn_in_loop && pending.len() == h {
            let (f, u) = pending.pop_front().unwrap_or_default();
            let e = model.partial_fit(&input(&f, sample.tip, rest, radius), u);
            if tau >= s.eval / 2 {
                late.0 += e[0] * e[0] + e[1] * e[1];
                late.1 += 1;
            }
        }
        pending.push_back((sample.features.clone(), issued));
        inverse.push(sample);
        lp.advance()?;
    }
    Ok(InverseRuns {
        forward,
        inverse,
        rest,
        radius,
        late_error: if late.1 > 0 {
            (late.0 / late.1 as f64).sqrt()
        } else {
            f64::NAN
        },
    })
}

/// The inverse loop's samples with targets and tips as offsets from rest over the radius, so
/// that the three-panel figure shows them in the units of the commands.
fn normalised(r: &InverseRuns) -> Vec<Sample> {
    r.inverse
        .iter()
        .map(|x| {
            let mut y = x.clone();
            for k in 0..2 {
                y.target[k] = (x.target[k] - r.rest[k]) / r.radius;
            }
            y
        })
        .collect()
}

/// The scores of one seed: (forward, inverse) against their references, and the inverse loop's
/// RMS distance from the desired circle, m.
pub fn scores(s: &Setup, r: &InverseRuns, window_from: usize) -> (TipFit, TipFit, f64) {
    let period = PERIOD;
    let from = window_from.min(r.inverse.len().saturating_sub(20));
    let forward_tip: Vec<[f64; 2]> = r.forward[from..].iter().map(|x| x.tip).collect();
    let inverse_tip: Vec<[f64; 2]> = r.inverse[from..].iter().map(|x| x.tip).collect();
    let commanded = |k: usize| s.trajectory.at((s.collect + from + k) as f64);
    let forward = tip_fit(&forward_tip, period, &commanded);
    let inverse = tip_fit(&inverse_tip, period, &commanded);
    let rms = (r.inverse[from..]
        .iter()
        .map(|x| (x.tip[0] - x.target[0]).powi(2) + (x.tip[1] - x.target[1]).powi(2))
        .sum::<f64>()
        / inverse_tip.len().max(1) as f64)
        .sqrt();
    (forward, inverse, rms)
}

/// Metrics of both loops under `prefix`.
pub fn add(m: &mut Metrics, forward: &TipFit, inverse: &TipFit, rms: f64, r: &InverseRuns) {
    m.add(
        "forward.procrustes_error",
        forward.procrustes,
        "1",
        "the forward readout's tip path against the commanded circle (soft-tip-path's tip.procrustes_error): RMS residual of the best similarity map, in units of the fitted radius",
    );
    m.add(
        "forward.axis_ratio",
        forward.axis_ratio,
        "1",
        "minor/major axis of the forward loop's tip ellipse",
    );
    m.add(
        "inverse.procrustes_error",
        inverse.procrustes,
        "1",
        "the inverse model's tip path against the desired physical circle, the same measure",
    );
    m.add(
        "inverse.axis_ratio",
        inverse.axis_ratio,
        "1",
        "minor/major axis of the inverse loop's tip ellipse",
    );
    m.add(
        "inverse.improvement",
        forward.procrustes / inverse.procrustes,
        "1",
        "forward Procrustes error over the inverse model's (> 1: the inverse model draws the rounder circle)",
    );
    m.add(
        "inverse.tracking_rms_mm",
        1e3 * rms,
        "mm",
        "RMS distance of the tip from the desired position at the same step (no fit)",
    );
    m.add(
        "inverse.radius_mm",
        1e3 * inverse.mean_radius,
        "mm",
        "mean distance of the inverse loop's tip from its centroid",
    );
    m.add(
        "inverse.desired_radius_mm",
        1e3 * r.radius,
        "mm",
        "radius of the desired circle",
    );
    m.add(
        "inverse.late_command_error",
        r.late_error,
        "1",
        "RMS a-priori error of the inverse model's command over the second half of the loop (hindsight labels)",
    );
    m.explain(
        "inverse.late_command_error",
        "task.learn_in_loop is off, so the inverse model sees no labels in the loop",
    );
}

/// The experiment: the headline seed with figures, and a seed table over `seeds` when given.
pub fn run(
    sc: &Scenario,
    task: &Section,
    s: &Setup,
    sink: &mut dyn somalab_core::Sink,
    m: &mut Metrics,
) -> Result<(), Error> {
    let p = SoftInverseTask::from_params(&task.params)?;
    let from = super::SoftTask::from_params(&task.params)?.window_from as usize;
    let r = runs(s, &p, sc.seed(), from)?;
    let (forward, inverse, rms) = scores(s, &r, from);
    add(m, &forward, &inverse, rms, &r);
    let mm = |v: &[Sample]| -> Vec<(f64, f64)> {
        v[from..]
            .iter()
            .map(|x| (1e3 * (x.tip[0] - r.rest[0]), 1e3 * (x.tip[1] - r.rest[1])))
            .collect()
    };
    let circle: Vec<(f64, f64)> = (0..=200)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 200.0;
            (1e3 * r.radius * a.cos(), 1e3 * r.radius * a.sin())
        })
        .collect();
    crate::out::figure(
        sink,
        "tip_paths.png",
        somalab_analysis::figures::path2d(
            &format!("{} — tip paths from rest (mm)", sc.name),
            "tip x − rest (mm)",
            "tip y − rest (mm)",
            &[
                ("forward readout".into(), mm(&r.forward)),
                ("inverse model".into(), mm(&r.inverse)),
                ("desired circle".into(), circle),
            ],
        ),
    )?;
    crate::out::figure(
        sink,
        "inverse_loop.png",
        super::plots::three_panel(
            &format!(
                "{} — inverse model in the loop (targets: desired tip offset / radius)",
                sc.name
            ),
            &normalised(&r),
        ),
    )?;
    let Some(list) = task.numbers.get("seeds") else {
        return Ok(());
    };
    let seeds = super::seed_list(list)?;
    super::seeds::table(
        &seeds,
        &super::seeds::Spec {
            counts: "an inverse-model tip path rounder than the forward readout's (smaller Procrustes error)",
            columns: &[
                ("improvement", "1", "forward over inverse Procrustes error"),
                ("inverse_procrustes_error", "1", "the inverse model's Procrustes error against the desired circle"),
                ("forward_procrustes_error", "1", "the forward readout's Procrustes error against the commanded circle"),
                ("tracking_rms_mm", "mm", "RMS distance of the tip from the desired position"),
            ],
        },
        sink,
        m,
        &|seed| {
            let r = runs(s, &p, seed, from)?;
            let (f, i, rms) = scores(s, &r, from);
            Ok(super::seeds::Outcome {
                success: i.procrustes < f.procrustes,
                values: vec![f.procrustes / i.procrustes, i.procrustes, f.procrustes, 1e3 * rms],
            })
        },
    )
}
