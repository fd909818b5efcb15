//! The soft arm as a [`Body`], so that any brain can drive it in the closed loop: three motors
//! set the pressures of the three muscle directions (shared by every segment, as in the paper's
//! M₁..M₃), and the 48 body sensors are the brain's input. A command y ∈ [−1, 1] maps linearly
//! onto [p_min, p_max]: p = p_mid + y (p_max − p_min)/2.
//!
//! The arm integrates one control period Δ per [`Body::step`] (with its own substeps), so the
//! scenario's `run.control_hz` must be 1/Δ.

use somalab_core::{
    Body, Channel, Error, Inspect, Inspection, ParamSpec, Params, Registry, Role, Scene, Shape,
    SimFailure, Value,
};

use super::{Mount, SoftArm, SoftArmConfig};

somalab_core::typed_params! {
    /// The body's parameters (defaults: [`SoftArmConfig::default`], the paper's arm).
    pub struct SoftArmBodyParams in "body" {
        segments: i64 = int(SoftArmConfig::default().segments as i64, 1, 8, "1"), "number of segments";
        payload: f64 = num(SoftArmConfig::default().payload, 0.0, 5.0, "kg"), "point mass at the tip plate (may change during a run)";
        tau_p: f64 = num(SoftArmConfig::default().tau_p, 1e-3, 10.0, "s"), "pressure time constant τ_p";
        p_min: f64 = num(SoftArmConfig::default().p_min, 0.0, 10.0, "bar"), "pressure at command −1";
        p_max: f64 = num(SoftArmConfig::default().p_max, 0.0, 10.0, "bar"), "pressure at command +1";
        heterogeneity: f64 = num(SoftArmConfig::default().heterogeneity, 0.0, 0.5, "1"), "relative spread of muscle gains, τ_p and spring stiffnesses";
        damping_bend: f64 = num(SoftArmConfig::default().damping_bend, 0.0, 1e3, "N·m·s/rad"), "bending damping";
        sensor_noise: f64 = num(SoftArmConfig::default().sensor_noise, 0.0, 10.0, "1"), "multiplier of the body sensors' noise and bias (0: noise-free)";
        mount: String = choice("hanging", &["hanging", "upright"]), "base on top (tip down) or at the bottom";
        control_dt: f64 = num(SoftArmConfig::default().control_dt, 1e-3, 1.0, "s"), "control period Δ the arm integrates per step; run.control_hz must be 1/Δ";
        substeps: i64 = int(SoftArmConfig::default().substeps as i64, 1, 100_000, "1"), "integrator substeps per control period";
        tare: bool = flag(false), "subtract the readings at rest (command 0) from every sensor reading";
    }
}

/// The parameters' registry (see [`SoftArmBodyParams`]).
pub fn registry() -> Registry {
    SoftArmBodyParams::registry()
}

/// The soft arm behind the [`Body`] trait.
pub struct SoftArmBody {
    arm: SoftArm,
    sensors: Vec<Channel>,
    motors: Vec<Channel>,
    probes: Vec<Channel>,
    /// Sensor values of the last control period (sensing draws noise, so it is done once).
    x: Vec<f64>,
    /// Readings at rest, subtracted from every reading when taring.
    offset: Vec<f64>,
    command: [f64; 3],
}

impl SoftArmBody {
    /// Builds the arm from resolved [`registry`] parameters; `seed` draws its heterogeneity and
    /// sensor noise.
    pub fn new(p: &Params, seed: u64) -> Result<Self, Error> {
        let p = &SoftArmBodyParams::from_params(p)?;
        let d = SoftArmConfig::default();
        let cfg = SoftArmConfig {
            segments: p.segments as usize,
            payload: p.payload,
            tau_p: p.tau_p,
            p_min: p.p_min,
            p_max: p.p_max,
            heterogeneity: p.heterogeneity,
            damping_bend: p.damping_bend,
            sensor_noise: p.sensor_noise,
            mount: if p.mount.as_str() == "upright" {
                Mount::Upright
            } else {
                Mount::Hanging
            },
            control_dt: p.control_dt,
            substeps: p.substeps as usize,
            seed,
            ..d
        };
        let mut arm = SoftArm::new(cfg)?;
        let sensors = arm
            .sensor_names()
            .into_iter()
            .map(|n| {
                let unit = if n.contains("pressure") {
                    "bar"
                } else if n.contains("acc") {
                    "g"
                } else if n.contains("gyro") {
                    "rad/s"
                } else {
                    "dm"
                };
                Channel::new(n, unit, (f64::NEG_INFINITY, f64::INFINITY))
            })
            .collect();
        let motors = (0..3)
            .map(|i| Channel::unit_range(format!("y{i}")))
            .collect();
        // The inner plates after the tip and the pressures, so that earlier columns keep their
        // places: they are what the arm draws itself from.
        let inner = (1..arm.config().segments).flat_map(|k| {
            ["x", "y", "z"].map(|c| {
                Channel::new(
                    format!("plate{k}_{c}"),
                    "m",
                    (f64::NEG_INFINITY, f64::INFINITY),
                )
            })
        });
        let probes = ["tip_x", "tip_y", "tip_z"]
            .iter()
            .map(|n| Channel::new(*n, "m", (f64::NEG_INFINITY, f64::INFINITY)))
            .chain((1..=3).map(|i| Channel::new(format!("p{i}"), "bar", (0.0, 10.0))))
            .chain(inner)
            .collect();
        let mut x = vec![0.0; arm.n_sensors()];
        arm.sense_into(&mut x);
        let offset = if p.tare {
            x.clone()
        } else {
            vec![0.0; x.len()]
        };
        let mid = 0.5 * (arm.config().p_min + arm.config().p_max);
        Ok(Self {
            arm,
            sensors,
            motors,
            probes,
            x,
            offset,
            command: [mid; 3],
        })
    }

    /// The arm itself, for protocols that need more than the trait.
    pub fn arm(&self) -> &SoftArm {
        &self.arm
    }
}

impl Inspect for SoftArmBody {
    fn inspectables(&self) -> Vec<&'static str> {
        vec!["q", "qdot", "pressures"]
    }

    fn inspect(&self, name: &str) -> Option<Inspection<'_>> {
        match name {
            "q" => Some(Inspection::Vector(self.arm.q())),
            "qdot" => Some(Inspection::Vector(self.arm.qd())),
            "pressures" => Some(Inspection::Vector(self.arm.pressures())),
            _ => None,
        }
    }
}

impl Body for SoftArmBody {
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
        for ((o, x), c) in out.iter_mut().zip(&self.x).zip(&self.offset) {
            *o = x - c;
        }
    }

    fn read_probes(&self, out: &mut [f64]) {
        let tip = self.arm.tip();
        out[..3].copy_from_slice(&[tip.x, tip.y, tip.z]);
        out[3..6].copy_from_slice(&self.command);
        let inner = self.arm.config().segments - 1;
        for (k, c) in self.arm.plate_centres().take(inner).enumerate() {
            out[6 + 3 * k..9 + 3 * k].copy_from_slice(&[c.x, c.y, c.z]);
        }
    }

    /// The segments as rods from the base through every end plate to the tip plate.
    fn scene(&self, probes: &[f64], out: &mut Scene) {
        out.clear();
        let n = self.arm.config().segments;
        if probes.len() != 6 + 3 * (n - 1) {
            return;
        }
        let mut points = vec![[0.0; 3]];
        points
            .extend((0..n - 1).map(|k| [probes[6 + 3 * k], probes[7 + 3 * k], probes[8 + 3 * k]]));
        points.push([probes[0], probes[1], probes[2]]);
        out.push(Shape::Slab {
            center: [0.0, 0.0, 0.0],
            half: [0.12, 0.12],
        });
        for w in points.windows(2) {
            out.push(Shape::Rod {
                a: w[0],
                b: w[1],
                radius: 0.03,
                role: Role::Link,
            });
        }
        for p in &points[1..] {
            out.push(Shape::Ball {
                center: *p,
                radius: 0.035,
                role: if p == &points[n] {
                    Role::Marker
                } else {
                    Role::Base
                },
            });
        }
    }

    fn set_motors(&mut self, commands: &[f64]) {
        let c = self.arm.config();
        let (mid, half) = (0.5 * (c.p_min + c.p_max), 0.5 * (c.p_max - c.p_min));
        for (k, y) in commands.iter().take(3).enumerate() {
            self.command[k] = mid + half * y.clamp(-1.0, 1.0);
        }
        self.arm.command(self.command);
    }

    fn check_control_period(&self, dt: f64) -> Result<(), Error> {
        let period = self.arm.config().control_dt;
        if (dt - period).abs() > 1e-9 * period {
            return Err(Error::BadValue {
                key: "run.control_hz".into(),
                value: format!("{}", 1.0 / dt),
                expected: format!(
                    "{} Hz: the soft arm integrates body.control_dt = {period} s per step (set \
                     both together)",
                    1.0 / period
                ),
            });
        }
        Ok(())
    }

    fn step(&mut self, dt: f64) -> Result<(), SimFailure> {
        let period = self.arm.config().control_dt;
        if (dt - period).abs() > 1e-9 * period {
            return Err(SimFailure {
                time: self.arm.time(),
                channel: "control period".into(),
                value: dt,
                reason: format!(
                    "the soft arm integrates body.control_dt = {period} s per step; set run.control_hz = {}",
                    1.0 / period
                ),
            });
        }
        self.arm.advance()?;
        self.arm.sense_into(&mut self.x);
        Ok(())
    }

    fn time(&self) -> f64 {
        self.arm.time()
    }

    fn push(&mut self, part: &str, force: [f64; 3], duration: f64) -> Result<(), Error> {
        if part != "tip" {
            return Err(Error::BadValue {
                key: "event.part".into(),
                value: format!("\"{part}\""),
                expected: "\"tip\" (the soft arm can be pushed at its tip)".into(),
            });
        }
        // The push acts within one control period: its impulse F·d is applied at once.
        self.arm.impulse(force.map(|f| f * duration))
    }

    fn live_params(&self) -> Vec<ParamSpec> {
        registry()
            .spec("payload")
            .map(|s| s.clone().with_value(Value::Num(self.arm.payload())))
            .into_iter()
            .collect()
    }

    fn parts(&self) -> Vec<(String, [f64; 3])> {
        let t = self.arm.tip();
        vec![("tip".to_string(), [t.x, t.y, t.z])]
    }

    fn set_param(&mut self, key: &str, value: &Value) -> Result<(), Error> {
        match (key, value) {
            ("payload", Value::Num(m)) => self.arm.set_payload(*m),
            _ => Err(Error::BadValue {
                key: format!("body.{key}"),
                value: value.to_string(),
                expected:
                    "payload (kg) — the soft arm's one parameter that may change during a run"
                        .into(),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    #[test]
    fn the_scene_chains_the_recorded_plates_from_the_base_to_the_tip() {
        let mut b = body();
        b.set_motors(&[1.0, -0.5, 0.0]);
        for _ in 0..20 {
            b.step(0.1).unwrap();
        }
        let mut probes = vec![0.0; b.probes().len()];
        b.read_probes(&mut probes);
        let mut scene = Scene::default();
        b.scene(&probes, &mut scene);
        let rods: Vec<([f64; 3], [f64; 3])> = scene
            .shapes
            .iter()
            .filter_map(|s| match s {
                Shape::Rod { a, b, .. } => Some((*a, *b)),
                _ => None,
            })
            .collect();
        let n = b.arm().config().segments;
        assert_eq!(rods.len(), n);
        // Each rod starts where the last ended, and the last one ends at the tip probe.
        for w in rods.windows(2) {
            assert_eq!(w[0].1, w[1].0);
        }
        let tip = b.arm().tip();
        assert_eq!(rods[n - 1].1, [tip.x, tip.y, tip.z]);
    }

    fn body() -> SoftArmBody {
        let p = registry().resolve(&BTreeMap::new()).unwrap();
        SoftArmBody::new(&p, 1).unwrap()
    }

    #[test]
    fn motors_set_the_pressures_of_the_three_directions() {
        let mut b = body();
        assert_eq!((b.sensors().len(), b.motors().len()), (48, 3));
        b.set_motors(&[1.0, -1.0, 0.0]);
        // τ_p = 0.3 s: after 3 s (10 τ_p) every pressure is at its command within 1e-3 bar.
        for _ in 0..30 {
            b.step(0.1).unwrap();
        }
        let mut probes = vec![0.0; b.probes().len()];
        b.read_probes(&mut probes);
        assert_eq!(&probes[3..6], &[3.0, 1.0, 2.0]);
        let p = b.arm().pressures();
        for s in 0..4 {
            for (i, want) in [3.0, 1.0, 2.0].iter().enumerate() {
                assert!(
                    (p[3 * s + i] - want).abs() < 1e-3,
                    "segment {s} muscle {i}: {}",
                    p[3 * s + i]
                );
            }
        }
        // An inflated muscle direction bends the arm away from the base axis.
        assert!(probes[0].hypot(probes[1]) > 0.01, "tip {probes:?}");
    }

    #[test]
    fn taring_subtracts_the_readings_at_rest() {
        let mut g = BTreeMap::new();
        g.insert("tare".to_string(), Value::Bool(true));
        g.insert("sensor_noise".to_string(), Value::Num(0.0));
        let p = registry().resolve(&g).unwrap();
        let tared = SoftArmBody::new(&p, 1).unwrap();
        let mut x = vec![0.0; 48];
        tared.read_sensors(&mut x);
        // Noise-free and untouched, the arm reads exactly its rest values: zero once tared.
        assert!(x.iter().all(|v| *v == 0.0), "{x:?}");
        g.insert("tare".to_string(), Value::Bool(false));
        let raw = SoftArmBody::new(&registry().resolve(&g).unwrap(), 1).unwrap();
        raw.read_sensors(&mut x);
        assert!(
            x.iter().any(|v| v.abs() > 0.1),
            "untared, the pressures read about 2 bar"
        );
    }

    #[test]
    fn a_wrong_control_period_is_a_named_failure() {
        let mut b = body();
        let e = b.step(0.01).unwrap_err();
        assert!(e.reason.contains("run.control_hz = 10"), "{e}");
    }
}
