//! The developmental arm as a [`Body`], so that any brain can drive it in the closed loop. Two
//! motors are the joint drives M₁, M₂ ∈ [−1, 1] of the paper's motor model (joint speed
//! Mᵢ · speed, stopped at 0 and at the joint limit); two sensors are the joint angles scaled to
//! [−1, 1] (x = 2q/limit − 1), the encoders of the paper, and with `touch_sensor` a third, the
//! fingertip's touch (1 while an object is under the probe). The probe at the fingertip and any
//! object on the table are recorded as probes. Distances are table units (1 unit = 1 cm).

use std::f64::consts::FRAC_PI_2;

use somalab_core::{
    Body, Channel, Error, Inspect, Inspection, Params, Registry, Role, Scene, Shape, SimFailure,
};

use super::{DevArm, DevArmConfig, TablePhysics};

somalab_core::typed_params! {
    /// The body's parameters (defaults: [`DevArmConfig::default`], the paper's arm).
    pub struct DevArmBodyParams in "body" {
        l1: f64 = num(DevArmConfig::default().l1, 1.0, 1e3, "cm"), "upper-arm length";
        l2: f64 = num(DevArmConfig::default().l2, 1.0, 1e3, "cm"), "forearm length";
        limit_deg: f64 = num(DevArmConfig::default().limit.to_degrees(), 1.0, 180.0, "deg"), "upper joint limit of both joints (the lower one is 0)";
        speed_deg: f64 = num(DevArmConfig::default().speed.to_degrees(), 1.0, 3600.0, "deg/s"), "joint speed at a drive of ±1";
        physics: String = choice("rapier", &["rapier", "geometric"]), "table and objects: rapier rigid bodies, or geometry only";
        object: String = choice("none", &["none", "low", "tall"]), "one cylinder in front of the arm (at q = 45°, 45°): low ones pass under the arm, tall ones are pushed";
        touch_sensor: bool = flag(false), "a third sensor, the fingertip's touch: 1 while an object is under the probe, else 0";
    }
}

/// The parameters' registry (see [`DevArmBodyParams`]).
pub fn registry() -> Registry {
    DevArmBodyParams::registry()
}

/// The developmental arm behind the [`Body`] trait.
pub struct DevArmBody {
    arm: DevArm,
    sensors: Vec<Channel>,
    motors: Vec<Channel>,
    probes: Vec<Channel>,
    drive: [f64; 2],
}

impl DevArmBody {
    /// Builds the arm from resolved [`registry`] parameters (the arm has no randomness: `seed`
    /// is unused).
    pub fn new(p: &Params, _seed: u64) -> Result<Self, Error> {
        let p = &DevArmBodyParams::from_params(p)?;
        let cfg = DevArmConfig {
            l1: p.l1,
            l2: p.l2,
            limit: p.limit_deg.to_radians(),
            speed: p.speed_deg.to_radians(),
            physics: if p.physics.as_str() == "geometric" {
                TablePhysics::Geometric
            } else {
                TablePhysics::Rapier
            },
            ..DevArmConfig::default()
        };
        let mut arm = DevArm::new(cfg)?;
        match p.object.as_str() {
            "low" => {
                arm.place([45.0, 45.0], 2.0, 0.5 * arm.cfg.gap)?;
            }
            "tall" => {
                arm.place([45.0, 45.0], 2.0, 3.0 * arm.cfg.gap)?;
            }
            _ => {}
        }
        let wide = (f64::NEG_INFINITY, f64::INFINITY);
        let mut sensors = vec![Channel::unit_range("x0"), Channel::unit_range("x1")];
        if p.touch_sensor {
            sensors.push(Channel::new("touch", "1", (0.0, 1.0)));
        }
        Ok(Self {
            sensors,
            motors: vec![Channel::unit_range("y0"), Channel::unit_range("y1")],
            probes: vec![
                Channel::new("q1", "rad", (0.0, FRAC_PI_2 * 2.0)),
                Channel::new("q2", "rad", (0.0, FRAC_PI_2 * 2.0)),
                Channel::new("hand_x", "cm", wide),
                Channel::new("hand_y", "cm", wide),
                Channel::new("under_probe", "1", (-1.0, 1e3)),
                Channel::new("object_x", "cm", wide),
                Channel::new("object_y", "cm", wide),
            ],
            arm,
            drive: [0.0; 2],
        })
    }
}

impl Inspect for DevArmBody {
    fn inspectables(&self) -> Vec<&'static str> {
        vec!["q"]
    }

    fn inspect(&self, name: &str) -> Option<Inspection<'_>> {
        match name {
            "q" => Some(Inspection::Vector(&self.arm.q)),
            _ => None,
        }
    }
}

impl Body for DevArmBody {
    fn sensors(&self) -> &[Channel] {
        &self.sensors
    }

    /// The planar arm 1 cm above its table (table units are cm; the scene is in metres), from
    /// the recorded joint angles and hand, with the first object where it was recorded.
    fn scene(&self, probes: &[f64], out: &mut Scene) {
        out.clear();
        if probes.len() != self.probes.len() {
            return;
        }
        let cm = 0.01;
        let cfg = &self.arm.cfg;
        let z = cfg.gap * cm;
        let t1 = std::f64::consts::PI - probes[0];
        let elbow = [cfg.l1 * t1.cos() * cm, cfg.l1 * t1.sin() * cm, z];
        let hand = [probes[2] * cm, probes[3] * cm, z];
        let reach = (cfg.l1 + cfg.l2) * cm;
        out.push(Shape::Slab {
            center: [0.0, 0.5 * reach, 0.0],
            half: [1.05 * reach, 0.55 * reach],
        });
        out.push(Shape::Ball {
            center: [0.0, 0.0, z],
            radius: 0.015,
            role: Role::Base,
        });
        out.push(Shape::Rod {
            a: [0.0, 0.0, z],
            b: elbow,
            radius: 0.008,
            role: Role::Link,
        });
        out.push(Shape::Rod {
            a: elbow,
            b: hand,
            radius: 0.007,
            role: Role::Link,
        });
        out.push(Shape::Ball {
            center: hand,
            radius: (cfg.probe_radius * cm).max(0.006),
            role: Role::Marker,
        });
        if let (Some(o), true) = (self.arm.objects.first(), probes[5].is_finite()) {
            let (x, y) = (probes[5] * cm, probes[6] * cm);
            out.push(Shape::Rod {
                a: [x, y, 0.0],
                b: [x, y, o.height * cm],
                radius: o.radius * cm,
                role: Role::Object,
            });
        }
    }

    fn motors(&self) -> &[Channel] {
        &self.motors
    }

    fn probes(&self) -> &[Channel] {
        &self.probes
    }

    fn read_sensors(&self, out: &mut [f64]) {
        let lim = self.arm.cfg.limit;
        for k in 0..2 {
            out[k] = 2.0 * self.arm.q[k] / lim - 1.0;
        }
        if let Some(touch) = out.get_mut(2) {
            *touch = f64::from(u8::from(self.arm.under_probe().is_some()));
        }
    }

    fn read_probes(&self, out: &mut [f64]) {
        let h = self.arm.hand();
        let (ox, oy) = self
            .arm
            .objects
            .first()
            .filter(|o| o.on_table)
            .map_or((f64::NAN, f64::NAN), |o| (o.centre[0], o.centre[1]));
        let under = self.arm.under_probe().map_or(-1.0, |i| i as f64);
        out.copy_from_slice(&[self.arm.q[0], self.arm.q[1], h[0], h[1], under, ox, oy]);
    }

    fn set_motors(&mut self, commands: &[f64]) {
        self.drive = [commands[0], commands[1]];
    }

    fn step(&mut self, dt: f64) -> Result<(), SimFailure> {
        // The arm's own integration step is fixed; a control period is a whole number of them.
        let n = (dt / self.arm.cfg.dt).round().max(1.0) as usize;
        for _ in 0..n {
            self.arm.step(self.drive, false);
        }
        Ok(())
    }

    fn time(&self) -> f64 {
        self.arm.time
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    #[test]
    fn the_scene_puts_the_hand_at_the_recorded_hand_in_metres() {
        let p = registry().resolve(&BTreeMap::new()).unwrap();
        let mut b = DevArmBody::new(&p, 1).unwrap();
        b.set_motors(&[1.0, 0.6]);
        for _ in 0..70 {
            b.step(0.01).unwrap();
        }
        let mut probes = vec![0.0; b.probes().len()];
        b.read_probes(&mut probes);
        let mut scene = Scene::default();
        b.scene(&probes, &mut scene);
        let rods: Vec<([f64; 3], [f64; 3])> = scene
            .shapes
            .iter()
            .filter_map(|s| match s {
                Shape::Rod {
                    a,
                    b,
                    role: Role::Link,
                    ..
                } => Some((*a, *b)),
                _ => None,
            })
            .collect();
        // Two links of 20 cm each, the forearm ending at the hand.
        assert_eq!(rods.len(), 2);
        let len =
            |(a, b): ([f64; 3], [f64; 3])| ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        assert!((len(rods[0]) - 0.2).abs() < 1e-12 && (len(rods[1]) - 0.2).abs() < 1e-12);
        let hand = b.arm.hand();
        assert!(
            (rods[1].1[0] - 0.01 * hand[0]).abs() < 1e-15
                && (rods[1].1[1] - 0.01 * hand[1]).abs() < 1e-15
        );
    }

    #[test]
    fn a_drive_moves_the_joints_at_its_speed_until_the_stop() {
        let p = registry().resolve(&BTreeMap::new()).unwrap();
        let mut b = DevArmBody::new(&p, 1).unwrap();
        let mut x = [0.0; 2];
        b.read_sensors(&mut x);
        assert_eq!(x, [-1.0, -1.0], "rest posture q = 0");
        b.set_motors(&[1.0, 0.5]);
        // 45°/s: after 1 s joint 1 is at 45° (x = 0), joint 2 at 22.5° (x = −0.5).
        for _ in 0..100 {
            b.step(0.01).unwrap();
        }
        b.read_sensors(&mut x);
        assert!(
            (x[0] - 0.0).abs() < 1e-9 && (x[1] + 0.5).abs() < 1e-9,
            "{x:?}"
        );
        for _ in 0..200 {
            b.step(0.01).unwrap();
        }
        b.read_sensors(&mut x);
        assert!(
            (x[0] - 1.0).abs() < 1e-12,
            "joint 1 stops at its limit: {x:?}"
        );
    }
}
