//! A horizontal planar 3R arm simulated in rapier for the torque-pulse experiments (review §7.1;
//! docs/model/som.md §5.6): three revolute joints about the vertical axis, point-like masses at the link
//! ends, task vector `(x, y, φ)` of the tip so that the Jacobian is square. A joint torque is
//! applied as equal and opposite torques on the two links it joins.

pub mod body;

use crate::backend::rapier::RapierChain;
use crate::backend::{ChainSpec, JointSpec, LinkSpec, Physics};

/// The arm's geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PulseArm3 {
    /// Link lengths, m.
    pub l: [f64; 3],
    /// Masses at the link ends, kg.
    pub m: [f64; 3],
}

impl Default for PulseArm3 {
    fn default() -> Self {
        Self {
            l: [0.3, 0.25, 0.15],
            m: [1.0, 0.6, 0.3],
        }
    }
}

impl PulseArm3 {
    fn chain(&self, q: &[f64; 3], dt: f64) -> Result<RapierChain, String> {
        self.chain_damped(q, dt, 0.0)
    }

    /// The rapier chain at rest in `q`, physics step `dt`, viscous joint damping `damping`.
    pub(crate) fn chain_damped(
        &self,
        q: &[f64; 3],
        dt: f64,
        damping: f64,
    ) -> Result<RapierChain, String> {
        let links = (0..3)
            .map(|j| LinkSpec {
                parent: j,
                joint: JointSpec::Revolute {
                    axis: [0.0, 0.0, 1.0],
                    limits: None,
                },
                anchor_parent: if j == 0 {
                    [0.0; 3]
                } else {
                    [self.l[j - 1], 0.0, 0.0]
                },
                anchor_child: [0.0; 3],
                mass: self.m[j],
                com: [self.l[j], 0.0, 0.0],
                inertia: [1e-6; 3],
                damping,
                initial_angle: q[j],
            })
            .collect();
        RapierChain::build(&ChainSpec {
            links,
            dt,
            gravity: 0.0,
            solver_iterations: 4,
        })
    }

    /// Starting at rest in `q`, applies joint torques `tau` for `width` seconds and returns the
    /// tip's mean task acceleration `(ẍ, ÿ, φ̈) ≈ Δ(ẋ, ẏ, φ̇)/width`. It takes at least 40 rapier
    /// steps: with 2 steps we measured 7/8 of `J M⁻¹ τ`, as if a quarter step carried no
    /// force, and finer steps shrink that loss (the test allows 2 %).
    pub fn pulse_response(
        &self,
        q: &[f64; 3],
        tau: &[f64; 3],
        width: f64,
    ) -> Result<[f64; 3], String> {
        let steps = ((width / 2.5e-4).ceil() as usize).max(40);
        let mut chain = self.chain(q, width / steps as f64)?;
        for _ in 0..steps {
            chain.clear_forces();
            for j in 0..3 {
                chain.add_torque(j + 1, [0.0, 0.0, tau[j]]);
                chain.add_torque(j, [0.0, 0.0, -tau[j]]);
            }
            chain.step();
        }
        let v = chain.point_velocity(3, [self.l[2], 0.0, 0.0]);
        let w = chain.angular_velocity(3);
        Ok([v[0] / width, v[1] / width, w[2] / width])
    }

    /// Inertia matrix of the point-mass model, for checks (row-major 3×3).
    pub fn inertia(&self, q: &[f64; 3]) -> [f64; 9] {
        // Σ_k m_k J_kᵀ J_k with J_k the Jacobian of mass k's position.
        let mut out = [0.0; 9];
        for k in 0..3 {
            let mut jac = [[0.0; 3]; 2];
            for i in 0..=k {
                let (mut sx, mut sy) = (0.0, 0.0);
                for n in i..=k {
                    let a: f64 = q[..=n].iter().sum();
                    sx -= self.l[n] * a.sin();
                    sy += self.l[n] * a.cos();
                }
                jac[0][i] = sx;
                jac[1][i] = sy;
            }
            for r in 0..3 {
                for c in 0..3 {
                    out[r * 3 + c] += self.m[k] * (jac[0][r] * jac[0][c] + jac[1][r] * jac[1][c]);
                }
            }
        }
        out
    }

    /// Task Jacobian of `(x, y, φ)` (row-major 3×3).
    pub fn jacobian(&self, q: &[f64; 3]) -> [f64; 9] {
        let mut out = [0.0; 9];
        for i in 0..3 {
            let (mut sx, mut sy) = (0.0, 0.0);
            for n in i..3 {
                let a: f64 = q[..=n].iter().sum();
                sx -= self.l[n] * a.sin();
                sy += self.l[n] * a.cos();
            }
            out[i] = sx;
            out[3 + i] = sy;
            out[6 + i] = 1.0;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn solve3(m: &[f64; 9], b: &[f64; 3]) -> [f64; 3] {
        let x = nalgebra::Matrix3::from_row_slice(m)
            .lu()
            .solve(&nalgebra::Vector3::from(*b))
            .expect("the inertia matrix is positive definite");
        [x[0], x[1], x[2]]
    }

    #[test]
    fn rapier_pulse_matches_j_m_inverse_tau() {
        let arm = PulseArm3::default();
        let q = [0.3, 0.9, -0.6];
        let tau = [0.2, -0.1, 0.05];
        let a = arm.pulse_response(&q, &tau, 2e-3).unwrap();
        let qdd = solve3(&arm.inertia(&q), &tau);
        let j = arm.jacobian(&q);
        let want: Vec<f64> = (0..3)
            .map(|r| (0..3).map(|c| j[r * 3 + c] * qdd[c]).sum())
            .collect();
        for k in 0..3 {
            // A 2 ms pulse from rest: the Coriolis terms are second order in the pulse width.
            assert!(
                (a[k] - want[k]).abs() < 0.02 * want[k].abs().max(0.1),
                "{a:?} vs {want:?}"
            );
        }
    }
}
