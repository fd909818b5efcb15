//! The shape of a planar path (the bob seen from above): principal axes of its covariance.
//! For an ellipse `x = a cos ωt, y = b sin ωt` the variances along the axes are a²/2 and b²/2,
//! so the semi-axes are `√(2 λ)`.

/// `(major semi-axis, minor semi-axis)` of a 2-D path, mean removed.
pub fn principal_axes(x: &[f64], y: &[f64]) -> (f64, f64) {
    let n = x.len().min(y.len()) as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        let (dx, dy) = (a - mx, b - my);
        sxx += dx * dx;
        syy += dy * dy;
        sxy += dx * dy;
    }
    let (sxx, syy, sxy) = (sxx / n, syy / n, sxy / n);
    let tr = sxx + syy;
    let det = sxx * syy - sxy * sxy;
    let disc = (tr * tr / 4.0 - det).max(0.0).sqrt();
    let l1 = tr / 2.0 + disc;
    let l2 = (tr / 2.0 - disc).max(0.0);
    ((2.0 * l1).sqrt(), (2.0 * l2).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotated_ellipse_axes() {
        let (a, b, rot) = (2.0, 0.5, 0.7f64);
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for k in 0..1000 {
            let t = std::f64::consts::TAU * k as f64 / 1000.0;
            let (u, v) = (a * t.cos(), b * t.sin());
            x.push(u * rot.cos() - v * rot.sin() + 3.0);
            y.push(u * rot.sin() + v * rot.cos() - 1.0);
        }
        let (ma, mi) = principal_axes(&x, &y);
        assert!((ma - a).abs() < 1e-9 && (mi - b).abs() < 1e-9, "{ma} {mi}");
    }
}
