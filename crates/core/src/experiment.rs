//! The experiment loop (docs/architecture.md, "One tick of the closed loop"): at each control tick read the body's sensors, add sensor
//! noise, let the brain learn and act, send its commands to the body, record, fire due events,
//! and advance the body by one control period. Buffers are sized once; the tick allocates nothing
//! (events and snapshots aside, which are rare and scheduled).

use std::borrow::BorrowMut;
use std::collections::BTreeMap;

use crate::body::Body;
use crate::brain::Brain;
use crate::error::{Error, SimFailure};
use crate::observer::{Observer, Tick};
use crate::param::Value;
use crate::record::Recording;
use crate::recorder::Recorder;
use crate::rng::Rng;
use crate::schedule::{Action, Schedule, Target, LIVE_RUN_KEYS};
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

/// Fires a `set` of `run.sensor_noise` (σ of the Gaussian noise the wiring adds to every
/// sensor, ≥ 0) at time `t`.
pub fn fire_on_wiring(
    action: &Action,
    t: f64,
    sensor_noise: &mut f64,
) -> Result<LoggedEvent, Error> {
    match action {
        Action::Set {
            target: Target::Run,
            key,
            value,
        } if key == "sensor_noise" => {
            match value {
                Value::Num(s) if s.is_finite() && *s >= 0.0 => *sensor_noise = *s,
                _ => {
                    return Err(Error::BadValue {
                        key: "run.sensor_noise".into(),
                        value: value.to_string(),
                        expected: "a noise σ ≥ 0".into(),
                    })
                }
            }
            Ok(LoggedEvent {
                t,
                what: "set".into(),
                detail: format!("run.{key} = {value}").to_lowercase(),
            })
        }
        Action::Set {
            target: Target::Run,
            key,
            value,
        } => Err(Error::BadValue {
            key: format!("run.{key}"),
            value: value.to_string(),
            expected: format!(
                "a run-time change of {}: the other run settings hold for the whole run",
                LIVE_RUN_KEYS.join(", ")
            ),
        }),
        other => Err(Error::Other(format!(
            "{other:?} acts on the body or the brain, not the wiring"
        ))),
    }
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
        Action::Load { name, snapshot, .. } => {
            // Logged by name alone: the run directory's copy replays it from another path.
            brain.restore(snapshot)?;
            snapshots.insert(name.clone(), (**snapshot).clone());
            ("load", name.clone())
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

    /// The control period, s.
    pub fn control_dt(&self) -> f64 {
        self.control_dt
    }

    /// σ of the Gaussian noise the wiring adds to every sensor now (`run.sensor_noise`).
    pub fn sensor_noise(&self) -> f64 {
        self.sensor_noise
    }

    fn fire(
        &mut self,
        action: &Action,
        t: f64,
        snapshots: &mut BTreeMap<String, Snapshot>,
    ) -> Result<LoggedEvent, Error> {
        if action.acts_on_wiring() {
            fire_on_wiring(action, t, &mut self.sensor_noise)
        } else if action.acts_on_body() {
            fire_on_body(action, t, self.body.as_mut())
        } else {
            fire_on_brain(action, t, self.brain.as_mut(), snapshots)
        }
    }

    /// Runs for `duration` seconds, telling `observer` about every tick, event and second.
    /// A simulation failure ends the run early but keeps everything recorded until then.
    pub fn run(&mut self, duration: f64, observer: &mut dyn Observer) -> Result<RunOutcome, Error> {
        let ticks = (duration / self.control_dt).round() as u64;
        let mut live = Live::new(&mut *self, ticks);
        for _ in 0..ticks {
            if live.tick(&[], observer)?.is_some() {
                break;
            }
        }
        Ok(live.finish(observer))
    }
}

/// An experiment advanced one control tick at a time, for a caller that decides as it goes
/// (a live viewer, a stepping script): the same tick as [`Experiment::run`], which is built on
/// it, plus actions injected at the tick (a drag, a slider) fired right after the scheduled
/// ones. `E` is the experiment, owned or borrowed.
pub struct Live<E: BorrowMut<Experiment>> {
    exp: E,
    recorder: Recorder,
    x: Vec<f64>,
    y: Vec<f64>,
    probes: Vec<f64>,
    events: Vec<LoggedEvent>,
    snapshots: BTreeMap<String, Snapshot>,
    failure: Option<SimFailure>,
    done: u64,
    progress_every: u64,
}

impl<E: BorrowMut<Experiment>> Live<E> {
    /// Starts recording `exp` at tick 0; `ticks_hint` reserves storage for that many ticks.
    pub fn new(mut exp: E, ticks_hint: u64) -> Self {
        let e = exp.borrow_mut();
        let n_s = e.body.sensors().len();
        let n_m = e.body.motors().len();
        let n_p = e.body.probes().len();
        let mut channels: Vec<String> = Vec::new();
        channels.extend(e.body.sensors().iter().map(|c| c.name.clone()));
        channels.extend(e.body.motors().iter().map(|c| c.name.clone()));
        channels.extend(e.body.probes().iter().map(|c| c.name.clone()));
        let recorder = Recorder::new(channels, &e.record, e.brain.as_ref(), ticks_hint);
        let progress_every = (1.0 / e.control_dt).round().max(1.0) as u64;
        Self {
            exp,
            recorder,
            x: vec![0.0; n_s],
            y: vec![0.0; n_m],
            probes: vec![0.0; n_p],
            events: Vec::new(),
            snapshots: BTreeMap::new(),
            failure: None,
            done: 0,
            progress_every,
        }
    }

    /// The experiment.
    pub fn experiment(&self) -> &Experiment {
        self.exp.borrow()
    }

    /// Ticks run so far.
    pub fn ticks(&self) -> u64 {
        self.done
    }

    /// The time of the next tick, s: `ticks() × control period`, the time an action injected
    /// into the next [`Live::tick`] is logged at.
    pub fn time(&self) -> f64 {
        self.done as f64 * self.exp.borrow().control_dt
    }

    /// Why the run stopped, once the simulation has failed; no tick runs after that.
    pub fn failure(&self) -> Option<&SimFailure> {
        self.failure.as_ref()
    }

    /// Events fired so far.
    pub fn events(&self) -> &[LoggedEvent] {
        &self.events
    }

    /// Snapshots stored so far by `store` actions.
    pub fn snapshots(&self) -> &BTreeMap<String, Snapshot> {
        &self.snapshots
    }

    /// The sensor values the brain saw at the last tick (noise included).
    pub fn sensors(&self) -> &[f64] {
        &self.x
    }

    /// The motor values the brain wrote at the last tick.
    pub fn motors(&self) -> &[f64] {
        &self.y
    }

    /// What has been recorded so far.
    pub fn recording(&self) -> &Recording {
        self.recorder.recording()
    }

    /// One control tick: due scheduled events, then `injected` (in order), then sensors,
    /// brain, motors, observer, record, body step. Returns the failure that ended the run at
    /// this tick, if any (and again at every later call, without ticking); an action the body
    /// or brain refuses is an error, and the tick does not run.
    pub fn tick(
        &mut self,
        injected: &[Action],
        observer: &mut dyn Observer,
    ) -> Result<Option<&SimFailure>, Error> {
        if self.failure.is_some() {
            return Ok(self.failure.as_ref());
        }
        let k = self.done;
        let e = self.exp.borrow_mut();
        let t = k as f64 * e.control_dt;
        while let Some(ev) = e.schedule.pop_due(t, 0.5 * e.control_dt) {
            let action = ev.action.clone();
            let logged = e.fire(&action, t, &mut self.snapshots)?;
            observer.on_event(&logged);
            self.events.push(logged);
        }
        for action in injected {
            let logged = e.fire(action, t, &mut self.snapshots)?;
            observer.on_event(&logged);
            self.events.push(logged);
        }
        e.body.read_sensors(&mut self.x);
        if e.sensor_noise > 0.0 {
            for v in self.x.iter_mut() {
                *v += e.sensor_noise * e.rng.normal();
            }
        }
        if let Some(j) = self.x.iter().position(|v| !v.is_finite()) {
            self.failure = Some(SimFailure {
                time: t,
                channel: e.body.sensors()[j].name.clone(),
                value: self.x[j],
                reason: "a sensor value is not finite".into(),
            });
            return Ok(self.failure.as_ref());
        }
        e.brain.step(&self.x, &mut self.y);
        if let Some(j) = self.y.iter().position(|v| !v.is_finite()) {
            self.failure = Some(SimFailure {
                time: t,
                channel: e.body.motors()[j].name.clone(),
                value: self.y[j],
                reason: "the brain produced a non-finite command".into(),
            });
            return Ok(self.failure.as_ref());
        }
        e.body.set_motors(&self.y);
        observer.on_tick(&Tick {
            index: k,
            t,
            sensors: &self.x,
            motors: &self.y,
            body: e.body.as_ref(),
            brain: e.brain.as_ref(),
        });
        if self.recorder.row_due(k) {
            e.body.read_probes(&mut self.probes);
        }
        self.recorder
            .tick(k, t, &[&self.x, &self.y, &self.probes], e.brain.as_ref());
        let stepped = e.body.step(e.control_dt);
        self.done = k + 1;
        if let Err(f) = stepped {
            self.failure = Some(f);
            return Ok(self.failure.as_ref());
        }
        if k % self.progress_every == 0 {
            observer.on_progress(t);
        }
        Ok(None)
    }

    /// Ends the run: a last progress report, and everything recorded.
    pub fn finish(self, observer: &mut dyn Observer) -> RunOutcome {
        self.into_parts(observer).1
    }

    /// Gives the experiment back with the outcome, e.g. to read the brain's final state.
    pub fn into_parts(self, observer: &mut dyn Observer) -> (E, RunOutcome) {
        let dt = self.exp.borrow().control_dt;
        observer.on_progress(self.done as f64 * dt);
        let outcome = RunOutcome {
            recording: self.recorder.finish(),
            events: self.events,
            snapshots: self.snapshots,
            failure: self.failure,
            ticks: self.done,
        };
        (self.exp, outcome)
    }
}
