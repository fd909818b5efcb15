//! Constant-curvature kinematics of the soft arm (docs/model/reservoir.md §4.3): each segment is a bending
//! vector κ = (a, b) (the rotation axis scaled by the bend angle) and an extension e. Plate s
//! follows plate s−1 by a half rotation, the chord, and another half rotation, which is exact for
//! a constant-curvature segment, twist-free, and smooth through κ = 0.

use nalgebra::{Matrix3, Vector3};

/// Rodrigues' formula for the rotation by the rotation vector `v` (angle ‖v‖ about v/‖v‖),
/// with the series of sin θ/θ and (1 − cos θ)/θ² near zero so that it stays smooth there.
pub fn rotation(v: Vector3<f64>) -> Matrix3<f64> {
    let t2 = v.norm_squared();
    let (a, b) = if t2 < 1e-8 {
        (
            1.0 - t2 / 6.0 + t2 * t2 / 120.0,
            0.5 - t2 / 24.0 + t2 * t2 / 720.0,
        )
    } else {
        let t = t2.sqrt();
        (t.sin() / t, (1.0 - t.cos()) / t2)
    };
    let k = v.cross_matrix();
    Matrix3::identity() + k * a + k * k * b
}

/// Half-bend rotation H of a segment with bending vector (a, b): angle ‖κ‖/2 about (a, b, 0).
pub fn half_bend(a: f64, b: f64) -> Matrix3<f64> {
    rotation(Vector3::new(0.5 * a, 0.5 * b, 0.0))
}

/// A point on a plate at angle `phi` and radius `r` in the plate's own frame.
pub fn on_plate(r: f64, phi: f64) -> Vector3<f64> {
    Vector3::new(r * phi.cos(), r * phi.sin(), 0.0)
}

/// Pose of the distal plate relative to the proximal one: rotation H·H and the chord
/// H·(0, 0, −(ℓ₀ + e)) (the chord runs along the local −z axis).
pub fn segment_pose(a: f64, b: f64, e: f64, chord: f64) -> (Matrix3<f64>, Vector3<f64>) {
    let h = half_bend(a, b);
    (h * h, h * Vector3::new(0.0, 0.0, -(chord + e)))
}

/// The left Jacobian of SO(3) at the rotation vector `v`, J(v) = I + (1 − cos θ)/θ² [v]× +
/// (θ − sin θ)/θ³ [v]×², with the series near zero: d/dt exp([v]×) = [J(v) v̇]× exp([v]×).
pub fn left_jacobian(v: Vector3<f64>) -> Matrix3<f64> {
    let t2 = v.norm_squared();
    let (b, c) = if t2 < 1e-8 {
        (
            0.5 - t2 / 24.0 + t2 * t2 / 720.0,
            1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0,
        )
    } else {
        let t = t2.sqrt();
        ((1.0 - t.cos()) / t2, (t - t.sin()) / (t2 * t))
    };
    let k = v.cross_matrix();
    Matrix3::identity() + k * b + k * k * c
}

/// A segment's pose relative to the plate before it: rotation R and shift d.
pub type Pose = (Matrix3<f64>, Vector3<f64>);

/// How a pose moves with one coordinate: ω with ∂R/∂q = [ω]× R, and δ = ∂d/∂q.
pub type Tangent = (Vector3<f64>, Vector3<f64>);

/// How a segment's pose (R, d) = [`segment_pose`] moves with each of its coordinates (a, b, e),
/// in the proximal plate's frame: for coordinate j, ∂R/∂q_j = [ω_j]× R and ∂d/∂q_j = δ_j. Returns
/// the pose and `[(ω_a, δ_a), (ω_b, δ_b), (ω_e, δ_e)]`. With R = exp([κ]×) for κ = (a, b, 0),
/// ω_j = J(κ) e_j (J the left Jacobian), and with d = H (0, 0, −(ℓ + e)), H = exp([κ/2]×),
/// δ_j = ½ J(κ/2) e_j × d for the bends and δ_e = −H e_z.
pub fn segment_pose_derivatives(a: f64, b: f64, e: f64, chord: f64) -> (Pose, [Tangent; 3]) {
    let h = half_bend(a, b);
    let d = h * Vector3::new(0.0, 0.0, -(chord + e));
    let bend = Vector3::new(a, b, 0.0);
    let (full, half) = (left_jacobian(bend), left_jacobian(0.5 * bend));
    let turn = |i: usize| -> (Vector3<f64>, Vector3<f64>) {
        let (w, w_half) = (full.column(i).into_owned(), half.column(i).into_owned());
        (w, 0.5 * w_half.cross(&d))
    };
    let stretch = (Vector3::zeros(), -h.column(2).into_owned());
    ((h * h, d), [turn(0), turn(1), stretch])
}

/// Length of a line element between the point at (`r`, `phi`) of the proximal plate and the
/// same point of the distal plate. It depends on the segment's own coordinates only, since the
/// plates before it move both ends rigidly.
pub fn line_length(a: f64, b: f64, e: f64, chord: f64, r: f64, phi: f64) -> f64 {
    let (rot, p) = segment_pose(a, b, e, chord);
    let x = on_plate(r, phi);
    (p + rot * x - x).norm()
}

/// Forward kinematics: positions and rotations of the distal plates 1..=n, from the base pose.
pub fn forward(
    q: &[f64],
    chord: f64,
    base: &Matrix3<f64>,
    out: &mut Vec<(Vector3<f64>, Matrix3<f64>)>,
) {
    out.clear();
    let mut p = Vector3::zeros();
    let mut r = *base;
    for s in q.chunks(3) {
        let (rot, d) = segment_pose(s[0], s[1], s[2], chord);
        p += r * d;
        r *= rot;
        out.push((p, r));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_derivatives_match_central_differences() {
        // Bent (the closed form), nearly straight (the series) and straight.
        for (a, b, e) in [(0.4, -0.25, 0.003), (2e-5, 1e-5, -0.001), (0.0, 0.0, 0.0)] {
            let (pose, tangents) = segment_pose_derivatives(a, b, e, 0.1);
            let (rot, d) = segment_pose(a, b, e, 0.1);
            assert_eq!((pose.0, pose.1), (rot, d));
            let h = 1e-6;
            for (j, (w, delta)) in tangents.iter().enumerate() {
                let mut up = [a, b, e];
                let mut down = [a, b, e];
                up[j] += h;
                down[j] -= h;
                let (ru, du) = segment_pose(up[0], up[1], up[2], 0.1);
                let (rd, dd) = segment_pose(down[0], down[1], down[2], 0.1);
                let d_rot = (ru - rd) / (2.0 * h) * rot.transpose();
                let d_shift = (du - dd) / (2.0 * h);
                let fd = Vector3::new(d_rot[(2, 1)], d_rot[(0, 2)], d_rot[(1, 0)]);
                assert!(
                    (w - fd).norm() < 1e-8,
                    "ω_{j} at {a}, {b}: {w} against {fd}"
                );
                assert!(
                    (delta - d_shift).norm() < 1e-9,
                    "δ_{j} at {a}, {b}: {delta} against {d_shift}"
                );
                // ∂R/∂q_j R^T is skew: its symmetric part is the difference's error only.
                assert!((d_rot + d_rot.transpose()).norm() < 1e-8);
            }
        }
    }

    #[test]
    fn rotation_is_orthonormal_and_smooth_through_zero() {
        for v in [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(1e-6, -2e-6, 0.0),
            Vector3::new(0.3, -0.2, 0.0),
            Vector3::new(1.0, 2.0, 0.5),
        ] {
            let r = rotation(v);
            assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-14);
            assert!((r.determinant() - 1.0).abs() < 1e-14);
            // The axis is left in place.
            assert!((r * v - v).norm() < 1e-14);
        }
        // Both branches agree at the switch-over.
        let v = Vector3::new(0.99e-4, 0.0, 0.0);
        let w = Vector3::new(1.01e-4, 0.0, 0.0);
        assert!((rotation(v) - rotation(w)).norm() < 3e-6);
    }

    #[test]
    fn a_constant_curvature_chord_has_the_arc_geometry() {
        // The coordinates carry the chord length (ℓ₀ + e) and the bend angle θ = ‖κ‖.
        let (rot, p) = segment_pose(0.0, 0.4, 0.0, 0.25);
        assert!((p.norm() - 0.25).abs() < 1e-15);
        let angle = (rot[(0, 0)].clamp(-1.0, 1.0)).acos();
        assert!((angle - 0.4).abs() < 1e-12);
        // The chord points along the half angle.
        assert!((p.x.atan2(-p.z).abs() - 0.2).abs() < 1e-12);
    }

    #[test]
    fn lines_opposite_the_bend_get_longer() {
        let l0 = line_length(0.0, 0.0, 0.0, 0.25, 0.06, 0.0);
        assert!((l0 - 0.25).abs() < 1e-15);
        // Rotation about −y tilts the chord to +x: the +x line shortens by about r·θ.
        let near = line_length(0.0, -0.2, 0.0, 0.25, 0.06, 0.0);
        let far = line_length(0.0, -0.2, 0.0, 0.25, 0.06, std::f64::consts::PI);
        assert!((l0 - near - 0.06 * 0.2).abs() < 2e-4, "{near}");
        assert!((far - l0 - 0.06 * 0.2).abs() < 2e-4, "{far}");
    }
}
