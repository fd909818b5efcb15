//! The live session behind the window, with no drawing in it: a scenario's experiment advanced
//! tick by tick at a chosen speed, and every interaction (a drag, a slider, a button) turned
//! into an ordinary event fired at a tick and logged with that tick's time. So the session's
//! record is a run's record, and its scenario plus the logged events replays it headless, bit
//! for bit (issue 13, "Recording").

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use somalab_core::{
    Action, Error, Event, Experiment, Inspection, Live, ParamSpec, Quiet, RunOutcome, Scene,
    Snapshot, Target, Value,
};
use somalab_experiments::scenario::check_snapshot_name;
use somalab_experiments::{catalog, closed_loop, Scenario};

use crate::drag::Drag;

/// Writes a finished or interrupted live run as a run directory and says where; supplied by
/// the front-end that owns run directories (the CLI), so the viewer never writes files itself.
pub type Saver = Box<dyn FnMut(&Scenario, &RunOutcome) -> Result<PathBuf, Error>>;

/// Where the scenario came from, to rebuild it on a reset.
#[derive(Debug, Clone)]
struct Source {
    text: String,
    file: String,
    sets: Vec<String>,
}

/// A live run of one closed-loop scenario.
pub struct Lab {
    source: Source,
    scenario: Scenario,
    live: Live<Experiment>,
    /// Interactions fired so far, in firing order, with their tick times.
    interactions: Vec<Event>,
    /// Actions waiting for the next tick.
    pending: Vec<Action>,
    drag: Option<Drag>,
    /// Paused: time moves only by [`Lab::step_once`].
    pub paused: bool,
    /// Simulated seconds per wall second; `f64::INFINITY` runs as fast as the machine allows.
    pub speed: f64,
    /// Stiffness of the spring a drag pulls through, N/m.
    pub drag_stiffness: f64,
    achieved: f64,
    /// Ticks owed to the wall clock, carried from frame to frame.
    owed: f64,
    message: Option<String>,
    probes: Vec<f64>,
}

impl Lab {
    /// Opens a catalog scenario or a scenario file, with `--set` overrides.
    pub fn open(name_or_path: &str, sets: &[String]) -> Result<Self, Error> {
        let (text, file) = catalog::load(name_or_path)?;
        Self::from_text(&text, &file, sets)
    }

    /// A live run of the scenario `text` (named `file` in messages).
    pub fn from_text(text: &str, file: &str, sets: &[String]) -> Result<Self, Error> {
        let source = Source {
            text: text.to_string(),
            file: file.to_string(),
            sets: sets.to_vec(),
        };
        let scenario = Scenario::parse(text, file, sets)?;
        if scenario.task.is_some() {
            return Err(Error::BadValue {
                key: "task".into(),
                value: format!("\"{}\"", scenario.name),
                expected: "a closed-loop scenario ([body] and [brain]); an offline task has \
                           nothing to watch live: run it with `somalab run`"
                    .into(),
            });
        }
        let exp = closed_loop::build(&scenario)?;
        let n_p = exp.body().probes().len();
        let hint = (scenario.duration() / scenario.dt()).round() as u64;
        Ok(Self {
            source,
            scenario,
            live: Live::new(exp, hint),
            interactions: Vec::new(),
            pending: Vec::new(),
            drag: None,
            paused: false,
            speed: 1.0,
            drag_stiffness: 200.0,
            achieved: 0.0,
            owed: 0.0,
            message: None,
            probes: vec![0.0; n_p],
        })
    }

    /// The scenario as parsed.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The running experiment (body and brain).
    pub fn experiment(&self) -> &Experiment {
        self.live.experiment()
    }

    /// The time of the next tick, s.
    pub fn time(&self) -> f64 {
        self.live.time()
    }

    /// The seed of this run.
    pub fn seed(&self) -> u64 {
        self.scenario.seed()
    }

    /// The simulated seconds per wall second reached over the last advance.
    pub fn achieved_speed(&self) -> f64 {
        self.achieved
    }

    /// The last refusal or failure, in words, for the status line.
    pub fn message(&self) -> Option<&str> {
        self.message.as_deref()
    }

    /// Says something on the status line.
    pub fn say(&mut self, text: impl Into<String>) {
        self.message = Some(text.into());
    }

    /// The interactions fired so far, with their tick times.
    pub fn interactions(&self) -> &[Event] {
        &self.interactions
    }

    /// The live run's recording so far.
    pub fn recording(&self) -> &somalab_core::Recording {
        self.live.recording()
    }

    /// Whether the simulation has failed (time stands still after that).
    pub fn failed(&self) -> bool {
        self.live.failure().is_some()
    }

    /// Queues an action for the next tick.
    pub fn act(&mut self, action: Action) {
        self.pending.push(action);
    }

    /// Queues a run-time parameter change of the brain or the body.
    pub fn set_param(&mut self, target: Target, key: &str, value: Value) {
        self.act(Action::Set {
            target,
            key: key.to_string(),
            value,
        });
    }

    /// The live parameters of the brain and of the body, each spec holding its value now.
    pub fn live_params(&self) -> (Vec<ParamSpec>, Vec<ParamSpec>) {
        let e = self.live.experiment();
        (e.brain().live_params(), e.body().live_params())
    }

    /// The wiring's live parameters (`run.sensor_noise`), each spec holding its value now.
    pub fn run_params(&self) -> Vec<ParamSpec> {
        let reg = somalab_experiments::config::RunParams::registry();
        let noise = self.live.experiment().sensor_noise();
        somalab_core::schedule::LIVE_RUN_KEYS
            .iter()
            .filter_map(|k| reg.spec(k))
            .map(|s| s.clone().with_value(Value::Num(noise)))
            .collect()
    }

    /// Whether the brain learns now.
    pub fn learning(&self) -> bool {
        self.live.experiment().brain().learning()
    }

    /// Names of the brain's stored slots.
    pub fn slots(&self) -> Vec<String> {
        self.live.snapshots().keys().cloned().collect()
    }

    /// The brain's whole state now (for saving to a file).
    pub fn brain_snapshot(&self) -> Snapshot {
        self.live.experiment().brain().snapshot()
    }

    /// A brain matrix or vector by its inspectable name (`C_hat`, `eig_re` …), as
    /// `(rows, cols, values row by row)`.
    pub fn inspect(&self, name: &str) -> Option<(usize, usize, Vec<f64>)> {
        let v: Inspection<'_> = self.live.experiment().brain().inspect(name)?;
        let (r, c) = v.shape();
        let mut out = vec![0.0; v.len()];
        v.copy_to(&mut out);
        Some((r, c, out))
    }

    /// The eigenvalues `[re, im]` of R = Ĉ Mᵀ now (docs/model/dep.md §8.1), for a brain that
    /// exposes `C_hat` and `M`.
    pub fn response_eigenvalues(&self) -> Option<Vec<[f64; 2]>> {
        let (n_m, n_s, c_hat) = self.inspect("C_hat")?;
        let (_, _, m) = self.inspect("M")?;
        let r = somalab_brains::dep::response_matrix(&c_hat, &m, n_m, n_s);
        Some(
            somalab_brains::dep::eigenvalues(&r)
                .into_iter()
                .map(|(re, im)| [re, im])
                .collect(),
        )
    }

    /// The body as it is now.
    pub fn scene(&mut self, out: &mut Scene) {
        out.clear();
        let body = self.live.experiment().body();
        body.read_probes(&mut self.probes);
        body.scene(&self.probes, out);
    }

    /// The parts a person can grab and where they are now.
    pub fn parts(&self) -> Vec<(String, [f64; 3])> {
        self.live.experiment().body().parts()
    }

    /// Takes hold of `part`, pulling it towards `target` (world frame, m) from the next tick.
    pub fn grab(&mut self, part: &str, target: [f64; 3]) {
        let at = self
            .parts()
            .into_iter()
            .find(|(p, _)| *p == part)
            .map(|(_, at)| at)
            .unwrap_or(target);
        self.drag = Some(Drag::new(part, at, target));
    }

    /// Moves the hand of the current drag.
    pub fn pull_to(&mut self, target: [f64; 3]) {
        if let Some(d) = self.drag.as_mut() {
            d.target = target;
        }
    }

    /// Lets go.
    pub fn release(&mut self) {
        self.drag = None;
    }

    /// The current drag: the part held and the hand's position.
    pub fn drag(&self) -> Option<(&str, [f64; 3])> {
        self.drag.as_ref().map(|d| (d.part.as_str(), d.target))
    }

    /// One tick with the queued actions (and the drag's spring force as a push for one
    /// control period). A refused action is dropped with a message, and the tick runs
    /// without it.
    pub fn tick(&mut self) {
        if self.failed() {
            return;
        }
        let dt = self.live.experiment().control_dt();
        let mut actions = std::mem::take(&mut self.pending);
        if let Some(d) = self.drag.as_mut() {
            let parts = self.live.experiment().body().parts();
            if let Some((_, at)) = parts.iter().find(|(p, _)| *p == d.part) {
                actions.push(d.push(*at, self.drag_stiffness, dt));
            }
        }
        let t = self.live.time();
        // Each action is checked on its own, so that a refused one is dropped without taking
        // the others (or the tick) down with it.
        let mut accepted = Vec::with_capacity(actions.len());
        for a in actions {
            match self.try_fire(&a) {
                Ok(()) => accepted.push(a),
                Err(e) => self.message = Some(format!("refused: {e}")),
            }
        }
        match self.live.tick(&accepted, &mut Quiet) {
            Ok(stopped) => {
                if let Some(f) = stopped {
                    self.message = Some(format!("the simulation stopped: {f}"));
                }
                self.interactions
                    .extend(accepted.into_iter().map(|a| Event { at: t, action: a }));
            }
            Err(e) => self.message = Some(format!("refused: {e}")),
        }
    }

    /// Checks an action against the live parameters and slots before it is fired, so that a
    /// refused one never reaches the tick.
    fn try_fire(&self, a: &Action) -> Result<(), Error> {
        let (brain, body) = self.live_params();
        let run = self.run_params();
        match a {
            Action::Set { target, key, value } => {
                let specs = match target {
                    Target::Brain => &brain,
                    Target::Body => &body,
                    Target::Run => &run,
                };
                let side = target.section();
                let spec = specs
                    .iter()
                    .find(|s| s.name == key)
                    .ok_or_else(|| Error::BadValue {
                        key: format!("{side}.{key}"),
                        value: value.to_string(),
                        expected: format!(
                            "one of the live parameters: {}",
                            specs.iter().map(|s| s.name).collect::<Vec<_>>().join(", ")
                        ),
                    })?;
                let mut reg = somalab_core::Registry::new(side);
                reg.specs.push(spec.clone());
                reg.check(key, value).map(|_| ())
            }
            Action::Store { name } => check_snapshot_name("slot", name),
            Action::Load {
                name,
                path,
                snapshot,
            } => {
                check_snapshot_name("slot", name)?;
                closed_loop::check_snapshot(&self.scenario, self.live.experiment().body(), snapshot)
                    .map_err(|e| Error::BadValue {
                        key: "load".into(),
                        value: format!("\"{path}\""),
                        expected: format!("a snapshot of this scenario's brain ({e})"),
                    })
            }
            Action::Recall { name } if !self.live.snapshots().contains_key(name) => {
                Err(Error::missing(
                    format!("the recall of `{name}`"),
                    format!("a slot `{name}`"),
                    "store the brain in that slot first",
                ))
            }
            _ => Ok(()),
        }
    }

    /// Queues the brain state of snapshot file `path` for the next tick, kept as slot `name`
    /// (the file is read now; the saved run keeps a copy, so its replay needs no other file).
    pub fn load_snapshot(&mut self, path: &str, name: &str) -> Result<(), Error> {
        let file = std::path::Path::new(path);
        let text = std::fs::read_to_string(file).map_err(|e| Error::io(file, e))?;
        let snapshot = Snapshot::from_json(&text, path)?;
        let absolute = std::fs::canonicalize(file).map_err(|e| Error::io(file, e))?;
        self.act(Action::Load {
            name: name.to_string(),
            path: absolute.display().to_string(),
            snapshot: Box::new(snapshot),
        });
        Ok(())
    }

    /// One tick now, paused or not.
    pub fn step_once(&mut self) {
        self.tick();
    }

    /// Advances by `wall_dt` seconds of wall time at [`Lab::speed`], spending at most
    /// `budget` of computation; returns the ticks run.
    pub fn advance(&mut self, wall_dt: f64, budget: Duration) -> u64 {
        if self.paused || self.failed() {
            self.achieved = 0.0;
            self.owed = 0.0;
            return 0;
        }
        let dt = self.live.experiment().control_dt();
        let wanted = if self.speed.is_finite() {
            self.owed += self.speed * wall_dt / dt;
            let whole = self.owed.floor();
            self.owed -= whole;
            whole as u64
        } else {
            u64::MAX
        };
        let started = Instant::now();
        let mut n = 0;
        while n < wanted && !self.failed() {
            self.tick();
            n += 1;
            if started.elapsed() >= budget {
                // Behind the clock: what could not run is dropped, not owed.
                self.owed = 0.0;
                break;
            }
        }
        if wall_dt > 0.0 {
            let now = n as f64 * dt / wall_dt;
            self.achieved = if self.achieved == 0.0 {
                now
            } else {
                0.8 * self.achieved + 0.2 * now
            };
        }
        n
    }

    /// Starts again from t = 0 with `seed` (or the same seed), forgetting every interaction.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<(), Error> {
        let mut sets = self.source.sets.clone();
        if let Some(s) = seed {
            sets.retain(|x| !x.starts_with("run.seed="));
            sets.push(format!("run.seed={s}"));
        }
        let mut fresh = Self::from_text(&self.source.text, &self.source.file, &sets)?;
        fresh.paused = self.paused;
        fresh.speed = self.speed;
        fresh.drag_stiffness = self.drag_stiffness;
        *self = fresh;
        Ok(())
    }

    /// The scenario of the run so far as TOML: the resolved scenario with `run.duration` set to
    /// the time reached and the interactions appended as `[[event]]`s, so that `somalab run`
    /// on it replays this session. A run stopped before the scenario's own end keeps no
    /// analyses or figures (their windows would lie past its end).
    pub fn replay_toml(&self) -> Result<String, Error> {
        let bad = |reason: String| Error::BadFile {
            file: "scenario.toml".into(),
            reason,
        };
        let mut doc: toml::Table = self
            .scenario
            .resolved_toml
            .parse()
            .map_err(|e| bad(format!("the resolved scenario does not read back ({e})")))?;
        let dt = self.live.experiment().control_dt();
        let duration = self.live.ticks() as f64 * dt;
        if let Some(toml::Value::Table(run)) = doc.get_mut("run") {
            run.insert("duration".into(), toml::Value::Float(duration));
        }
        let shortened = duration < self.scenario.duration() - 0.5 * dt;
        if shortened {
            doc.remove("analysis");
            doc.remove("figure");
        }
        let events: Vec<toml::Value> = self
            .scenario
            .events
            .iter()
            .filter(|e| e.at < duration - 0.5 * dt)
            .chain(&self.interactions)
            .map(|e| toml::Value::Table(event_table(e)))
            .collect();
        if events.is_empty() {
            doc.remove("event");
        } else {
            doc.insert("event".into(), toml::Value::Array(events));
        }
        let mut text = String::from(
            "# A live session of somalab view: the scenario it ran, with every interaction as an\n\
             # [[event]] at the tick it acted; `somalab run` on this file replays the session.\n",
        );
        text.push_str(&toml::to_string(&doc).map_err(|e| bad(e.to_string()))?);
        Ok(text)
    }

    /// The scenario of [`Lab::replay_toml`], parsed, and the outcome so far (the brain's state
    /// now stored as the snapshot `final`, as a headless run stores it).
    pub fn outcome(&self) -> Result<(Scenario, RunOutcome), Error> {
        let loaded: Vec<(String, Snapshot)> = self
            .interactions
            .iter()
            .filter_map(|e| match &e.action {
                Action::Load { path, snapshot, .. } => Some((path.clone(), (**snapshot).clone())),
                _ => None,
            })
            .collect();
        let sc = Scenario::parse_preloaded(&self.replay_toml()?, "scenario.toml", &[], &loaded)?;
        let mut snapshots: BTreeMap<String, Snapshot> = self.live.snapshots().clone();
        snapshots.insert("final".into(), self.brain_snapshot());
        let outcome = RunOutcome {
            recording: self.live.recording().clone(),
            events: self.live.events().to_vec(),
            snapshots,
            failure: self.live.failure().cloned(),
            ticks: self.live.ticks(),
        };
        Ok((sc, outcome))
    }
}

/// One event as a scenario file's `[[event]]` table.
fn event_table(e: &Event) -> toml::Table {
    let mut t = toml::Table::new();
    t.insert("at".into(), toml::Value::Float(e.at));
    let text = |s: &str| toml::Value::String(s.to_string());
    match &e.action {
        Action::Freeze => {
            t.insert("action".into(), text("freeze"));
        }
        Action::Unfreeze => {
            t.insert("action".into(), text("unfreeze"));
        }
        Action::Set { target, key, value } => {
            let side = target.section();
            t.insert("action".into(), text("set"));
            t.insert("key".into(), text(&format!("{side}.{key}")));
            t.insert(
                "value".into(),
                match value {
                    Value::Num(x) => toml::Value::Float(*x),
                    Value::Bool(b) => toml::Value::Boolean(*b),
                    Value::Text(s) => text(s),
                },
            );
        }
        Action::Push {
            part,
            force,
            duration,
        } => {
            t.insert("action".into(), text("push"));
            t.insert("part".into(), text(part));
            t.insert(
                "force".into(),
                toml::Value::Array(force.iter().map(|f| toml::Value::Float(*f)).collect()),
            );
            t.insert("duration".into(), toml::Value::Float(*duration));
        }
        Action::Store { name } => {
            t.insert("action".into(), text("store"));
            t.insert("name".into(), text(name));
        }
        Action::Recall { name } => {
            t.insert("action".into(), text("recall"));
            t.insert("name".into(), text(name));
        }
        Action::Load { name, path, .. } => {
            t.insert("action".into(), text("load"));
            t.insert("name".into(), text(name));
            t.insert("path".into(), text(path));
        }
    }
    t
}
