//! The camera analyses (Der & Martius 2017 §3.8, Figs. 10–11): vision weight, reorganisation
//! after a camera roll, and following a dummy marker.

use somalab_analysis::stats;
use somalab_core::{Action, Error, Event, Recording};

use super::{next_event_time, Metrics};
use crate::config::Section;

/// The camera (Der & Martius 2017 §3.8.1, Fig. 10): the share of Ĉ carried by the vision
/// columns (those whose M column is zero), and for each camera roll how long ‖ΔC‖ per second
/// takes to settle into a new consistent mode.
pub fn camera(
    sec: &Section,
    events: &[Event],
    rec: &Recording,
    end: f64,
    m: &mut Metrics,
) -> Result<(), Error> {
    let (Some(c), Some(mm)) = (rec.matrix("C_hat"), rec.constant("M")) else {
        return Err(Error::missing(
            "analysis `camera`",
            "the recorded C_hat and M",
            "use a DEP brain and add \"C_hat\" to [record] matrices",
        ));
    };
    let (rows, cols) = (c.rows, c.cols);
    let mm = mm.at(0);
    let vision: Vec<usize> = (0..cols)
        .filter(|&j| (0..rows).all(|i| mm[i * cols + j] == 0.0))
        .collect();
    if vision.is_empty() {
        return Err(Error::missing(
            "analysis `camera`",
            "vision columns (zero columns of M)",
            "set body.camera = true and brain.motors to the muscle count",
        ));
    }
    let share_at = |k: usize| {
        let a = c.at(k);
        let total: f64 = a.iter().map(|x| x * x).sum();
        let vis: f64 = (0..rows)
            .flat_map(|i| vision.iter().map(move |&j| i * cols + j))
            .map(|idx| a[idx] * a[idx])
            .sum();
        (vis / total.max(1e-300)).sqrt()
    };
    // Rolls the run reached; one scheduled after its end never happened.
    let rolls: Vec<f64> = events
        .iter()
        .filter(|e| e.at < end)
        .filter(|e| matches!(&e.action, Action::Set { key, .. } if key == "camera_roll"))
        .map(|e| e.at)
        .collect();
    let from = super::CameraAnalysis::from_params(&sec.params)?.from;
    let mean_share = |a: f64, b: f64| {
        let v: Vec<f64> = (0..c.len())
            .filter(|&k| c.times[k] >= a && c.times[k] < b)
            .map(share_at)
            .collect();
        stats::mean(&v)
    };
    let first = rolls.first().copied().unwrap_or(end);
    m.add(
        "vision.weight_share",
        mean_share(from, first),
        "1",
        &format!("‖Ĉ over the vision columns (zero M columns)‖_F / ‖Ĉ‖_F, mean over {from} s to the first camera roll"),
    );
    let no_snapshot = "no Ĉ snapshot in the window (it starts at analysis.camera.from, ends at \
                       the next camera roll or the run's end): run longer or lower \
                       record.matrix_every";
    m.explain("vision.weight_share", no_snapshot);
    let mut phases = vec![from];
    phases.extend(&rolls);
    phases.push(end);
    let shares: Vec<f64> = phases.windows(2).map(|w| mean_share(w[0], w[1])).collect();
    m.add_list(
        "vision.weight_share_per_phase",
        &shares,
        "1",
        "the same share between consecutive camera rolls",
    );
    m.explain("vision.weight_share_per_phase", no_snapshot);
    // ‖ΔC‖ per second; a roll's reorganisation ends once it stays below twice the level of
    // the 20 s before the roll for `settle` seconds.
    let dc = somalab_analysis::spectrum::delta_c(c, 1.0);
    let roll_deg = rec.column("camera_roll").unwrap_or_default();
    let t = rec.column("t").unwrap_or_default();
    let settle = super::CameraAnalysis::from_params(&sec.params)?.settle;
    let mut times = Vec::new();
    for (i, &at) in rolls.iter().enumerate() {
        let next = rolls.get(i + 1).copied().unwrap_or(end);
        // The roll ends when the angle stops changing.
        let target = t
            .iter()
            .zip(&roll_deg)
            .rev()
            .find(|(tt, _)| **tt < next)
            .map_or(0.0, |(_, r)| *r);
        let done = t
            .iter()
            .zip(&roll_deg)
            .find(|(tt, r)| **tt >= at && (*r - target).abs() < 0.5)
            .map_or(at, |(tt, _)| *tt);
        let before: Vec<f64> = dc
            .iter()
            .filter(|(tt, _)| *tt >= at - 20.0 && *tt < at)
            .map(|x| x.1)
            .collect();
        let level = 2.0 * stats::median(&before);
        let after: Vec<(f64, f64)> = dc
            .iter()
            .copied()
            .filter(|(tt, _)| *tt >= done && *tt < next)
            .collect();
        let mut found = f64::NAN;
        for (k, (tk, _)) in after.iter().enumerate() {
            let span: Vec<&(f64, f64)> = after[k..]
                .iter()
                .take_while(|(tt, _)| *tt < tk + settle)
                .collect();
            let long = span
                .last()
                .is_some_and(|(tt, _)| *tt >= tk + settle - 1.0 - 1e-9);
            if long && span.iter().all(|(_, v)| *v <= level) {
                found = tk - done;
                break;
            }
        }
        times.push(found);
    }
    m.add_list(
        "camera.reorganize_s",
        &times,
        "s",
        &format!("per camera roll: time from the end of the roll until ‖ΔC‖ per second stays for {settle} s below twice its median over the 20 s before the roll (null: not within the phase)"),
    );
    m.explain(
        "camera.reorganize_s",
        &format!("after some rolls ‖ΔC‖ per second did not stay low for {settle} s (analysis.camera.settle) before the next roll or the run's end: no new consistent mode formed"),
    );
    m.add(
        "camera.reorganized",
        times.iter().filter(|x| x.is_finite()).count() as f64,
        "1",
        "camera rolls after which a new consistent mode formed",
    );
    Ok(())
}

/// Mean Pearson correlation of each `a[c]` with `b[c]` shifted by one common lag of up to
/// `max_lag` samples either way, at the best such lag.
fn best_lag_correlation(a: &[Vec<f64>], b: &[Vec<f64>], max_lag: usize) -> f64 {
    let n = a.iter().chain(b).map(Vec::len).min().unwrap_or(0);
    let mut best = f64::NEG_INFINITY;
    for lag in 0..=2 * max_lag {
        let l = lag as isize - max_lag as isize;
        // Fewer samples than the lag leaves no overlap: skip it (a short run has no lags).
        let (lo, hi) = ((-l).max(0), n as isize - l.max(0));
        if hi <= lo + 10 {
            continue;
        }
        let (lo, hi) = (lo as usize, hi as usize);
        let r: Vec<f64> = a
            .iter()
            .zip(b)
            .map(|(x, y)| {
                let ys: Vec<f64> = (lo..hi).map(|k| y[(k as isize + l) as usize]).collect();
                stats::pearson(&x[lo..hi], &ys)
            })
            .collect();
        best = best.max(stats::mean(&r));
    }
    best
}

/// The dummy fist (Der & Martius 2017 §3.8.2, Fig. 11): with C frozen and a dummy marker in
/// place of the tip's, how well the arm follows the dummy. For every `set body.dummy` event
/// the window from `settle` seconds after it to the next event: the correlation, at the best
/// lag within ±`max_lag`, of where the camera would see the real tip with where it sees the
/// dummy, averaged over image x and y and clipped at 0.
pub fn dummy(
    sec: &Section,
    events: &[Event],
    rec: &Recording,
    dt: f64,
    end: f64,
    m: &mut Metrics,
) -> Result<(), Error> {
    let settle = super::DummyAnalysis::from_params(&sec.params)?.settle;
    let max_lag = (super::DummyAnalysis::from_params(&sec.params)?.max_lag / dt).round() as usize;
    let phases: Vec<(usize, &Event)> = events
        .iter()
        .enumerate()
        .filter(|(_, e)| e.at < end)
        .filter(|(_, e)| matches!(&e.action, Action::Set { key, .. } if key == "dummy"))
        .collect();
    if phases.is_empty() {
        return Err(Error::missing(
            "analysis `dummy`",
            "`set body.dummy` events",
            "add [[event]] entries with action = \"set\", key = \"dummy\"",
        ));
    }
    for (i, e) in phases {
        let Action::Set { value, .. } = &e.action else {
            continue;
        };
        let mode = value.to_string().trim_matches('"').to_string();
        if mode == "none" {
            continue;
        }
        let next = next_event_time(events, i, end);
        let w = rec.window(e.at + settle, next);
        let (mut arm, mut shown) = (Vec::new(), Vec::new());
        for axis in ["x", "y"] {
            let (Some(a), Some(b)) = (
                w.column(&format!("cam_true_{axis}")),
                w.column(&format!("marker_{axis}")),
            ) else {
                return Err(Error::missing(
                    "analysis `dummy`",
                    "a body with a camera",
                    "set body.camera = true",
                ));
            };
            arm.push(a);
            shown.push(b);
        }
        let r = best_lag_correlation(&arm, &shown, max_lag).max(0.0);
        m.add(
            &format!("dummy.follow_{mode}_path"),
            r,
            "1",
            &format!("correlation of the real tip's image position with the {mode} dummy's, {:.0}–{next:.0} s, mean of x and y at the best common lag within ±{} s, clipped at 0 (1: the arm follows)", e.at + settle, super::DummyAnalysis::from_params(&sec.params)?.max_lag),
        );
    }
    Ok(())
}
