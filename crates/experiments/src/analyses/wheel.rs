//! The crank-wheel analysis (Der & Martius 2017 §3.6, Fig. 8).

use somalab_analysis::stats;
use somalab_core::{Error, Recording};

use super::Metrics;
use crate::config::Section;

/// The crank wheel (Der & Martius 2017 §3.6, Fig. 8): how long it turns one way, the local
/// Lyapunov exponents of R = Ĉ Mᵀ while it turns, and whether a torque hint reversed it.
pub fn wheel(sec: &Section, rec: &Recording, end: f64, m: &mut Metrics) -> Result<(), Error> {
    let from = super::WheelAnalysis::from_params(&sec.params)?.from;
    let hint_at = super::WheelAnalysis::from_params(&sec.params)?.hint_at;
    let hint_end = hint_at + super::WheelAnalysis::from_params(&sec.params)?.hint_duration;
    let (Some(angle), Some(t)) = (rec.column("wheel_angle"), rec.column("t")) else {
        return Err(Error::missing(
            "analysis `wheel`",
            "a body with a wheel",
            "set body.object = \"wheel_frontal\" or \"wheel_parallel\"",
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
    m.explain(
        "wheel.mean_speed_rad_s",
        &super::why::no_data_between(from, stop, end),
    );
    // Local Lyapunov exponents of R over the rotation window.
    let w = rec.window(from, stop);
    if let (Some(c), Some(mm)) = (w.matrix("C_hat"), rec.constant("M")) {
        let (spectra, _) = somalab_analysis::spectrum::spectrum_over_time(c, mm);
        let (mut first, mut second, mut top2, mut rest) = (vec![], vec![], vec![], vec![]);
        let mut complex = Vec::new();
        for (_, ev) in &spectra {
            let l = somalab_analysis::spectrum::lyapunov(ev);
            if l.len() >= 3 {
                first.push(l[0]);
                second.push(l[1]);
                top2.push(0.5 * (l[0] + l[1]));
                rest.push(l[2]);
                complex.push(f64::from(somalab_analysis::spectrum::leading_is_complex(
                    ev,
                )));
            }
        }
        m.add(
            "lyapunov.largest_during_rotation",
            stats::mean(&first),
            "1/tick",
            "mean of the largest ln|λ(R)| over the rotation window (paper Fig. 8A: slightly above 0)",
        );
        m.add(
            "lyapunov.second_during_rotation",
            stats::mean(&second),
            "1/tick",
            "mean of the second largest ln|λ(R)| over the rotation window (paper: also slightly above 0, the pair of the rotation)",
        );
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
        m.add(
            "eigen.leading_complex_share_during_rotation",
            stats::mean(&complex),
            "1",
            "share of the Ĉ snapshots in the rotation window whose largest eigenvalue of R is one of a complex pair (a rotation stored in Ĉ) rather than real",
        );
        let why = format!(
            "no Ĉ snapshot between {from:.1} and {stop:.1} s (the rotation window): run longer \
             or lower record.matrix_every"
        );
        for key in [
            "lyapunov.largest_during_rotation",
            "lyapunov.second_during_rotation",
            "lyapunov.top2_mean_during_rotation",
            "lyapunov.rest_max_during_rotation",
            "eigen.leading_complex_share_during_rotation",
        ] {
            m.explain(key, &why);
        }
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
        m.explain(
            "wheel.speed_before_hint_rad_s",
            &super::why::no_data_between(hint_at - 10.0, hint_at, end),
        );
        m.explain(
            "wheel.speed_after_hint_rad_s",
            &super::why::no_data_between(hint_end + 5.0, hint_end + 25.0, end),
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
