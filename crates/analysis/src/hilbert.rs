//! Hilbert phase via the FFT analytic signal (docs/model/dep.md §8.4).

use rustfft::num_complex::Complex;
use rustfft::FftPlanner;

use crate::stats::wrap;

/// Instantaneous phase `atan2(Im a, Re a)` of the mean-removed signal's analytic signal.
pub fn phase(x: &[f64]) -> Vec<f64> {
    let n = x.len();
    if n == 0 {
        return Vec::new();
    }
    let m = x.iter().sum::<f64>() / n as f64;
    let mut buf: Vec<Complex<f64>> = x.iter().map(|v| Complex::new(v - m, 0.0)).collect();
    let mut planner = FftPlanner::new();
    planner.plan_fft_forward(n).process(&mut buf);
    for (k, c) in buf.iter_mut().enumerate() {
        let factor = if k == 0 || (n % 2 == 0 && k == n / 2) {
            1.0
        } else if k < n.div_ceil(2) {
            2.0
        } else {
            0.0
        };
        *c *= factor;
    }
    planner.plan_fft_inverse(n).process(&mut buf);
    buf.iter().map(|c| c.im.atan2(c.re)).collect()
}

/// Phase difference `wrap(φ_a − φ_b)` per sample, with `trim` samples dropped at both ends
/// (FFT edge effects).
pub fn phase_difference(a: &[f64], b: &[f64], trim: usize) -> Vec<f64> {
    let (pa, pb) = (phase(a), phase(b));
    let n = pa.len().min(pb.len());
    if n <= 2 * trim {
        return Vec::new();
    }
    (trim..n - trim).map(|k| wrap(pa[k] - pb[k])).collect()
}

/// Sliding circular medians of the Hilbert phase difference of `a` and `b` (Der & Martius
/// 2017, Fig. 9): one `(time of the window's centre, rad)` per `step` seconds over windows of
/// `window` seconds, for samples `dt` apart starting at `t0`. The first and last 2 s are
/// dropped against the transform's edge effects.
pub fn sliding_phase_difference(
    a: &[f64],
    b: &[f64],
    t0: f64,
    dt: f64,
    window: f64,
    step: f64,
) -> Vec<(f64, f64)> {
    let trim = ((2.0 / dt) as usize).min(a.len() / 4);
    let d = phase_difference(a, b, trim);
    let w = ((window / dt) as usize).max(1);
    let s = ((step / dt) as usize).max(1);
    let mut out = Vec::new();
    let mut k = 0;
    while k + w <= d.len() {
        let centre = t0 + (trim + k + w / 2) as f64 * dt;
        out.push((centre, crate::stats::circular_median(&d[k..k + w])));
        k += s;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::circular;

    #[test]
    fn quadrature_signals_differ_by_ninety_degrees() {
        let w = std::f64::consts::TAU / 97.0;
        let a: Vec<f64> = (0..2000).map(|k| (w * k as f64).cos()).collect();
        let b: Vec<f64> = (0..2000).map(|k| (w * k as f64).sin()).collect();
        let d = phase_difference(&a, &b, 100);
        let (m, s) = circular(&d);
        assert!((m - std::f64::consts::FRAC_PI_2).abs() < 0.02, "{m}");
        assert!(s < 0.05);
    }

    #[test]
    fn sliding_median_follows_a_phase_switch() {
        // 0° for the first 100 s, then b lags by 120°: the medians read 0° and 120° away from
        // the switch, within the 0.5° a finite window of a pure tone allows.
        let dt = 0.01;
        let w = std::f64::consts::TAU * 0.9;
        let lag = 120f64.to_radians();
        let a: Vec<f64> = (0..20_000).map(|k| (w * k as f64 * dt).sin()).collect();
        let b: Vec<f64> = (0..20_000)
            .map(|k| {
                let t = k as f64 * dt;
                (w * t - if t >= 100.0 { lag } else { 0.0 }).sin()
            })
            .collect();
        let s = sliding_phase_difference(&a, &b, 0.0, dt, 10.0, 5.0);
        for (t, d) in &s {
            if *t < 90.0 {
                assert!(d.abs() < 0.5f64.to_radians(), "{t}: {d}");
            } else if *t > 110.0 && *t < 190.0 {
                assert!((d - lag).abs() < 0.5f64.to_radians(), "{t}: {d}");
            }
        }
    }

    #[test]
    fn phase_of_cosine_advances_linearly() {
        let w = 0.1;
        let x: Vec<f64> = (0..1000).map(|k| (w * k as f64 + 0.3).cos()).collect();
        let p = phase(&x);
        for k in 200..800 {
            assert!(wrap(p[k] - (w * k as f64 + 0.3)).abs() < 0.02, "k {k}");
        }
    }
}
