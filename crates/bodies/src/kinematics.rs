//! Analytic kinematic chains from standard Denavit–Hartenberg parameters (docs/model/som.md §5): the planar
//! 2R/3R/5R arms, SCARA and the first three joints of a PUMA 560 used by the self-organizing-map
//! experiments. Link `j` contributes `Rot_z(θ_j) · Trans_z(d_j) · Trans_x(a_j) · Rot_x(α_j)`.

use nalgebra::{Matrix3, Vector3};

use crate::backend::V3;

/// Rotation by `angle` (right hand) about the unit `axis` (Rodrigues' formula).
pub fn axis_rotation(axis: V3, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let [x, y, z] = axis;
    let t = 1.0 - c;
    Matrix3::new(
        t * x * x + c,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        t * y * y + c,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        t * z * z + c,
    )
}

/// One joint's DH row; revolute joints add the joint variable to `theta`, prismatic ones to `d`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dh {
    /// Joint angle offset θ, rad.
    pub theta: f64,
    /// Link offset d, m.
    pub d: f64,
    /// Link length a, m.
    pub a: f64,
    /// Link twist α, rad.
    pub alpha: f64,
    /// True for a prismatic joint (the variable is added to d).
    pub prismatic: bool,
}

impl Dh {
    /// A revolute row.
    pub const fn revolute(d: f64, a: f64, alpha: f64) -> Self {
        Self {
            theta: 0.0,
            d,
            a,
            alpha,
            prismatic: false,
        }
    }
}

/// A serial chain with joint limits and a tool point in the last frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// DH rows, base to tip.
    pub links: Vec<Dh>,
    /// Joint limits `[lo, hi]`.
    pub limits: Vec<[f64; 2]>,
    /// Tool point in the last frame (the PUMA's wrist centre is d4 along z₃).
    pub tool: V3,
}

impl Chain {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.links.len()
    }

    /// Position of the tool point for joint values `q`.
    pub fn position(&self, q: &[f64]) -> V3 {
        let mut r = Matrix3::identity();
        let mut p = Vector3::zeros();
        for (l, &qj) in self.links.iter().zip(q) {
            let (theta, d) = if l.prismatic {
                (l.theta, l.d + qj)
            } else {
                (l.theta + qj, l.d)
            };
            // p ← p + R (Rz(θ) (0, 0, d) + Rz(θ) (a, 0, 0)); R ← R Rz(θ) Rx(α).
            let rz = axis_rotation([0.0, 0.0, 1.0], theta);
            let offset = rz * Vector3::new(l.a, 0.0, d);
            p += r * offset;
            r = r * rz * axis_rotation([1.0, 0.0, 0.0], l.alpha);
        }
        (p + r * Vector3::from(self.tool)).into()
    }

    /// Scales the length `a` of link `j` (run-time elongation, docs/model/som.md §2.8 and review §5.5).
    pub fn elongate(&mut self, j: usize, factor: f64) {
        if let Some(l) = self.links.get_mut(j) {
            l.a *= factor;
        }
    }

    /// A planar arm in the x–y plane with the given link lengths and joint limits.
    pub fn planar(lengths: &[f64], limits: &[[f64; 2]]) -> Self {
        Self {
            links: lengths.iter().map(|&a| Dh::revolute(0.0, a, 0.0)).collect(),
            limits: limits.to_vec(),
            tool: [0.0; 3],
        }
    }

    /// The 2R test arm of docs/model/som.md §5.1 (l = 1.0, 0.8; θ1 ∈ [−90°, 90°], θ2 ∈ [0.1, 3.0]).
    pub fn planar_2r() -> Self {
        Self::planar(
            &[1.0, 0.8],
            &[
                [-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2],
                [0.1, 3.0],
            ],
        )
    }

    /// The redundant planar 3R arm of docs/model/som.md §5.2 (l = 0.5, 0.4, 0.3; joints ±π).
    pub fn planar_3r() -> Self {
        let pi = std::f64::consts::PI;
        Self::planar(&[0.5, 0.4, 0.3], &[[-pi, pi]; 3])
    }

    /// A SCARA (Jones & Vernon, docs/model/som.md §5.4): a prismatic z axis (0–0.35 m) under two horizontal
    /// revolute links of 0.25 m; joint order (z, shoulder, elbow).
    pub fn scara() -> Self {
        let h = std::f64::consts::FRAC_PI_2;
        Self {
            links: vec![
                Dh {
                    theta: 0.0,
                    d: 0.0,
                    a: 0.0,
                    alpha: 0.0,
                    prismatic: true,
                },
                Dh::revolute(0.0, 0.25, 0.0),
                Dh::revolute(0.0, 0.25, 0.0),
            ],
            limits: vec![[0.0, 0.35], [-h, h], [-2.5, 2.5]],
            tool: [0.0; 3],
        }
    }

    /// PUMA 560, first three joints, wrist centre as tool (docs/model/som.md §5.3), reference joint box
    /// q1 ∈ [−45°, 45°], q2 ∈ [−90°, 0°], q3 ∈ [−45°, 45°].
    pub fn puma560_wrist() -> Self {
        let h = std::f64::consts::FRAC_PI_2;
        let deg = std::f64::consts::PI / 180.0;
        Self {
            links: vec![
                Dh::revolute(0.0, 0.0, h),
                Dh::revolute(0.0, 0.4318, 0.0),
                Dh::revolute(0.15005, 0.0203, -h),
            ],
            limits: vec![
                [-45.0 * deg, 45.0 * deg],
                [-90.0 * deg, 0.0],
                [-45.0 * deg, 45.0 * deg],
            ],
            tool: [0.0, 0.0, 0.4318],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planar_2r_matches_closed_form() {
        let c = Chain::planar_2r();
        for q in [[0.0f64, 0.5], [0.7, 1.9], [-1.2, 0.3]] {
            let p = c.position(&q);
            let x = q[0].cos() + 0.8 * (q[0] + q[1]).cos();
            let y = q[0].sin() + 0.8 * (q[0] + q[1]).sin();
            assert!((p[0] - x).abs() < 1e-12 && (p[1] - y).abs() < 1e-12 && p[2].abs() < 1e-12);
        }
    }

    #[test]
    fn puma_wrist_matches_closed_form() {
        let c = Chain::puma560_wrist();
        let (a2, a3, d3, d4) = (0.4318, 0.0203, 0.15005, 0.4318);
        for q in [[0.0f64, 0.0, 0.0], [0.3, -0.8, 0.4], [-0.7, -1.4, -0.6]] {
            let x = a2 * q[1].cos() + a3 * (q[1] + q[2]).cos() - d4 * (q[1] + q[2]).sin();
            let want = [
                x * q[0].cos() + d3 * q[0].sin(),
                x * q[0].sin() - d3 * q[0].cos(),
                a2 * q[1].sin() + a3 * (q[1] + q[2]).sin() + d4 * (q[1] + q[2]).cos(),
            ];
            let p = c.position(&q);
            for k in 0..3 {
                assert!((p[k] - want[k]).abs() < 1e-12, "q {q:?}: {p:?} vs {want:?}");
            }
        }
    }

    #[test]
    fn scara_and_3r_positions() {
        let s = Chain::scara();
        let p = s.position(&[0.2, 0.3, -0.5]);
        let want = [
            0.25 * 0.3f64.cos() + 0.25 * (-0.2f64).cos(),
            0.25 * 0.3f64.sin() + 0.25 * (-0.2f64).sin(),
            0.2,
        ];
        for k in 0..3 {
            assert!((p[k] - want[k]).abs() < 1e-12, "{p:?} vs {want:?}");
        }
        let r = Chain::planar_3r();
        let p = r.position(&[0.0, 0.0, 0.0]);
        assert!((p[0] - 1.2).abs() < 1e-12 && p[1].abs() < 1e-12);
    }

    #[test]
    fn elongation_scales_reach() {
        let mut c = Chain::planar_2r();
        c.elongate(1, 1.1);
        let p = c.position(&[0.0, 0.1]);
        let x = 1.0 + 0.88 * 0.1f64.cos();
        assert!((p[0] - x).abs() < 1e-12);
    }
}
