//! How much one proprioceptive encoding distorts another, field by field (Lee, Meng & Chao 2007,
//! §2 and Fig. 10; docs/model/developmental.md D7). Each encoding maps a posture q onto its sheet
//! through `P(q)` (its calibration). Between encodings A and B the map is `φ = P_B ∘ P_A⁻¹`, whose
//! Jacobian at q is `J = (∂P_B/∂q)(∂P_A/∂q)⁻¹`. At each field of a lattice over the joint box:
//!
//! - **singular-value ratio** σ_max/σ_min of J: 1 when φ is locally a similarity (shapes kept),
//!   larger where it shears or stretches one way more than the other;
//! - **area ratio** |det J|, divided by its mean over the fields: 1 where φ scales areas as it
//!   does on average, reported as |ln| so that halving and doubling count alike;
//! - **local Procrustes residual**: the field and its eight lattice neighbours in A, fitted onto
//!   the same postures in B by a similarity (a reflection allowed: a mirrored map keeps shapes);
//!   the RMS residual over the neighbourhood's RMS radius in B (0 where φ is locally a
//!   similarity).

use somalab_analysis::orbit::similarity_fit;
use somalab_brains::develop::{ArmGeometry, Calibration};

/// Cells per axis of the lattice of postures.
pub const CELLS: usize = 32;

/// The distortion of one pair of encodings at every cell, row-major (q₂ rows, q₁ columns).
pub struct PairDistortion {
    /// σ_max/σ_min of J per cell.
    pub sigma_ratio: Vec<f64>,
    /// |ln(|det J| / mean)| per cell.
    pub area_log: Vec<f64>,
    /// Local Procrustes residual per interior cell (NaN on the lattice edge).
    pub local_procrustes: Vec<f64>,
}

/// The lattice's postures: cell centres of a CELLS × CELLS grid over the joint box (never on
/// its edge, where the straight arm makes the Cartesian-like encodings singular).
pub fn postures(g: &ArmGeometry) -> Vec<[f64; 2]> {
    let step = g.limit / CELLS as f64;
    (0..CELLS)
        .flat_map(|r| (0..CELLS).map(move |c| [(c as f64 + 0.5) * step, (r as f64 + 0.5) * step]))
        .collect()
}

/// ∂P/∂q by central differences (h = 1e-6 rad; the encodings are smooth inside the box).
fn jacobian(c: &Calibration, g: &ArmGeometry, q: [f64; 2]) -> [[f64; 2]; 2] {
    let h = 1e-6;
    let mut j = [[0.0; 2]; 2];
    for k in 0..2 {
        let (mut a, mut b) = (q, q);
        a[k] += h;
        b[k] -= h;
        let (pa, pb) = (c.point(g, a), c.point(g, b));
        for (i, row) in j.iter_mut().enumerate() {
            row[k] = (pa[i] - pb[i]) / (2.0 * h);
        }
    }
    j
}

/// Singular values (σ_max, σ_min) of a 2 × 2 matrix, in closed form.
fn singular_values(m: [[f64; 2]; 2]) -> (f64, f64) {
    let [[a, b], [c, d]] = m;
    let s1 = a * a + b * b + c * c + d * d;
    let det = a * d - b * c;
    let disc = (s1 * s1 - 4.0 * det * det).max(0.0).sqrt();
    let hi = (0.5 * (s1 + disc)).sqrt();
    let lo = (0.5 * (s1 - disc)).max(0.0).sqrt();
    (hi, lo)
}

/// The distortion of B against A at every cell of the lattice.
pub fn between(a: &Calibration, b: &Calibration, g: &ArmGeometry) -> PairDistortion {
    let qs = postures(g);
    let mut sigma_ratio = Vec::with_capacity(qs.len());
    let mut dets = Vec::with_capacity(qs.len());
    for q in &qs {
        let ja = jacobian(a, g, *q);
        let jb = jacobian(b, g, *q);
        let det_a = ja[0][0] * ja[1][1] - ja[0][1] * ja[1][0];
        // J = J_B J_A⁻¹.
        let inv = [
            [ja[1][1] / det_a, -ja[0][1] / det_a],
            [-ja[1][0] / det_a, ja[0][0] / det_a],
        ];
        let mut j = [[0.0; 2]; 2];
        for (r, row) in j.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = jb[r][0] * inv[0][c] + jb[r][1] * inv[1][c];
            }
        }
        let (hi, lo) = singular_values(j);
        sigma_ratio.push(if lo > 0.0 { hi / lo } else { f64::INFINITY });
        dets.push((j[0][0] * j[1][1] - j[0][1] * j[1][0]).abs());
    }
    let finite: Vec<f64> = dets.iter().copied().filter(|d| d.is_finite()).collect();
    let mean = finite.iter().sum::<f64>() / finite.len().max(1) as f64;
    let area_log = dets.iter().map(|d| (d / mean).ln().abs()).collect();
    let pa: Vec<[f64; 2]> = qs.iter().map(|q| a.point(g, *q)).collect();
    let pb: Vec<[f64; 2]> = qs.iter().map(|q| b.point(g, *q)).collect();
    let mut local_procrustes = vec![f64::NAN; qs.len()];
    for r in 1..CELLS - 1 {
        for c in 1..CELLS - 1 {
            let idx: Vec<usize> = (r - 1..=r + 1)
                .flat_map(|rr| (c - 1..=c + 1).map(move |cc| rr * CELLS + cc))
                .collect();
            let na: Vec<[f64; 2]> = idx.iter().map(|&i| pa[i]).collect();
            let nb: Vec<[f64; 2]> = idx.iter().map(|&i| pb[i]).collect();
            // A mirrored map keeps shapes: the fit may reflect.
            let mirrored: Vec<[f64; 2]> = na.iter().map(|p| [-p[0], p[1]]).collect();
            let f = similarity_fit(&nb, &na, true);
            let fm = similarity_fit(&nb, &mirrored, true);
            let residual = f.residual_after.min(fm.residual_after);
            let n = nb.len() as f64;
            let mean_b = nb
                .iter()
                .fold([0.0, 0.0], |s, p| [s[0] + p[0] / n, s[1] + p[1] / n]);
            let radius = (nb
                .iter()
                .map(|p| (p[0] - mean_b[0]).powi(2) + (p[1] - mean_b[1]).powi(2))
                .sum::<f64>()
                / n)
                .sqrt();
            local_procrustes[r * CELLS + c] = residual / radius.max(1e-12);
        }
    }
    PairDistortion {
        sigma_ratio,
        area_log,
        local_procrustes,
    }
}

/// The median and the 90th percentile of the finite values.
pub fn median_p90(v: &[f64]) -> (f64, f64) {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    s.sort_by(f64::total_cmp);
    let at = |p: f64| s[((s.len() - 1) as f64 * p).round() as usize];
    (at(0.5), at(0.9))
}

#[cfg(test)]
mod tests {
    use super::*;
    use somalab_brains::develop::Encoding;

    fn cal(e: Encoding, g: &ArmGeometry) -> Calibration {
        Calibration::new(e, g, 320.0)
    }

    #[test]
    fn an_encoding_against_itself_has_no_distortion() {
        let g = ArmGeometry::default();
        let c = cal(Encoding::Cartesian, &g);
        let d = between(&c, &c, &g);
        for k in 0..d.sigma_ratio.len() {
            assert!((d.sigma_ratio[k] - 1.0).abs() < 1e-6);
            assert!(d.area_log[k] < 1e-6);
        }
        let (m, _) = median_p90(&d.local_procrustes);
        assert!(m < 1e-9);
    }

    #[test]
    fn joint_against_cartesian_distorts_most_near_the_straight_arm() {
        // The Cartesian map's Jacobian in q has det l₁ l₂ sin q₂ (times the calibration's
        // scales): it shrinks areas towards the straight arm (q₂ → 0), so the area distortion is
        // larger in the first row of cells than in the middle.
        let g = ArmGeometry::default();
        let d = between(&cal(Encoding::Joint, &g), &cal(Encoding::Cartesian, &g), &g);
        let first_row = d.area_log[CELLS / 2];
        let middle = d.area_log[(CELLS / 2) * CELLS + CELLS / 2];
        assert!(first_row > middle, "{first_row} vs {middle}");
        // Singular values in closed form against a known matrix: diag(3, 1) rotated.
        let (hi, lo) = singular_values([[0.0, -1.0], [3.0, 0.0]]);
        assert!((hi - 3.0).abs() < 1e-12 && (lo - 1.0).abs() < 1e-12);
    }
}
