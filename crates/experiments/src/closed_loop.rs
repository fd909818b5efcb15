//! A `[body]` + `[brain]` scenario: the body and brain are built from the registry of kinds,
//! wired by [`somalab_core::Experiment`], run, and their recording analysed and drawn.

use somalab_core::experiment::RunOutcome;
use somalab_core::{Error, Experiment, Metrics, Observer, Recording, Schedule, SimFailure, Sink};

use crate::config::Scenario;
use crate::{analyses, figs, kinds};

/// What a closed-loop run reports back besides what went to the sink.
#[derive(Debug, Clone)]
pub struct LoopReport {
    /// The analyses' metrics (empty when the run failed or its analysis did).
    pub metrics: Metrics,
    /// Why the simulation stopped early, if it did; the recording ends there.
    pub failure: Option<SimFailure>,
    /// Why the analyses or figures failed on a complete recording, if they did.
    pub analysis_error: Option<Error>,
    /// Control ticks run.
    pub ticks: u64,
    /// Simulated seconds run.
    pub simulated_s: f64,
}

/// Builds the scenario's experiment: body and brain from their kinds, sizes checked.
pub fn build(sc: &Scenario) -> Result<Experiment, Error> {
    let body = kinds::body(&sc.body_kind)?.build(&sc.body, sc.seed())?;
    let context = kinds::BrainContext {
        n_sensors: body.sensors().len(),
        n_motors: Some(body.motors().len()),
        dt: sc.dt(),
        seed: sc.seed(),
    };
    let brain = kinds::brain(&sc.brain_kind)?.build(&sc.brain, &context)?;
    Experiment::new(
        body,
        brain,
        sc.run_params.control_hz,
        sc.run_params.sensor_noise,
        sc.seed(),
        Schedule::new(sc.events.clone()),
        sc.record.clone(),
    )
}

/// Runs the closed loop for the scenario's duration, hands the recording (with the brain's
/// final state stored as the snapshot `final`) to `sink`, then analyses and draws it.
pub fn run(
    sc: &Scenario,
    sink: &mut dyn Sink,
    observer: &mut dyn Observer,
) -> Result<LoopReport, Error> {
    let mut exp = build(sc)?;
    let mut outcome: RunOutcome = exp.run(sc.duration(), observer)?;
    outcome
        .snapshots
        .insert("final".into(), exp.brain().snapshot());
    sink.recording(&outcome)?;
    let (metrics, analysis_error) = if outcome.failure.is_none() {
        match report(sc, &outcome.recording, sink) {
            Ok(m) => (m, None),
            Err(e) => (Metrics::default(), Some(e)),
        }
    } else {
        (Metrics::default(), None)
    };
    Ok(LoopReport {
        metrics,
        failure: outcome.failure,
        analysis_error,
        ticks: outcome.ticks,
        simulated_s: outcome.ticks as f64 * sc.dt(),
    })
}

/// The analyses and figures of a recording (a fresh one, or one read back from a run).
pub fn report(sc: &Scenario, rec: &Recording, sink: &mut dyn Sink) -> Result<Metrics, Error> {
    let metrics = analyses::analyse(sc, rec)?;
    figs::draw(sc, rec, sink)?;
    Ok(metrics)
}
