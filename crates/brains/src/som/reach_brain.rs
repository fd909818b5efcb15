//! Visuomotor reaching with a local linear map as a [`Brain`] (Ritter, Martinetz & Schulten;
//! docs/model/som.md §2.6b, the rule of [`super::llm::visuomotor_trial`]), run tick by tick on a
//! body whose last `retina` sensors report where the hand is seen and whose motors set the
//! joint posture (e.g. `kinematic_arm` with `tool_sensors`).
//!
//! Each trial has three moves, each held for `settle` seconds while the body follows:
//! 1. *babble*: a random posture `θ_b ∈ [−babble, babble]^m`; the hand seen there is the
//!    trial's target `u` (so every target is reachable, and no model of the body is needed);
//! 2. *coarse*: `θ0 = θ_s + A_s (u − w_s)`, the hand is seen at `v0`;
//! 3. *fine*: `θ1 = θ0 + A_s (u − v0)`, seen at `v1`; then the map learns from the trial.
//!
//! The input centres start at the first targets seen (one per node), the outputs at random
//! postures and the Jacobians at random, as in the `som-servo` tasks. Rates follow the
//! exponential schedules over `trials` trials. A trial's steps allocate small vectors.

use std::collections::BTreeMap;

use somalab_core::snapshot::Array;
use somalab_core::{Brain, Error, Inspect, Inspection, Params, Registry, Rng, Snapshot, Value};

use super::lattice::{Lattice, Topology};
use super::llm::{Llm, LlmConfig, Reach};
use super::schedule::Schedule;

somalab_core::typed_params! {
    /// The parameters of `[brain] kind = "llm_reach"`.
    pub struct LlmReachParams in "brain" {
        retina: i64 = int(2, 1, 3, "1"), "the last this many sensors are where the hand is seen";
        side: i64 = int(6, 1, 100, "1"), "the map is side × side nodes";
        trials: i64 = int(600, 1, 10_000_000, "1"), "trials over which the rates anneal (learning goes on at the end rates after)";
        settle: f64 = num(1.0, 1e-3, 100.0, "s"), "how long each move is held before the hand is seen";
        babble: f64 = num(0.8, 0.0, 1.0, "1"), "random postures for the targets lie in [−babble, babble] per motor";
        max_correction: f64 = num(0.5, 0.0, 2.0, "1"), "clip of each motor's fine correction";
        min_dv: f64 = num(1e-4, 0.0, 1e3, "sensor units"), "the Jacobian learns only from hand moves at least this long (above the camera noise)";
        learning: bool = flag(true), "learning on at the start";
    }
}

/// The parameters' registry (see [`LlmReachParams`]).
pub fn registry() -> Registry {
    LlmReachParams::registry()
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Move {
    Babble,
    Coarse,
    Fine,
}

/// The reaching map behind the [`Brain`] trait.
pub struct LlmReachBrain {
    llm: Llm,
    n_sensors: usize,
    n_motors: usize,
    retina: usize,
    settle: usize,
    babble: f64,
    max_correction: f64,
    min_dv: f64,
    trials: usize,
    rng: Rng,
    step: Move,
    held: usize,
    posture: Vec<f64>,
    target: Vec<f64>,
    reach: Option<Reach>,
    trial: usize,
    seeded: usize,
    errors: [f64; 2],
    learning: bool,
}

impl LlmReachBrain {
    /// A fresh map for `n_sensors` sensors and `n_motors` motors at control period `dt`.
    pub fn new(
        p: &Params,
        n_sensors: usize,
        n_motors: usize,
        dt: f64,
        seed: u64,
    ) -> Result<Self, Error> {
        let raw = p;
        let p = &LlmReachParams::from_params(raw)?;
        let retina = p.retina as usize;
        if n_sensors < retina || n_motors == 0 {
            return Err(Error::Shape {
                what: format!(
                    "sensors of a reaching map (brain.retina = {retina} of them see the hand)"
                ),
                expected: retina,
                found: n_sensors,
            });
        }
        let side = p.side as usize;
        let nodes = side * side;
        let cfg = LlmConfig {
            dim_in: retina,
            dim_out: n_motors,
            epsilon: (1.0, Schedule::Exponential { end: 0.005 }),
            epsilon_out: (0.9, Schedule::Exponential { end: 0.3 }),
            sigma: (side as f64 / 2.5, Schedule::Exponential { end: 0.5 }),
            delta: 1e-6,
        };
        let mut rng = Rng::derive(seed, 401);
        let mut llm = Llm::new(
            cfg,
            Lattice::new(side, side, Topology::Rectangular, false)?,
            vec![0.0; nodes * retina],
        );
        let w_out: Vec<f64> = (0..nodes * n_motors)
            .map(|_| 0.5 * (2.0 * rng.uniform() - 1.0))
            .collect();
        let a: Vec<f64> = (0..nodes * n_motors * retina)
            .map(|_| rng.uniform() - 0.5)
            .collect();
        llm.set_outputs(&w_out, &a);
        Ok(Self {
            llm,
            n_sensors,
            n_motors,
            retina,
            settle: (p.settle / dt).round().max(1.0) as usize,
            babble: p.babble,
            max_correction: p.max_correction,
            min_dv: p.min_dv,
            trials: p.trials as usize,
            rng,
            step: Move::Babble,
            held: 0,
            posture: vec![0.0; n_motors],
            target: vec![0.0; retina],
            reach: None,
            trial: 0,
            seeded: 0,
            errors: [f64::NAN; 2],
            learning: p.learning,
        })
    }

    fn babble_posture(&mut self) {
        for v in self.posture.iter_mut() {
            *v = self.babble * (2.0 * self.rng.uniform() - 1.0);
        }
    }

    /// Ends the move just held, with the hand seen at `seen`, and starts the next.
    fn advance(&mut self, seen: &[f64]) {
        match self.step {
            Move::Babble => {
                self.target.copy_from_slice(seen);
                let nodes = self.llm.len();
                if self.seeded < nodes {
                    self.llm.set_input_centre(self.seeded, seen);
                    self.seeded += 1;
                }
                let reach = Reach::coarse(&self.llm, seen);
                self.posture.copy_from_slice(&reach.theta0);
                self.reach = Some(reach);
                self.step = Move::Coarse;
            }
            Move::Coarse => {
                if let Some(r) = self.reach.as_mut() {
                    r.fine(&self.llm, seen.to_vec(), self.max_correction);
                    self.posture.copy_from_slice(&r.theta1);
                }
                self.step = Move::Fine;
            }
            Move::Fine => {
                if let Some(r) = self.reach.take() {
                    let t = self.trial.min(self.trials) as f64;
                    let (e0, e1) = if self.learning {
                        r.learn(&mut self.llm, seen, t, self.trials as f64, self.min_dv)
                    } else {
                        r.errors(seen)
                    };
                    self.errors = [e0, e1];
                }
                self.trial += 1;
                self.babble_posture();
                self.step = Move::Babble;
            }
        }
    }
}

impl Inspect for LlmReachBrain {
    fn inspectables(&self) -> Vec<&'static str> {
        vec!["trial", "error_coarse", "error_fine", "target", "posture"]
    }

    fn inspect(&self, name: &str) -> Option<Inspection<'_>> {
        match name {
            "trial" => Some(Inspection::Scalar(self.trial as f64)),
            "error_coarse" => Some(Inspection::Scalar(self.errors[0])),
            "error_fine" => Some(Inspection::Scalar(self.errors[1])),
            "target" => Some(Inspection::Vector(&self.target)),
            "posture" => Some(Inspection::Vector(&self.posture)),
            _ => None,
        }
    }
}

impl Brain for LlmReachBrain {
    fn kind(&self) -> &'static str {
        "llm_reach"
    }

    fn n_inputs(&self) -> usize {
        self.n_sensors
    }

    fn n_outputs(&self) -> usize {
        self.n_motors
    }

    fn step(&mut self, x: &[f64], y: &mut [f64]) {
        if self.trial == 0 && self.step == Move::Babble && self.held == 0 {
            self.babble_posture();
        }
        self.held += 1;
        if self.held > self.settle {
            self.held = 1;
            let seen = x[self.n_sensors - self.retina..].to_vec();
            self.advance(&seen);
        }
        for (o, p) in y.iter_mut().zip(&self.posture) {
            *o = if p.is_finite() {
                p.clamp(-1.0, 1.0)
            } else {
                0.0
            };
        }
    }

    fn set_learning(&mut self, on: bool) {
        self.learning = on;
    }

    fn learning(&self) -> bool {
        self.learning
    }

    fn set_param(&mut self, key: &str, value: &Value) -> Result<(), Error> {
        match (key, registry().check(key, value)?.1) {
            ("learning", Value::Bool(b)) => {
                self.learning = b;
                Ok(())
            }
            ("max_correction", Value::Num(c)) => {
                self.max_correction = c;
                Ok(())
            }
            _ => Err(Error::BadValue {
                key: format!("brain.{key}"),
                value: value.to_string(),
                expected: "a run-time change of learning or max_correction".into(),
            }),
        }
    }

    fn snapshot(&self) -> Snapshot {
        let (w_in, w_out, a) = self.llm.parts();
        let nodes = self.llm.len();
        let mut arrays = BTreeMap::new();
        let arr = |cols: usize, data: &[f64]| Array {
            rows: nodes,
            cols,
            data: data.to_vec(),
        };
        arrays.insert("w_in".into(), arr(self.retina, w_in));
        arrays.insert("w_out".into(), arr(self.n_motors, w_out));
        arrays.insert("A".into(), arr(self.n_motors * self.retina, a));
        let mut scalars = BTreeMap::new();
        scalars.insert("trial".into(), self.trial as f64);
        scalars.insert("seeded".into(), self.seeded as f64);
        Snapshot::new("llm_reach", arrays, scalars)
    }

    fn restore(&mut self, s: &Snapshot) -> Result<(), Error> {
        if s.brain != "llm_reach" {
            return Err(Error::BadFile {
                file: "snapshot".into(),
                reason: format!("it holds a `{}` brain, this is `llm_reach`", s.brain),
            });
        }
        let nodes = self.llm.len();
        let w_in = s.array("w_in", nodes, self.retina)?.to_vec();
        let w_out = s.array("w_out", nodes, self.n_motors)?.to_vec();
        let a = s.array("A", nodes, self.n_motors * self.retina)?.to_vec();
        let trial = s.scalar("trial")?;
        let seeded = s.scalar("seeded")?;
        for i in 0..nodes {
            self.llm
                .set_input_centre(i, &w_in[i * self.retina..(i + 1) * self.retina]);
        }
        self.llm.set_outputs(&w_out, &a);
        self.trial = trial.max(0.0) as usize;
        self.seeded = (seeded.max(0.0) as usize).min(nodes);
        self.step = Move::Babble;
        self.held = 0;
        self.reach = None;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A planar 2R arm (l = 1, 0.8) with perfect position servos: the posture is reached
    /// within one tick and the hand is seen exactly.
    fn hand(y: &[f64]) -> [f64; 2] {
        let q = [y[0] * 1.2, 1.3 + 0.7 * y[1]];
        [
            q[0].cos() + 0.8 * (q[0] + q[1]).cos(),
            q[0].sin() + 0.8 * (q[0] + q[1]).sin(),
        ]
    }

    #[test]
    fn the_coarse_reach_improves_with_trials() {
        let p = registry().resolve(&BTreeMap::new()).unwrap();
        // settle 1 s at 100 Hz: 300 ticks a trial.
        let mut b = LlmReachBrain::new(&p, 2, 2, 0.01, 1).unwrap();
        let mut y = [0.0; 2];
        let mut seen = hand(&y);
        let mut early = Vec::new();
        let mut late = Vec::new();
        while b.trial < 600 {
            let before = b.trial;
            b.step(&seen, &mut y);
            seen = hand(&y);
            if b.trial != before {
                if (20..60).contains(&before) {
                    early.push(b.errors[0]);
                }
                if before >= 560 {
                    late.push(b.errors[0]);
                }
            }
        }
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let (e, l) = (mean(&early), mean(&late));
        // The workspace spans ≈ 1.5 m; a 6 × 6 map's local linear pieces reach a few cm.
        assert!(l < 0.25 * e, "the coarse error fell only from {e} to {l}");
        assert!(l < 0.05, "the coarse error after 600 trials is {l} m");
    }
}
