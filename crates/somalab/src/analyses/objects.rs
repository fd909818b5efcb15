//! Analyses of the arm's objects (Der & Martius 2017 §3.3–3.8): the handshake, the crank
//! wheel, the bottle, wiping and the camera; each turns a recording into its claim's measure.

use somalab_analysis::{frequency, hilbert, path, stats};
use somalab_core::{Error, Recording};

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
