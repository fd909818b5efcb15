//! The event schedule: what happens when during a run (freeze learning, set a parameter, push
//! the body, store or recall a brain snapshot).

use serde::Serialize;

use crate::param::Value;
use crate::snapshot::Snapshot;

/// Which side of the loop a parameter change goes to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Target {
    /// The brain.
    Brain,
    /// The body.
    Body,
    /// The wiring between them (`run.sensor_noise`).
    Run,
}

/// What an event does.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "action", rename_all = "snake_case")]
pub enum Action {
    /// Stop learning: the acting weights stay as they are.
    Freeze,
    /// Resume learning.
    Unfreeze,
    /// Change a parameter.
    Set {
        /// Brain or body.
        target: Target,
        /// Parameter key.
        key: String,
        /// New value.
        value: Value,
    },
    /// Push a body part with a force for a while.
    Push {
        /// Part name (`tip`, `bob` …).
        part: String,
        /// Force in N, world frame.
        force: [f64; 3],
        /// Duration in s.
        duration: f64,
    },
    /// Store the brain's state under a name (also written to `snapshots/NAME.json`).
    Store {
        /// Snapshot name.
        name: String,
    },
    /// Restore a stored state.
    Recall {
        /// Snapshot name.
        name: String,
    },
    /// Restore a state read from a snapshot file (read when the scenario was read, so firing
    /// it touches no file); it is also kept as a stored snapshot under `name`.
    Load {
        /// The name it is stored under (and written as `snapshots/NAME.json`).
        name: String,
        /// The file it came from, as the scenario wrote it.
        path: String,
        /// The state.
        snapshot: Box<Snapshot>,
    },
}

impl Target {
    /// The scenario section its keys live in: `brain`, `body` or `run`.
    pub fn section(self) -> &'static str {
        match self {
            Target::Brain => "brain",
            Target::Body => "body",
            Target::Run => "run",
        }
    }
}

/// The wiring's parameters that may change during a run, as `run.KEY` events set them.
pub const LIVE_RUN_KEYS: &[&str] = &["sensor_noise"];

impl Action {
    /// Whether the action sets a parameter of the wiring (`run.KEY`), which the side that adds
    /// the sensor noise fires: the experiment, or across the network bridge the robot.
    pub fn acts_on_wiring(&self) -> bool {
        matches!(
            self,
            Action::Set {
                target: Target::Run,
                ..
            }
        )
    }

    /// Whether the action acts on the body (a push, a `set` of `body.KEY`); all others act on
    /// the brain. Across the network bridge each side fires its own.
    pub fn acts_on_body(&self) -> bool {
        matches!(
            self,
            Action::Push { .. }
                | Action::Set {
                    target: Target::Body,
                    ..
                }
        )
    }
}

/// One scheduled event.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Event {
    /// Time in seconds.
    pub at: f64,
    /// What happens.
    #[serde(flatten)]
    pub action: Action,
}

/// Events in time order; fired by the experiment loop at the first tick at or after their time.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Schedule {
    events: Vec<Event>,
    next: usize,
}

impl Schedule {
    /// A schedule from events in any order (ties keep their given order).
    pub fn new(mut events: Vec<Event>) -> Self {
        events.sort_by(|a, b| a.at.total_cmp(&b.at));
        Self { events, next: 0 }
    }

    /// All events.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// The next due event at time `t` (with half a tick of slack `eps`), advancing the cursor.
    pub fn pop_due(&mut self, t: f64, eps: f64) -> Option<&Event> {
        let e = self.events.get(self.next)?;
        if e.at <= t + eps {
            self.next += 1;
            Some(&self.events[self.next - 1])
        } else {
            None
        }
    }
}
