//! Small statistics helpers.

/// Arithmetic mean (NaN for an empty slice).
pub fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// Population standard deviation.
pub fn std(x: &[f64]) -> f64 {
    let m = mean(x);
    (x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / x.len() as f64).sqrt()
}

/// Root mean square.
pub fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// Median (NaN for an empty slice).
pub fn median(x: &[f64]) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    let mut v = x.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Pearson correlation of two equal-length slices (0 when either is constant).
pub fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let (ma, mb) = (mean(a), mean(b));
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        let (dx, dy) = (x - ma, y - mb);
        sab += dx * dy;
        saa += dx * dx;
        sbb += dy * dy;
    }
    if saa <= 0.0 || sbb <= 0.0 {
        0.0
    } else {
        sab / (saa * sbb).sqrt()
    }
}

/// Wraps an angle into (−π, π].
pub fn wrap(a: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let mut r = a % tau;
    if r <= -std::f64::consts::PI {
        r += tau;
    } else if r > std::f64::consts::PI {
        r -= tau;
    }
    r
}

/// Circular mean and circular standard deviation `√(−2 ln R)` of angles.
pub fn circular(angles: &[f64]) -> (f64, f64) {
    let (s, c) = angles
        .iter()
        .fold((0.0, 0.0), |(s, c), a| (s + a.sin(), c + a.cos()));
    let n = angles.len() as f64;
    let r = ((s / n).powi(2) + (c / n).powi(2)).sqrt();
    (s.atan2(c), (-2.0 * r.max(1e-300).ln()).sqrt())
}

/// Circular median: the median of the angles' offsets from their circular mean, added back
/// to it and wrapped (robust to the phase slips a sliding window straddles).
pub fn circular_median(angles: &[f64]) -> f64 {
    let (m, _) = circular(angles);
    let offsets: Vec<f64> = angles.iter().map(|a| wrap(a - m)).collect();
    wrap(m + median(&offsets))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circular_median_straddles_the_wrap() {
        let pi = std::f64::consts::PI;
        // Angles around ±π: the plain median would be near 0, the circular one is near π.
        let a = [pi - 0.1, -pi + 0.05, pi - 0.02, -pi + 0.2, 1.0];
        let m = circular_median(&a);
        assert!((wrap(m - (pi - 0.02))).abs() < 1e-12, "{m}");
    }

    #[test]
    fn basics() {
        assert_eq!(mean(&[1.0, 2.0, 3.0]), 2.0);
        assert!((std(&[1.0, -1.0]) - 1.0).abs() < 1e-15);
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert!((pearson(&[1.0, 2.0, 3.0], &[2.0, 4.0, 6.0]) - 1.0).abs() < 1e-12);
        assert!((wrap(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        let (m, s) = circular(&[0.1, 0.1, 0.1]);
        assert!((m - 0.1).abs() < 1e-12 && s < 1e-6);
    }
}
