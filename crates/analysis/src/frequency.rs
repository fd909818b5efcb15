//! Dominant frequency: the peak of a Hann-windowed power spectrum (docs/model/dep.md §8.6), refined by
//! parabolic interpolation of the log power around the peak bin.

use rustfft::num_complex::Complex;
use rustfft::FftPlanner;

/// One-sided power spectrum of a mean-removed, Hann-windowed signal sampled at `dt`;
/// returns `(frequencies in Hz, power)`.
pub fn power_spectrum(x: &[f64], dt: f64) -> (Vec<f64>, Vec<f64>) {
    let n = x.len();
    if n < 4 {
        return (Vec::new(), Vec::new());
    }
    let m = x.iter().sum::<f64>() / n as f64;
    let mut buf: Vec<Complex<f64>> = x
        .iter()
        .enumerate()
        .map(|(k, v)| {
            let w = 0.5 - 0.5 * (std::f64::consts::TAU * k as f64 / (n - 1) as f64).cos();
            Complex::new((v - m) * w, 0.0)
        })
        .collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buf);
    let half = n / 2;
    let freqs = (0..=half).map(|k| k as f64 / (n as f64 * dt)).collect();
    let power = buf[..=half].iter().map(|c| c.norm_sqr()).collect();
    (freqs, power)
}

/// Peak frequency (Hz) of the summed power spectra of `channels` between `f_min` and `f_max`.
/// Returns `None` when the signals carry no power there.
pub fn dominant_frequency(channels: &[Vec<f64>], dt: f64, f_min: f64, f_max: f64) -> Option<f64> {
    let mut total: Vec<f64> = Vec::new();
    let mut freqs = Vec::new();
    for x in channels {
        let (f, p) = power_spectrum(x, dt);
        if total.is_empty() {
            total = p;
            freqs = f;
        } else {
            for (t, v) in total.iter_mut().zip(p) {
                *t += v;
            }
        }
    }
    let k = (1..total.len().saturating_sub(1))
        .filter(|&k| freqs[k] >= f_min && freqs[k] <= f_max)
        .max_by(|&a, &b| total[a].total_cmp(&total[b]))?;
    if total[k] <= 0.0 {
        return None;
    }
    let (a, b, c) = (
        total[k - 1].max(1e-300).ln(),
        total[k].ln(),
        total[k + 1].max(1e-300).ln(),
    );
    let denom = a - 2.0 * b + c;
    let shift = if denom.abs() > 1e-12 {
        0.5 * (a - c) / denom
    } else {
        0.0
    };
    let df = freqs[1] - freqs[0];
    Some(freqs[k] + shift.clamp(-0.5, 0.5) * df)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_sine_frequency_between_bins() {
        let dt = 0.01;
        let f = 0.913;
        let x: Vec<f64> = (0..3000)
            .map(|k| (std::f64::consts::TAU * f * k as f64 * dt).sin())
            .collect();
        let got = dominant_frequency(&[x], dt, 0.1, 10.0).unwrap();
        // Bin width is 1/30 Hz; Hann + parabolic interpolation is good to a few % of a bin.
        assert!((got - f).abs() < 0.003, "{got}");
    }

    #[test]
    fn silence_has_no_peak() {
        assert_eq!(dominant_frequency(&[vec![1.0; 500]], 0.01, 0.1, 10.0), None);
    }
}
