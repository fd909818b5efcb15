//! The developmental agent as a [`Brain`]: the trial protocol of docs/model/developmental.md §1.3 run
//! tick by tick from the body's sensors, so that any body with two joint drives can host it.
//!
//! Sensors: the two joint angles scaled to [−1, 1] over `[0, limit]` (the developmental arm's
//! encoders), and optionally a third, the fingertip's touch (> 0.5: an object under the probe).
//! Motors: the drives M₁, M₂. Each trial is
//! 1. *select*: the agent chooses an action (reflex, directed replay, spontaneous burst);
//! 2. *outward*: its drive until a driven joint reaches its stop, the fingertip touches an
//!    object while contact is attended (touch sensor), a replay reaches its extent
//!    (progress `d·M̂ ≥ target·M̂` along the motor path, `d = q/speed`), or `timeout` passes;
//! 3. the agent *observes* the outcome (joint angles, touch, stop, extents) and updates its maps;
//! 4. *return*: drive (−1, −1) until both joints are at rest (or `timeout`).
//!
//! Unlike the `dev-*` tasks, where the arm stops at a contact inside the same physics step,
//! here the body has moved one control period into the object before the brain sees the touch.
//! The maps grow when fields are created, so a trial's end allocates.

use std::collections::BTreeMap;

use somalab_core::snapshot::Array;
use somalab_core::{Brain, Error, Inspect, Inspection, Params, Registry, Snapshot, Value};

use super::agent::{Action, DevAgent, Outcome, StopReason};
use super::params::{agent_config, with_agent_params};

somalab_core::typed_params! {
    /// The brain's own keys, besides the agent's ([`super::params::AgentParams`]).
    pub struct DevAgentBrainParams in "brain" {
        limit_deg: f64 = num(90.0, 1.0, 180.0, "deg"), "upper joint limit of the body (sensor value 1); must match the body's";
        speed_deg: f64 = num(45.0, 1.0, 3600.0, "deg/s"), "joint speed of a drive of 1; must match the body's";
        timeout: f64 = num(5.0, 0.01, 1e4, "s"), "longest outward action, and longest return";
        contact_at_start: bool = flag(false), "touch attended from the first trial (the paper starts without)";
        coarse_to_fine: bool = flag(false), "drive from the coarsest map and switch finer on each plateau";
    }
}

/// The parameters of `[brain] kind = "dev_agent"`: the agent's and the brain's own.
pub fn registry() -> Registry {
    let mut r = with_agent_params(Registry::new("brain"));
    r.specs.extend(DevAgentBrainParams::specs());
    r
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    Select,
    Outward { action: Action, ticks: usize },
    Return { ticks: usize },
}

/// The developmental agent behind the [`Brain`] trait.
pub struct DevAgentBrain {
    agent: DevAgent,
    n_sensors: usize,
    limit: f64,
    speed: f64,
    timeout: usize,
    dt: f64,
    phase: Phase,
    drive: [f64; 2],
    last_stop: f64,
    learning: bool,
}

impl DevAgentBrain {
    /// An agent for `n_sensors` sensors (2, or 3 with touch) at control period `dt`, seeded.
    pub fn new(p: &Params, n_sensors: usize, dt: f64, seed: u64) -> Result<Self, Error> {
        if !(2..=3).contains(&n_sensors) {
            return Err(Error::Shape {
                what:
                    "sensors of the developmental agent (two joint angles, then optionally touch)"
                        .into(),
                expected: if n_sensors < 2 { 2 } else { 3 },
                found: n_sensors,
            });
        }
        let mut cfg = agent_config(p, seed)?;
        let p = &DevAgentBrainParams::from_params(p)?;
        cfg.geometry.limit = p.limit_deg.to_radians();
        cfg.contact_at_start = p.contact_at_start;
        cfg.coarse_to_fine = p.coarse_to_fine;
        let speed = p.speed_deg.to_radians();
        cfg.motor_range = cfg.geometry.limit / speed;
        Ok(Self {
            limit: cfg.geometry.limit,
            agent: DevAgent::new(cfg)?,
            n_sensors,
            speed,
            timeout: (p.timeout / dt).round().max(1.0) as usize,
            dt,
            phase: Phase::Select,
            drive: [0.0; 2],
            last_stop: 0.0,
            learning: true,
        })
    }

    /// The agent inside, for its maps and records.
    pub fn agent(&self) -> &DevAgent {
        &self.agent
    }

    fn angles(&self, x: &[f64]) -> [f64; 2] {
        [0, 1].map(|k| (x[k] + 1.0) * 0.5 * self.limit)
    }

    /// Why the outward action stops now, if it does.
    fn stop(&self, action: &Action, q: [f64; 2], touch: bool, ticks: usize) -> Option<StopReason> {
        let m = action.drive();
        let tol = 1e-9 * self.limit;
        if touch && self.agent.contact_enabled {
            return Some(StopReason::Contact);
        }
        if (0..2).any(|k| m[k] > 0.0 && q[k] >= self.limit - tol) {
            return Some(StopReason::Limit);
        }
        let norm = m[0].hypot(m[1]);
        if norm == 0.0 {
            return Some(StopReason::Target);
        }
        if let Some(t) = action.target() {
            let dir = [m[0] / norm, m[1] / norm];
            let d = [q[0] / self.speed, q[1] / self.speed];
            if d[0] * dir[0] + d[1] * dir[1] >= t[0] * dir[0] + t[1] * dir[1] {
                return Some(StopReason::Target);
            }
        }
        (ticks >= self.timeout).then_some(StopReason::Timeout)
    }
}

impl Inspect for DevAgentBrain {
    fn inspectables(&self) -> Vec<&'static str> {
        let mut v = self.agent.inspectables();
        v.extend(["phase", "stop"]);
        v
    }

    fn inspect(&self, name: &str) -> Option<Inspection<'_>> {
        match name {
            // 0 selecting, 1 outward, 2 returning.
            "phase" => Some(Inspection::Scalar(match self.phase {
                Phase::Select => 0.0,
                Phase::Outward { .. } => 1.0,
                Phase::Return { .. } => 2.0,
            })),
            // The last outward stop: 1 limit, 2 contact, 3 target, 4 timeout.
            "stop" => Some(Inspection::Scalar(self.last_stop)),
            other => self.agent.inspect(other),
        }
    }
}

impl Brain for DevAgentBrain {
    fn kind(&self) -> &'static str {
        "dev_agent"
    }

    fn n_inputs(&self) -> usize {
        self.n_sensors
    }

    fn n_outputs(&self) -> usize {
        2
    }

    fn step(&mut self, x: &[f64], y: &mut [f64]) {
        let q = self.angles(x);
        let touch = self.n_sensors == 3 && x[2] > 0.5;
        if self.phase == Phase::Select {
            let action = self.agent.select();
            self.phase = Phase::Outward { action, ticks: 0 };
        }
        match self.phase {
            Phase::Outward { action, ticks } => match self.stop(&action, q, touch, ticks) {
                Some(stop) => {
                    let outcome = Outcome {
                        q,
                        touch: self.agent.contact_enabled && touch,
                        stop,
                        extent: [q[0] / self.speed, q[1] / self.speed],
                    };
                    if self.learning {
                        self.agent.observe(&outcome);
                    }
                    self.last_stop = 1.0 + stop as u8 as f64;
                    self.phase = Phase::Return { ticks: 0 };
                    self.drive = [-1.0, -1.0];
                }
                None => {
                    self.drive = action.drive();
                    self.phase = Phase::Outward {
                        action,
                        ticks: ticks + 1,
                    };
                }
            },
            Phase::Return { ticks } => {
                let at_rest = q.iter().all(|v| *v <= 1e-9 * self.limit);
                if at_rest || ticks >= self.timeout {
                    self.phase = Phase::Select;
                    self.drive = [0.0, 0.0];
                } else {
                    self.drive = [-1.0, -1.0];
                    self.phase = Phase::Return { ticks: ticks + 1 };
                }
            }
            Phase::Select => {}
        }
        y[..2].copy_from_slice(&self.drive);
    }

    fn set_learning(&mut self, on: bool) {
        self.learning = on;
    }

    fn learning(&self) -> bool {
        self.learning
    }

    fn set_param(&mut self, key: &str, value: &Value) -> Result<(), Error> {
        match (key, registry().check(key, value)?.1) {
            ("timeout", Value::Num(t)) => {
                self.timeout = (t / self.dt).round().max(1.0) as usize;
                Ok(())
            }
            _ => Err(Error::BadValue {
                key: format!("brain.{key}"),
                value: value.to_string(),
                expected: "a run-time change of timeout (the maps' constants are set before a run)"
                    .into(),
            }),
        }
    }

    fn snapshot(&self) -> Snapshot {
        // The fields of every map, one row each: site i, j, kind, touch, visits, s̄₁, s̄₂,
        // extent₁, extent₂, ν, σ, h.
        let mut arrays = BTreeMap::new();
        for (name, map) in ["small", "medium", "large"].iter().zip(&self.agent.maps) {
            let mut data = Vec::new();
            for (site, f) in &map.sensory {
                data.extend([
                    f64::from(site.0),
                    f64::from(site.1),
                    f.kind as u8 as f64,
                    f64::from(u8::from(f.touch)),
                    f64::from(f.visits),
                    f.s_mean[0],
                    f.s_mean[1],
                    f.extent[0],
                    f.extent[1],
                    f.nu,
                    f.sigma,
                    f.h,
                ]);
            }
            let rows = data.len() / 12;
            arrays.insert(
                format!("fields_{name}"),
                Array {
                    rows,
                    cols: 12,
                    data,
                },
            );
        }
        let mut scalars = BTreeMap::new();
        scalars.insert("trial".into(), f64::from(self.agent.trials()));
        scalars.insert("reflex_drive".into(), self.agent.reflex);
        scalars.insert(
            "contact_enabled".into(),
            f64::from(u8::from(self.agent.contact_enabled)),
        );
        scalars.insert("driving".into(), self.agent.driving as f64);
        Snapshot::new("dev_agent", arrays, scalars)
    }

    fn restore(&mut self, s: &Snapshot) -> Result<(), Error> {
        Err(Error::BadFile {
            file: format!("snapshot of `{}`", s.brain),
            reason: "a developmental agent cannot be restored: its snapshot lists the maps' \
                     fields for inspection, but not the plateau detectors and the random \
                     stream that the next trials depend on; rerun the scenario instead"
                .into(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The developmental arm's motor model, enough for the protocol: q̇ = M·speed, stopped at
    /// 0 and the limit; touch when the joint-space point is within 0.1 rad of an object.
    fn run(brain: &mut DevAgentBrain, object: Option<[f64; 2]>, ticks: usize) -> usize {
        let (lim, speed, dt) = (brain.limit, brain.speed, brain.dt);
        let mut q = [0.0f64; 2];
        let mut y = [0.0; 2];
        let mut returns = 0;
        let mut was_out = false;
        for _ in 0..ticks {
            let touch = object.is_some_and(|o| (q[0] - o[0]).hypot(q[1] - o[1]) < 0.1);
            let x = [
                2.0 * q[0] / lim - 1.0,
                2.0 * q[1] / lim - 1.0,
                f64::from(u8::from(touch)),
            ];
            brain.step(&x[..brain.n_sensors], &mut y);
            let out = matches!(brain.phase, Phase::Outward { .. });
            if was_out && !out {
                returns += 1;
            }
            was_out = out;
            for k in 0..2 {
                q[k] = (q[k] + y[k].clamp(-1.0, 1.0) * speed * dt).clamp(0.0, lim);
            }
        }
        returns
    }

    fn brain(n_sensors: usize, sets: &[(&str, Value)]) -> DevAgentBrain {
        let mut g = BTreeMap::new();
        for (k, v) in sets {
            g.insert(k.to_string(), v.clone());
        }
        DevAgentBrain::new(&registry().resolve(&g).unwrap(), n_sensors, 0.01, 1).unwrap()
    }

    #[test]
    fn trials_follow_one_another_and_the_maps_grow() {
        let mut b = brain(2, &[]);
        // The first action is the reflex: full drive to both stops takes limit/speed = 2 s,
        // the return as long, and no action runs longer: 60 s hold at least 14 trials.
        let trials = run(&mut b, None, 6000);
        assert!(trials >= 14, "only {trials} trials in 60 s");
        let selected = b.agent().trials() as usize;
        assert!(
            selected == trials || selected == trials + 1,
            "{selected} selected, {trials} ended"
        );
        let fields: usize = b.agent().maps.iter().map(|m| m.sensory.len()).sum();
        assert!(fields >= 3, "no map grew: {fields} fields");
    }

    #[test]
    fn an_attended_touch_stops_the_hand() {
        let mut b = brain(3, &[("contact_at_start", Value::Bool(true))]);
        // The reflex drives both joints at once, along q₁ = q₂: an object there is met.
        run(&mut b, Some([0.6, 0.6]), 150);
        assert_eq!(b.last_stop, 1.0 + StopReason::Contact as u8 as f64);
        let internal: usize = b
            .agent()
            .maps
            .iter()
            .map(|m| m.count(super::super::FieldKind::Internal))
            .sum();
        assert_eq!(
            internal, 3,
            "a touched end state makes an internal field on every map"
        );
    }

    #[test]
    fn wrong_sensor_counts_are_refused() {
        let p = registry().resolve(&BTreeMap::new()).unwrap();
        assert!(DevAgentBrain::new(&p, 1, 0.01, 1).is_err());
        assert!(DevAgentBrain::new(&p, 4, 0.01, 1).is_err());
    }
}
