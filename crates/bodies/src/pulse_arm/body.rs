//! The 3R pulse arm as a [`Body`]: three torque motors `τ_j = y_j · τ_max` (equal and opposite
//! on the two links a joint joins), six sensors (the joint angles `q_j/π` and rates
//! `q̇_j/ω_s`), the tip's task vector `(x, y, φ)` as probes. The arm moves in the horizontal
//! plane (no gravity) with viscous joint damping, simulated in rapier at a fixed physics step.

use std::f64::consts::PI;

use somalab_core::{
    Body, Channel, Error, Inspect, Inspection, Params, Registry, SimFailure, Value,
};

use super::PulseArm3;
use crate::backend::rapier::RapierChain;
use crate::backend::Physics;

somalab_core::typed_params! {
    /// The body's parameters (geometry defaults: [`PulseArm3::default`]).
    pub struct PulseArmParams in "body" {
        l1: f64 = num(PulseArm3::default().l[0], 0.01, 10.0, "m"), "shoulder link length";
        m1: f64 = num(PulseArm3::default().m[0], 1e-3, 100.0, "kg"), "point mass at the shoulder link's end";
        l2: f64 = num(PulseArm3::default().l[1], 0.01, 10.0, "m"), "elbow link length";
        m2: f64 = num(PulseArm3::default().m[1], 1e-3, 100.0, "kg"), "point mass at the elbow link's end";
        l3: f64 = num(PulseArm3::default().l[2], 0.01, 10.0, "m"), "wrist link length";
        m3: f64 = num(PulseArm3::default().m[2], 1e-3, 100.0, "kg"), "point mass at the wrist link's end (the tip)";
        torque_max: f64 = num(0.5, 0.0, 1e3, "N·m"), "joint torque at a command of ±1";
        damping: f64 = num(0.2, 0.0, 1e3, "N·m·s/rad"), "viscous damping of each joint";
        velocity_scale: f64 = num(5.0, 1e-3, 1e3, "rad/s"), "joint rate that reads as a sensor value of 1";
        physics_dt: f64 = num(1e-3, 1e-5, 0.01, "s"), "rapier step; a control period is a whole number of them";
        q1_deg: f64 = num(0.0, -180.0, 180.0, "deg"), "initial shoulder angle";
        q2_deg: f64 = num(60.0, -180.0, 180.0, "deg"), "initial elbow angle";
        q3_deg: f64 = num(-30.0, -180.0, 180.0, "deg"), "initial wrist angle";
    }
}

/// The parameters' registry (see [`PulseArmParams`]).
pub fn registry() -> Registry {
    PulseArmParams::registry()
}

/// The pulse arm behind the [`Body`] trait.
pub struct PulseArmBody {
    arm: PulseArm3,
    chain: RapierChain,
    physics_dt: f64,
    torque_max: f64,
    velocity_scale: f64,
    torque: [f64; 3],
    q: [f64; 3],
    qd: [f64; 3],
    push: Option<(usize, [f64; 3], f64)>,
    time: f64,
    sensors: Vec<Channel>,
    motors: Vec<Channel>,
    probes: Vec<Channel>,
}

impl PulseArmBody {
    /// Builds the arm at rest from resolved [`registry`] parameters (no randomness: `seed` is
    /// unused).
    pub fn new(p: &Params, _seed: u64) -> Result<Self, Error> {
        let p = &PulseArmParams::from_params(p)?;
        let arm = PulseArm3 {
            l: [p.l1, p.l2, p.l3],
            m: [p.m1, p.m2, p.m3],
        };
        let q = [
            p.q1_deg.to_radians(),
            p.q2_deg.to_radians(),
            p.q3_deg.to_radians(),
        ];
        let physics_dt = p.physics_dt;
        let chain = arm
            .chain_damped(&q, physics_dt, p.damping)
            .map_err(|reason| Error::Numerical {
                what: "building the pulse arm in rapier".into(),
                reason,
            })?;
        let wide = (f64::NEG_INFINITY, f64::INFINITY);
        let mut body = Self {
            arm,
            chain,
            physics_dt,
            torque_max: p.torque_max,
            velocity_scale: p.velocity_scale,
            torque: [0.0; 3],
            q,
            qd: [0.0; 3],
            push: None,
            time: 0.0,
            sensors: (0..6)
                .map(|k| Channel::new(format!("x{k}"), "1", wide))
                .collect(),
            motors: (0..3)
                .map(|k| Channel::unit_range(format!("y{k}")))
                .collect(),
            probes: vec![
                Channel::new("q1", "rad", wide),
                Channel::new("q2", "rad", wide),
                Channel::new("q3", "rad", wide),
                Channel::new("tip_x", "m", wide),
                Channel::new("tip_y", "m", wide),
                Channel::new("tip_phi", "rad", wide),
            ],
        };
        body.read_joints();
        Ok(body)
    }

    fn read_joints(&mut self) {
        for j in 0..3 {
            let (q, qd) = self.chain.joint_state(j + 1);
            self.q[j] = q;
            self.qd[j] = qd;
        }
    }

    fn tip(&self) -> [f64; 3] {
        let p = self.chain.point_world(3, [self.arm.l[2], 0.0, 0.0]);
        [p[0], p[1], self.q.iter().sum()]
    }
}

impl Inspect for PulseArmBody {
    fn inspectables(&self) -> Vec<&'static str> {
        vec!["q", "qd", "torque"]
    }

    fn inspect(&self, name: &str) -> Option<Inspection<'_>> {
        match name {
            "q" => Some(Inspection::Vector(&self.q)),
            "qd" => Some(Inspection::Vector(&self.qd)),
            "torque" => Some(Inspection::Vector(&self.torque)),
            _ => None,
        }
    }
}

impl Body for PulseArmBody {
    fn sensors(&self) -> &[Channel] {
        &self.sensors
    }

    fn motors(&self) -> &[Channel] {
        &self.motors
    }

    fn probes(&self) -> &[Channel] {
        &self.probes
    }

    fn read_sensors(&self, out: &mut [f64]) {
        for j in 0..3 {
            out[j] = self.q[j] / PI;
            out[3 + j] = self.qd[j] / self.velocity_scale;
        }
    }

    fn read_probes(&self, out: &mut [f64]) {
        let t = self.tip();
        out.copy_from_slice(&[self.q[0], self.q[1], self.q[2], t[0], t[1], t[2]]);
    }

    fn set_motors(&mut self, commands: &[f64]) {
        for (t, c) in self.torque.iter_mut().zip(commands) {
            *t = c.clamp(-1.0, 1.0) * self.torque_max;
        }
    }

    fn step(&mut self, dt: f64) -> Result<(), SimFailure> {
        let n = (dt / self.physics_dt).round().max(1.0) as usize;
        for _ in 0..n {
            self.chain.clear_forces();
            for j in 0..3 {
                self.chain.add_torque(j + 1, [0.0, 0.0, self.torque[j]]);
                self.chain.add_torque(j, [0.0, 0.0, -self.torque[j]]);
            }
            if let Some((link, force, until)) = self.push {
                if self.time < until {
                    let at = self
                        .chain
                        .point_world(link, [self.arm.l[link - 1], 0.0, 0.0]);
                    self.chain.add_force(link, at, force);
                } else {
                    self.push = None;
                }
            }
            self.chain.step();
            self.time += self.physics_dt;
        }
        self.read_joints();
        for j in 0..3 {
            for (name, v) in [("q", self.q[j]), ("qd", self.qd[j])] {
                if !v.is_finite() || v.abs() > 1e6 {
                    return Err(SimFailure {
                        time: self.time,
                        channel: format!("{name}{}", j + 1),
                        value: v,
                        reason: "the arm's joint state diverged; lower body.torque_max or \
                                 body.physics_dt"
                            .into(),
                    });
                }
            }
        }
        Ok(())
    }

    fn time(&self) -> f64 {
        self.time
    }

    fn push(&mut self, part: &str, force: [f64; 3], duration: f64) -> Result<(), Error> {
        let link = match part {
            "link1" => 1,
            "link2" => 2,
            "link3" | "tip" => 3,
            _ => {
                return Err(Error::BadValue {
                    key: "event.part".into(),
                    value: format!("\"{part}\""),
                    expected: "`link1`, `link2`, `link3` or `tip` (a force at the link's end)"
                        .into(),
                })
            }
        };
        self.push = Some((link, [force[0], force[1], 0.0], self.time + duration));
        Ok(())
    }

    fn set_param(&mut self, key: &str, value: &Value) -> Result<(), Error> {
        match (key, registry().check(key, value)?.1) {
            ("torque_max", Value::Num(t)) => {
                self.torque_max = t;
                Ok(())
            }
            ("velocity_scale", Value::Num(v)) => {
                self.velocity_scale = v;
                Ok(())
            }
            _ => Err(Error::BadValue {
                key: format!("body.{key}"),
                value: value.to_string(),
                expected: "a run-time change of torque_max or velocity_scale".into(),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn body(sets: &[(&str, f64)]) -> PulseArmBody {
        let mut g = BTreeMap::new();
        for (k, v) in sets {
            g.insert(k.to_string(), Value::Num(*v));
        }
        PulseArmBody::new(&registry().resolve(&g).unwrap(), 1).unwrap()
    }

    #[test]
    fn a_torque_accelerates_the_arm_as_its_inertia_says() {
        // From rest, undamped: q̈ = M(q)⁻¹ τ, so after a short time h the rates are h q̈
        // (the Coriolis terms are second order in h, 1e-3 of the result here).
        let mut b = body(&[("damping", 0.0), ("physics_dt", 2.5e-4)]);
        let q0 = b.q;
        b.set_motors(&[0.4, -0.2, 0.1]);
        let h = 0.01;
        b.step(h).unwrap();
        let tau = b.torque;
        let m = nalgebra::Matrix3::from_row_slice(&b.arm.inertia(&q0));
        let qdd = m.lu().solve(&nalgebra::Vector3::from(tau)).unwrap();
        for j in 0..3 {
            let want = qdd[j] * h;
            assert!(
                (b.qd[j] - want).abs() < 0.02 * want.abs().max(0.05),
                "joint {j}: q̇ {} vs {want}",
                b.qd[j]
            );
        }
    }

    #[test]
    fn damping_brings_a_pushed_arm_to_rest() {
        let mut b = body(&[]);
        b.push("tip", [0.0, 2.0, 0.0], 0.05).unwrap();
        for _ in 0..10 {
            b.step(0.01).unwrap();
        }
        let moving = b.qd.iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(
            moving > 0.05,
            "the push did not move the arm: {moving} rad/s"
        );
        for _ in 0..2000 {
            b.step(0.01).unwrap();
        }
        let left = b.qd.iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(
            left < 1e-3 * moving,
            "still moving at {left} rad/s after 20 s"
        );
        assert!(b.push("elbow", [0.0; 3], 1.0).is_err());
    }
}
