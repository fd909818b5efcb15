//! Closed-loop trajectory metrics of docs/model/reservoir.md §6: errors that do not punish an autonomous
//! loop for its free phase (phase-aligned and Chamfer orbit errors), per-cycle radius, decay,
//! period, chattering, the similarity (Umeyama) fit and the moment ellipse of a path.

use std::f64::consts::TAU;

/// A point in the plane.
pub type P2 = [f64; 2];

fn mean(p: &[P2]) -> P2 {
    let n = p.len().max(1) as f64;
    let s = p.iter().fold([0.0, 0.0], |a, q| [a[0] + q[0], a[1] + q[1]]);
    [s[0] / n, s[1] / n]
}

fn dist(a: P2, b: P2) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// RMS radius R̂ = √mean‖p̂ − c̄‖² of a reference.
pub fn rms_radius(reference: &[P2]) -> f64 {
    let c = mean(reference);
    (reference.iter().map(|p| dist(*p, c).powi(2)).sum::<f64>() / reference.len().max(1) as f64)
        .sqrt()
}

/// NRMSE per axis, √mean(x − x̂)²/std(x̂); the plain RMSE where the target has no spread.
pub fn nrmse_axis(out: &[P2], target: &[P2], axis: usize) -> f64 {
    let n = out.len().min(target.len()).max(1) as f64;
    let rmse = (out
        .iter()
        .zip(target)
        .map(|(a, b)| (a[axis] - b[axis]).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    let m = target.iter().map(|p| p[axis]).sum::<f64>() / n;
    let sd = (target.iter().map(|p| (p[axis] - m).powi(2)).sum::<f64>() / n).sqrt();
    if sd > 1e-12 {
        rmse / sd
    } else {
        rmse
    }
}

/// NRMSE_2D = √mean‖p − p̂‖² / R̂.
pub fn nrmse_2d(out: &[P2], target: &[P2]) -> f64 {
    let n = out.len().min(target.len()).max(1) as f64;
    let e = out
        .iter()
        .zip(target)
        .map(|(a, b)| dist(*a, *b).powi(2))
        .sum::<f64>()
        / n;
    e.sqrt() / rms_radius(target).max(1e-12)
}

/// Phase-aligned error: min over τ₀ of NRMSE_2D(p(τ), p̂(τ + τ₀)), with the arg-min. The
/// `reference` must hold `out.len() + lags` samples.
pub fn phase_aligned(out: &[P2], reference: &[P2], lags: usize) -> (f64, usize) {
    let mut best = (f64::INFINITY, 0);
    for lag in 0..lags {
        if lag + out.len() > reference.len() {
            break;
        }
        let e = nrmse_2d(out, &reference[lag..lag + out.len()]);
        if e < best.0 {
            best = (e, lag);
        }
    }
    best
}

/// Orbit (shape) error: mean nearest distance from the output to the dense reference curve
/// and back, each divided by R̂ of the curve. Returns (symmetric, output→curve, curve→output).
pub fn orbit_error(out: &[P2], curve: &[P2]) -> (f64, f64, f64) {
    let r = rms_radius(curve).max(1e-12);
    let one_way = |from: &[P2], to: &[P2]| {
        from.iter()
            .map(|a| {
                to.iter()
                    .map(|b| dist(*a, *b))
                    .fold(f64::INFINITY, f64::min)
            })
            .sum::<f64>()
            / from.len().max(1) as f64
            / r
    };
    let a = one_way(out, curve);
    let b = one_way(curve, out);
    (0.5 * (a + b), a, b)
}

/// One cycle of a closed-loop output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cycle {
    /// First sample of the cycle.
    pub start: usize,
    /// Samples in the cycle.
    pub len: usize,
    /// Mean distance from the cycle's own centre.
    pub radius: f64,
    /// The cycle's centre.
    pub centre: P2,
}

/// Cycles cut at the upward zero crossings of coordinate `axis` minus its window mean (y, axis
/// 1, in docs/model/reservoir.md §6.4; x for targets that hardly move in y), with a hysteresis of a quarter
/// standard deviation, and per-cycle radius r_n = mean‖p − c_n‖.
pub fn cycles(out: &[P2], axis: usize) -> Vec<Cycle> {
    let c = mean(out);
    let n = out.len().max(1) as f64;
    let sd = (out.iter().map(|p| (p[axis] - c[axis]).powi(2)).sum::<f64>() / n).sqrt();
    // Hysteresis: a crossing counts only once the signal has been below −sd/4 since the last
    // one, so that jitter around the mean does not cut spurious short cycles.
    let h = 0.25 * sd;
    let mut armed = false;
    let mut cuts = Vec::new();
    for t in 1..out.len() {
        let v = out[t][axis] - c[axis];
        if v < -h {
            armed = true;
        }
        if armed && out[t - 1][axis] - c[axis] < 0.0 && v >= 0.0 {
            cuts.push(t);
            armed = false;
        }
    }
    cuts.windows(2)
        .map(|w| {
            let seg = &out[w[0]..w[1]];
            let cn = mean(seg);
            Cycle {
                start: w[0],
                len: w[1] - w[0],
                radius: seg.iter().map(|p| dist(*p, cn)).sum::<f64>() / seg.len() as f64,
                centre: cn,
            }
        })
        .collect()
}

/// Slope of ln r_n against time (per step), fitted over the cycles' mid points.
pub fn decay_rate(cycles: &[Cycle]) -> f64 {
    let pts: Vec<(f64, f64)> = cycles
        .iter()
        .filter(|c| c.radius > 0.0)
        .map(|c| (c.start as f64 + 0.5 * c.len as f64, c.radius.ln()))
        .collect();
    if pts.len() < 2 {
        return f64::NAN;
    }
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

/// Period in steps from the mean angular speed about the centre of the whole cycles (2π/|ω̄|); infinite
/// when the output does not turn.
pub fn period_by_angle(out: &[P2]) -> f64 {
    // The centre of whole cycles: a window mean over a fractional cycle is off-centre.
    let cyc = cycles(out, 1);
    let c = if cyc.is_empty() {
        mean(out)
    } else {
        mean(&cyc.iter().map(|c| c.centre).collect::<Vec<_>>())
    };
    let mut total = 0.0;
    let mut prev = out
        .first()
        .map_or(0.0, |p| (p[1] - c[1]).atan2(p[0] - c[0]));
    for p in out.iter().skip(1) {
        let a = (p[1] - c[1]).atan2(p[0] - c[0]);
        let mut d = a - prev;
        while d > std::f64::consts::PI {
            d -= TAU;
        }
        while d < -std::f64::consts::PI {
            d += TAU;
        }
        total += d;
        prev = a;
    }
    let w = total / (out.len().max(2) - 1) as f64;
    if w.abs() < 1e-12 {
        f64::INFINITY
    } else {
        TAU / w.abs()
    }
}

/// Period in steps from the upward zero crossings of x − mean(x) (for the axial case).
pub fn period_by_crossings(x: &[f64]) -> f64 {
    let m = x.iter().sum::<f64>() / x.len().max(1) as f64;
    let cuts: Vec<usize> = (1..x.len())
        .filter(|&t| x[t - 1] - m < 0.0 && x[t] - m >= 0.0)
        .collect();
    if cuts.len() < 2 {
        return f64::INFINITY;
    }
    (cuts[cuts.len() - 1] - cuts[0]) as f64 / (cuts.len() - 1) as f64
}

/// Chattering index: sign changes of ΔMᵢ(τ) per target period, averaged over the channels
/// (smooth periodic motion gives 2).
pub fn chattering(channels: &[Vec<f64>], period: f64) -> f64 {
    let mut total = 0.0;
    for m in channels {
        let d: Vec<f64> = m.windows(2).map(|w| w[1] - w[0]).collect();
        let eps = 1e-9;
        let signs: Vec<f64> = d
            .iter()
            .filter(|v| v.abs() > eps)
            .map(|v| v.signum())
            .collect();
        let changes = signs.windows(2).filter(|w| w[0] != w[1]).count();
        total += changes as f64 / (m.len().max(2) - 1) as f64 * period;
    }
    total / channels.len().max(1) as f64
}

/// The similarity fit p ≈ s R_θ p̂ + c (Umeyama 1991), in closed form.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Similarity {
    /// Scale s.
    pub scale: f64,
    /// Rotation θ, rad (0 when fitted without rotation).
    pub rotation: f64,
    /// Offset c.
    pub offset: P2,
    /// RMS ‖p − p̂‖ before the fit.
    pub residual_before: f64,
    /// RMS ‖p − (s R p̂ + c)‖ after it.
    pub residual_after: f64,
}

/// Least-squares similarity from `reference` onto `out`, with or without the rotation.
pub fn similarity_fit(out: &[P2], reference: &[P2], rotate: bool) -> Similarity {
    let n = out.len().min(reference.len());
    let (out, reference) = (&out[..n], &reference[..n]);
    let (mo, mr) = (mean(out), mean(reference));
    let mut sxx = 0.0;
    let mut a = 0.0; // Σ r·o
    let mut b = 0.0; // Σ r×o
    for (o, r) in out.iter().zip(reference) {
        let (ox, oy) = (o[0] - mo[0], o[1] - mo[1]);
        let (rx, ry) = (r[0] - mr[0], r[1] - mr[1]);
        sxx += rx * rx + ry * ry;
        a += rx * ox + ry * oy;
        b += rx * oy - ry * ox;
    }
    let theta = if rotate { b.atan2(a) } else { 0.0 };
    let proj = a * theta.cos() + b * theta.sin();
    let scale = if sxx > 0.0 { proj / sxx } else { 0.0 };
    let (ct, st) = (theta.cos(), theta.sin());
    let offset = [
        mo[0] - scale * (ct * mr[0] - st * mr[1]),
        mo[1] - scale * (st * mr[0] + ct * mr[1]),
    ];
    let rms = |f: &dyn Fn(P2) -> P2| {
        (out.iter()
            .zip(reference)
            .map(|(o, r)| dist(*o, f(*r)).powi(2))
            .sum::<f64>()
            / n.max(1) as f64)
            .sqrt()
    };
    Similarity {
        scale,
        rotation: theta,
        offset,
        residual_before: rms(&|r| r),
        residual_after: rms(&|r| {
            [
                scale * (ct * r[0] - st * r[1]) + offset[0],
                scale * (st * r[0] + ct * r[1]) + offset[1],
            ]
        }),
    }
}

/// The moment ellipse of a path: the ellipse with the path's mean and covariance (semi-axes
/// √(2λ) for a path sampled evenly in phase).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipse {
    /// Centre.
    pub centre: P2,
    /// Semi-major axis.
    pub major: f64,
    /// Semi-minor axis.
    pub minor: f64,
    /// Major-axis direction, degrees in (−90, 90].
    pub orientation_deg: f64,
    /// RMS of (normalised elliptic radius − 1) over the path.
    pub residual: f64,
}

/// Fits the moment ellipse of `path`.
pub fn ellipse_fit(path: &[P2]) -> Ellipse {
    let c = mean(path);
    let n = path.len().max(1) as f64;
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for p in path {
        let (x, y) = (p[0] - c[0], p[1] - c[1]);
        sxx += x * x / n;
        syy += y * y / n;
        sxy += x * y / n;
    }
    let tr = sxx + syy;
    let det = sxx * syy - sxy * sxy;
    let disc = (0.25 * tr * tr - det).max(0.0).sqrt();
    let (l1, l2) = (0.5 * tr + disc, (0.5 * tr - disc).max(0.0));
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let (major, minor) = ((2.0 * l1).sqrt(), (2.0 * l2).sqrt());
    let (ca, sa) = (angle.cos(), angle.sin());
    let residual = (path
        .iter()
        .map(|p| {
            let (x, y) = (p[0] - c[0], p[1] - c[1]);
            let u = ca * x + sa * y;
            let v = -sa * x + ca * y;
            let rho = ((u / major.max(1e-12)).powi(2) + (v / minor.max(1e-12)).powi(2)).sqrt();
            (rho - 1.0).powi(2)
        })
        .sum::<f64>()
        / n)
        .sqrt();
    Ellipse {
        centre: c,
        major,
        minor,
        orientation_deg: angle.to_degrees(),
        residual,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(n: usize, r: f64, c: P2, period: f64, phase: f64) -> Vec<P2> {
        (0..n)
            .map(|t| {
                let a = TAU * t as f64 / period + phase;
                [c[0] - r * a.sin(), c[1] + r * a.cos()]
            })
            .collect()
    }

    #[test]
    fn a_perfect_but_phase_shifted_circle_has_no_orbit_error() {
        let reference = circle(500, 1.0, [0.0, 0.0], 75.0, 0.0);
        let out = circle(350, 1.0, [0.0, 0.0], 75.0, 1.1);
        let dense = circle(2000, 1.0, [0.0, 0.0], 2000.0, 0.0);
        // Plain NRMSE punishes the phase; the orbit error and the aligned error do not.
        assert!(nrmse_2d(&out, &reference) > 0.5);
        let (sym, a, b) = orbit_error(&out, &dense);
        // The curve→output side cannot fall below the output's own sampling: curve points sit
        // up to half a sample spacing (π/75 ≈ 0.042) from the nearest sample, 0.021 on average.
        assert!(
            a < 1e-3 && (b - 0.021).abs() < 0.002 && sym < 0.012,
            "{a} {b}"
        );
        let (e, lag) = phase_aligned(&out, &reference, 75);
        assert!(e < 0.05, "{e}");
        assert_eq!(lag, (1.1 / TAU * 75.0).round() as usize);
        assert!((period_by_angle(&out) - 75.0).abs() < 0.01);
        // Collapse onto one point of the curve is caught by the curve→output side.
        let point = vec![[0.0, 1.0]; 100];
        let (_, to, back) = orbit_error(&point, &dense);
        assert!(to < 1e-3 && back > 1.0);
    }

    #[test]
    fn cycle_radii_follow_an_exponential_decay() {
        let lambda = -0.002;
        let out: Vec<P2> = (0..600)
            .map(|t| {
                let a = TAU * t as f64 / 75.0;
                let r = (lambda * t as f64).exp();
                [-r * a.sin(), r * a.cos()]
            })
            .collect();
        let cyc = cycles(&out, 1);
        assert!(cyc.len() >= 6);
        assert!(cyc.windows(2).all(|w| w[1].radius < w[0].radius));
        assert!(
            (decay_rate(&cyc) - lambda).abs() < 2e-4,
            "{}",
            decay_rate(&cyc)
        );
        assert!(cyc
            .iter()
            .all(|c| c.len == 75 || c.len == 74 || c.len == 76));
    }

    #[test]
    fn jitter_at_the_crossing_does_not_cut_extra_cycles() {
        let out: Vec<P2> = (0..750)
            .map(|t| {
                let a = TAU * t as f64 / 75.0;
                let jitter = if t % 2 == 0 { 0.03 } else { -0.03 };
                [-a.sin(), a.cos() + jitter]
            })
            .collect();
        let cyc = cycles(&out, 1);
        assert_eq!(cyc.len(), 9);
        assert!(cyc.iter().all(|c| (c.len as i64 - 75).abs() <= 2));
    }

    #[test]
    fn similarity_fit_recovers_scale_rotation_and_offset() {
        let reference = circle(300, 1.0, [0.5, 0.5], 75.0, 0.0);
        let (s, th, c) = (0.4, 0.3f64, [-0.2, 0.1]);
        let out: Vec<P2> = reference
            .iter()
            .map(|r| {
                [
                    s * (th.cos() * r[0] - th.sin() * r[1]) + c[0],
                    s * (th.sin() * r[0] + th.cos() * r[1]) + c[1],
                ]
            })
            .collect();
        let f = similarity_fit(&out, &reference, true);
        assert!((f.scale - s).abs() < 1e-12 && (f.rotation - th).abs() < 1e-12);
        assert!((f.offset[0] - c[0]).abs() < 1e-12 && (f.offset[1] - c[1]).abs() < 1e-12);
        assert!(f.residual_after < 1e-12 && f.residual_before > 0.3);
        let f0 = similarity_fit(&out, &reference, false);
        assert!(f0.rotation == 0.0 && f0.residual_after > 0.0);
    }

    #[test]
    fn the_moment_ellipse_of_an_ellipse_is_itself() {
        let a = 0.3f64.to_radians() * 100.0;
        let path: Vec<P2> = (0..400)
            .map(|k| {
                let t = TAU * k as f64 / 400.0;
                let (u, v) = (0.2 * t.cos(), 0.05 * t.sin());
                [1.0 + a.cos() * u - a.sin() * v, a.sin() * u + a.cos() * v]
            })
            .collect();
        let e = ellipse_fit(&path);
        assert!((e.major - 0.2).abs() < 1e-9 && (e.minor - 0.05).abs() < 1e-9);
        assert!((e.orientation_deg - a.to_degrees()).abs() < 1e-6);
        assert!(e.residual < 1e-9);
    }

    #[test]
    fn chattering_counts_reversals_per_period() {
        let smooth: Vec<f64> = (0..750).map(|t| (TAU * t as f64 / 75.0).sin()).collect();
        assert!((chattering(&[smooth], 75.0) - 2.0).abs() < 0.05);
        let zigzag: Vec<f64> = (0..750)
            .map(|t| if t % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        assert!(chattering(&[zigzag], 75.0) > 70.0);
        assert!(
            (period_by_crossings(
                &(0..750)
                    .map(|t| (TAU * t as f64 / 75.0 + 0.3).sin())
                    .collect::<Vec<_>>()
            ) - 75.0)
                .abs()
                < 0.1
        );
    }
}
