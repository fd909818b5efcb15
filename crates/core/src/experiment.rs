//! The experiment loop (docs/architecture.md, "One tick of the closed loop"): at each control tick read the body's sensors, add sensor
//! noise, let the brain learn and act, send its commands to the body, record, fire due events,
//! and advance the body by one control period. Buffers are sized once; the tick allocates nothing
//! (events and snapshots aside, which are rare and scheduled).

use std::collections::BTreeMap;

use crate::body::Body;
use crate::brain::Brain;
use crate::error::{Error, SimFailure};
use crate::observer::{Observer, Tick};
use crate::record::Recording;
use crate::recorder::Recorder;
use crate::rng::Rng;
use crate::schedule::{Action, Schedule, Target};
use crate::snapshot::Snapshot;

/// What to record.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordSpec {
    /// Record scalar channels every `decimate` ticks (1 = every tick).
    pub decimate: usize,
    /// Brain inspectables to record over time (`C_hat`, `eig_re` …; vectors as n×1).
    pub matrices: Vec<String>,
    /// Record matrices every `matrix_every` ticks.
    pub matrix_every: usize,
    /// Brain inspectables recorded once at the start (`M` …).
    pub constants: Vec<String>,
    /// Bytes of recorded values kept in memory; older values go to a temporary file.
    pub memory_bytes: usize,
}

impl Default for RecordSpec {
    fn default() -> Self {
        Self {
            decimate: 1,
            matrices: Vec::new(),
            matrix_every: 10,
            constants: Vec::new(),
            memory_bytes: 32 << 20,
        }
    }
}

/// One line of `events.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct LoggedEvent {
    /// Time in s.
    pub t: f64,
    /// Short name (`freeze`, `set`, `store` …).
    pub what: String,
    /// Details in words.
    pub detail: String,
}

/// The result of a run: everything recorded up to its end or its failure.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// The recording.
    pub recording: Recording,
    /// Events that fired.
    pub events: Vec<LoggedEvent>,
    /// Stored snapshots by name.
    pub snapshots: BTreeMap<String, Snapshot>,
    /// Set when the simulation failed; the recording stops there.
    pub failure: Option<SimFailure>,
    /// Ticks executed.
    pub ticks: u64,
}

/// Fires an event that acts on the body (a push, a `set` of `body.KEY`) at time `t`.
pub fn fire_on_body(action: &Action, t: f64, body: &mut dyn Body) -> Result<LoggedEvent, Error> {
    let (what, detail) = match action {
        Action::Set {
            target: Target::Body,
            key,
            value,
        } => {
            body.set_param(key, value)?;
            ("set", format!("body.{key} = {value}").to_lowercase())
        }
        Action::Push {
            part,
            force,
            duration,
        } => {
            body.push(part, *force, *duration)?;
            (
                "push",
                format!(
                    "{part}: ({}, {}, {}) N for {duration} s",
                    force[0], force[1], force[2]
                ),
            )
        }
        other => {
            return Err(Error::Other(format!(
                "{other:?} acts on the brain, not the body"
            )))
        }
    };
    Ok(LoggedEvent {
        t,
        what: what.into(),
        detail,
    })
}

/// Fires an event that acts on the brain (freeze, unfreeze, `set` of `brain.KEY`, store,
/// recall) at time `t`; stored snapshots live in `snapshots`.
pub fn fire_on_brain(
    action: &Action,
    t: f64,
    brain: &mut dyn Brain,
    snapshots: &mut BTreeMap<String, Snapshot>,
) -> Result<LoggedEvent, Error> {
    let (what, detail) = match action {
        Action::Freeze => {
            brain.set_learning(false);
            ("freeze", "learning off".to_string())
        }
        Action::Unfreeze => {
            brain.set_learning(true);
            ("unfreeze", "learning on".to_string())
        }
        Action::Set {
            target: Target::Brain,
            key,
            value,
        } => {
            brain.set_param(key, value)?;
            ("set", format!("brain.{key} = {value}").to_lowercase())
        }
        Action::Store { name } => {
            snapshots.insert(name.clone(), brain.snapshot());
            ("store", name.clone())
        }
        Action::Recall { name } => {
            let s = snapshots.get(name).ok_or_else(|| {
                Error::missing(
                    format!("the recall of `{name}` at t = {t} s"),
                    format!("a snapshot `{name}` stored before it"),
                    "add a `store` event with that name earlier in the run",
                )
            })?;
            brain.restore(s)?;
            ("recall", name.clone())
        }
        other => {
            return Err(Error::Other(format!(
                "{other:?} acts on the body, not the brain"
            )))
        }
    };
    Ok(LoggedEvent {
        t,
        what: what.into(),
        detail,
    })
}

/// A body, a brain and a schedule, wired at a control rate.
pub struct Experiment {
    body: Box<dyn Body>,
    brain: Box<dyn Brain>,
    control_dt: f64,
    sensor_noise: f64,
    rng: Rng,
    schedule: Schedule,
    record: RecordSpec,
}

impl Experiment {
    /// Wires `brain` to `body`; their sizes must agree.
    pub fn new(
        body: Box<dyn Body>,
        brain: Box<dyn Brain>,
        control_hz: f64,
        sensor_noise: f64,
        seed: u64,
        schedule: Schedule,
        record: RecordSpec,
    ) -> Result<Self, Error> {
        if brain.n_inputs() != body.sensors().len() {
            return Err(Error::Shape {
                what: format!(
                    "sensors of the body for a brain that reads {}",
                    brain.n_inputs()
                ),
                expected: brain.n_inputs(),
                found: body.sensors().len(),
            });
        }
        if brain.n_outputs() != body.motors().len() {
            return Err(Error::Shape {
                what: format!(
                    "motor values the brain writes for a body with {} motors (set brain.motors = {})",
                    body.motors().len(),
                    body.motors().len()
                ),
                expected: body.motors().len(),
                found: brain.n_outputs(),
            });
        }
        for name in record.matrices.iter().chain(&record.constants) {
            if brain.inspect(name).is_none() {
                return Err(Error::BadValue {
                    key: "record.matrices".into(),
                    value: format!("\"{name}\""),
                    expected: format!("one of {}", brain.inspectables().join(", ")),
                });
            }
        }
        Ok(Self {
            body,
            brain,
            control_dt: 1.0 / control_hz,
            sensor_noise,
            rng: Rng::derive(seed, 1),
            schedule,
            record,
        })
    }

    /// The body.
    pub fn body(&self) -> &dyn Body {
        self.body.as_ref()
    }

    /// The brain.
    pub fn brain(&self) -> &dyn Brain {
        self.brain.as_ref()
    }

    fn fire(
        &mut self,
        action: &Action,
        t: f64,
        snapshots: &mut BTreeMap<String, Snapshot>,
    ) -> Result<LoggedEvent, Error> {
        if action.acts_on_body() {
            fire_on_body(action, t, self.body.as_mut())
        } else {
            fire_on_brain(action, t, self.brain.as_mut(), snapshots)
        }
    }

    /// Runs for `duration` seconds, telling `observer` about every tick, event and second.
    /// A simulation failure ends the run early but keeps everything recorded until then.
    pub fn run(&mut self, duration: f64, observer: &mut dyn Observer) -> Result<RunOutcome, Error> {
        let n_s = self.body.sensors().len();
        let n_m = self.body.motors().len();
        let n_p = self.body.probes().len();
        let ticks = (duration / self.control_dt).round() as u64;
        let mut channels: Vec<String> = Vec::new();
        channels.extend(self.body.sensors().iter().map(|c| c.name.clone()));
        channels.extend(self.body.motors().iter().map(|c| c.name.clone()));
        channels.extend(self.body.probes().iter().map(|c| c.name.clone()));
        let mut recorder = Recorder::new(channels, &self.record, self.brain.as_ref(), ticks);

        let mut x = vec![0.0; n_s];
        let mut y = vec![0.0; n_m];
        let mut probes = vec![0.0; n_p];
        let mut events = Vec::new();
        let mut snapshots = BTreeMap::new();
        let mut failure = None;
        let progress_every = (1.0 / self.control_dt).round().max(1.0) as u64;
        let mut done = 0;
        for k in 0..ticks {
            let t = k as f64 * self.control_dt;
            while let Some(e) = self.schedule.pop_due(t, 0.5 * self.control_dt) {
                let action = e.action.clone();
                let logged = self.fire(&action, t, &mut snapshots)?;
                observer.on_event(&logged);
                events.push(logged);
            }
            self.body.read_sensors(&mut x);
            if self.sensor_noise > 0.0 {
                for v in x.iter_mut() {
                    *v += self.sensor_noise * self.rng.normal();
                }
            }
            if let Some(j) = x.iter().position(|v| !v.is_finite()) {
                failure = Some(SimFailure {
                    time: t,
                    channel: self.body.sensors()[j].name.clone(),
                    value: x[j],
                    reason: "a sensor value is not finite".into(),
                });
                break;
            }
            self.brain.step(&x, &mut y);
            if let Some(j) = y.iter().position(|v| !v.is_finite()) {
                failure = Some(SimFailure {
                    time: t,
                    channel: self.body.motors()[j].name.clone(),
                    value: y[j],
                    reason: "the brain produced a non-finite command".into(),
                });
                break;
            }
            self.body.set_motors(&y);
            observer.on_tick(&Tick {
                index: k,
                t,
                sensors: &x,
                motors: &y,
                body: self.body.as_ref(),
                brain: self.brain.as_ref(),
            });
            if recorder.row_due(k) {
                self.body.read_probes(&mut probes);
            }
            recorder.tick(k, t, &[&x, &y, &probes], self.brain.as_ref());
            if let Err(f) = self.body.step(self.control_dt) {
                failure = Some(f);
                done = k + 1;
                break;
            }
            done = k + 1;
            if k % progress_every == 0 {
                observer.on_progress(t);
            }
        }
        observer.on_progress(done as f64 * self.control_dt);
        Ok(RunOutcome {
            recording: recorder.finish(),
            events,
            snapshots,
            failure,
            ticks: done,
        })
    }
}
