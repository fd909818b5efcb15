//! One function per experiment of docs/model/reservoir.md §5 and §7.

use somalab_brains::reservoir::Readout;
use somalab_core::{Cell, Error, Sink, Table};

use super::protocol::{self, Sample, Setup};
use super::{plots, score, setup};
use crate::config::{Scenario, Section};
use somalab_core::Metrics;

/// Where the figures go, and the title they share.
struct Out<'a> {
    sink: &'a mut dyn Sink,
    title: String,
}

impl Out<'_> {
    fn three_panel(&mut self, file: &str, what: &str, samples: &[Sample]) -> Result<(), Error> {
        crate::out::figure(
            self.sink,
            format!("{file}.png"),
            plots::three_panel(&format!("{} — {what}", self.title), samples),
        )?;
        Ok(())
    }

    fn tip(&mut self, file: &str, what: &str, samples: &[Sample]) -> Result<(), Error> {
        crate::out::figure(
            self.sink,
            format!("{file}.png"),
            plots::tip_path(&format!("{} — {what}", self.title), samples),
        )?;
        Ok(())
    }
}

fn no_perturbation(_: usize, _: &mut somalab_bodies::soft_arm::SoftArm) -> Result<(), Error> {
    Ok(())
}

/// The trace of both phases (`trace`): one row per step, every readout feature included.
fn write_trace(sink: &mut dyn Sink, train: &[Sample], eval: &[Sample]) -> Result<(), Error> {
    let nf = train.first().map_or(0, |s| s.features.len());
    let mut columns: Vec<String> = [
        "phase", "step", "target_x", "target_y", "output_x", "output_y", "m1", "m2", "m3", "p1",
        "p2", "p3", "tip_x", "tip_y", "clipped",
    ]
    .iter()
    .map(|c| c.to_string())
    .collect();
    columns.extend((0..nf).map(|k| format!("f{k}")));
    let mut table = Table::new(columns);
    for (phase, rows) in [("teacher", train), ("closed", eval)] {
        for (t, s) in rows.iter().enumerate() {
            let mut row: Vec<Cell> = vec![phase.into(), Cell::Num(t as f64)];
            row.extend(
                [
                    s.target[0],
                    s.target[1],
                    s.output[0],
                    s.output[1],
                    s.command[0],
                    s.command[1],
                    s.command[2],
                    s.pressure[0],
                    s.pressure[1],
                    s.pressure[2],
                    s.tip[0],
                    s.tip[1],
                    f64::from(u8::from(s.clipped)),
                ]
                .map(Cell::Num),
            );
            row.extend(s.features.iter().map(|&v| Cell::Num(v)));
            table.push(row)?;
        }
    }
    sink.table("trace", &table)
}

/// Writes the fitted readout (weights, input scaling, singular values) as JSON, so that it can
/// be inspected or reused on another body.
fn write_readout(sink: &mut dyn Sink, r: &Readout, features: &str) -> Result<(), Error> {
    let column = |c: usize| {
        (0..r.weights.nrows())
            .map(|k| r.weights[(k, c)])
            .collect::<Vec<_>>()
    };
    let doc = serde_json::json!({
        "format": "somalab-readout/1",
        "features": features,
        "input": "r = [1, (s - mean) / scale]; output = [w_x · r, w_y · r]",
        "mean": r.scaler.mean,
        "scale": r.scaler.scale,
        "w_x": column(0),
        "w_y": column(1),
        "singular_values": r.diagnostics.as_ref().map(|d| d.singular_values.clone()),
        "rank": r.diagnostics.as_ref().map(|d| d.rank),
        "rcond": r.diagnostics.as_ref().map(|d| d.rcond),
        "ridge": r.diagnostics.as_ref().map(|d| d.ridge),
    });
    sink.document("readout", &doc)
}

fn diagnostics(m: &mut Metrics, r: &Readout) {
    if let Some(d) = &r.diagnostics {
        m.add(
            "readout.rank",
            d.rank as f64,
            "1",
            "singular values kept of the design matrix",
        );
        m.add(
            "readout.columns",
            (r.n_inputs() + 1) as f64,
            "1",
            "columns of the design matrix (features + bias)",
        );
        m.add(
            "readout.rows",
            d.rows as f64,
            "1",
            "rows of the design matrix (k − l)",
        );
        m.add(
            "readout.rcond",
            d.rcond,
            "1",
            "relative cut of the singular values",
        );
        m.add("readout.ridge", d.ridge, "1", "ridge λ");
        m.add(
            "readout.condition",
            d.singular_values[0] / d.singular_values[d.rank.max(1) - 1],
            "1",
            "σ_max / smallest kept σ",
        );
        m.add(
            "readout.weight_norm_x",
            d.weight_norms[0],
            "1",
            "‖w_x‖₂ (standardised inputs)",
        );
        m.add(
            "readout.weight_norm_y",
            d.weight_norms[1],
            "1",
            "‖w_y‖₂ (standardised inputs)",
        );
    }
    if r.n_inputs() == 48 {
        for (g, name) in ["stretch", "pressure", "acc", "gyro"].iter().enumerate() {
            let mut big: f64 = 0.0;
            for j in 0..48 {
                if j % 12 / 3 == g {
                    big = big
                        .max(r.weights[(j + 1, 0)].abs())
                        .max(r.weights[(j + 1, 1)].abs());
                }
            }
            m.add(
                &format!("readout.max_weight_{name}"),
                big,
                "1",
                "largest |weight| in this sensor group",
            );
        }
    }
}

fn offline(m: &mut Metrics, s: &Setup, train: &[Sample]) {
    m.add(
        "offline.nrmse_2d",
        score::offline_nrmse(train, s.washout),
        "1",
        "√mean‖p − p̂‖² / R̂ on the fitted teacher-forced rows (§6.1)",
    );
    let rows = &train[s.washout..];
    let out: Vec<[f64; 2]> = rows.iter().map(|r| r.output).collect();
    let tgt: Vec<[f64; 2]> = rows.iter().map(|r| r.target).collect();
    for (k, a) in ["x", "y"].iter().enumerate() {
        m.add(
            &format!("offline.nrmse_{a}"),
            somalab_analysis::orbit::nrmse_axis(&out, &tgt, k),
            "1",
            "NRMSE of one axis (plain RMSE where the target has no spread)",
        );
    }
}

/// The headline run of a scenario: the protocol, its scores, the trace and figures.
fn headline(
    sc: &Scenario,
    task: &Section,
    s: &Setup,
    out: &mut Out,
    m: &mut Metrics,
) -> Result<(Vec<Sample>, Readout, Vec<Sample>, score::Score), Error> {
    let (train, readout, eval) = protocol::standard(s, sc.seed(), &mut no_perturbation)?;
    let from = super::SoftTask::from_params(&task.params)?.window_from as usize;
    let sc_ = score::score(&eval, &s.trajectory, from, s.collect);
    offline(m, s, &train);
    score::add(m, "closed_loop", &sc_);
    diagnostics(m, &readout);
    write_trace(out.sink, &train, &eval)?;
    write_readout(out.sink, &readout, s.features.name())?;
    out.three_panel(
        "offline",
        "teacher forcing, offline readout (phase A)",
        &train[s.washout..],
    )?;
    out.three_panel("closed_loop", "closed loop (phase B)", &eval)?;
    out.tip("tip_path", "tip path in closed loop", &eval)?;
    Ok((train, readout, eval, sc_))
}

fn list(task: &Section, key: &str, default: &[f64]) -> Vec<f64> {
    task.numbers
        .get(key)
        .cloned()
        .unwrap_or_else(|| default.to_vec())
}

/// A key fragment for a number: 0.1 → `0_1`.
fn tag(v: f64) -> String {
    let t = format!("{v}");
    t.replace(['.', '-'], "_")
}

fn flag(b: bool) -> f64 {
    f64::from(u8::from(b))
}

/// E4's criterion: radius falls cycle by cycle, λ < 0, last/first < 0.7, centre within 0.2.
fn spirals_in(sc: &score::Score) -> bool {
    let monotone = sc.cycles.windows(2).all(|w| w[1].radius <= w[0].radius);
    monotone && sc.decay_rate < 0.0 && sc.last_first_radius_ratio < 0.7 && sc.centre_offset < 0.2
}

fn weight(
    sc: &Scenario,
    task: &Section,
    s: &mut Setup,
    out: &mut Out,
    m: &mut Metrics,
) -> Result<(), Error> {
    let payload = super::SoftTask::from_params(&task.params)?.payload;
    match task.kind.as_str() {
        "soft-weight-after" => s.payload_eval = payload,
        "soft-weight-both" => {
            s.payload_learn = payload;
            s.payload_eval = payload;
        }
        _ => s.payload_learn = payload,
    }
    let (_, _, _, score) = headline(sc, task, s, out, m)?;
    m.add(
        "weight.payload_learn",
        s.payload_learn,
        "kg",
        "tip payload during teacher forcing",
    );
    m.add(
        "weight.payload_eval",
        s.payload_eval,
        "kg",
        "tip payload during the closed loop",
    );
    let monotone = score.cycles.windows(2).all(|w| w[1].radius <= w[0].radius);
    m.add(
        "weight.radius_monotone",
        flag(monotone),
        "1",
        "1 when every cycle is smaller than the one before",
    );
    m.add(
        "weight.spirals_in",
        flag(spirals_in(&score)),
        "1",
        "E4's criterion: radius falls monotonically, decay rate < 0, last/first < 0.7, centre within 0.2",
    );
    Ok(())
}

/// E7's ways for the closed loop of a line to fail: chattering (index > 3), shape (orbit error
/// > 0.3), saturation (over 25 % clipped or ‖p‖ > 3), decay (amplitude ratio < 0.8).
fn axial_failures(score: &score::Score) -> [bool; 4] {
    [
        score.chattering > 3.0,
        score.orbit > 0.3,
        score.saturation > 0.25 || score.max_radius > 3.0,
        score.amplitude_ratio < 0.8,
    ]
}

/// E9's criterion on the fit of the output onto the restarted spiral: the residual halves and
/// the copy is scaled (|s − 1| > 0.1) or shifted (‖c‖ > 0.1).
fn spiral_reproduces(f: &somalab_analysis::orbit::Similarity) -> bool {
    let offset = f.offset[0].hypot(f.offset[1]);
    f.residual_after < 0.5 * f.residual_before && ((f.scale - 1.0).abs() > 0.1 || offset > 0.1)
}

fn axial(
    sc: &Scenario,
    task: &Section,
    s: &Setup,
    out: &mut Out,
    m: &mut Metrics,
) -> Result<(), Error> {
    let (train, _, _, score) = headline(sc, task, s, out, m)?;
    let offline_ok = score::offline_nrmse(&train, s.washout) < 0.1;
    let [chatter, shape, saturated, decays] = axial_failures(&score);
    m.add(
        "axial.offline_ok",
        flag(offline_ok),
        "1",
        "1 when the offline NRMSE_2D < 0.1",
    );
    m.add(
        "axial.fails_by_chattering",
        flag(chatter),
        "1",
        "chattering index > 3",
    );
    m.add(
        "axial.fails_by_shape",
        flag(shape),
        "1",
        "orbit error > 0.3",
    );
    m.add(
        "axial.fails_by_saturation",
        flag(saturated),
        "1",
        "over 25 % of commands clipped, or ‖p‖ > 3",
    );
    m.add(
        "axial.fails_by_decay",
        flag(decays),
        "1",
        "amplitude ratio < 0.8 (the swing dies out; not among docs/model/reservoir.md's three modes)",
    );
    m.add(
        "axial.closed_loop_fails",
        flag(chatter || shape || saturated || decays),
        "1",
        "the paper's outcome (E7): the closed loop fails by any of the four",
    );
    Ok(())
}

/// E8 over a list of axis ratios for one seed, largest ratio first.
struct OvalScan {
    scores: Vec<(f64, score::Score)>,
    /// Smallest ratio meeting the E2 criterion.
    d_min: f64,
    /// Smallest ratio down to which every larger one meets it.
    d_min_contiguous: f64,
}

fn oval_scan(s: &Setup, seed: u64, from: usize, ratios: &[f64]) -> Result<OvalScan, Error> {
    let mut sorted = ratios.to_vec();
    sorted.sort_by(|a, b| b.total_cmp(a));
    let mut out = OvalScan {
        scores: Vec::new(),
        d_min: f64::NAN,
        d_min_contiguous: f64::NAN,
    };
    let mut contiguous = true;
    for &d in &sorted {
        if !(0.0..=1.0).contains(&d) {
            return Err(Error::BadValue {
                key: "task.ratios".into(),
                value: d.to_string(),
                expected: "axis ratios in [0, 1]".into(),
            });
        }
        let mut sd = s.clone();
        sd.trajectory = somalab_brains::reservoir::Trajectory::Oval { ratio: d };
        let (_, _, eval) = protocol::standard(&sd, seed, &mut no_perturbation)?;
        let r = score::score(&eval, &sd.trajectory, from, sd.collect);
        if r.success {
            out.d_min = d;
            if contiguous {
                out.d_min_contiguous = d;
            }
        } else {
            contiguous = false;
        }
        out.scores.push((d, r));
    }
    Ok(out)
}

fn oval(
    sc: &Scenario,
    task: &Section,
    s: &mut Setup,
    out: &mut Out,
    m: &mut Metrics,
) -> Result<(), Error> {
    headline(sc, task, s, out, m)?;
    let from = super::SoftTask::from_params(&task.params)?.window_from as usize;
    let ratios = list(task, "ratios", &[1.0, 0.5, 0.3, 0.2, 0.1, 0.05, 0.02, 0.0]);
    let scan = oval_scan(s, sc.seed(), from, &ratios)?;
    let mut orbit = Vec::new();
    let mut amp = Vec::new();
    for (d, r) in &scan.scores {
        score::add(m, &format!("oval.d_{}", tag(*d)), r);
        orbit.push((*d, r.orbit));
        amp.push((*d, r.amplitude_ratio));
    }
    let (d_min, d_min_contiguous) = (scan.d_min, scan.d_min_contiguous);
    m.add(
        "oval.d_min",
        d_min,
        "1",
        "smallest axis ratio whose closed loop meets the E2 criterion (paper: 0.1)",
    );
    m.add(
        "oval.d_min_contiguous",
        d_min_contiguous,
        "1",
        "smallest axis ratio down to which every larger ratio also succeeds",
    );
    let file = "oval_sweep";
    crate::out::figure(
        out.sink,
        format!("{file}.png"),
        somalab_analysis::figures::lines(
            &format!("{} — closed loop against the axis ratio d", out.title),
            "axis ratio d",
            "score",
            &[
                ("orbit error".into(), orbit),
                ("amplitude ratio".into(), amp),
            ],
        ),
    )?;
    Ok(())
}

fn spiral(
    sc: &Scenario,
    window_from: usize,
    s: &Setup,
    out: &mut Out,
    m: &mut Metrics,
) -> Result<(), Error> {
    let (train, readout, eval) = protocol::standard(s, sc.seed(), &mut no_perturbation)?;
    offline(m, s, &train);
    diagnostics(m, &readout);
    write_trace(out.sink, &train, &eval)?;
    write_readout(out.sink, &readout, s.features.name())?;
    out.three_panel(
        "offline",
        "teacher forcing, offline readout (phase A)",
        &train[s.washout..],
    )?;
    out.three_panel(
        "closed_loop",
        "closed loop against the spiral restarted at τ = 0",
        &eval,
    )?;
    let p: Vec<[f64; 2]> = eval.iter().map(|x| x.output).collect();
    let restarted: Vec<[f64; 2]> = eval.iter().map(|x| x.target).collect();
    let continued: Vec<[f64; 2]> = (0..eval.len())
        .map(|t| s.trajectory.at((s.collect + t) as f64))
        .collect();
    use somalab_analysis::orbit::similarity_fit;
    for (name, reference) in [
        ("spiral", &restarted),
        ("spiral.continued_time", &continued),
    ] {
        for (rot, sub) in [(true, ""), (false, ".no_rotation")] {
            let f = similarity_fit(&p, reference, rot);
            let k = |x: &str| format!("{name}{sub}.{x}");
            m.add(
                &k("scale"),
                f.scale,
                "1",
                "s of the fit p ≈ s R_θ p̂ + c (§6.6)",
            );
            if rot {
                m.add(
                    &k("rotation_deg"),
                    f.rotation.to_degrees(),
                    "deg",
                    "θ of the fit",
                );
            }
            m.add(&k("offset_x"), f.offset[0], "1", "c_x of the fit");
            m.add(&k("offset_y"), f.offset[1], "1", "c_y of the fit");
            m.add(
                &k("residual_before"),
                f.residual_before,
                "1",
                "RMS ‖p − p̂‖ before the fit",
            );
            m.add(
                &k("residual_after"),
                f.residual_after,
                "1",
                "RMS ‖p − (s R p̂ + c)‖ after it",
            );
            if rot && name == "spiral" {
                let reproduces = spiral_reproduces(&f);
                m.add(
                    "spiral.criterion_met",
                    flag(reproduces),
                    "1",
                    "docs/model/reservoir.md E9: residual halves under the fit and |s − 1| > 0.1 or ‖c‖ > 0.1",
                );
                m.add(
                    "spiral.collapsed",
                    flag(f.scale < 0.2),
                    "1",
                    "1 when the fitted copy is under a fifth of the target's size: the loop settles near a point, not on a copy",
                );
            }
        }
    }
    // §6's closed-loop scores against the restarted spiral.
    use somalab_analysis::orbit;
    let from = window_from.min(p.len().saturating_sub(20));
    let window = &p[from..];
    let curve = s
        .trajectory
        .dense(from as f64, (p.len() - from) as f64, 2000);
    let (sym, to_curve, to_output) = orbit::orbit_error(window, &curve);
    let cyc = orbit::cycles(&p, 1);
    let recent = orbit::cycles(window, 1);
    let centre = s.trajectory.at(1e9);
    let ref_radius = |a: usize, b: usize| {
        (a..b)
            .map(|t| {
                let q = s.trajectory.at(t as f64);
                (q[0] - centre[0]).hypot(q[1] - centre[1])
            })
            .sum::<f64>()
            / (b - a).max(1) as f64
    };
    let amplitude = if recent.len() >= 2 {
        let (a, b) = (&recent[recent.len() - 2], &recent[recent.len() - 1]);
        let start = from + a.start;
        let end = from + b.start + b.len;
        0.5 * (a.radius + b.radius) / ref_radius(start, end)
    } else {
        f64::NAN
    };
    let period = orbit::period_by_angle(window);
    let decay = orbit::decay_rate(&cyc);
    let last_first = match (cyc.first(), cyc.last()) {
        (Some(f), Some(l)) if cyc.len() >= 2 => l.radius / f.radius,
        _ => f64::NAN,
    };
    m.add(
        "closed_loop.orbit_error",
        sym,
        "1",
        "symmetric Chamfer distance to the restarted spiral over the window, / its R̂ (§6.3)",
    );
    m.add(
        "closed_loop.orbit_error_to_curve",
        to_curve,
        "1",
        "output → spiral side",
    );
    m.add(
        "closed_loop.orbit_error_to_output",
        to_output,
        "1",
        "spiral → output side",
    );
    m.add("closed_loop.amplitude_ratio", amplitude, "1", "mean radius of the output's last two cycles over the spiral's radius at those steps (NaN: fewer than two cycles)");
    m.add(
        "closed_loop.period_steps",
        period,
        "steps",
        "period from the output's mean angular speed",
    );
    m.add(
        "closed_loop.decay_rate",
        decay,
        "1/step",
        "slope of ln(cycle radius) of the output (the target's is −2π/1500 = −0.0042)",
    );
    m.add(
        "closed_loop.last_first_radius_ratio",
        last_first,
        "1",
        "radius of the output's last cycle over its first",
    );
    score::explain_cycles(m, "closed_loop");
    m.add(
        "closed_loop.cycles",
        cyc.len() as f64,
        "1",
        "complete cycles of the output",
    );
    Ok(())
}

fn tip_path(
    sc: &Scenario,
    task: &Section,
    s: &Setup,
    out: &mut Out,
    m: &mut Metrics,
) -> Result<(), Error> {
    let (_, _, eval, _) = headline(sc, task, s, out, m)?;
    let from = super::SoftTask::from_params(&task.params)?.window_from as usize;
    let tip: Vec<[f64; 2]> = eval[from..].iter().map(|x| x.tip).collect();
    let e = somalab_analysis::orbit::ellipse_fit(&tip);
    m.add(
        "tip.major_mm",
        1e3 * e.major,
        "mm",
        "semi-major axis of the tip path's moment ellipse (§6.7)",
    );
    m.add("tip.minor_mm", 1e3 * e.minor, "mm", "semi-minor axis");
    m.add(
        "tip.axis_ratio",
        e.minor / e.major,
        "1",
        "minor/major of the tip ellipse (a circle: 1)",
    );
    m.add(
        "tip.orientation_deg",
        e.orientation_deg,
        "deg",
        "direction of the major axis",
    );
    m.add(
        "tip.ellipse_residual",
        e.residual,
        "1",
        "RMS of (normalised elliptic radius − 1)",
    );
    // Procrustes against the commanded circle, over the best phase shift.
    let mut best = f64::INFINITY;
    for lag in 0..75 {
        let reference: Vec<[f64; 2]> = (0..tip.len())
            .map(|k| s.trajectory.at((s.collect + from + k + lag) as f64))
            .collect();
        let f = somalab_analysis::orbit::similarity_fit(&tip, &reference, true);
        if f.scale > 0.0 {
            best = best.min(f.residual_after / f.scale);
        }
    }
    m.add(
        "tip.procrustes_error",
        best,
        "1",
        "RMS residual of the best similarity map from the commanded circle onto the tip path, in units of the fitted radius",
    );
    Ok(())
}

/// E3's closed loop: the tip held at rest for the first `hold` steps, then released, and pushed
/// tangentially with `impulse` at step `at` (none when 0).
fn clamp_loop(
    s: &Setup,
    seed: u64,
    readout: &Readout,
    hold: usize,
    at: usize,
    impulse: f64,
) -> Result<Vec<Sample>, Error> {
    use somalab_bodies::soft_arm::Clamp;
    let mass = s.arm.plate_mass;
    let mut lp = protocol::Loop::start(s, seed)?;
    let _ = protocol::teacher_force(s, &mut lp)?;
    let rest = lp.rest_tip;
    let stiffness = 2000.0;
    lp.arm.set_clamp(Some(Clamp {
        target: rest,
        stiffness,
        damping: 2.0 * (stiffness * mass).sqrt(),
    }));
    let mut policy = |_: usize, f: &[f64]| readout.predict(f);
    let mut perturb = |tau: usize, arm: &mut somalab_bodies::soft_arm::SoftArm| {
        if tau + 1 == hold {
            arm.set_clamp(None);
        }
        if impulse > 0.0 && tau == at {
            // Tangent to the learned circle at the tip's angle, counter-clockwise like the
            // target (commands along (x, y) move the tip along (x, y)).
            let t = arm.tip();
            let (dx, dy) = (t.x - rest[0], t.y - rest[1]);
            let psi = if dx.hypot(dy) > 1e-3 {
                dy.atan2(dx)
            } else {
                0.0
            };
            arm.impulse([-impulse * psi.sin(), impulse * psi.cos(), 0.0])?;
        }
        Ok(())
    };
    protocol::closed_loop(s, &mut lp, s.eval, false, &mut policy, &mut perturb)
}

/// Mean output radius over the steps `a .. b` (clipped to the run).
fn mean_radius(e: &[Sample], a: usize, b: usize) -> f64 {
    let w = &e[a.min(e.len())..b.min(e.len())];
    w.iter()
        .map(|x| x.output[0].hypot(x.output[1]))
        .sum::<f64>()
        / w.len().max(1) as f64
}

fn clamp(
    sc: &Scenario,
    task: &Section,
    s: &Setup,
    out: &mut Out,
    m: &mut Metrics,
) -> Result<(), Error> {
    let p = &super::SoftClampTask::from_params(&task.params)?;
    let common = &super::SoftTask::from_params(&task.params)?;
    let hold = p.clamp_steps as usize;
    let at = p.impulse_at as usize;
    if hold >= s.eval || at >= s.eval {
        return Err(Error::BadValue {
            key: "task.clamp_steps / task.impulse_at".into(),
            value: format!("{hold} / {at}"),
            expected: format!("steps inside the closed loop of task.eval = {}", s.eval),
        });
    }
    let from = common.window_from as usize;
    let mut lp = protocol::Loop::start(s, sc.seed())?;
    let mut train = protocol::teacher_force(s, &mut lp)?;
    let readout = protocol::fit(s, &mut train)?;
    offline(m, s, &train);
    diagnostics(m, &readout);
    let run = |impulse: f64| clamp_loop(s, sc.seed(), &readout, hold, at, impulse);
    let radius = mean_radius;
    let free = run(0.0)?;
    let during = radius(&free, 0, hold);
    let clipped = free[..hold].iter().filter(|x| x.clipped).count() as f64 / hold as f64;
    m.add(
        "clamp.mean_radius_during",
        during,
        "1",
        "mean output radius while the tip is held (paper: no fight, < 0.3)",
    );
    m.add(
        "clamp.saturation_during",
        clipped,
        "1",
        "share of clipped commands while held (wind-up check)",
    );
    m.add(
        "clamp.quiet_during",
        flag(during < 0.3 && clipped < 0.05),
        "1",
        "E3(a): radius < 0.3 and commands in range",
    );
    let after = radius(&free, hold + 75, hold + 150);
    m.add(
        "no_push.radius_second_period",
        after,
        "1",
        "mean output radius in the second period after release",
    );
    m.add(
        "no_push.recovered",
        flag(after > 0.8),
        "1",
        "E3a: radius above 0.8 within two periods (paper: no)",
    );
    m.add(
        "no_push.final_radius",
        radius(&free, s.eval.saturating_sub(75), s.eval),
        "1",
        "mean output radius over the last 75 steps",
    );
    out.three_panel(
        "clamp_no_push",
        "tip held for the first steps, released, no push",
        &free,
    )?;
    let impulses = list(task, "impulses", &[0.25, 0.5, 1.0, 2.0]);
    let mut smallest = f64::NAN;
    let mut sorted = impulses.clone();
    sorted.sort_by(f64::total_cmp);
    for &j in sorted.iter().rev() {
        let e = run(j)?;
        let r = score::score(
            &e,
            &s.trajectory,
            from.max(at + 90).min(s.eval - 20),
            s.collect,
        );
        score::add(m, &format!("push.j_{}", tag(j)), &r);
        m.add(
            &format!("push.j_{}.radius_after_push", tag(j)),
            radius(&e, at + 1, at + 76),
            "1",
            "mean output radius in the period after the push",
        );
        if r.success {
            smallest = j;
        }
    }
    m.add(
        "push.smallest_working_impulse",
        smallest,
        "N·s",
        "smallest push after which the E2 criterion holds (NaN: none did)",
    );
    m.explain(
        "push.smallest_working_impulse",
        "after none of the pushes tried (task.impulses) did the closed loop meet the E2 criterion",
    );
    let e = run(p.impulse)?;
    let r = score::score(
        &e,
        &s.trajectory,
        from.max(at + 90).min(s.eval - 20),
        s.collect,
    );
    score::add(m, "closed_loop", &r);
    m.add(
        "push.recovered",
        flag(r.success),
        "1",
        "E3b: the E2 criterion after the push (paper: yes)",
    );
    write_trace(out.sink, &train, &e)?;
    out.three_panel("closed_loop", "tip held, released, pushed", &e)?;
    Ok(())
}

/// E2, E4 and E7 of one set-up: (circle, weight after, axial) scores.
fn trio(sc: &Scenario, task: &Section, s: &Setup) -> Result<[score::Score; 3], Error> {
    let [c, w, a] = trio_runs(sc, task, s)?;
    Ok([c.0, w.0, a.0])
}

/// E2, E4 and E7 of one set-up: each closed loop's score and samples.
fn trio_runs(
    sc: &Scenario,
    task: &Section,
    s: &Setup,
) -> Result<[(score::Score, Vec<Sample>); 3], Error> {
    let from = super::SoftTask::from_params(&task.params)?.window_from as usize;
    let payload = super::SoftTask::from_params(&task.params)?.payload;
    let mut c = s.clone();
    c.trajectory = somalab_brains::reservoir::Trajectory::Circle;
    let mut w = c.clone();
    w.payload_eval = payload;
    let mut a = c.clone();
    a.trajectory = somalab_brains::reservoir::Trajectory::Axial;
    let one = |x: &Setup| -> Result<(score::Score, Vec<Sample>), Error> {
        let (_, _, e) = protocol::standard(x, sc.seed(), &mut no_perturbation)?;
        Ok((score::score(&e, &x.trajectory, from, x.collect), e))
    };
    Ok([one(&c)?, one(&w)?, one(&a)?])
}

fn add_trio(m: &mut Metrics, prefix: &str, t: &[score::Score; 3]) {
    for (name, r) in ["circle", "weight_after", "axial"].iter().zip(t) {
        let k = |x: &str| format!("{prefix}.{name}.{x}");
        m.add(&k("orbit_error"), r.orbit, "1", "orbit error (§6.3)");
        m.add(
            &k("amplitude_ratio"),
            r.amplitude_ratio,
            "1",
            "amplitude ratio (§6.4)",
        );
        m.add(&k("period_steps"), r.period_steps, "steps", "period (§6.5)");
        m.add(
            &k("decay_rate"),
            r.decay_rate,
            "1/step",
            "decay rate (§6.4)",
        );
        m.add(
            &k("last_first_radius_ratio"),
            r.last_first_radius_ratio,
            "1",
            "last/first cycle radius",
        );
        score::explain_cycles(m, &format!("{prefix}.{name}"));
        m.add(
            &k("chattering_index"),
            r.chattering,
            "1",
            "chattering index (§6.5)",
        );
        m.add(&k("success"), flag(r.success), "1", "E2 criterion");
        if *name == "weight_after" {
            m.add(&k("spirals_in"), flag(spirals_in(r)), "1", "E4 criterion");
        }
    }
}

fn ablation(
    sc: &Scenario,
    task: &Section,
    s: &Setup,
    out: &mut Out,
    m: &mut Metrics,
) -> Result<(), Error> {
    use super::protocol::Features;
    let sets = [
        Features::All,
        Features::Pressure,
        Features::StretchImu,
        Features::Imu,
        Features::NoBody,
    ];
    let mut orbit = Vec::new();
    let mut amp = Vec::new();
    for f in sets {
        let mut x = s.clone();
        x.features = f;
        let t = trio(sc, task, &x)?;
        add_trio(m, &format!("ablation.{}", f.name()), &t);
        orbit.extend(t.iter().map(|r| r.orbit.min(2.0)));
        amp.extend(t.iter().map(|r| r.amplitude_ratio.min(3.0)));
    }
    headline(sc, task, s, out, m)?;
    let file = "ablation";
    crate::out::figure(
        out.sink,
        format!("{file}.png"),
        somalab_analysis::figures::heatmaps(
            &format!(
                "{}: rows (top down) all, pressure, stretch+IMU, IMU, no body",
                out.title
            ),
            &[
                somalab_analysis::figures::Heat {
                    label: "orbit error (≤ 2); columns circle, weight after, axial".into(),
                    rows: sets.len(),
                    cols: 3,
                    data: &orbit,
                    axes: ("experiment", "feature set"),
                },
                somalab_analysis::figures::Heat {
                    label: "amplitude ratio (≤ 3)".into(),
                    rows: sets.len(),
                    cols: 3,
                    data: &amp,
                    axes: ("experiment", "feature set"),
                },
            ],
        ),
    )?;
    Ok(())
}

/// One cell of the E12 sensitivity map (docs/model/reservoir.md §9): E2, E4 and E7 (circle,
/// weight after, axial) of the set-up at `task.tau_p` and `task.heterogeneity`.
/// `scenarios/sweeps/soft-sweep.toml` sweeps it over τ_p × heterogeneity with `somalab sweep`.
fn trio_cell(
    sc: &Scenario,
    task: &Section,
    s: &Setup,
    out: &mut Out,
    m: &mut Metrics,
) -> Result<(), Error> {
    s.arm.validate()?;
    let [c, w, a] = trio_runs(sc, task, s)?;
    add_trio(m, "trio", &[c.0.clone(), w.0.clone(), a.0.clone()]);
    out.three_panel("circle", "E2: circle, closed loop", &c.1)?;
    out.three_panel(
        "weight_after",
        "E4: 250 g after learning, closed loop",
        &w.1,
    )?;
    out.three_panel("axial", "E7: axial, closed loop", &a.1)?;
    Ok(())
}

fn return_map(
    sc: &Scenario,
    task: &Section,
    s: &Setup,
    out: &mut Out,
    m: &mut Metrics,
) -> Result<(), Error> {
    let mut lp = protocol::Loop::start(s, sc.seed())?;
    let mut train = protocol::teacher_force(s, &mut lp)?;
    let readout = protocol::fit(s, &mut train)?;
    offline(m, s, &train);
    let amplitudes = list(task, "amplitudes", &[0.1, 0.25, 0.5, 0.75, 1.0, 1.25]);
    let mut series = Vec::new();
    let mut pairs = Vec::new();
    let mut best: Option<(f64, score::Score)> = None;
    for &a in &amplitudes {
        let mut x = s.clone();
        x.collect = 150;
        x.washout = 0;
        let mut lp = protocol::Loop::start(&x, sc.seed())?;
        for t in 0..150 {
            let p = x.trajectory.at(t as f64);
            let target = [a * p[0], a * p[1]];
            lp.step(target, &mut |_| target, true)?;
            lp.advance()?;
        }
        let e = protocol::closed_loop(
            &x,
            &mut lp,
            s.eval,
            false,
            &mut |_, f| readout.predict(f),
            &mut no_perturbation,
        )?;
        let r = score::score(
            &e,
            &s.trajectory,
            super::SoftTask::from_params(&task.params)?.window_from as usize,
            x.collect,
        );
        score::add(m, &format!("return_map.a_{}", tag(a)), &r);
        if best
            .as_ref()
            .is_none_or(|(b, _)| (a - 1.0).abs() < (b - 1.0f64).abs())
        {
            best = Some((a, r));
        }
        let out_p: Vec<[f64; 2]> = e.iter().map(|z| z.output).collect();
        let cyc = somalab_analysis::orbit::cycles(&out_p, 1);
        let radii: Vec<f64> = cyc.iter().map(|c| c.radius).collect();
        let k = format!("return_map.a_{}", tag(a));
        m.add(
            &format!("{k}.first_radius"),
            radii.first().copied().unwrap_or(f64::NAN),
            "1",
            "radius of the first closed-loop cycle",
        );
        m.add(
            &format!("{k}.last_radius"),
            radii.last().copied().unwrap_or(f64::NAN),
            "1",
            "radius of the last closed-loop cycle (NaN: no cycle, the output stopped turning)",
        );
        let last = &out_p[out_p.len().saturating_sub(75)..];
        let mean_r = last.iter().map(|p| p[0].hypot(p[1])).sum::<f64>() / last.len().max(1) as f64;
        m.add(
            &format!("{k}.final_mean_norm"),
            mean_r,
            "1",
            "mean ‖p‖ over the last 75 steps",
        );
        for w in radii.windows(2) {
            pairs.push((w[0], w[1]));
        }
        series.push((
            format!("a = {a}"),
            radii.windows(2).map(|w| (w[0], w[1])).collect::<Vec<_>>(),
        ));
    }
    if let Some((a, r)) = &best {
        score::add(m, "closed_loop", r);
        m.add(
            "closed_loop.start_amplitude",
            *a,
            "1",
            "the start amplitude nearest 1, whose run the closed_loop scores describe",
        );
    }
    let (lo, hi) = pairs.iter().fold((f64::INFINITY, 0.0f64), |(l, h), p| {
        (l.min(p.0).min(p.1), h.max(p.0).max(p.1))
    });
    if lo.is_finite() {
        series.push(("r_{n+1} = r_n".into(), vec![(lo, lo), (hi, hi)]));
    }
    let file = "return_map";
    crate::out::figure(
        out.sink,
        format!("{file}.png"),
        somalab_analysis::figures::path2d(
            &format!("{} — cycle radius return map", out.title),
            "r_n",
            "r_{n+1}",
            &series,
        ),
    )?;
    Ok(())
}

fn online(
    sc: &Scenario,
    task: &Section,
    s: &Setup,
    out: &mut Out,
    m: &mut Metrics,
) -> Result<(), Error> {
    use somalab_brains::reservoir::{Rls, Scaler};
    let p = &super::SoftOnlineTask::from_params(&task.params)?;
    let common = &super::SoftTask::from_params(&task.params)?;
    let from = common.window_from as usize;
    let alpha = p.rls_alpha;
    // O1: one streaming pass of RLS over the teacher-forced rows, against the batch fit.
    let mut lp = protocol::Loop::start(s, sc.seed())?;
    let mut train = protocol::teacher_force(s, &mut lp)?;
    let batch = protocol::fit(s, &mut train)?;
    offline(m, s, &train);
    let rows = &train[s.washout..];
    let mut rls = Rls::new(batch.scaler.clone(), alpha, 1.0)?;
    for r in rows {
        rls.partial_fit(&r.features, r.target);
    }
    let o1 = rls.readout.clone();
    let out1: Vec<[f64; 2]> = rows.iter().map(|r| o1.predict(&r.features)).collect();
    let tgt: Vec<[f64; 2]> = rows.iter().map(|r| r.target).collect();
    m.add(
        "online.o1.offline_nrmse_2d",
        somalab_analysis::orbit::nrmse_2d(&out1, &tgt),
        "1",
        "offline NRMSE_2D of the streaming RLS readout",
    );
    m.add(
        "online.o1.trace_p",
        rls.trace_p(),
        "1",
        "trace(P) after the pass (wind-up check)",
    );
    let e = protocol::closed_loop(
        s,
        &mut lp,
        s.eval,
        false,
        &mut |_, f| o1.predict(f),
        &mut no_perturbation,
    )?;
    score::add(
        m,
        "online.o1",
        &score::score(&e, &s.trajectory, from, s.collect),
    );
    // O2: FORCE. Input scaling from the washout steps of teacher forcing; weights from zero;
    // the command is the readout's own output from the first step while RLS trains it.
    let force_steps = p.force_steps as usize;
    let mut lp = protocol::Loop::start(s, sc.seed())?;
    let mut warm = Vec::new();
    let washout = s.washout.max(10);
    for t in 0..washout {
        let target = s.trajectory.at(t as f64);
        let (x, _) = lp.step(target, &mut |_| target, true)?;
        warm.push(x.features);
        lp.advance()?;
    }
    let mut force = Rls::new(Scaler::fit(&warm), alpha, 1.0)?;
    let mut errs = Vec::with_capacity(force_steps);
    for t in washout..washout + force_steps {
        let target = s.trajectory.at(t as f64);
        let (_, _) = lp.step(
            target,
            &mut |f| {
                let y = force.readout.predict(f);
                let e = force.partial_fit(f, target);
                errs.push(e[0].hypot(e[1]));
                y
            },
            false,
        )?;
        lp.advance()?;
    }
    let tail = &errs[errs.len() - errs.len().min(75)..];
    m.add(
        "online.force.training_error_last_period",
        tail.iter().sum::<f64>() / tail.len() as f64,
        "1",
        "mean a-priori error over the last training period",
    );
    m.add(
        "online.force.trace_p",
        force.trace_p(),
        "1",
        "trace(P) at the end of training",
    );
    let frozen = force.readout.clone();
    let mut fs = s.clone();
    fs.collect = washout + force_steps;
    let e = protocol::closed_loop(
        &fs,
        &mut lp,
        s.eval,
        false,
        &mut |_, f| frozen.predict(f),
        &mut no_perturbation,
    )?;
    let r = score::score(&e, &s.trajectory, from, fs.collect);
    score::add(m, "online.force", &r);
    score::add(m, "closed_loop", &r);
    out.three_panel(
        "force_closed_loop",
        "FORCE-trained readout, frozen, closed loop",
        &e,
    )?;
    // O3: the payload arrives after learning; RLS keeps adapting towards a phase-locked target.
    let payload = common.payload;
    let forgetting = p.forgetting;
    let steps = p.adapt_steps as usize;
    let w = std::f64::consts::TAU / somalab_brains::reservoir::Trajectory::PERIOD;
    let mut adapt_setup = s.clone();
    adapt_setup.payload_eval = payload;
    let window = from.min(steps.saturating_sub(20));
    let score_from = steps.saturating_sub(350).max(window);
    for (name, learn) in [("online.adapt_baseline", false), ("online.adapt", true)] {
        let mut lp = protocol::Loop::start(&adapt_setup, sc.seed())?;
        let mut train = protocol::teacher_force(&adapt_setup, &mut lp)?;
        let readout = protocol::fit(&adapt_setup, &mut train)?;
        let mut rls = Rls::warm(readout, 1.0, forgetting)?;
        let mut prev = [0.0f64, 1.0];
        let e = protocol::closed_loop(
            &adapt_setup,
            &mut lp,
            steps,
            false,
            &mut |_, f| {
                let y = rls.readout.predict(f);
                if learn {
                    let n = prev[0].hypot(prev[1]).max(1e-9);
                    let (c, sn) = (w.cos(), w.sin());
                    let u = [prev[0] / n, prev[1] / n];
                    rls.partial_fit(f, [c * u[0] - sn * u[1], sn * u[0] + c * u[1]]);
                }
                prev = y;
                y
            },
            &mut no_perturbation,
        )?;
        let r = score::score(&e, &adapt_setup.trajectory, score_from, adapt_setup.collect);
        score::add(m, name, &r);
        if learn {
            out.three_panel(
                "adapt_closed_loop",
                "payload after learning, RLS adapting (phase-locked target)",
                &e,
            )?;
        }
    }
    Ok(())
}

/// The seed table of the experiment of `task.kind` (docs/model/reservoir.md §5, ten seeds), when
/// the task has a `seeds` list: each seed reruns the whole experiment.
fn seed_table(
    task: &Section,
    s: &Setup,
    sink: &mut dyn Sink,
    m: &mut Metrics,
) -> Result<(), Error> {
    use super::seeds::{table, Outcome, Spec};
    let Some(given) = task.numbers.get("seeds") else {
        return Ok(());
    };
    let seeds = super::seed_list(given)?;
    let common = super::SoftTask::from_params(&task.params)?;
    let from = common.window_from as usize;
    let closed = |seed: u64| -> Result<score::Score, Error> {
        let (_, _, e) = protocol::standard(s, seed, &mut no_perturbation)?;
        Ok(score::score(&e, &s.trajectory, from, s.collect))
    };
    let orbit = ("orbit_error", "1", "the closed loop's orbit error (§6.3)");
    let amplitude = (
        "amplitude_ratio",
        "1",
        "the closed loop's amplitude ratio (§6.4)",
    );
    match task.kind.as_str() {
        "soft-circle" | "soft-weight-both" | "soft-weight-removed" => table(
            &seeds,
            &Spec {
                counts: "the E2 criterion in closed loop",
                columns: &[orbit, amplitude],
            },
            sink,
            m,
            &|seed| {
                let r = closed(seed)?;
                Ok(Outcome {
                    success: r.success,
                    values: vec![r.orbit, r.amplitude_ratio],
                })
            },
        ),
        "soft-weight-after" => table(
            &seeds,
            &Spec {
                counts: "E4's spiral-in (radius falls every cycle, decay < 0, last/first < 0.7, centre within 0.2)",
                columns: &[
                    ("last_first_radius_ratio", "1", "radius of the last cycle over the first"),
                    ("decay_rate", "1/step", "slope of ln(cycle radius)"),
                ],
            },
            sink,
            m,
            &|seed| {
                let r = closed(seed)?;
                Ok(Outcome {
                    success: spirals_in(&r),
                    values: vec![r.last_first_radius_ratio, r.decay_rate],
                })
            },
        ),
        "soft-axial" => table(
            &seeds,
            &Spec {
                counts: "E7's failure of the closed loop (chattering, shape, saturation or decay)",
                columns: &[
                    ("chattering_index", "1", "sign changes of ΔMᵢ per period (§6.5)"),
                    orbit,
                    amplitude,
                ],
            },
            sink,
            m,
            &|seed| {
                let r = closed(seed)?;
                Ok(Outcome {
                    success: axial_failures(&r).iter().any(|&f| f),
                    values: vec![r.chattering, r.orbit, r.amplitude_ratio],
                })
            },
        ),
        "soft-spiral" => table(
            &seeds,
            &Spec {
                counts: "E9's criterion (the residual halves under a similarity fit and the copy is scaled or shifted)",
                columns: &[
                    ("scale", "1", "s of the fit of the output onto the restarted spiral"),
                    ("residual_after", "1", "RMS residual after the fit"),
                    ("collapsed", "1", "1 when the fitted copy is under a fifth of the target's size"),
                ],
            },
            sink,
            m,
            &|seed| {
                let (_, _, e) = protocol::standard(s, seed, &mut no_perturbation)?;
                let p: Vec<[f64; 2]> = e.iter().map(|x| x.output).collect();
                let reference: Vec<[f64; 2]> = e.iter().map(|x| x.target).collect();
                let f = somalab_analysis::orbit::similarity_fit(&p, &reference, true);
                Ok(Outcome {
                    success: spiral_reproduces(&f),
                    values: vec![f.scale, f.residual_after, flag(f.scale < 0.2)],
                })
            },
        ),
        "soft-oval" => {
            let ratios = list(task, "ratios", &[1.0, 0.5, 0.3, 0.2, 0.1, 0.05, 0.02, 0.0]);
            table(
                &seeds,
                &Spec {
                    counts: "E8's limit: every axis ratio down to the paper's 0.1 meets the E2 criterion",
                    columns: &[
                        ("d_min_contiguous", "1", "smallest axis ratio down to which every larger one succeeds"),
                        ("d_min", "1", "smallest axis ratio that succeeds"),
                    ],
                },
                sink,
                m,
                &|seed| {
                    let scan = oval_scan(s, seed, from, &ratios)?;
                    Ok(Outcome {
                        success: scan.d_min_contiguous <= 0.1 + 1e-12,
                        values: vec![scan.d_min_contiguous, scan.d_min],
                    })
                },
            )
        }
        "soft-tip-path" => table(
            &seeds,
            &Spec {
                counts: "E10's distortion: a Procrustes error over ten times the tracker's noise floor (0.5 mm over the path's mean radius)",
                columns: &[
                    ("procrustes_error", "1", "the tip path's Procrustes error against the commanded circle"),
                    ("axis_ratio", "1", "minor/major axis of the tip ellipse"),
                ],
            },
            sink,
            m,
            &|seed| {
                let (_, _, e) = protocol::standard(s, seed, &mut no_perturbation)?;
                let tip: Vec<[f64; 2]> = e[from..].iter().map(|x| x.tip).collect();
                let f = super::inverse::tip_fit(&tip, 75, &|k| {
                    s.trajectory.at((s.collect + from + k) as f64)
                });
                Ok(Outcome {
                    success: f.procrustes > 10.0 * 0.5e-3 / f.mean_radius,
                    values: vec![f.procrustes, f.axis_ratio],
                })
            },
        ),
        "soft-clamp" => {
            let p = super::SoftClampTask::from_params(&task.params)?;
            let (hold, at) = (p.clamp_steps as usize, p.impulse_at as usize);
            table(
                &seeds,
                &Spec {
                    counts: "E3's outcome in the paper: quiet while held, no recovery without a push, recovery after the push",
                    columns: &[
                        ("radius_during", "1", "mean output radius while the tip is held"),
                        ("radius_second_period", "1", "mean output radius in the second period after release, no push"),
                        ("push_orbit_error", "1", "orbit error after the push of task.impulse"),
                        ("push_success", "1", "1 when the closed loop meets the E2 criterion after the push"),
                    ],
                },
                sink,
                m,
                &|seed| {
                    let mut lp = protocol::Loop::start(s, seed)?;
                    let mut train = protocol::teacher_force(s, &mut lp)?;
                    let readout = protocol::fit(s, &mut train)?;
                    let free = clamp_loop(s, seed, &readout, hold, at, 0.0)?;
                    let during = mean_radius(&free, 0, hold);
                    let clipped =
                        free[..hold].iter().filter(|x| x.clipped).count() as f64 / hold as f64;
                    let after = mean_radius(&free, hold + 75, hold + 150);
                    let pushed = clamp_loop(s, seed, &readout, hold, at, p.impulse)?;
                    let r = score::score(
                        &pushed,
                        &s.trajectory,
                        from.max(at + 90).min(s.eval - 20),
                        s.collect,
                    );
                    let quiet = during < 0.3 && clipped < 0.05;
                    Ok(Outcome {
                        success: quiet && after <= 0.8 && r.success,
                        values: vec![during, after, r.orbit, flag(r.success)],
                    })
                },
            )
        }
        _ => Ok(()),
    }
}

/// Runs the experiment of `task.kind`.
pub fn run(sc: &Scenario, task: &Section, sink: &mut dyn Sink) -> Result<Metrics, Error> {
    let mut s = setup(task)?;
    let mut m = Metrics::default();
    let mut out = Out {
        sink,
        title: sc.name.clone(),
    };
    match task.kind.as_str() {
        "soft-circle" => {
            headline(sc, task, &s, &mut out, &mut m)?;
        }
        "soft-weight-after" | "soft-weight-both" | "soft-weight-removed" => {
            weight(sc, task, &mut s, &mut out, &mut m)?
        }
        "soft-axial" => axial(sc, task, &s, &mut out, &mut m)?,
        "soft-oval" => oval(sc, task, &mut s, &mut out, &mut m)?,
        "soft-spiral" => spiral(
            sc,
            super::SoftTask::from_params(&task.params)?.window_from as usize,
            &s,
            &mut out,
            &mut m,
        )?,
        "soft-tip-path" => tip_path(sc, task, &s, &mut out, &mut m)?,
        "soft-clamp" => clamp(sc, task, &s, &mut out, &mut m)?,
        "soft-ablation" => ablation(sc, task, &s, &mut out, &mut m)?,
        "soft-trio" => trio_cell(sc, task, &s, &mut out, &mut m)?,
        "soft-return-map" => return_map(sc, task, &s, &mut out, &mut m)?,
        "soft-online" => online(sc, task, &s, &mut out, &mut m)?,
        "soft-inverse-model" => super::inverse::run(sc, task, &s, out.sink, &mut m)?,
        other => return Err(Error::Other(format!("unknown soft-arm task `{other}`"))),
    }
    if task.kind != "soft-inverse-model" {
        seed_table(task, &s, out.sink, &mut m)?;
    }
    Ok(m)
}
