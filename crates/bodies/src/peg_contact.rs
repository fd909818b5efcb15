//! A quasi-static 2-D peg-in-hole contact model (Cervera et al. 1996, review §7.2; docs/model/som.md
//! §2.11) that yields the six wrench components a wrist force/torque sensor reads. The peg
//! (width 20 mm, wrist 100 mm above its tip) is pushed down with a random force; each contact
//! state has its own contact points and normals, and the contact forces balance the push with
//! Coulomb friction (coefficient μ, stick or slip drawn at random). Forces act in the x–z plane,
//! so `F_y`, `T_x` and `T_z` carry only sensor noise.

use somalab_core::Rng;

/// The contact states.
pub const STATES: &[&str] = &[
    "free",
    "surface",
    "edge_left",
    "edge_right",
    "two_point",
    "wall_left",
    "wall_right",
    "bottom",
];

/// Peg half width, m.
const HALF: f64 = 0.01;
/// Wrist height above the peg tip, m.
const WRIST: f64 = 0.1;

/// Noise and friction of the model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactModel {
    /// Coulomb friction coefficient.
    pub mu: f64,
    /// Force noise σ, N.
    pub force_noise: f64,
    /// Torque noise σ, N·m.
    pub torque_noise: f64,
}

impl Default for ContactModel {
    fn default() -> Self {
        Self {
            mu: 0.3,
            force_noise: 0.1,
            torque_noise: 0.002,
        }
    }
}

impl ContactModel {
    /// A wrench `(Fx, Fy, Fz, Tx, Ty, Tz)` for contact state `state` (index into [`STATES`]), or
    /// for the state "side obstacle" (index `STATES.len()`) that training never sees.
    pub fn wrench(&self, state: usize, rng: &mut Rng) -> [f64; 6] {
        let push = 5.0 + 10.0 * rng.uniform(); // N, downward
        let lateral = 2.0 * (rng.uniform() - 0.5); // N
        let slip = 2.0 * rng.uniform() - 1.0; // friction use in [−1, 1]
        let off = 0.004 * (rng.uniform() - 0.5); // contact offset, m
                                                 // (point x, point z, normal x, normal z, magnitude) of each contact, tip at the origin.
        let contacts: Vec<(f64, f64, f64, f64, f64)> = match state {
            0 => vec![],
            1 => vec![(off, 0.0, 0.0, 1.0, push)],
            2 => vec![(
                -HALF,
                0.0,
                std::f64::consts::FRAC_1_SQRT_2,
                std::f64::consts::FRAC_1_SQRT_2,
                push * std::f64::consts::SQRT_2,
            )],
            3 => vec![(
                HALF,
                0.0,
                -std::f64::consts::FRAC_1_SQRT_2,
                std::f64::consts::FRAC_1_SQRT_2,
                push * std::f64::consts::SQRT_2,
            )],
            4 => {
                let jam = 10.0 + 20.0 * rng.uniform();
                vec![
                    (-HALF, 0.0, 1.0, 0.0, jam),
                    (HALF, 0.02, -1.0, 0.0, jam),
                    (0.0, 0.0, 0.0, 1.0, 0.2 * push),
                ]
            }
            5 => vec![
                (-HALF, 0.01 + off, 1.0, 0.0, 1.0 + lateral.abs() * 2.0),
                (0.0, 0.0, 0.0, 1.0, 0.1 * push),
            ],
            6 => vec![
                (HALF, 0.01 + off, -1.0, 0.0, 1.0 + lateral.abs() * 2.0),
                (0.0, 0.0, 0.0, 1.0, 0.1 * push),
            ],
            7 => vec![(off, 0.0, 0.0, 1.0, push)],
            // Unknown: an obstacle hit from the side, pushing the peg's flank towards −x.
            _ => vec![
                (HALF, 0.05, -1.0, 0.0, push),
                (0.0, 0.0, 0.0, 1.0, 0.3 * push),
            ],
        };
        let (mut fx, mut fz, mut ty) = (0.0, 0.0, 0.0);
        for (px, pz, nx, nz, n) in contacts {
            // Friction along the tangent (−nz, nx), a share `slip` of μN.
            let (tx, tz) = (-nz, nx);
            let f = [
                n * nx + self.mu * slip * n * tx,
                n * nz + self.mu * slip * n * tz,
            ];
            fx += f[0];
            fz += f[1];
            // Torque about the wrist (at height WRIST above the tip): r × f, y component.
            let (rx, rz) = (px, pz - WRIST);
            ty += rz * f[0] - rx * f[1];
        }
        // The bottom of the hole differs from the surface by where the wrist stands: inside the
        // hole the peg presses with the full push and no lateral slide (stiff walls), so its
        // lateral force is near zero; on the surface it slides with the lateral push.
        if state == 1 {
            fx += lateral;
            ty += -WRIST * lateral;
        }
        let n = |s: f64, rng: &mut Rng| s * rng.normal();
        [
            fx + n(self.force_noise, rng),
            n(self.force_noise, rng),
            fz + n(self.force_noise, rng),
            n(self.torque_noise, rng),
            ty + n(self.torque_noise, rng),
            n(self.torque_noise, rng),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrenches_follow_the_contact_geometry() {
        let model = ContactModel {
            mu: 0.3,
            force_noise: 0.0,
            torque_noise: 0.0,
        };
        let mut rng = Rng::new(1);
        for _ in 0..50 {
            let free = model.wrench(0, &mut rng);
            assert!(free.iter().all(|v| *v == 0.0));
            // Resting on the surface or the bottom: the normal force carries the 5–15 N push.
            let bottom = model.wrench(7, &mut rng);
            assert!(
                (5.0 * 0.999..=15.0 * 1.001).contains(&bottom[2]),
                "{bottom:?}"
            );
            // The left edge pushes the peg towards +x, the right edge towards −x (μ < 1).
            assert!(model.wrench(2, &mut rng)[0] > 0.0);
            assert!(model.wrench(3, &mut rng)[0] < 0.0);
            // Jamming: the two wall forces cancel in x but leave a torque.
            let jam = model.wrench(4, &mut rng);
            assert!(jam[4].abs() > 0.1, "{jam:?}");
        }
    }
}
