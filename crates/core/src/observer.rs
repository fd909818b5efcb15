//! Observers: watch the closed loop tick by tick without owning it (a live viewer, a progress
//! bar, a streaming plot). The loop calls them after the brain has acted and before the body
//! moves, so `sensors` and `motors` are the pair that the brain saw and wrote at time `t`.

use crate::body::Body;
use crate::brain::Brain;
use crate::experiment::LoggedEvent;

/// One control tick as an observer sees it.
pub struct Tick<'a> {
    /// Tick index from 0.
    pub index: u64,
    /// Time in s.
    pub t: f64,
    /// Sensor values the brain saw (noise included).
    pub sensors: &'a [f64],
    /// Motor values the brain wrote.
    pub motors: &'a [f64],
    /// The body (probes, inspectables, scene).
    pub body: &'a dyn Body,
    /// The brain (inspectables such as `C_hat`).
    pub brain: &'a dyn Brain,
}

/// Watches a running experiment. Every method has an empty default.
pub trait Observer {
    /// Called at every control tick; must not be slow, the loop waits for it.
    fn on_tick(&mut self, _tick: &Tick<'_>) {}
    /// Called when a scheduled event has fired.
    fn on_event(&mut self, _event: &LoggedEvent) {}
    /// Called about once per simulated second, and at the end, with the simulated time.
    fn on_progress(&mut self, _t: f64) {}
}

/// An observer that only follows progress, through a closure.
pub struct OnProgress<F: FnMut(f64)>(pub F);

impl<F: FnMut(f64)> Observer for OnProgress<F> {
    fn on_progress(&mut self, t: f64) {
        (self.0)(t)
    }
}

/// An observer that watches nothing.
#[derive(Debug, Default, Clone, Copy)]
pub struct Quiet;

impl Observer for Quiet {}
