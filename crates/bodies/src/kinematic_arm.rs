//! The analytic kinematic chains of [`crate::kinematics`] (planar 2R and 3R, SCARA, PUMA 560
//! wrist) as a [`Body`]: each joint is a first-order position servo `q̇ = (q_c − q)/τ_s`
//! towards the commanded value `q_c = lo + (y + 1)(hi − lo)/2` of its range, integrated exactly
//! (`q ← q_c + (q − q_c) e^{−Δt/τ_s}`), so a command of −1 … 1 spans the joint box of the map
//! experiments (docs/som.md). Sensors are the joint values scaled to [−1, 1] over the same box,
//! and with `tool_sensors` the tool point (what a camera sees of the hand); the tool point is
//! recorded as probes too.

use somalab_core::{
    Body, Channel, Error, Inspect, Inspection, Params, Registry, SimFailure, Value,
};

use crate::kinematics::Chain;

/// The chains a scenario can name.
pub const CHAINS: &[&str] = &["planar_2r", "planar_3r", "scara", "puma560_wrist"];

somalab_core::typed_params! {
    /// The body's parameters.
    pub struct KinematicArmParams in "body" {
        chain: String = choice("planar_2r", CHAINS), "the kinematic chain (docs/som.md): planar 2R or 3R, SCARA, or the PUMA 560's first three joints";
        servo_tau: f64 = num(0.1, 1e-4, 100.0, "s"), "time constant τ_s of every joint's position servo";
        start: f64 = num(0.0, -1.0, 1.0, "1"), "initial posture, in command units (0: the middle of every joint range)";
        tool_sensors: bool = flag(false), "three more sensors after the joints: the tool point (x, y, z) in m, as a calibrated camera sees it";
    }
}

/// The parameters' registry (see [`KinematicArmParams`]).
pub fn registry() -> Registry {
    KinematicArmParams::registry()
}

/// A kinematic chain with position-servoed joints behind the [`Body`] trait.
pub struct KinematicArmBody {
    chain: Chain,
    tau: f64,
    q: Vec<f64>,
    command: Vec<f64>,
    time: f64,
    sensors: Vec<Channel>,
    motors: Vec<Channel>,
    probes: Vec<Channel>,
}

fn chain_named(name: &str) -> Chain {
    match name {
        "planar_3r" => Chain::planar_3r(),
        "scara" => Chain::scara(),
        "puma560_wrist" => Chain::puma560_wrist(),
        _ => Chain::planar_2r(),
    }
}

impl KinematicArmBody {
    /// Builds the chain from resolved [`registry`] parameters (no randomness: `seed` is unused).
    pub fn new(p: &Params, _seed: u64) -> Result<Self, Error> {
        let p = &KinematicArmParams::from_params(p)?;
        let chain = chain_named(p.chain.as_str());
        let n = chain.dof();
        let start = p.start;
        let mut body = Self {
            tau: p.servo_tau,
            q: vec![0.0; n],
            command: vec![start; n],
            time: 0.0,
            sensors: (0..n)
                .map(|k| Channel::unit_range(format!("x{k}")))
                .chain(
                    p.tool_sensors
                        .then(|| {
                            (n..n + 3).map(|k| Channel::new(format!("x{k}"), "m", (-10.0, 10.0)))
                        })
                        .into_iter()
                        .flatten(),
                )
                .collect(),
            motors: (0..n)
                .map(|k| Channel::unit_range(format!("y{k}")))
                .collect(),
            probes: ["tool_x", "tool_y", "tool_z"]
                .iter()
                .map(|s| Channel::new(*s, "m", (f64::NEG_INFINITY, f64::INFINITY)))
                .collect(),
            chain,
        };
        for j in 0..n {
            body.q[j] = body.commanded(j);
        }
        Ok(body)
    }

    /// The joint value the command of joint `j` asks for.
    fn commanded(&self, j: usize) -> f64 {
        let [lo, hi] = self.chain.limits[j];
        lo + (self.command[j] + 1.0) * 0.5 * (hi - lo)
    }
}

impl Inspect for KinematicArmBody {
    fn inspectables(&self) -> Vec<&'static str> {
        vec!["q"]
    }

    fn inspect(&self, name: &str) -> Option<Inspection<'_>> {
        match name {
            "q" => Some(Inspection::Vector(&self.q)),
            _ => None,
        }
    }
}

impl Body for KinematicArmBody {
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
        let n = self.q.len();
        for (j, o) in out[..n].iter_mut().enumerate() {
            let [lo, hi] = self.chain.limits[j];
            *o = 2.0 * (self.q[j] - lo) / (hi - lo) - 1.0;
        }
        if out.len() > n {
            out[n..n + 3].copy_from_slice(&self.chain.position(&self.q));
        }
    }

    fn read_probes(&self, out: &mut [f64]) {
        out.copy_from_slice(&self.chain.position(&self.q));
    }

    fn set_motors(&mut self, commands: &[f64]) {
        for (c, y) in self.command.iter_mut().zip(commands) {
            *c = y.clamp(-1.0, 1.0);
        }
    }

    fn step(&mut self, dt: f64) -> Result<(), SimFailure> {
        let decay = (-dt / self.tau).exp();
        for j in 0..self.q.len() {
            let target = self.commanded(j);
            self.q[j] = target + (self.q[j] - target) * decay;
        }
        self.time += dt;
        Ok(())
    }

    fn time(&self) -> f64 {
        self.time
    }

    fn set_param(&mut self, key: &str, value: &Value) -> Result<(), Error> {
        match (key, registry().check(key, value)?.1) {
            ("servo_tau", Value::Num(t)) => {
                self.tau = t;
                Ok(())
            }
            _ => Err(Error::BadValue {
                key: format!("body.{key}"),
                value: value.to_string(),
                expected: "a run-time change of servo_tau".into(),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn body(chain: &str) -> KinematicArmBody {
        let mut g = BTreeMap::new();
        g.insert("chain".to_string(), Value::Text(chain.into()));
        KinematicArmBody::new(&registry().resolve(&g).unwrap(), 1).unwrap()
    }

    #[test]
    fn a_step_command_is_followed_with_the_servo_time_constant() {
        for chain in CHAINS {
            let mut b = body(chain);
            let n = b.sensors().len();
            let mut x = vec![0.0; n];
            b.read_sensors(&mut x);
            assert!(
                x.iter().all(|v| v.abs() < 1e-12),
                "{chain} starts mid-range: {x:?}"
            );
            b.set_motors(&vec![1.0; n]);
            // After one time constant the first-order servo has covered 1 − 1/e of the way.
            for _ in 0..10 {
                b.step(0.01).unwrap();
            }
            b.read_sensors(&mut x);
            let want = 1.0 - (-1.0f64).exp();
            assert!(x.iter().all(|v| (v - want).abs() < 1e-12), "{chain}: {x:?}");
        }
    }

    #[test]
    fn the_probes_are_the_chain_s_tool_point() {
        let mut b = body("planar_2r");
        b.set_motors(&[0.3, -0.5]);
        for _ in 0..500 {
            b.step(0.01).unwrap();
        }
        let mut tool = [0.0; 3];
        b.read_probes(&mut tool);
        let (q1, q2) = (b.q[0], b.q[1]);
        let want = [
            q1.cos() + 0.8 * (q1 + q2).cos(),
            q1.sin() + 0.8 * (q1 + q2).sin(),
        ];
        assert!((tool[0] - want[0]).abs() < 1e-12 && (tool[1] - want[1]).abs() < 1e-12);
    }
}
