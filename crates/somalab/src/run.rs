//! `somalab run`: a scenario → an experiment → a run directory with record, metrics and figures.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::json;
use somalab_bodies::build_body;
use somalab_brains::build_brain;
use somalab_core::{Error, Experiment, Recording, Schedule, RNG_ALGORITHM};

use crate::analyses::{analyse, Metrics};
use crate::rundir::{timestamps, PendingDir};
use crate::scenario::Scenario;

/// somalab's version.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
/// The git revision the binary was built from.
pub const GIT_REV: &str = env!("SOMALAB_GIT_REV");

/// What a finished run reports back.
pub struct RunSummary {
    /// The run directory.
    pub dir: PathBuf,
    /// The metrics.
    pub metrics: Metrics,
    /// Whether the run reached its end.
    pub complete: bool,
    /// The failure, in words, when it did not.
    pub failure: Option<String>,
    /// Wall time of the simulation, s.
    pub wall_s: f64,
    /// Simulated time, s.
    pub sim_s: f64,
}

/// Options of one run.
pub struct RunOptions {
    /// Output directory (default `runs/NAME-TIMESTAMP`).
    pub out: Option<PathBuf>,
    /// Show a progress bar (only on a terminal, and only for runs longer than ~2 s).
    pub progress: bool,
    /// Print nothing but errors.
    pub quiet: bool,
}

fn events_csv(events: &[somalab_core::experiment::LoggedEvent]) -> String {
    let mut s = String::from("t,event,detail\n");
    for e in events {
        s.push_str(&format!(
            "{},{},\"{}\"\n",
            e.t,
            e.what,
            e.detail.replace('"', "'")
        ));
    }
    s
}

/// Runs a parsed scenario and writes its run directory.
pub fn run(sc: &Scenario, opts: &RunOptions, command_line: &str) -> Result<RunSummary, Error> {
    if let Some(task) = &sc.task {
        return run_task(sc, task, opts, command_line);
    }
    let dt = sc.dt();
    let body = build_body(&sc.body_kind, &sc.body, sc.seed())?;
    let n_sensors = body.sensors().len();
    let brain = build_brain(&sc.brain_kind, &sc.brain, n_sensors, dt)?;
    let mut exp = Experiment::new(
        body,
        brain,
        sc.run.num("control_hz"),
        sc.run.num("sensor_noise"),
        sc.seed(),
        Schedule::new(sc.events.clone()),
        sc.record.clone(),
    )?;
    let (stamp, iso) = timestamps();
    let target = opts
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(format!("{}-{stamp}", sc.name)));
    let pending = PendingDir::start(target)?;

    let duration = sc.duration();
    // The bar appears only on a terminal, and only once a run has taken two seconds.
    let bar = (opts.progress && !opts.quiet && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::with_draw_target(
            Some((duration * 10.0) as u64),
            indicatif::ProgressDrawTarget::hidden(),
        );
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{prefix} [{bar:40}] {msg} sim s  ({elapsed} elapsed, ~{eta} left)",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b.set_prefix(sc.name.clone());
        b
    });
    let started = Instant::now();
    let mut shown = false;
    let mut progress = |t: f64| {
        if let Some(b) = &bar {
            if !shown && started.elapsed().as_secs_f64() > 2.0 {
                b.set_draw_target(indicatif::ProgressDrawTarget::stderr());
                shown = true;
            }
            b.set_position((t * 10.0) as u64);
            b.set_message(format!("{t:.0}/{duration:.0}"));
        }
    };
    let outcome = exp.run(duration, &mut progress)?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let wall_s = started.elapsed().as_secs_f64();
    let sim_s = outcome.ticks as f64 * dt;
    let rec = &outcome.recording;

    pending.write("scenario.toml", sc.resolved_toml.as_bytes())?;
    pending.write("record.csv", rec.to_csv().as_bytes())?;
    for m in rec.matrices.iter().chain(&rec.constants) {
        pending.write(
            &format!("matrices/{}.csv", m.name),
            Recording::matrix_csv(m).as_bytes(),
        )?;
    }
    pending.write("events.csv", events_csv(&outcome.events).as_bytes())?;
    for (name, s) in &outcome.snapshots {
        pending.write(&format!("snapshots/{name}.json"), s.to_json().as_bytes())?;
    }
    let final_snapshot = exp.brain().snapshot();
    pending.write("snapshots/final.json", final_snapshot.to_json().as_bytes())?;

    let complete = outcome.failure.is_none();
    let (metrics, figures, analysis_error) = if complete {
        match report_into(sc, rec, &pending.tmp) {
            Ok((m, f)) => (m, f, None),
            Err(e) => (Metrics::default(), Vec::new(), Some(e.to_string())),
        }
    } else {
        (Metrics::default(), Vec::new(), None)
    };
    let failure = outcome.failure.as_ref().map(|f| f.to_string());
    let manifest = json!({
        "somalab_version": VERSION,
        "git_revision": GIT_REV,
        "scenario": sc.name,
        "created_utc": iso,
        "command_line": command_line,
        "seed": sc.seed(),
        "rng": RNG_ALGORITHM,
        "complete": complete && analysis_error.is_none(),
        "failure": outcome.failure.as_ref().map(|f| json!({
            "time_s": f.time, "channel": f.channel, "value": if f.value.is_finite() { json!(f.value) } else { json!(f.value.to_string()) }, "reason": f.reason,
        })),
        "analysis_error": analysis_error,
        "timings": {
            "wall_s": wall_s,
            "simulated_s": sim_s,
            "real_time_factor": if wall_s > 0.0 { sim_s / wall_s } else { 0.0 },
            "ticks": outcome.ticks,
        },
        "files": {
            "record": "record.csv", "events": "events.csv", "metrics": "metrics.json",
            "figures": figures,
            "matrices": rec.matrices.iter().chain(&rec.constants).map(|m| format!("matrices/{}.csv", m.name)).collect::<Vec<_>>(),
        },
        "config": toml::from_str::<toml::Table>(&sc.resolved_toml).ok().map(|t| serde_json::to_value(t).unwrap_or_default()),
    });
    pending.write(
        "manifest.json",
        serde_json::to_string_pretty(&manifest)
            .unwrap_or_default()
            .as_bytes(),
    )?;
    let dir = pending.commit()?;
    if let Some(e) = analysis_error {
        return Err(Error::Other(format!(
            "the run finished but its analysis failed: {e} (record kept in {})",
            dir.display()
        )));
    }
    Ok(RunSummary {
        dir,
        metrics,
        complete,
        failure,
        wall_s,
        sim_s,
    })
}

/// A `[task]` scenario: the offline experiment writes metrics and figures; there is no record.
fn run_task(
    sc: &Scenario,
    task: &crate::scenario::Section,
    opts: &RunOptions,
    command_line: &str,
) -> Result<RunSummary, Error> {
    let (stamp, iso) = timestamps();
    let target = opts
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(format!("{}-{stamp}", sc.name)));
    let pending = PendingDir::start(target)?;
    pending.write("scenario.toml", sc.resolved_toml.as_bytes())?;
    let started = Instant::now();
    let (metrics, figures) = crate::tasks::run(sc, task, &pending.tmp)?;
    let wall_s = started.elapsed().as_secs_f64();
    pending.write(
        "metrics.json",
        serde_json::to_string_pretty(&metrics.to_json())
            .unwrap_or_default()
            .as_bytes(),
    )?;
    let manifest = json!({
        "somalab_version": VERSION,
        "git_revision": GIT_REV,
        "scenario": sc.name,
        "task": task.kind,
        "created_utc": iso,
        "command_line": command_line,
        "seed": sc.seed(),
        "rng": RNG_ALGORITHM,
        "complete": true,
        "failure": null,
        "timings": { "wall_s": wall_s },
        "files": { "metrics": "metrics.json", "figures": figures },
        "config": toml::from_str::<toml::Table>(&sc.resolved_toml).ok().map(|t| serde_json::to_value(t).unwrap_or_default()),
    });
    pending.write(
        "manifest.json",
        serde_json::to_string_pretty(&manifest)
            .unwrap_or_default()
            .as_bytes(),
    )?;
    let dir = pending.commit()?;
    Ok(RunSummary {
        dir,
        metrics,
        complete: true,
        failure: None,
        wall_s,
        sim_s: 0.0,
    })
}

/// Analyses and figures of a recording, written into `dir` (metrics.json, figures/).
pub fn report_into(
    sc: &Scenario,
    rec: &Recording,
    dir: &Path,
) -> Result<(Metrics, Vec<String>), Error> {
    let metrics = analyse(sc, rec)?;
    crate::rundir::write_atomic(
        &dir.join("metrics.json"),
        serde_json::to_string_pretty(&metrics.to_json())
            .unwrap_or_default()
            .as_bytes(),
    )?;
    let figures = crate::figs::draw(sc, rec, &dir.join("figures"))?;
    Ok((metrics, figures))
}

/// `somalab report RUN_DIR`: redraws metrics and figures from a run directory's recording.
pub fn report(dir: &Path) -> Result<(Metrics, Vec<String>), Error> {
    let read = |rel: &str| {
        let p = dir.join(rel);
        std::fs::read_to_string(&p).map_err(|e| Error::BadFile {
            file: p.display().to_string(),
            reason: format!(
                "cannot read it ({e}); is {} a somalab run directory?",
                dir.display()
            ),
        })
    };
    let sc = Scenario::parse(&read("scenario.toml")?, "scenario.toml", &[])?;
    if let Some(task) = &sc.task {
        // Tasks are deterministic for their seed: rerun them to redraw.
        let (m, figures) = crate::tasks::run(&sc, task, dir)?;
        crate::rundir::write_atomic(
            &dir.join("metrics.json"),
            serde_json::to_string_pretty(&m.to_json())
                .unwrap_or_default()
                .as_bytes(),
        )?;
        return Ok((m, figures));
    }
    let mut rec = Recording::from_csv(&read("record.csv")?, "record.csv")?;
    for name in sc.record.matrices.iter() {
        let rel = format!("matrices/{name}.csv");
        if let Ok(text) = read(&rel) {
            rec.matrices
                .push(Recording::matrix_from_csv(name, &text, &rel)?);
        }
    }
    for name in sc.record.constants.iter() {
        let rel = format!("matrices/{name}.csv");
        if let Ok(text) = read(&rel) {
            rec.constants
                .push(Recording::matrix_from_csv(name, &text, &rel)?);
        }
    }
    report_into(&sc, &rec, dir)
}
