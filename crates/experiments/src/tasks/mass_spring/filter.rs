//! `mass-spring-filter`: the network emulates nonlinear fading-memory filters (Hauser et al.
//! 2011 §5, with the NARMA benchmarks of Atiya & Parlos 2000 used by Nakajima et al. 2013 for
//! soft bodies). An i.i.d. input `u_t ~ U[lo, hi]` is applied as the force command for one
//! period; a ridge readout of the spring lengths at the period's end predicts
//!
//! * NARMA-2:  `y_{t+1} = 0.4 y_t + 0.4 y_t y_{t−1} + 0.6 u_t³ + 0.1`,
//! * NARMA-10: `y_{t+1} = 0.3 y_t + 0.05 y_t Σ_{i=0}^{9} y_{t−i} + 1.5 u_{t−9} u_t + 0.1`.
//!
//! Baselines on the same rows: a linear regression on the raw input `[1, u_t]`, and on a tapped
//! delay line `[1, u_t … u_{t−K+1}]` with as many taps K as the network has springs (linear
//! memory of the same readout size, no nonlinearity).

use somalab_core::{Body, Cell, Error, Metrics, Rng, Sink, Table};

use super::{drive, fit, nrmse, MassSpringTask};
use crate::config::{Scenario, Section};
use somalab_bodies::mass_spring::MassSpring;

somalab_core::typed_params! {
    /// The own keys of `mass-spring-filter`.
    pub struct FilterTask in "task" {
        input_low: f64 = num(0.0, -1.0, 1.0, "1"), "lower end of the uniform input u (NARMA: 0)";
        input_high: f64 = num(0.5, -1.0, 1.0, "1"), "upper end (NARMA: 0.5)";
    }
}

/// NARMA-2 and NARMA-10 driven by `u`; element t + 1 is the response to `u_t`.
pub fn narma(u: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = u.len();
    let (mut y2, mut y10) = (vec![0.0; n + 1], vec![0.0; n + 1]);
    for t in 0..n {
        let prev = if t >= 1 { y2[t - 1] } else { 0.0 };
        y2[t + 1] = 0.4 * y2[t] + 0.4 * y2[t] * prev + 0.6 * u[t].powi(3) + 0.1;
        let window: f64 = (0..10).filter(|&i| i <= t).map(|i| y10[t - i]).sum();
        let u9 = if t >= 9 { u[t - 9] } else { 0.0 };
        y10[t + 1] = 0.3 * y10[t] + 0.05 * y10[t] * window + 1.5 * u9 * u[t] + 0.1;
    }
    (y2, y10)
}

/// The scores of one predictor set on the test rows: (NARMA-2, NARMA-10) NRMSE.
fn score(
    rows: &[Vec<f64>],
    targets: &[[f64; 2]],
    split: (usize, usize),
    ridge: f64,
) -> Result<([f64; 2], Vec<[f64; 2]>), Error> {
    let (a, b) = split;
    let r = fit(&rows[a..b], &targets[a..b], ridge)?;
    let pred: Vec<[f64; 2]> = rows[b..].iter().map(|x| r.predict(x)).collect();
    let mut out = [0.0; 2];
    for (k, o) in out.iter_mut().enumerate() {
        let p: Vec<f64> = pred.iter().map(|v| v[k]).collect();
        let y: Vec<f64> = targets[b..].iter().map(|v| v[k]).collect();
        *o = nrmse(&p, &y);
    }
    Ok((out, pred))
}

pub(super) fn run(
    sc: &Scenario,
    task: &Section,
    common: &MassSpringTask,
    mut body: MassSpring,
    sink: &mut dyn Sink,
    m: &mut Metrics,
) -> Result<(), Error> {
    let p = FilterTask::from_params(&task.params)?;
    if p.input_high <= p.input_low {
        return Err(Error::BadValue {
            key: "task.input_high".into(),
            value: p.input_high.to_string(),
            expected: format!("more than task.input_low = {}", p.input_low),
        });
    }
    let (washout, train, test) = (
        common.washout as usize,
        common.train as usize,
        common.test as usize,
    );
    let n = washout + train + test;
    let mut rng = Rng::derive(sc.seed(), 71);
    let u: Vec<f64> = (0..n)
        .map(|_| p.input_low + (p.input_high - p.input_low) * rng.uniform())
        .collect();
    let (y2, y10) = narma(&u);
    if let Some(t) = y10.iter().position(|v| !v.is_finite() || v.abs() > 1e3) {
        return Err(Error::BadValue {
            key: "task.input_high".into(),
            value: p.input_high.to_string(),
            expected: format!(
                "an input range that keeps NARMA-10 bounded (it reached {} at step {t}; the benchmark's is [0, 0.5])",
                y10[t]
            ),
        });
    }
    let targets: Vec<[f64; 2]> = (0..n).map(|t| [y2[t + 1], y10[t + 1]]).collect();
    // The command spans [−1, 1] over the input range.
    let mid = 0.5 * (p.input_low + p.input_high);
    let half = 0.5 * (p.input_high - p.input_low);
    let mut lengths = Vec::with_capacity(n);
    for &ut in &u {
        lengths.push(drive(
            &mut body,
            &[(ut - mid) / half],
            common.control_period,
        )?);
    }
    let k = body.sensors().len();
    let raw: Vec<Vec<f64>> = u.iter().map(|&v| vec![v]).collect();
    let taps: Vec<Vec<f64>> = (0..n)
        .map(|t| {
            (0..k)
                .map(|i| if t >= i { u[t - i] } else { 0.0 })
                .collect()
        })
        .collect();
    let split = (washout, washout + train);
    let (body_score, pred) = score(&lengths, &targets, split, common.ridge)?;
    let (raw_score, _) = score(&raw, &targets, split, common.ridge)?;
    let (tap_score, _) = score(&taps, &targets, split, common.ridge)?;
    for (j, name) in ["narma2", "narma10"].iter().enumerate() {
        m.add(
            &format!("{name}.nrmse_body"),
            body_score[j],
            "1",
            "test NRMSE of the linear readout of the spring lengths",
        );
        m.add(
            &format!("{name}.nrmse_input"),
            raw_score[j],
            "1",
            "test NRMSE of a linear regression on the raw input u_t (the baseline)",
        );
        m.add(
            &format!("{name}.nrmse_delay_line"),
            tap_score[j],
            "1",
            "test NRMSE of a linear regression on u_t … u_{t−K+1}, K = springs (linear memory of the readout's size)",
        );
        m.add(
            &format!("{name}.gain_over_input"),
            raw_score[j] / body_score[j],
            "1",
            "input baseline's NRMSE over the body's (> 1: the body computes)",
        );
    }
    // The series, for comparisons outside somalab (scripts/narma_esn.py).
    let mut table = Table::new(
        [
            "step",
            "phase",
            "u",
            "narma2",
            "narma10",
            "pred_narma2",
            "pred_narma10",
        ]
        .iter()
        .map(|c| c.to_string())
        .collect::<Vec<_>>(),
    );
    for t in 0..n {
        let phase = if t < washout {
            "washout"
        } else if t < washout + train {
            "train"
        } else {
            "test"
        };
        let (p2, p10) = if t >= washout + train {
            let v = pred[t - washout - train];
            (Cell::Num(v[0]), Cell::Num(v[1]))
        } else {
            (Cell::Text(String::new()), Cell::Text(String::new()))
        };
        table.push(vec![
            Cell::Num(t as f64),
            phase.into(),
            Cell::Num(u[t]),
            Cell::Num(targets[t][0]),
            Cell::Num(targets[t][1]),
            p2,
            p10,
        ])?;
    }
    sink.table("series", &table)?;
    let shown = test.min(200);
    let base = washout + train;
    let line = |k: usize, prediction: bool| -> Vec<(f64, f64)> {
        (0..shown)
            .map(|i| {
                let t = base + i;
                let v = if prediction {
                    pred[i][k]
                } else {
                    targets[t][k]
                };
                (t as f64 * common.control_period, v)
            })
            .collect()
    };
    crate::out::figure(
        sink,
        "narma_test.png",
        somalab_analysis::figures::stacked(
            &format!("{} — test window: target and body readout", sc.name),
            "time (s)",
            &[
                (
                    "NARMA-2".into(),
                    vec![
                        ("target".into(), line(0, false)),
                        ("readout".into(), line(0, true)),
                    ],
                ),
                (
                    "NARMA-10".into(),
                    vec![
                        ("target".into(), line(1, false)),
                        ("readout".into(), line(1, true)),
                    ],
                ),
            ],
        ),
    )?;
    super::cycle::layout_figure(sc, &body, sink)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::narma;

    #[test]
    fn narma_follows_its_recurrences() {
        let u: Vec<f64> = (0..30).map(|t| 0.01 * t as f64).collect();
        let (y2, y10) = narma(&u);
        assert_eq!(y2[1], 0.6 * 0.0 + 0.1);
        let t = 20;
        let want2 = 0.4 * y2[t] + 0.4 * y2[t] * y2[t - 1] + 0.6 * u[t].powi(3) + 0.1;
        assert_eq!(y2[t + 1], want2);
        let s: f64 = (0..10).map(|i| y10[t - i]).sum();
        let want10 = 0.3 * y10[t] + 0.05 * y10[t] * s + 1.5 * u[t - 9] * u[t] + 0.1;
        assert_eq!(y10[t + 1], want10);
    }
}
