//! Hilbert phase via the FFT analytic signal (dep.md §8.4).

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
    fn phase_of_cosine_advances_linearly() {
        let w = 0.1;
        let x: Vec<f64> = (0..1000).map(|k| (w * k as f64 + 0.3).cos()).collect();
        let p = phase(&x);
        for k in 200..800 {
            assert!(wrap(p[k] - (w * k as f64 + 0.3)).abs() < 0.02, "k {k}");
        }
    }
}
