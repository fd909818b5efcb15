//! The shape of a path (the bob seen from above, the tip in space): principal axes of its
//! covariance.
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

/// The shape of each orbit of a quasi-periodic 2-D path: the median, over consecutive windows
/// of `period` samples (one orbit each), of the window's minor/major semi-axis ratio. The
/// whole path's ratio (`principal_axes`) also grows when a thin ellipse precesses, filling a
/// disc over many periods; one orbit's does not. `None` for a window under 3 samples or a path
/// shorter than one window.
pub fn orbit_axis_ratio(x: &[f64], y: &[f64], period: usize) -> Option<f64> {
    let n = x.len().min(y.len());
    if period < 3 || n < period {
        return None;
    }
    let mut ratios: Vec<f64> = (0..n / period)
        .map(|k| {
            let w = k * period..(k + 1) * period;
            let (major, minor) = principal_axes(&x[w.clone()], &y[w]);
            if major > 0.0 {
                minor / major
            } else {
                0.0
            }
        })
        .collect();
    ratios.sort_by(f64::total_cmp);
    let m = ratios.len();
    Some(if m % 2 == 1 {
        ratios[m / 2]
    } else {
        0.5 * (ratios[m / 2 - 1] + ratios[m / 2])
    })
}

/// Principal axes of a 3-D path, mean removed: the variances along them, largest first, and
/// the unit direction of each (eigen-decomposition of the 3 × 3 covariance).
pub fn principal_axes_3d(p: [&[f64]; 3]) -> ([f64; 3], [[f64; 3]; 3]) {
    let n = p.iter().map(|c| c.len()).min().unwrap_or(0);
    if n == 0 {
        return ([f64::NAN; 3], [[f64::NAN; 3]; 3]);
    }
    let m = p.map(|c| c[..n].iter().sum::<f64>() / n as f64);
    let cov = nalgebra::Matrix3::from_fn(|i, j| {
        (0..n)
            .map(|k| (p[i][k] - m[i]) * (p[j][k] - m[j]))
            .sum::<f64>()
            / n as f64
    });
    let eig = nalgebra::SymmetricEigen::new(cov);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let var = order.map(|i| eig.eigenvalues[i].max(0.0));
    let dirs = order.map(|i| {
        let c = eig.eigenvectors.column(i);
        [c[0], c[1], c[2]]
    });
    (var, dirs)
}

/// Angle between two lines (not directed), degrees in [0, 90].
pub fn line_angle_deg(a: [f64; 3], b: [f64; 3]) -> f64 {
    let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let na = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    let nb = (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]).sqrt();
    (dot.abs() / (na * nb)).clamp(0.0, 1.0).acos().to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_along_a_known_direction() {
        // Points on a line along (1, 2, 2)/3 with a small circle across it: the first axis is
        // the line, its variance the line's (L²/12 for a uniform segment of length L = 3).
        let (mut x, mut y, mut z) = (Vec::new(), Vec::new(), Vec::new());
        for k in 0..3000 {
            let s = 3.0 * (k as f64 / 3000.0 - 0.5);
            let t = k as f64 * 0.37;
            let (u, v) = (0.01 * t.cos(), 0.01 * t.sin());
            // (2, −1, 0)/√5 and (2, 4, −5)/√45 span the plane normal to the line.
            let e1 = [2.0 / 5f64.sqrt(), -1.0 / 5f64.sqrt(), 0.0];
            let e2 = [2.0 / 45f64.sqrt(), 4.0 / 45f64.sqrt(), -5.0 / 45f64.sqrt()];
            x.push(s / 3.0 + u * e1[0] + v * e2[0]);
            y.push(2.0 * s / 3.0 + u * e1[1] + v * e2[1]);
            z.push(2.0 * s / 3.0 + u * e1[2] + v * e2[2]);
        }
        let (var, dirs) = principal_axes_3d([&x, &y, &z]);
        assert!((var[0] - 0.75).abs() < 1e-3, "{var:?}");
        assert!(line_angle_deg(dirs[0], [1.0, 2.0, 2.0]) < 0.1);
        assert!(var[1] < 1e-4 && var[2] < 1e-4);
        assert!((line_angle_deg([1.0, 0.0, 0.0], [0.0, -3.0, 0.0]) - 90.0).abs() < 1e-9);
    }

    #[test]
    fn a_precessing_ellipse_is_thin_orbit_by_orbit() {
        // x + iy = (a cos ωt + i b sin ωt)·e^{iΩt}, a 4:1 ellipse whose axes turn once in 40
        // orbits: over all of them the path fills a disc, each orbit keeps its 0.25.
        let (a, b, period) = (2.0, 0.5, 100usize);
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for k in 0..40 * period {
            let t = k as f64 / period as f64 * std::f64::consts::TAU;
            let (u, v) = (a * t.cos(), b * t.sin());
            let turn = t / 40.0;
            x.push(u * turn.cos() - v * turn.sin());
            y.push(u * turn.sin() + v * turn.cos());
        }
        let (major, minor) = principal_axes(&x, &y);
        assert!(minor / major > 0.95, "whole path {}", minor / major);
        let r = orbit_axis_ratio(&x, &y, period).unwrap();
        // Within one orbit the axes turn by 9°, which fattens the moment ellipse a little.
        assert!((r - 0.25).abs() < 0.02, "per orbit {r}");
        // A circle stays a circle, a line a line.
        let c: Vec<f64> = (0..1000).map(|k| (k as f64 * 0.0628).cos()).collect();
        let s: Vec<f64> = (0..1000).map(|k| (k as f64 * 0.0628).sin()).collect();
        assert!((orbit_axis_ratio(&c, &s, 100).unwrap() - 1.0).abs() < 0.01);
        assert!(orbit_axis_ratio(&c, &c, 100).unwrap() < 1e-6);
        assert_eq!(orbit_axis_ratio(&c[..50], &s[..50], 100), None);
    }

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
