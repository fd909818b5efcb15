//! Geometry of the Myorobotics-like arm (docs/model/muscle-arm.md §1–§2): frames, segments, the 11 muscles'
//! attachment points, and analytic forward kinematics used for the start-up tensioning.
//!
//! Frames: Z up, X forward, Y left; a right arm. Shoulder: flexion about −Y, then abduction about
//! −X, then humeral rotation about +Z; elbow flexion about −Y of the upper arm.

use nalgebra::{Matrix3, Vector3};

use crate::backend::V3;
use crate::kinematics::axis_rotation;

/// Upper-arm length (shoulder to elbow), m.
pub const UPPER_LEN: f64 = 0.30;
/// Forearm length (elbow to tip), m.
pub const FORE_LEN: f64 = 0.28;

/// Link indices in the chain.
pub mod link {
    /// The fixed torso (world frame T).
    pub const TORSO: usize = 0;
    /// First shoulder hub (after flexion).
    pub const HUB1: usize = 1;
    /// Second shoulder hub (after abduction).
    pub const HUB2: usize = 2;
    /// Upper arm U (after humeral rotation).
    pub const UPPER: usize = 3;
    /// Forearm F (after the elbow).
    pub const FORE: usize = 4;
    /// Pendulum bob, when attached.
    pub const BOB: usize = 5;
}

/// Joint axes in their parent frames, and limits (rad), docs/model/muscle-arm.md §1.3.
pub const JOINTS: [(V3, [f64; 2], &str); 4] = [
    ([0.0, -1.0, 0.0], [-0.8, 2.1], "shoulder_flexion"),
    ([-1.0, 0.0, 0.0], [-0.35, 1.4], "shoulder_abduction"),
    ([0.0, 0.0, 1.0], [-1.0, 1.2], "humeral_rotation"),
    ([0.0, -1.0, 0.0], [0.0, 2.4], "elbow_flexion"),
];

/// One muscle: a straight path from origin through optional via point to insertion.
#[derive(Debug, Clone, PartialEq)]
pub struct MuscleSpec {
    /// Anatomical name.
    pub name: &'static str,
    /// Path points `(link, point in that link's frame)`, origin first.
    pub path: Vec<(usize, V3)>,
    /// Connected by default (the paper disconnected two shoulder muscles).
    pub active: bool,
}

/// The 11 muscles of docs/model/muscle-arm.md §2.1 (positions in metres).
pub fn muscles() -> Vec<MuscleSpec> {
    use link::{FORE, TORSO, UPPER};
    let m = |name, path: Vec<(usize, V3)>, active| MuscleSpec { name, path, active };
    vec![
        m(
            "anterior_deltoid",
            vec![(TORSO, [0.06, -0.02, 0.05]), (UPPER, [0.03, -0.01, -0.13])],
            true,
        ),
        m(
            "posterior_deltoid",
            vec![
                (TORSO, [-0.06, -0.02, 0.05]),
                (UPPER, [-0.03, -0.01, -0.13]),
            ],
            true,
        ),
        m(
            "lateral_deltoid",
            vec![(TORSO, [0.0, -0.06, 0.05]), (UPPER, [0.0, -0.03, -0.13])],
            true,
        ),
        m(
            "adductor",
            vec![(TORSO, [-0.01, 0.12, -0.12]), (UPPER, [0.0, 0.03, -0.08])],
            true,
        ),
        m(
            "internal_rotator",
            vec![(TORSO, [0.04, 0.10, -0.02]), (UPPER, [0.03, 0.0, -0.04])],
            true,
        ),
        m(
            "external_rotator",
            vec![(TORSO, [-0.04, 0.10, -0.02]), (UPPER, [-0.03, 0.0, -0.04])],
            true,
        ),
        m(
            "supraspinatus",
            vec![(TORSO, [0.0, 0.05, 0.06]), (UPPER, [0.0, -0.035, -0.02])],
            false,
        ),
        m(
            "pectoralis",
            vec![(TORSO, [0.08, 0.12, -0.05]), (UPPER, [0.02, 0.0, -0.10])],
            false,
        ),
        m(
            "brachialis",
            vec![(UPPER, [0.02, 0.0, -0.15]), (FORE, [0.02, 0.0, -0.04])],
            true,
        ),
        m(
            "triceps",
            vec![(UPPER, [-0.02, 0.0, -0.10]), (FORE, [-0.025, 0.0, 0.02])],
            true,
        ),
        m(
            "biceps",
            vec![
                (TORSO, [0.04, -0.02, 0.03]),
                (UPPER, [0.035, 0.0, -0.08]),
                (FORE, [0.02, 0.0, -0.05]),
            ],
            true,
        ),
    ]
}

/// A rotator with its insertion's fore–aft offset on the upper arm scaled by `lever` (the
/// body's `rotator_lever`); every other muscle unchanged. The humeral-rotation moment arm is
/// the offset's lever about the upper arm's axis, so it scales with `lever` (§2.2).
pub fn with_rotator_lever(mut m: MuscleSpec, lever: f64) -> MuscleSpec {
    if matches!(m.name, "internal_rotator" | "external_rotator") {
        for (l, point) in &mut m.path {
            if *l == link::UPPER {
                point[0] *= lever;
            }
        }
    }
    m
}

/// Poses of the torso, upper arm and forearm for joint angles `q` (flexion, abduction,
/// rotation, elbow): `(rotation, origin)` per link index 0…4 (hubs share the shoulder origin).
pub fn forward_kinematics(q: &[f64; 4]) -> [(Matrix3<f64>, V3); 5] {
    let r1 = axis_rotation(JOINTS[0].0, q[0]);
    let r2 = r1 * axis_rotation(JOINTS[1].0, q[1]);
    let ru = r2 * axis_rotation(JOINTS[2].0, q[2]);
    let rf = ru * axis_rotation(JOINTS[3].0, q[3]);
    let elbow = (ru * Vector3::new(0.0, 0.0, -UPPER_LEN)).into();
    let o = [0.0; 3];
    [
        (Matrix3::identity(), o),
        (r1, o),
        (r2, o),
        (ru, o),
        (rf, elbow),
    ]
}

/// World position of a point in a link's frame, for joint angles `q`.
pub fn point_at(q: &[f64; 4], link: usize, local: V3) -> V3 {
    let poses = forward_kinematics(q);
    let (r, o) = poses[link.min(4)];
    (Vector3::from(o) + r * Vector3::from(local)).into()
}

/// Musculotendon path length for joint angles `q`.
pub fn path_length(q: &[f64; 4], path: &[(usize, V3)]) -> f64 {
    path.windows(2)
        .map(|w| {
            let a = point_at(q, w[0].0, w[0].1);
            let b = point_at(q, w[1].0, w[1].1);
            (Vector3::from(b) - Vector3::from(a)).norm()
        })
        .sum()
}

/// Moment arms `r_ij = −∂L_i/∂q_j` (m) by central differences.
pub fn moment_arms(q: &[f64; 4], paths: &[&[(usize, V3)]]) -> Vec<[f64; 4]> {
    let h = 1e-6;
    paths
        .iter()
        .map(|p| {
            let mut r = [0.0; 4];
            for (j, rj) in r.iter_mut().enumerate() {
                let mut qp = *q;
                let mut qm = *q;
                qp[j] += h;
                qm[j] -= h;
                *rj = -(path_length(&qp, p) - path_length(&qm, p)) / (2.0 * h);
            }
            r
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rest_pose_tip_is_forward() {
        let q = [0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2];
        let tip = point_at(&q, link::FORE, [0.0, 0.0, -FORE_LEN]);
        for (a, b) in tip.iter().zip([0.28, 0.0, -0.30]) {
            assert!((a - b).abs() < 1e-12, "{tip:?}");
        }
        // Positive flexion lifts the arm forward; positive abduction swings it out (−Y).
        let mut qf = q;
        qf[0] = 0.1;
        assert!(point_at(&qf, link::UPPER, [0.0, 0.0, -0.3])[0] > 0.0);
        let mut qa = q;
        qa[1] = 0.1;
        assert!(point_at(&qa, link::UPPER, [0.0, 0.0, -0.3])[1] < 0.0);
    }

    #[test]
    fn moment_arms_match_table() {
        // docs/model/muscle-arm.md §2.2, cm, at the rest pose.
        let q = [0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2];
        let ms = muscles();
        let paths: Vec<&[(usize, V3)]> = ms.iter().map(|m| m.path.as_slice()).collect();
        let r = moment_arms(&q, &paths);
        let table: [[f64; 4]; 11] = [
            [5.09, 1.70, 0.0, 0.0],
            [-5.09, 1.70, 0.0, 0.0],
            [0.0, 5.10, 0.0, 0.0],
            [-0.81, -6.06, 0.30, 0.0],
            [0.98, -3.90, 2.93, 0.0],
            [-0.98, -3.90, -2.93, 0.0],
            [0.0, 0.94, 0.0, 0.0],
            [4.89, -8.38, 1.68, 0.0],
            [0.0, 0.0, 0.0, 4.26],
            [0.0, 0.0, 0.0, -2.00],
            [3.80, 1.43, -0.63, 5.14],
        ];
        for (i, row) in table.iter().enumerate() {
            for j in 0..4 {
                // The table is printed to 0.01 cm.
                assert!(
                    (100.0 * r[i][j] - row[j]).abs() < 0.011,
                    "muscle {} dof {j}: {} cm vs {}",
                    ms[i].name,
                    100.0 * r[i][j],
                    row[j]
                );
            }
        }
    }
}
