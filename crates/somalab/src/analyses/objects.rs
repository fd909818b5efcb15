//! Analyses of the arm's objects (Der & Martius 2017 §3.3–3.8): the handshake, the crank
//! wheel, the bottle, wiping and the camera; each turns a recording into its claim's measure.

use somalab_analysis::{frequency, hilbert, path, stats};
use somalab_core::{Action, Error, Event, Recording};

use super::Metrics;
use crate::scenario::Section;

/// The handshake (Der & Martius 2017 §3.4): phase locking of the arm to the hand while it
/// drives, and how many periods the arm keeps the hand's rhythm after the release.
pub fn handshake(
    sec: &Section,
    rec: &Recording,
    dt: f64,
    end: f64,
    m: &mut Metrics,
) -> Result<(), Error> {
    let (from, release, f) = (
        sec.params.num("from"),
        sec.params.num("release"),
        sec.params.num("frequency"),
    );
    let ch = sec.word("channels", "tip_y");
    if !(from < release && release < end) {
        return Err(Error::BadValue {
            key: "analysis.handshake.release".into(),
            value: format!("from {from} s, release {release} s"),
            expected: format!("from < release < the end of the run ({end:.1} s)"),
        });
    }
    let driven = rec.window(from, release);
    let (Some(x), Some(t)) = (driven.column(&ch), driven.column("t")) else {
        return Err(Error::Other(format!(
            "analysis `handshake` needs the recorded channel `{ch}`"
        )));
    };
    let mean = stats::mean(&x);
    let xd: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let phase = hilbert::phase(&xd);
    let trim = xd.len() / 20;
    let (mut c, mut s) = (0.0, 0.0);
    let mut n = 0.0f64;
    for k in trim..xd.len().saturating_sub(trim) {
        let d = phase[k] - std::f64::consts::TAU * f * t[k];
        c += d.cos();
        s += d.sin();
        n += 1.0;
    }
    let plv = (c * c + s * s).sqrt() / n.max(1.0);
    m.add(
        "handshake.phase_locking",
        plv,
        "1",
        &format!("|mean e^(i(φ_arm − 2πf t))| of the Hilbert phase of {ch} against the hand's, {from}–{release} s (1: locked)"),
    );
    let tail = rec.window(release - 5.0, release);
    let amp = tail.column(&ch).map_or(0.0, |v| {
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
                (l.min(*x), h.max(*x))
            });
        0.5 * (hi - lo)
    });
    m.add(
        "handshake.driven_amplitude_m",
        amp,
        "m",
        "half the peak-to-peak of the channel over the last 5 s of driving",
    );
    let after = rec.window(release, end);
    let y = after.column(&ch).unwrap_or_default();
    let ym = stats::mean(&y);
    let cuts: Vec<usize> = (1..y.len())
        .filter(|&k| y[k - 1] < ym && y[k] >= ym)
        .collect();
    // The longest run of cycles at the hand's rhythm (the release itself jolts the arm, so
    // the first cycle or two may not count).
    let (mut periods, mut run) = (0, 0);
    for w in cuts.windows(2) {
        let cyc = &y[w[0]..w[1]];
        let period = (w[1] - w[0]) as f64 * dt;
        let (lo, hi) = cyc
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
                (l.min(*x), h.max(*x))
            });
        if (period * f - 1.0).abs() < 0.15 && 0.5 * (hi - lo) > 0.3 * amp {
            run += 1;
            periods = periods.max(run);
        } else {
            run = 0;
        }
    }
    m.add(
        "handshake.periods_after_release",
        periods as f64,
        "1",
        "longest run of consecutive periods after the release within 15 % of the hand's period and above 30 % of the driven amplitude",
    );
    m.add(
        "handshake.seconds_after_release",
        periods as f64 / f,
        "s",
        "the same, in seconds",
    );
    let chans = vec![y.clone()];
    let fa = frequency::dominant_frequency(&chans, dt, 0.1, 10.0);
    m.add(
        "handshake.frequency_after_release_hz",
        fa.unwrap_or(f64::NAN),
        "Hz",
        "dominant frequency of the channel after the release",
    );
    Ok(())
}

/// The crank wheel (Der & Martius 2017 §3.6, Fig. 8): how long it turns one way, the local
/// Lyapunov exponents of R = Ĉ Mᵀ while it turns, and whether a torque hint reversed it.
pub fn wheel(sec: &Section, rec: &Recording, end: f64, m: &mut Metrics) -> Result<(), Error> {
    let from = sec.params.num("from");
    let hint_at = sec.params.num("hint_at");
    let hint_end = hint_at + sec.params.num("hint_duration");
    let (Some(angle), Some(t)) = (rec.column("wheel_angle"), rec.column("t")) else {
        return Err(Error::Other(
            "analysis `wheel` needs a body with a wheel (object = \"wheel_…\")".into(),
        ));
    };
    // The angle once a second; a second counts as turning when it moves by more than 0.3 rad.
    let mut samples = Vec::new();
    let mut next = 0.0;
    for (a, tt) in angle.iter().zip(&t) {
        if *tt >= next {
            samples.push(*a);
            next += 1.0;
        }
    }
    let (mut best, mut run, mut dir) = (0usize, 0usize, 0.0f64);
    for w in samples.windows(2) {
        let d = w[1] - w[0];
        if d.abs() > 0.3 && d.signum() == dir {
            run += 1;
        } else if d.abs() > 0.3 {
            dir = d.signum();
            run = 1;
        } else {
            run = 0;
            dir = 0.0;
        }
        best = best.max(run);
    }
    m.add("wheel.longest_one_way_rotation_s", best as f64, "s", "longest stretch of whole seconds in which the wheel turned one way by more than 0.3 rad each second");
    let turns = (angle.last().copied().unwrap_or(0.0) - angle.first().copied().unwrap_or(0.0))
        / std::f64::consts::TAU;
    m.add(
        "wheel.net_revolutions",
        turns,
        "1",
        "net crank revolutions over the run (sign: direction)",
    );
    let speed_over = |a: f64, b: f64| -> f64 {
        let w = rec.window(a, b.min(end));
        match (w.column("wheel_angle"), w.column("t")) {
            (Some(x), Some(tt)) if x.len() > 1 => {
                (x[x.len() - 1] - x[0]) / (tt[tt.len() - 1] - tt[0])
            }
            _ => f64::NAN,
        }
    };
    let stop = if hint_at >= 0.0 { hint_at } else { end };
    m.add(
        "wheel.mean_speed_rad_s",
        speed_over(from, stop),
        "rad/s",
        "mean crank speed over the rotation window",
    );
    // Local Lyapunov exponents of R over the rotation window.
    let w = rec.window(from, stop);
    if let (Some(c), Some(mm)) = (w.matrix("C_hat"), rec.constant("M")) {
        let spectra = somalab_analysis::spectrum::spectrum_over_time(c, mm);
        let mut top2 = Vec::new();
        let mut rest = Vec::new();
        for (_, ev) in &spectra {
            let l = somalab_analysis::spectrum::lyapunov(ev);
            if l.len() >= 3 {
                top2.push(0.5 * (l[0] + l[1]));
                rest.push(l[2]);
            }
        }
        m.add(
            "lyapunov.top2_mean_during_rotation",
            stats::mean(&top2),
            "1/tick",
            "mean of the two largest ln|λ(R)| over the rotation window (paper: slightly above 0)",
        );
        m.add(
            "lyapunov.rest_max_during_rotation",
            stats::mean(&rest),
            "1/tick",
            "mean of the third largest ln|λ(R)|, the largest of the rest (paper: below 0)",
        );
    }
    if hint_at >= 0.0 {
        let before = speed_over(hint_at - 10.0, hint_at);
        let after = speed_over(hint_end + 5.0, hint_end + 25.0);
        m.add(
            "wheel.speed_before_hint_rad_s",
            before,
            "rad/s",
            "mean crank speed over the 10 s before the hint",
        );
        m.add(
            "wheel.speed_after_hint_rad_s",
            after,
            "rad/s",
            "mean crank speed 5–25 s after the hint ends",
        );
        m.add(
            "wheel.reversed_by_torque",
            f64::from(u8::from(before * after < 0.0 && after.abs() > 0.3)),
            "1",
            "1 when the wheel turns the other way, faster than 0.3 rad/s, 5–25 s after the hint",
        );
    }
    Ok(())
}

/// Circular mean and standard deviation (degrees) of the Hilbert phase of `a` minus that of
/// `b`, with 2 s trimmed at both ends against the transform's edge effects.
fn phase_pair(w: &Recording, a: &str, b: &str, dt: f64) -> Result<(f64, f64), Error> {
    let (Some(x), Some(y)) = (w.column(a), w.column(b)) else {
        return Err(Error::Other(format!(
            "this analysis needs the recorded channels `{a}` and `{b}`"
        )));
    };
    let centre = |v: &[f64]| {
        let m = stats::mean(v);
        v.iter().map(|x| x - m).collect::<Vec<f64>>()
    };
    let trim = ((2.0 / dt) as usize).min(x.len() / 4);
    let d = hilbert::phase_difference(&centre(&x), &centre(&y), trim);
    let (mean, sd) = stats::circular(&d);
    Ok((mean.to_degrees(), sd.to_degrees()))
}

/// The bottle (Der & Martius 2017 §3.5, Table 1, Fig. 7): the principal axis of the tip's
/// motion against the bottle's axis, and the phase relations of the motor pairs (y1, y3) and
/// (y6, y9) in the paper's 1-based numbering (our `y0`, `y2` and `y5`, `y8`).
pub fn bottle(
    sec: &Section,
    w: &Recording,
    dt: f64,
    last: f64,
    m: &mut Metrics,
) -> Result<(), Error> {
    let axis = match sec.params.text("bottle_axis") {
        "vertical" => [0.0, 0.0, 1.0],
        _ => [1.0, 0.0, 0.0],
    };
    let tip: Vec<Vec<f64>> = ["tip_x", "tip_y", "tip_z"]
        .iter()
        .map(|c| w.column(c).unwrap_or_default())
        .collect();
    if tip.iter().any(|c| c.len() < 2) {
        return Err(Error::Other(
            "analysis `bottle` needs the recorded channels tip_x, tip_y and tip_z".into(),
        ));
    }
    let (var, dirs) = path::principal_axes_3d([&tip[0], &tip[1], &tip[2]]);
    m.add(
        "tip.principal_axis_angle_to_bottle_deg",
        path::line_angle_deg(dirs[0], axis),
        "deg",
        &format!("angle between the first principal axis of the tip's path over the last {last} s and the bottle's axis at rest ({axis:?}); 0: shaking along the bottle"),
    );
    let d = dirs[0];
    let sign = if d[0] + d[1] + d[2] < 0.0 { -1.0 } else { 1.0 };
    m.add_list(
        "tip.principal_axis",
        &d.map(|c| sign * c),
        "1",
        "unit direction (world x, y, z) of that first principal axis",
    );
    let total: f64 = var.iter().sum();
    m.add(
        "tip.principal_share",
        var[0] / total,
        "1",
        "share of the tip's positional variance along its first principal axis (1: a line)",
    );
    m.add(
        "tip.rms_amplitude_m",
        total.sqrt(),
        "m",
        "root of the tip's total positional variance",
    );
    let chans = vec![tip[0].clone(), tip[1].clone(), tip[2].clone()];
    let f = frequency::dominant_frequency(&chans, dt, 0.1, 10.0);
    m.add(
        "tip.dominant_frequency_hz",
        f.unwrap_or(f64::NAN),
        "Hz",
        "peak of the summed power spectra of the tip's coordinates",
    );
    for (name, a, b) in [("y1_y3", "y0", "y2"), ("y6_y9", "y5", "y8")] {
        let (mean, sd) = phase_pair(w, a, b, dt)?;
        m.add(
            &format!("motor.phase_{name}_deg"),
            mean,
            "deg",
            &format!("circular mean of the Hilbert phase of {a} minus {b} over the last {last} s (paper's {name}, 1-based)"),
        );
        m.add(
            &format!("motor.phase_{name}_std_deg"),
            sd,
            "deg",
            "circular standard deviation of that phase difference (small: a fixed relation)",
        );
    }
    Ok(())
}

/// Wiping (Der & Martius 2017 §3.7, Fig. 9): how much of the brush's motion lies in the
/// table's plane, and how much of the time it touches the table.
pub fn wipe(w: &Recording, last: f64, m: &mut Metrics) -> Result<(), Error> {
    let cols: Vec<Vec<f64>> = ["brush_x", "brush_y", "brush_z", "normal_force"]
        .iter()
        .map(|c| w.column(c).unwrap_or_default())
        .collect();
    if cols.iter().any(|c| c.len() < 2) {
        return Err(Error::Other(
            "analysis `wipe` needs a body with a brush (object = \"brush\")".into(),
        ));
    }
    let var = |c: &[f64]| stats::std(c).powi(2);
    let (vx, vy, vz) = (var(&cols[0]), var(&cols[1]), var(&cols[2]));
    m.add(
        "tip.in_plane_variance_ratio",
        (vx + vy) / vz.max(1e-18),
        "1",
        &format!("(var x + var y) / var z of the brush head over the last {last} s: the table's plane against its normal"),
    );
    m.add(
        "tip.in_plane_rms_m",
        (vx + vy).sqrt(),
        "m",
        "root of the brush head's in-plane positional variance",
    );
    m.add(
        "tip.normal_rms_m",
        vz.sqrt(),
        "m",
        "standard deviation of the brush head's height",
    );
    let n = &cols[3];
    m.add(
        "contact.share",
        n.iter().filter(|f| **f > 0.0).count() as f64 / n.len() as f64,
        "1",
        "share of ticks with the bristles on the table",
    );
    m.add(
        "contact.mean_normal_force_n",
        stats::mean(n),
        "N",
        "mean normal force of the table on the brush",
    );
    Ok(())
}

/// Phase signature of a window: the circular mean Hilbert phase difference of each channel
/// pair, rad.
fn signature(rec: &Recording, pairs: &[(String, String)], from: f64, to: f64) -> Vec<f64> {
    let w = rec.window(from, to);
    pairs
        .iter()
        .map(|(a, b)| match (w.column(a), w.column(b)) {
            (Some(x), Some(y)) if x.len() > 16 => {
                let trim = x.len() / 8;
                stats::circular(&hilbert::phase_difference(&x, &y, trim)).0
            }
            _ => f64::NAN,
        })
        .collect()
}

/// The largest difference between two signatures, degrees.
fn distance_deg(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| stats::wrap(x - y).abs().to_degrees())
        .fold(0.0, f64::max)
}

/// A repertoire of stored controllers (Der & Martius 2017 §3.7, Fig. 9B): each `store` event
/// takes the phase signature of the `window` seconds before it; each `recall` the signature of
/// the last `window` seconds before the next event (or the end). Recalled patterns that differ
/// by more than `tolerance_deg` in some pair count as distinct; a recall's transient is the
/// time until the sliding signature stays within the tolerance of its final one.
pub fn recall(
    sec: &Section,
    events: &[Event],
    rec: &Recording,
    end: f64,
    m: &mut Metrics,
) -> Result<(), Error> {
    let names = sec.lists.get("channels").cloned().unwrap_or_default();
    if names.len() < 2 || names.len() % 2 != 0 {
        return Err(Error::BadValue {
            key: "analysis.recall.channels".into(),
            value: format!("{names:?}"),
            expected: "channel pairs, e.g. [\"x0\", \"x4\", \"x2\", \"x6\"]".into(),
        });
    }
    let pairs: Vec<(String, String)> = names
        .chunks(2)
        .map(|p| (p[0].clone(), p[1].clone()))
        .collect();
    let window = sec.params.num("window");
    let tol = sec.params.num("tolerance_deg");
    let mut stored = std::collections::BTreeMap::new();
    let mut recalls = Vec::new();
    for (i, e) in events.iter().enumerate() {
        let next = events
            .iter()
            .skip(i + 1)
            .map(|n| n.at)
            .find(|t| *t > e.at + 1e-9)
            .unwrap_or(end)
            .min(end);
        match &e.action {
            Action::Store { name } => {
                stored.insert(
                    name.clone(),
                    signature(rec, &pairs, (e.at - window).max(0.0), e.at),
                );
            }
            Action::Recall { name } => recalls.push((name.clone(), e.at, next)),
            _ => {}
        }
    }
    if recalls.is_empty() {
        return Err(Error::Other(
            "analysis `recall` needs `recall` events in the scenario".into(),
        ));
    }
    let mut clusters: Vec<Vec<f64>> = Vec::new();
    let mut transients = Vec::new();
    let mut matches = 0usize;
    let mut store_gap: Vec<f64> = Vec::new();
    for (name, at, next) in &recalls {
        let fin = signature(rec, &pairs, (next - window).max(*at), *next);
        if let Some(s) = stored.get(name) {
            let d = distance_deg(s, &fin);
            store_gap.push(d);
            if d <= tol {
                matches += 1;
            }
        }
        if !clusters.iter().any(|c| distance_deg(c, &fin) <= tol) {
            clusters.push(fin.clone());
        }
        // Sliding 2 s signatures (about two cycles) every 0.25 s: the transient ends where
        // they settle for good.
        let mut settled = *next - *at;
        let mut t = *next - 2.0;
        while t >= *at {
            if distance_deg(&signature(rec, &pairs, t, t + 2.0), &fin) > tol {
                break;
            }
            // The window's centre: the switch is dated to within a second.
            settled = t + 1.0 - at;
            t -= 0.25;
        }
        transients.push(settled);
    }
    let mut stored_clusters: Vec<Vec<f64>> = Vec::new();
    for s in stored.values() {
        if !stored_clusters.iter().any(|c| distance_deg(c, s) <= tol) {
            stored_clusters.push(s.clone());
        }
    }
    for (name, sig) in &stored {
        m.add_list(
            &format!("recall.stored_signature_deg.{name}"),
            &sig.iter().map(|x| x.to_degrees()).collect::<Vec<f64>>(),
            "deg",
            "phase difference of each channel pair over the window before the store",
        );
    }
    m.add(
        "recall.distinct_patterns",
        clusters.len() as f64,
        "1",
        &format!("recalled patterns whose phase signatures (pairs {names:?}) differ by more than {tol}° in some pair"),
    );
    m.add(
        "recall.distinct_stored",
        stored_clusters.len() as f64,
        "1",
        "the same count over the stored patterns",
    );
    m.add_list(
        "recall.transient_s",
        &transients,
        "s",
        "per recall: time from the recall to the centre of the first 2 s sliding window from which on the signature stays within the tolerance of the recall's final pattern (resolution 1 s)",
    );
    m.add_list(
        "recall.distance_to_stored_deg",
        &store_gap,
        "deg",
        "per recall: largest phase difference between the recalled pattern and the pattern at its store",
    );
    m.add(
        "recall.matching_stored",
        matches as f64,
        "1",
        "recalls whose pattern matches the one at their store (within the tolerance)",
    );
    Ok(())
}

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
        return Err(Error::Other(
            "analysis `camera` needs record.matrices with C_hat and a DEP brain (its M)".into(),
        ));
    };
    let (rows, cols) = (c.rows, c.cols);
    let vision: Vec<usize> = (0..cols)
        .filter(|&j| (0..rows).all(|i| mm.data[i * cols + j] == 0.0))
        .collect();
    if vision.is_empty() {
        return Err(Error::Other(
            "analysis `camera` found no vision columns (no zero column in M): set body.camera = true and brain.motors to the muscle count".into(),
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
    let rolls: Vec<f64> = events
        .iter()
        .filter(|e| matches!(&e.action, Action::Set { key, .. } if key == "camera_roll"))
        .map(|e| e.at)
        .collect();
    let from = sec.params.num("from");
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
    // ‖ΔC‖ per second; a roll's reorganisation ends once it stays below twice the level of
    // the 20 s before the roll for `settle` seconds.
    let dc = somalab_analysis::spectrum::delta_c(c, 1.0);
    let roll_deg = rec.column("camera_roll").unwrap_or_default();
    let t = rec.column("t").unwrap_or_default();
    let settle = sec.params.num("settle");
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
        let (lo, hi) = ((-l).max(0) as usize, (n as isize - l.max(0)) as usize);
        if hi <= lo + 10 {
            continue;
        }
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
    let settle = sec.params.num("settle");
    let max_lag = (sec.params.num("max_lag") / dt).round() as usize;
    let phases: Vec<(usize, &Event)> = events
        .iter()
        .enumerate()
        .filter(|(_, e)| matches!(&e.action, Action::Set { key, .. } if key == "dummy"))
        .collect();
    if phases.is_empty() {
        return Err(Error::Other(
            "analysis `dummy` needs `set body.dummy` events in the scenario".into(),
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
        let next = events
            .iter()
            .skip(i + 1)
            .map(|n| n.at)
            .find(|t| *t > e.at + 1e-9)
            .unwrap_or(end)
            .min(end);
        let w = rec.window(e.at + settle, next);
        let (mut arm, mut shown) = (Vec::new(), Vec::new());
        for axis in ["x", "y"] {
            let (Some(a), Some(b)) = (
                w.column(&format!("cam_true_{axis}")),
                w.column(&format!("dummy_{axis}")),
            ) else {
                return Err(Error::Other(
                    "analysis `dummy` needs a body with a camera (body.camera = true)".into(),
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
            &format!("correlation of the real tip's image position with the {mode} dummy's, {:.0}–{next:.0} s, mean of x and y at the best common lag within ±{} s, clipped at 0 (1: the arm follows)", e.at + settle, sec.params.num("max_lag")),
        );
    }
    Ok(())
}
