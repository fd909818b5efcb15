//! somalab's experiments as a library: a scenario (a typed, checked configuration) and a seed
//! go in; metrics come back, and figures, tables and the closed loop's recording go to a
//! [`somalab_core::Sink`]. Nothing here touches a file: the command line's run directory is one
//! sink, [`somalab_core::MemorySink`] another.
//!
//! Module graph (no cycle): `config` ← `analyses`, `figs`, `tasks` ← `kinds` ← `scenario`
//! (the parser) and `closed_loop` ← [`run`].

pub mod analyses;
pub mod catalog;
pub mod closed_loop;
pub mod config;
pub mod figs;
pub mod kinds;
mod out;
pub mod scenario;
pub mod sweep;
pub mod tasks;

pub use closed_loop::LoopReport;
pub use config::{Scenario, Section};

use somalab_core::{Error, Metrics, Observer, Sink};

/// What a run of any scenario reports back.
#[derive(Debug, Clone)]
pub enum Report {
    /// A closed-loop run.
    Loop(LoopReport),
    /// A `[task]` experiment's metrics.
    Task(Metrics),
}

impl Report {
    /// The metrics, whichever kind of run made them.
    pub fn metrics(&self) -> &Metrics {
        match self {
            Report::Loop(r) => &r.metrics,
            Report::Task(m) => m,
        }
    }
}

/// Runs a scenario: its `[task]` when it has one, else the closed loop of its body and brain.
/// Products go to `sink`; `observer` watches the closed loop's ticks (tasks report no ticks).
pub fn run(
    sc: &Scenario,
    sink: &mut dyn Sink,
    observer: &mut dyn Observer,
) -> Result<Report, Error> {
    match &sc.task {
        Some(task) => Ok(Report::Task((kinds::task(&task.kind)?.run)(
            sc, task, sink,
        )?)),
        None => Ok(Report::Loop(closed_loop::run(sc, sink, observer)?)),
    }
}
