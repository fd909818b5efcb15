//! A horizontal planar 2R arm with point masses at the link ends (docs/model/som.md §5.6): closed-form
//! inertia `M(q)` and Coriolis terms, integrated exactly enough for the ballistic torque-pulse
//! experiments of the review (§7.1, eqs. 21–22). No gravity (the arm moves in the horizontal
//! plane).

/// The arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoLink {
    /// Link lengths, m.
    pub l: [f64; 2],
    /// Point masses at the link ends, kg.
    pub m: [f64; 2],
}

impl Default for TwoLink {
    fn default() -> Self {
        Self {
            l: [0.3, 0.25],
            m: [1.0, 0.5],
        }
    }
}

impl TwoLink {
    /// Inertia matrix `M(q)` (row-major 2×2).
    pub fn inertia(&self, q: &[f64; 2]) -> [f64; 4] {
        let ([l1, l2], [m1, m2]) = (self.l, self.m);
        let c = q[1].cos();
        let m11 = (m1 + m2) * l1 * l1 + m2 * l2 * l2 + 2.0 * m2 * l1 * l2 * c;
        let m12 = m2 * l2 * l2 + m2 * l1 * l2 * c;
        [m11, m12, m12, m2 * l2 * l2]
    }

    /// Hand Jacobian `J(q)` (row-major 2×2).
    pub fn jacobian(&self, q: &[f64; 2]) -> [f64; 4] {
        let [l1, l2] = self.l;
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        [-l1 * s1 - l2 * s12, -l2 * s12, l1 * c1 + l2 * c12, l2 * c12]
    }

    fn acceleration(&self, q: &[f64; 2], qd: &[f64; 2], tau: &[f64; 2]) -> [f64; 2] {
        let m = self.inertia(q);
        let h = self.m[1] * self.l[0] * self.l[1] * q[1].sin();
        // Coriolis and centrifugal torques of the two-link arm.
        let c = [
            -h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]),
            h * qd[0] * qd[0],
        ];
        let r = [tau[0] - c[0], tau[1] - c[1]];
        let det = m[0] * m[3] - m[1] * m[2];
        [
            (m[3] * r[0] - m[1] * r[1]) / det,
            (-m[2] * r[0] + m[0] * r[1]) / det,
        ]
    }

    /// Starting at rest in `q`, applies the torque `tau` for `width` seconds (100 substeps of
    /// semi-implicit Euler) and returns the hand's mean acceleration `Δẋ/width`.
    pub fn pulse_response(&self, q: &[f64; 2], tau: &[f64; 2], width: f64) -> [f64; 2] {
        let (mut q, mut qd) = (*q, [0.0; 2]);
        let h = width / 100.0;
        for _ in 0..100 {
            let a = self.acceleration(&q, &qd, tau);
            qd = [qd[0] + h * a[0], qd[1] + h * a[1]];
            q = [q[0] + h * qd[0], q[1] + h * qd[1]];
        }
        let j = self.jacobian(&q);
        [
            (j[0] * qd[0] + j[1] * qd[1]) / width,
            (j[2] * qd[0] + j[3] * qd[1]) / width,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_pulse_response_is_j_m_inverse_tau() {
        let arm = TwoLink::default();
        let q = [0.4, 1.1];
        let tau = [0.3, -0.2];
        let a = arm.pulse_response(&q, &tau, 1e-4);
        let m = arm.inertia(&q);
        let det = m[0] * m[3] - m[1] * m[2];
        let qdd = [
            (m[3] * tau[0] - m[1] * tau[1]) / det,
            (-m[2] * tau[0] + m[0] * tau[1]) / det,
        ];
        let j = arm.jacobian(&q);
        let want = [j[0] * qdd[0] + j[1] * qdd[1], j[2] * qdd[0] + j[3] * qdd[1]];
        for k in 0..2 {
            assert!(
                (a[k] - want[k]).abs() < 1e-3 * want[k].abs().max(1e-3),
                "{a:?} vs {want:?}"
            );
        }
    }

    #[test]
    fn inertia_is_symmetric_positive_definite() {
        let arm = TwoLink::default();
        for q2 in [0.1, 1.0, 2.5] {
            let m = arm.inertia(&[0.0, q2]);
            assert_eq!(m[1], m[2]);
            assert!(m[0] > 0.0 && m[0] * m[3] - m[1] * m[2] > 0.0);
        }
    }
}
