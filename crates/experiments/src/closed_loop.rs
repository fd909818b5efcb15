//! A `[body]` + `[brain]` scenario: the body and brain are built from the registry of kinds,
//! wired by [`somalab_core::Experiment`], run, and their recording analysed and drawn.

use somalab_core::experiment::fire_on_body;
use somalab_core::experiment::RunOutcome;
use somalab_core::{
    Action, Body, Error, Experiment, Metrics, Observer, Recording, Schedule, SimFailure, Sink,
    Snapshot,
};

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

/// Whether `wanted` names a column of `columns`: exactly, or as a prefix followed by digits
/// (`x` for `x0`, `x1` …), as [`crate::analyses::select`] reads it.
fn names_a_column(wanted: &str, columns: &[&str]) -> bool {
    columns.iter().any(|c| {
        *c == wanted
            || c.strip_prefix(wanted)
                .is_some_and(|rest| !rest.is_empty() && rest.bytes().all(|b| b.is_ascii_digit()))
    })
}

/// What only the built body can tell, checked before the run (issue 18, class 4): the
/// events that act on the body (pushes and sets, tried on a separate copy of the body, so the
/// run's own body is untouched), and the channels that analyses and figures name.
pub fn check_against_body(sc: &Scenario, body: &dyn Body) -> Result<(), Error> {
    // Pushes and run-time sets, tried in order on a separate copy of the body: what the body
    // would refuse mid-run is refused now.
    let body_events: Vec<(usize, &Action)> = sc
        .events
        .iter()
        .enumerate()
        .filter(|(_, e)| e.action.acts_on_body())
        .map(|(i, e)| (i, &e.action))
        .collect();
    if !body_events.is_empty() {
        let mut probe = kinds::body(&sc.body_kind)?.build(&sc.body, sc.seed())?;
        for (i, action) in body_events {
            let at = sc.events[i].at;
            fire_on_body(action, at, probe.as_mut()).map_err(|e| match e {
                Error::BadValue {
                    key,
                    value,
                    expected,
                } => Error::BadValue {
                    key: if matches!(action, Action::Push { .. }) {
                        format!("event[{i}].part")
                    } else {
                        key
                    },
                    value,
                    expected,
                },
                other => other,
            })?;
        }
    }
    let columns: Vec<&str> = body
        .sensors()
        .iter()
        .chain(body.motors())
        .chain(body.probes())
        .map(|c| c.name.as_str())
        .collect();
    let sections = sc
        .analyses
        .iter()
        .enumerate()
        .map(|(i, s)| ("analysis", i, s))
        .chain(sc.figures.iter().enumerate().map(|(i, s)| ("figure", i, s)));
    for (what, i, sec) in sections {
        for key in ["channels", "force", "motor"] {
            // An empty list selects nothing: refused rather than analysed into no value.
            if sec.lists.get(key).is_some_and(Vec::is_empty) {
                return Err(Error::BadValue {
                    key: format!("{what}[{i}].{key}"),
                    value: "[]".into(),
                    expected: "at least one channel name, or no key for the kind's default".into(),
                });
            }
            for wanted in sec.lists.get(key).into_iter().flatten() {
                if !names_a_column(wanted, &columns) {
                    return Err(Error::BadValue {
                        key: format!("{what}[{i}].{key}"),
                        value: format!("\"{wanted}\""),
                        expected: format!(
                            "a channel of the {} body (or the prefix of numbered ones, e.g. \
                             \"x\" for x0, x1 …): {}",
                            sc.body_kind,
                            columns.join(", ")
                        ),
                    });
                }
            }
        }
    }
    Ok(())
}

/// Checks that `snapshot` fits the scenario's brain (its kind and shapes) by restoring it into
/// a separate copy of that brain, so a `load` is refused before the run, not in the middle.
pub fn check_snapshot(sc: &Scenario, body: &dyn Body, snapshot: &Snapshot) -> Result<(), Error> {
    let context = brain_context(sc, body);
    let mut probe = kinds::brain(&sc.brain_kind)?.build(&sc.brain, &context)?;
    probe.restore(snapshot)
}

fn brain_context(sc: &Scenario, body: &dyn Body) -> kinds::BrainContext {
    kinds::BrainContext {
        n_sensors: body.sensors().len(),
        n_motors: Some(body.motors().len()),
        dt: sc.dt(),
        seed: sc.seed(),
    }
}

/// Builds the scenario's experiment: body and brain from their kinds, sizes checked, and
/// what the scenario names of the body (channels, parts) checked against it.
pub fn build(sc: &Scenario) -> Result<Experiment, Error> {
    analyses::schedule::check(sc)?;
    let body = kinds::body(&sc.body_kind)?.build(&sc.body, sc.seed())?;
    check_against_body(sc, body.as_ref())?;
    body.check_control_period(sc.dt())?;
    for (i, e) in sc.events.iter().enumerate() {
        if let Action::Load { path, snapshot, .. } = &e.action {
            check_snapshot(sc, body.as_ref(), snapshot).map_err(|err| Error::BadValue {
                key: format!("event[{i}].path"),
                value: format!("\"{path}\""),
                expected: format!("a snapshot of this scenario's brain ({err})"),
            })?;
        }
    }
    let context = brain_context(sc, body.as_ref());
    let brain = kinds::brain(&sc.brain_kind)?.build(&sc.brain, &context)?;
    check_brain_events(sc, &context)?;
    somalab_core::limits::check_loop(
        sc.duration(),
        sc.run_params.control_hz,
        brain.as_ref(),
        body.sensors().len() + body.motors().len() + body.probes().len(),
        &sc.record,
        sc.analyses
            .iter()
            .any(|a| a.kind == "eigen" || a.kind == "wheel")
            || sc.figures.iter().any(|f| f.kind.starts_with("eigen")),
    )?;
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

/// The brain's events (sets, freezes, stores, recalls, loads), fired in time order on a
/// separate copy of the brain: what the brain would refuse mid-run is refused now.
fn check_brain_events(sc: &Scenario, context: &kinds::BrainContext) -> Result<(), Error> {
    let mut events: Vec<(usize, &somalab_core::Event)> = sc
        .events
        .iter()
        .enumerate()
        .filter(|(_, e)| !e.action.acts_on_body() && !e.action.acts_on_wiring())
        .collect();
    if events.is_empty() {
        return Ok(());
    }
    events.sort_by(|a, b| a.1.at.total_cmp(&b.1.at));
    let mut probe = kinds::brain(&sc.brain_kind)?.build(&sc.brain, context)?;
    let mut snapshots = std::collections::BTreeMap::new();
    for (i, e) in events {
        somalab_core::experiment::fire_on_brain(&e.action, e.at, probe.as_mut(), &mut snapshots)
            .map_err(|err| match err {
                Error::BadValue {
                    key,
                    value,
                    expected,
                } => Error::BadValue {
                    key: format!("event[{i}]: {key}"),
                    value,
                    expected,
                },
                other => other,
            })?;
    }
    Ok(())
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
