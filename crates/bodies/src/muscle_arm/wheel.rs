//! The crank wheel (docs/model/muscle-arm.md §4.3): a 1-DOF rotor with inertia, viscous and Coulomb axle
//! friction, an optional axle torque and an optional guiding hand, its crank pin joined to the
//! arm's tip by a stiff spring (the spec's "loose" connection), integrated with the arm's
//! substeps.

use crate::backend::V3;
use crate::backend::{LinkId, Physics};

/// A crank wheel (docs/model/muscle-arm.md §4.3) joined to the tip through a stiff spring: a 1-DOF
/// rotor with viscous and Coulomb axle friction, integrated with the arm's substeps.
#[derive(Debug, Clone, Copy)]
pub struct Wheel {
    /// Wheel in the sagittal x–z plane (axle along y); else frontal, in the y–z plane.
    pub parallel: bool,
    /// Inertia about the axle, kg·m².
    pub inertia: f64,
    /// Crank radius r_c, m.
    pub radius: f64,
    /// Viscous axle friction, N·m·s/rad.
    pub friction: f64,
    /// Coulomb axle friction, N·m (smoothed over 0.05 rad/s).
    pub coulomb: f64,
    /// Crank spring rate, N/m.
    pub stiffness: f64,
    /// Crank spring damping, N·s/m.
    pub damping: f64,
    /// External axle torque, N·m.
    pub torque: f64,
    /// The speed a guiding hand turns the wheel towards, rad/s.
    pub guide_speed: f64,
    /// The guiding hand's gain, N·m·s/rad: it adds `guide_gain (guide_speed − speed)` to the
    /// axle torque; 0 lets go.
    pub guide_gain: f64,
    /// Crank angle (unwrapped), rad.
    pub angle: f64,
    /// Crank speed, rad/s.
    pub speed: f64,
    /// Axle position, fixed where the pin sits r_c below it at the first step.
    pub axle: Option<[f64; 3]>,
}

impl Wheel {
    /// The wheel plane: u points from the axle to the pin at angle 0 (down), v a quarter turn on.
    fn plane(&self) -> ([f64; 3], [f64; 3]) {
        let u = [0.0, 0.0, -1.0];
        let v = if self.parallel {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        (u, v)
    }

    /// Joins the pin to the tip (`tip_local` on link `fore`) by the crank spring for the next
    /// physics step, and advances the rotor by `h` seconds under the spring's reaction, the
    /// axle torque and its friction.
    pub fn apply(&mut self, physics: &mut dyn Physics, fore: LinkId, tip_local: V3, h: f64) {
        let tip = physics.point_world(fore, tip_local);
        let vt = physics.point_velocity(fore, tip_local);
        // At angle 0 the pin is at the tip's start position and the axle r_c above it.
        let axle = *self
            .axle
            .get_or_insert([tip[0], tip[1], tip[2] + self.radius]);
        let (u, v) = self.plane();
        let (c, sn) = (self.angle.cos(), self.angle.sin());
        let pin = [0, 1, 2].map(|k| axle[k] + self.radius * (c * u[k] + sn * v[k]));
        let pin_v = [0, 1, 2].map(|k| self.radius * self.speed * (-sn * u[k] + c * v[k]));
        let f = [0, 1, 2]
            .map(|k| self.stiffness * (pin[k] - tip[k]) + self.damping * (pin_v[k] - vt[k]));
        physics.add_force(fore, tip, f);
        // The reaction −f acts on the pin: torque about the axle (u × v).
        let r = [0, 1, 2].map(|k| pin[k] - axle[k]);
        let axis = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let rxf = [
            r[1] * -f[2] - r[2] * -f[1],
            r[2] * -f[0] - r[0] * -f[2],
            r[0] * -f[1] - r[1] * -f[0],
        ];
        let tau = rxf[0] * axis[0] + rxf[1] * axis[1] + rxf[2] * axis[2] + self.torque
            - self.friction * self.speed
            - self.coulomb * (self.speed / 0.05).tanh();
        if self.guide_gain > 0.0 {
            // The hand's pull towards its speed, implicit in the speed so that any gain is
            // stable: I (ω' − ω)/h = τ + g (ω* − ω').
            let (g, i) = (self.guide_gain, self.inertia);
            self.speed = (self.speed + h / i * (tau + g * self.guide_speed)) / (1.0 + h * g / i);
        } else {
            self.speed += tau / self.inertia * h;
        }
        self.angle += self.speed * h;
    }
}
