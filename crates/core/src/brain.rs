//! The `Brain` trait: a learning controller from sensor values to motor values.

use crate::error::Error;
use crate::inspect::Inspect;
use crate::param::{ParamSpec, Value};
use crate::snapshot::Snapshot;

/// A controller over plain slices, so the same brain drives a simulation or a real robot.
pub trait Brain: Inspect + Send {
    /// Short name of the rule (`dep`, …), also the snapshot's `brain` field.
    fn kind(&self) -> &'static str;
    /// Number of sensor values expected by [`Brain::step`].
    fn n_inputs(&self) -> usize;
    /// Number of motor values written by [`Brain::step`].
    fn n_outputs(&self) -> usize;
    /// One control tick: learn from the newest sensors `x` (if learning is on), then write `y`.
    /// Must not allocate.
    fn step(&mut self, x: &[f64], y: &mut [f64]);
    /// Turns learning on or off (off: the acting weights are frozen).
    fn set_learning(&mut self, on: bool);
    /// Whether learning is on.
    fn learning(&self) -> bool;
    /// The parameters [`Brain::set_param`] accepts during a run, with their bounds, unit and
    /// help; each spec's `default` holds the value now.
    fn live_params(&self) -> Vec<ParamSpec> {
        Vec::new()
    }
    /// Changes a parameter while running.
    fn set_param(&mut self, key: &str, value: &Value) -> Result<(), Error>;
    /// Multiply-adds of an average tick over a run of `ticks` ticks, for the resource bound
    /// ([`crate::limits::check_loop`]); by default one pass over an outputs × inputs matrix.
    fn work_per_tick(&self, _ticks: f64) -> f64 {
        self.n_inputs() as f64 * self.n_outputs() as f64
    }
    /// The whole learned state, for store and recall.
    fn snapshot(&self) -> Snapshot;
    /// Restores a state from [`Brain::snapshot`]; shapes and kind must match.
    fn restore(&mut self, snapshot: &Snapshot) -> Result<(), Error>;
}
