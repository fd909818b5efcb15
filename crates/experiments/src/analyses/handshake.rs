//! The handshake analysis (Der & Martius 2017 §3.4).

use somalab_analysis::{frequency, hilbert, stats};
use somalab_bodies::muscle_arm::params::MuscleArmParams;
use somalab_core::{Error, Recording};

use super::Metrics;
use crate::config::{Scenario, Section};

/// The handshake (Der & Martius 2017 §3.4): phase locking of the arm to the hand while it
/// drives, and how many periods the arm keeps the hand's rhythm after the release.
pub fn handshake(
    sc: &Scenario,
    sec: &Section,
    rec: &Recording,
    dt: f64,
    end: f64,
    m: &mut Metrics,
) -> Result<(), Error> {
    let own = super::HandshakeAnalysis::from_params(&sec.params)?;
    let (from, release) = (own.from, own.release);
    // The hand's frequency is the body's unless the analysis names another.
    let f = if own.frequency > 0.0 {
        own.frequency
    } else {
        MuscleArmParams::from_params(&sc.body_resolved)
            .map_err(|_| {
                Error::missing(
                    "analysis `handshake`",
                    "a muscle arm with a hand, or the analysis's `frequency`",
                    "set body.kind = \"muscle_arm\", or analysis frequency = the hand's in Hz",
                )
            })?
            .hand_frequency
    };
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
        return Err(Error::missing(
            "analysis `handshake`",
            format!("the recorded channel `{ch}`"),
            "name a recorded channel in the analysis's `channel`",
        ));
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
    m.explain(
        "handshake.frequency_after_release_hz",
        &super::why::no_peak(&after, 0.1, 10.0),
    );
    Ok(())
}
