//! `mass-spring-limit-cycle`: feedback turns the network into a pattern generator (Hauser,
//! Ijspeert, Füchslin, Pfeifer & Maass 2012, §3–4). The target is the Van der Pol oscillator
//! `ẍ = μ(1 − x²)ẋ − x`, its time scaled to the period `T` and its amplitude to `A`:
//!
//! 1. **Teacher forcing**: the target (plus noise σ) is the input; a ridge readout of the
//!    spring lengths at the end of period t is fitted to the target at t + 1.
//! 2. **Closed loop**: the readout's output is fed back as the input. The output should settle
//!    on the target's limit cycle: period, amplitude and shape (in the delay embedding
//!    `(o_t, o_{t−d})`, d a quarter period).
//! 3. **Perturbation**: the feedback is replaced by a constant for a while; a stable limit
//!    cycle is found again.
//! 4. **Controls**: the same network without feedback (input held at zero) is a damped
//!    passive filter and comes to rest; a readout of the fed-back input alone (no body) is a
//!    linear first-order map and cannot cycle. Neither produces the oscillation.

use somalab_analysis::orbit::orbit_error;
use somalab_core::{Cell, Error, Metrics, Rng, Sink, Table};

use super::{drive, fit, network, MassSpringTask};
use crate::config::{Scenario, Section};
use somalab_bodies::mass_spring::MassSpring;

somalab_core::typed_params! {
    /// The own keys of `mass-spring-limit-cycle`.
    pub struct CycleTask in "task" {
        mu: f64 = num(1.0, 0.01, 10.0, "1"), "μ of the Van der Pol target (1: a clearly non-sinusoidal cycle)";
        period: f64 = num(4.0, 0.01, 1000.0, "s"), "period T of the target (20 control periods at the default Δ)";
        amplitude: f64 = num(0.8, 0.01, 1.0, "1"), "peak of the target in command units (the Van der Pol x ≈ ±2 is scaled to ±A)";
        teacher_noise: f64 = num(0.01, 0.0, 1.0, "1"), "σ of noise on the fed-back target during teacher forcing (makes the loop robust)";
        eval: i64 = int(2400, 40, 10_000_000, "steps"), "closed-loop steps";
        perturb_at: i64 = int(1000, 0, 10_000_000, "steps"), "closed-loop step at which the feedback is replaced";
        perturb_steps: i64 = int(20, 0, 10_000_000, "steps"), "steps the feedback stays replaced";
        perturb_value: f64 = num(0.0, -1.0, 1.0, "1"), "the input while the feedback is replaced";
        window: i64 = int(400, 20, 10_000_000, "steps"), "steps scored before the perturbation and at the end";
    }
}

/// The Van der Pol cycle sampled every `dt` s with period `period` and peak `amplitude`: returns
/// `n` samples, starting on the limit cycle at an upward zero crossing.
pub fn van_der_pol(mu: f64, period: f64, amplitude: f64, dt: f64, n: usize) -> Vec<f64> {
    // RK4 in the oscillator's own time τ, small enough for μ ≤ 10.
    let h = 1e-3;
    let rhs = |s: [f64; 2]| [s[1], mu * (1.0 - s[0] * s[0]) * s[1] - s[0]];
    let step = |s: [f64; 2], h: f64| {
        let k1 = rhs(s);
        let k2 = rhs([s[0] + 0.5 * h * k1[0], s[1] + 0.5 * h * k1[1]]);
        let k3 = rhs([s[0] + 0.5 * h * k2[0], s[1] + 0.5 * h * k2[1]]);
        let k4 = rhs([s[0] + h * k3[0], s[1] + h * k3[1]]);
        [
            s[0] + h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
            s[1] + h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
        ]
    };
    // Onto the cycle, then measure its period and peak between two upward zero crossings.
    let mut s = [0.5, 0.0];
    for _ in 0..(60.0 / h) as usize {
        s = step(s, h);
    }
    while !(s[0] < 0.0 && step(s, h)[0] >= 0.0) {
        s = step(s, h);
    }
    s = step(s, h);
    let start = s;
    let (mut tau, mut peak) = (0.0, 0.0f64);
    loop {
        let next = step(s, h);
        tau += h;
        peak = peak.max(next[0].abs());
        if s[0] < 0.0 && next[0] >= 0.0 && tau > 1.0 {
            break;
        }
        s = next;
    }
    let own_period = tau;
    // Sample with τ advancing own_period/period per second.
    let dtau = dt * own_period / period;
    let sub = (dtau / h).ceil().max(1.0) as usize;
    let hh = dtau / sub as f64;
    let mut s = start;
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        out.push(amplitude * s[0] / peak);
        for _ in 0..sub {
            s = step(s, hh);
        }
    }
    out
}

/// Period (s, from upward crossings of the mean) and amplitude (half the peak-to-peak) of `y`.
fn period_and_amplitude(y: &[f64], dt: f64) -> (f64, f64) {
    let n = y.len().max(1) as f64;
    let mean = y.iter().sum::<f64>() / n;
    let ups: Vec<usize> = (1..y.len())
        .filter(|&t| y[t - 1] < mean && y[t] >= mean)
        .collect();
    let period = if ups.len() >= 2 {
        (ups[ups.len() - 1] - ups[0]) as f64 / (ups.len() - 1) as f64 * dt
    } else {
        f64::NAN
    };
    let (lo, hi) = y
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    (period, 0.5 * (hi - lo))
}

/// Samples of the dense target curve per control period.
const FINE: usize = 10;

/// Delay embedding `(y_t, y_{t−d})`.
fn embed(y: &[f64], d: usize) -> Vec<[f64; 2]> {
    (d..y.len()).map(|t| [y[t], y[t - d]]).collect()
}

/// How a window of output stands against the target cycle.
struct CycleScore {
    period: f64,
    amplitude_ratio: f64,
    orbit: f64,
}

impl CycleScore {
    /// `curve` is the target's cycle sampled `FINE` times per control period, so that the
    /// orbit error measures the distance to the curve, not to its samples.
    fn of(y: &[f64], curve: &[f64], dt: f64, d: usize) -> Self {
        let (period, amp) = period_and_amplitude(y, dt);
        let (_, target_amp) = period_and_amplitude(curve, dt / FINE as f64);
        let (orbit, _, _) = orbit_error(&embed(y, d), &embed(curve, d * FINE));
        Self {
            period,
            amplitude_ratio: amp / target_amp,
            orbit,
        }
    }

    /// Period within 5 %, amplitude within 10 %, orbit error under 0.1.
    fn on_cycle(&self, period: f64) -> bool {
        (self.period / period - 1.0).abs() < 0.05
            && (self.amplitude_ratio - 1.0).abs() < 0.1
            && self.orbit < 0.1
    }

    fn add(&self, m: &mut Metrics, prefix: &str, period: f64, what: &str) {
        m.add(
            &format!("{prefix}.period_s"),
            self.period,
            "s",
            &format!("period of the output {what} (upward crossings of its mean)"),
        );
        m.explain(
            &format!("{prefix}.period_s"),
            "the output crossed its mean upwards fewer than twice in the window: it does not oscillate",
        );
        m.add(
            &format!("{prefix}.amplitude_ratio"),
            self.amplitude_ratio,
            "1",
            &format!("half the output's peak-to-peak {what} over the target's"),
        );
        m.add(
            &format!("{prefix}.orbit_error"),
            self.orbit,
            "1",
            &format!("symmetric Chamfer distance of the delay embedding (o_t, o_t−T/4) {what} to the target's, over its RMS radius"),
        );
        m.add(
            &format!("{prefix}.on_cycle"),
            f64::from(u8::from(self.on_cycle(period))),
            "1",
            "1 when the period is within 5 %, the amplitude within 10 % and the orbit error under 0.1",
        );
    }
}

/// The network's layout: springs, nodes, and the input nodes marked.
pub(super) fn layout_figure(
    sc: &Scenario,
    body: &MassSpring,
    sink: &mut dyn Sink,
) -> Result<(), Error> {
    let pos = body.rest_positions();
    let segments: Vec<_> = body
        .springs()
        .iter()
        .map(|s| {
            let (a, b) = (pos[s.ends[0]], pos[s.ends[1]]);
            ((a[0], a[1]), (b[0], b[1]))
        })
        .collect();
    let all: Vec<(f64, f64)> = pos.iter().map(|p| (p[0], p[1])).collect();
    let inputs: Vec<(f64, f64)> = body
        .input_nodes()
        .iter()
        .map(|i| (pos[i.node][0], pos[i.node][1]))
        .collect();
    crate::out::figure(
        sink,
        "network.png",
        somalab_analysis::figures::points_and_segments(
            &format!(
                "{} — {} nodes ({} fixed on the hull), {} springs; input nodes marked",
                sc.name,
                pos.len(),
                body.fixed().iter().filter(|f| **f).count(),
                segments.len()
            ),
            "x (m)",
            "y (m)",
            &all,
            &inputs,
            &segments,
        ),
    )
}

/// A network after teacher forcing, with the spring lengths and the inputs of every step.
struct Taught {
    body: MassSpring,
    rows: Vec<Vec<f64>>,
    inputs: Vec<f64>,
}

/// The teacher-forced phase on a fresh network.
fn teach(
    task: &Section,
    seed: u64,
    common: &MassSpringTask,
    p: &CycleTask,
    target: &[f64],
) -> Result<Taught, Error> {
    let mut body = network(task, seed)?;
    let mut noise = Rng::derive(seed, 72);
    let steps = (common.washout + common.train) as usize;
    let mut rows = Vec::with_capacity(steps);
    let mut inputs = Vec::with_capacity(steps);
    for &y in &target[..steps] {
        let c = y + p.teacher_noise * noise.normal();
        rows.push(drive(&mut body, &[c], common.control_period)?);
        inputs.push(c);
    }
    Ok(Taught { body, rows, inputs })
}

pub(super) fn run(
    sc: &Scenario,
    task: &Section,
    common: &MassSpringTask,
    body: MassSpring,
    sink: &mut dyn Sink,
    m: &mut Metrics,
) -> Result<(), Error> {
    let p = CycleTask::from_params(&task.params)?;
    let dt = common.control_period;
    let (washout, train, eval) = (
        common.washout as usize,
        common.train as usize,
        p.eval as usize,
    );
    let window = p.window as usize;
    let (at, len) = (p.perturb_at as usize, p.perturb_steps as usize);
    if window > at || at + len + window > eval {
        return Err(Error::BadValue {
            key: "task.perturb_at".into(),
            value: at.to_string(),
            expected: format!(
                "at least task.window = {window} steps into the closed loop, and task.perturb_at + task.perturb_steps + task.window ≤ task.eval = {eval}"
            ),
        });
    }
    let per_period = p.period / dt;
    if per_period < 8.0 {
        return Err(Error::BadValue {
            key: "task.period".into(),
            value: p.period.to_string(),
            expected: format!(
                "at least 8 control periods (8 × {dt} s) so that the cycle is sampled"
            ),
        });
    }
    layout_figure(sc, &body, sink)?;
    drop(body);
    let total = washout + train + eval + 1;
    let target = van_der_pol(p.mu, p.period, p.amplitude, dt, total);
    let d = (per_period / 4.0).round().max(1.0) as usize;
    let Taught {
        body: mut net,
        rows,
        inputs,
    } = teach(task, sc.seed(), common, &p, &target)?;
    let fit_targets: Vec<[f64; 2]> = (washout..washout + train)
        .map(|t| [target[t + 1], target[t + 1]])
        .collect();
    let readout = fit(&rows[washout..], &fit_targets, common.ridge)?;
    let offline: Vec<f64> = rows[washout..]
        .iter()
        .map(|x| readout.predict(x)[0])
        .collect();
    let truth: Vec<f64> = fit_targets.iter().map(|v| v[0]).collect();
    m.add(
        "teacher.nrmse",
        super::nrmse(&offline, &truth),
        "1",
        "NRMSE of the one-step prediction on the teacher-forced rows",
    );
    // Closed loop, from the state the teacher left.
    let mut last = rows[rows.len() - 1].clone();
    let mut out = Vec::with_capacity(eval);
    for tau in 0..eval {
        let o = readout.predict(&last)[0];
        if !o.is_finite() {
            return Err(Error::Numerical {
                what: "mass-spring-limit-cycle".into(),
                reason: format!(
                    "the fed-back output became {o} at closed-loop step {tau}; raise task.ridge"
                ),
            });
        }
        out.push(o);
        let c = if (at..at + len).contains(&tau) {
            p.perturb_value
        } else {
            o
        };
        last = drive(&mut net, &[c], dt)?;
    }
    let reference = &target[washout + train..];
    // Two periods plus the embedding's lag of the cycle, finely sampled.
    let fine_len = FINE * (2.0 * per_period).ceil() as usize + FINE * d + 1;
    let curve = van_der_pol(p.mu, p.period, p.amplitude, dt / FINE as f64, fine_len);
    let before = CycleScore::of(&out[at - window..at], &curve, dt, d);
    let after = CycleScore::of(&out[eval - window..], &curve, dt, d);
    before.add(m, "closed_loop", p.period, "before the perturbation");
    after.add(
        m,
        "recovered",
        p.period,
        "over the last window, after the perturbation",
    );
    m.add(
        "target.period_s",
        p.period,
        "s",
        "the Van der Pol target's period",
    );
    // Control 1: no feedback; the input held at zero from the same state.
    let Taught {
        body: mut passive,
        rows: rows_p,
        ..
    } = teach(task, sc.seed(), common, &p, &target)?;
    let mut last = rows_p[rows_p.len() - 1].clone();
    let mut quiet = Vec::with_capacity(eval);
    for _ in 0..eval {
        quiet.push(readout.predict(&last)[0]);
        last = drive(&mut passive, &[0.0], dt)?;
    }
    let (_, target_amp) = period_and_amplitude(&reference[..window * 2], dt);
    let (_, quiet_amp) = period_and_amplitude(&quiet[eval - window..], dt);
    m.add(
        "no_feedback.amplitude_ratio",
        quiet_amp / target_amp,
        "1",
        "the readout's amplitude over the last window with the input held at zero instead of fed back (the body as a filter alone)",
    );
    // Control 2: no body; the readout sees only the fed-back input.
    let raw: Vec<Vec<f64>> = inputs[washout..].iter().map(|&c| vec![c]).collect();
    let bare = fit(&raw, &fit_targets, common.ridge)?;
    let mut c = inputs[inputs.len() - 1];
    let mut bare_out = Vec::with_capacity(eval);
    for _ in 0..eval {
        let o = bare.predict(&[c])[0].clamp(-1.0, 1.0);
        bare_out.push(o);
        c = o;
    }
    let (_, bare_amp) = period_and_amplitude(&bare_out[eval - window..], dt);
    m.add(
        "no_body.amplitude_ratio",
        bare_amp / target_amp,
        "1",
        "the amplitude over the last window of a readout of the fed-back input alone, fed back (a first-order linear map; clamped to [−1, 1] like the body's input)",
    );
    // Trace and figures.
    let mut table = Table::new(
        [
            "step",
            "target",
            "output",
            "input",
            "no_feedback",
            "no_body",
        ]
        .iter()
        .map(|c| c.to_string())
        .collect::<Vec<_>>(),
    );
    for tau in 0..eval {
        let input = if (at..at + len).contains(&tau) {
            p.perturb_value
        } else {
            out[tau]
        };
        table.push(vec![
            Cell::Num(tau as f64),
            Cell::Num(reference[tau]),
            Cell::Num(out[tau]),
            Cell::Num(input),
            Cell::Num(quiet[tau]),
            Cell::Num(bare_out[tau]),
        ])?;
    }
    sink.table("closed_loop", &table)?;
    let span = |y: &[f64], a: usize, b: usize| -> Vec<(f64, f64)> {
        (a..b.min(y.len())).map(|t| (t as f64 * dt, y[t])).collect()
    };
    let show = (at + len + window).min(eval);
    let from = at.saturating_sub(window / 2);
    crate::out::figure(
        sink,
        "closed_loop.png",
        somalab_analysis::figures::stacked(
            &format!(
                "{} — closed loop; feedback replaced for {:.1} s at {:.1} s",
                sc.name,
                len as f64 * dt,
                at as f64 * dt
            ),
            "closed-loop time (s)",
            &[(
                "output".into(),
                vec![
                    ("fed-back readout".into(), span(&out, from, show)),
                    ("target (no phase)".into(), span(reference, from, show)),
                ],
            )],
        ),
    )?;
    let early = (4.0 * per_period).ceil() as usize;
    crate::out::figure(
        sink,
        "controls.png",
        somalab_analysis::figures::stacked(
            &format!("{} — the first periods after teacher forcing", sc.name),
            "closed-loop time (s)",
            &[(
                "output".into(),
                vec![
                    ("fed back".into(), span(&out, 0, early)),
                    ("no feedback (input 0)".into(), span(&quiet, 0, early)),
                    ("no body (input alone)".into(), span(&bare_out, 0, early)),
                ],
            )],
        ),
    )?;
    let pairs =
        |y: &[f64]| -> Vec<(f64, f64)> { embed(y, d).iter().map(|v| (v[0], v[1])).collect() };
    crate::out::figure(
        sink,
        "phase_portrait.png",
        somalab_analysis::figures::path2d(
            &format!("{} — delay embedding (o_t, o_t−T/4)", sc.name),
            "o_t",
            "o_t−d",
            &[
                ("target".into(), pairs(&reference[..window * 2])),
                (
                    "closed loop, last window".into(),
                    pairs(&out[eval - window..]),
                ),
            ],
        ),
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_van_der_pol_target_has_the_asked_period_and_peak() {
        let dt = 0.01;
        let y = van_der_pol(1.0, 2.0, 0.8, dt, 1000);
        let (period, amp) = period_and_amplitude(&y, dt);
        // Crossings are found to one sample (0.01 s over 4 periods).
        assert!((period - 2.0).abs() < 0.01, "period {period}");
        assert!((amp - 0.8).abs() < 0.01, "amplitude {amp}");
        // μ = 1 is far from a sine: its peak is reached late in the half cycle.
        let sine_peak_sample = 50;
        let peak = (0..100).max_by(|&a, &b| y[a].total_cmp(&y[b])).unwrap();
        assert!(peak.abs_diff(sine_peak_sample) > 5, "peak at {peak}");
    }
}
