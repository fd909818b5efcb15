//! `somalab run`: a scenario → the library's experiment → a run directory (the [`DirSink`]),
//! with its manifest. `somalab report`: the analyses and figures again, from a run directory.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;
use somalab_core::experiment::RunOutcome;
use somalab_core::{Error, Metrics, OnProgress, Sink, RNG_ALGORITHM};
use somalab_experiments::scenario::Scenario;
use somalab_experiments::{closed_loop, LoopReport, Report};

use crate::csvio;
use crate::dirsink::DirSink;
use crate::rundir::{timestamps, write_atomic, PendingDir};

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
    /// Simulated time, s (0 for a task).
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

/// Where and why a closed loop stopped early.
#[derive(Serialize)]
struct FailureEntry {
    time_s: f64,
    channel: String,
    /// The value as JSON can hold it: a number, or its text when not finite.
    value: serde_json::Value,
    reason: String,
}

impl FailureEntry {
    fn of(f: &somalab_core::SimFailure) -> Self {
        FailureEntry {
            time_s: f.time,
            channel: f.channel.clone(),
            value: if f.value.is_finite() {
                serde_json::json!(f.value)
            } else {
                serde_json::json!(f.value.to_string())
            },
            reason: f.reason.clone(),
        }
    }
}

#[derive(Serialize)]
struct Timings {
    wall_s: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    simulated_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    real_time_factor: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    ticks: Option<u64>,
}

#[derive(Serialize)]
struct Files {
    #[serde(skip_serializing_if = "Option::is_none")]
    record: Option<&'static str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    events: Option<&'static str>,
    metrics: &'static str,
    figures: Vec<String>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    matrices: Vec<String>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    other: Vec<String>,
}

/// `manifest.json`: what ran, from which source, with which seed, and how it ended.
#[derive(Serialize)]
struct Manifest<'a> {
    somalab_version: &'static str,
    git_revision: &'static str,
    scenario: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    task: Option<&'a str>,
    created_utc: String,
    command_line: &'a str,
    seed: u64,
    rng: &'static str,
    complete: bool,
    failure: Option<FailureEntry>,
    #[serde(skip_serializing_if = "Option::is_none")]
    analysis_error: Option<String>,
    /// What stopped a run that did not finish, in words (a task's failure, a write that failed).
    #[serde(skip_serializing_if = "Option::is_none")]
    error: Option<String>,
    timings: Timings,
    files: Files,
    #[serde(skip_serializing_if = "Option::is_none")]
    bridge: Option<serde_json::Value>,
    config: Option<serde_json::Value>,
}

fn json_text(what: &str, v: &impl Serialize) -> Result<Vec<u8>, Error> {
    serde_json::to_string_pretty(v)
        .map(String::into_bytes)
        .map_err(|e| Error::Other(format!("{what}: {e}")))
}

/// A progress bar that appears only on a terminal, and only once a run has taken two seconds.
fn progress_bar(sc: &Scenario, opts: &RunOptions) -> Option<indicatif::ProgressBar> {
    let duration = sc.duration();
    (opts.progress && !opts.quiet && sc.task.is_none() && std::io::stderr().is_terminal()).then(
        || {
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
        },
    )
}

fn resolved_config(sc: &Scenario) -> Option<serde_json::Value> {
    toml::from_str::<toml::Table>(&sc.resolved_toml)
        .ok()
        .and_then(|t| serde_json::to_value(t).ok())
}

/// The manifest of a closed loop, in-process or across the bridge.
fn loop_manifest<'a>(
    sc: &'a Scenario,
    r: &LoopReport,
    sink: &DirSink<'_>,
    wall_s: f64,
    command_line: &'a str,
    iso: String,
    bridge: Option<serde_json::Value>,
) -> Manifest<'a> {
    let sim_s = r.simulated_s;
    Manifest {
        somalab_version: VERSION,
        git_revision: GIT_REV,
        scenario: &sc.name,
        task: None,
        created_utc: iso,
        command_line,
        seed: sc.seed(),
        rng: RNG_ALGORITHM,
        complete: r.failure.is_none() && r.analysis_error.is_none(),
        failure: r.failure.as_ref().map(FailureEntry::of),
        analysis_error: r.analysis_error.as_ref().map(|e| e.to_string()),
        error: None,
        timings: Timings {
            wall_s,
            simulated_s: Some(sim_s),
            real_time_factor: Some(if wall_s > 0.0 { sim_s / wall_s } else { 0.0 }),
            ticks: Some(r.ticks),
        },
        files: Files {
            record: Some("record.csv"),
            events: Some("events.csv"),
            metrics: "metrics.json",
            figures: sink.figures.clone(),
            matrices: sink.matrices.clone(),
            other: sink.files.clone(),
        },
        bridge,
        config: resolved_config(sc),
    }
}

/// The manifest of a `[task]`, or of any run that stopped with error `error` before it had a
/// report: then `complete: false`, the error in words, and for a simulation failure its time,
/// channel and value.
fn task_manifest<'a>(
    sc: &'a Scenario,
    error: Option<&Error>,
    sink: &DirSink<'_>,
    wall_s: f64,
    command_line: &'a str,
    iso: String,
) -> Manifest<'a> {
    Manifest {
        somalab_version: VERSION,
        git_revision: GIT_REV,
        scenario: &sc.name,
        task: sc.task.as_ref().map(|t| t.kind.as_str()),
        created_utc: iso,
        command_line,
        seed: sc.seed(),
        rng: RNG_ALGORITHM,
        complete: error.is_none(),
        failure: match error {
            Some(Error::Sim(f)) => Some(FailureEntry::of(f)),
            _ => None,
        },
        analysis_error: None,
        error: error.map(|e| e.to_string()),
        timings: Timings {
            wall_s,
            simulated_s: None,
            real_time_factor: None,
            ticks: None,
        },
        files: Files {
            record: None,
            events: None,
            metrics: "metrics.json",
            figures: sink.figures.clone(),
            matrices: sink.matrices.clone(),
            other: sink.files.clone(),
        },
        bridge: None,
        config: resolved_config(sc),
    }
}

/// How a run was started, for its manifest.
pub(crate) struct RanAs<'a> {
    /// The command line.
    pub command_line: &'a str,
    /// Start time, ISO 8601 UTC.
    pub created_utc: String,
    /// Wall time, s.
    pub wall_s: f64,
}

/// Writes a closed loop that ran elsewhere (across the bridge) into `pending`: the outcome's
/// recording, events and snapshots, the analyses and figures when `analyse` and the run is
/// complete, metrics, and a manifest with the bridge's `bridge` entry; then commits it.
pub(crate) fn commit_outcome(
    sc: &Scenario,
    pending: PendingDir,
    outcome: &RunOutcome,
    analyse: bool,
    how: RanAs<'_>,
    bridge: Option<serde_json::Value>,
) -> Result<(PathBuf, LoopReport), Error> {
    let RanAs {
        command_line,
        created_utc: iso,
        wall_s,
    } = how;
    let mut sink = DirSink::new(&pending);
    sink.recording(outcome)?;
    let complete_record = outcome.failure.is_none() && outcome.recording.rows() > 0;
    let (metrics, analysis_error) = if analyse && complete_record {
        match closed_loop::report(sc, &outcome.recording, &mut sink) {
            Ok(m) => (m, None),
            Err(e) => (Metrics::default(), Some(e)),
        }
    } else {
        (Metrics::default(), None)
    };
    let report = LoopReport {
        metrics,
        failure: outcome.failure.clone(),
        analysis_error,
        ticks: outcome.ticks,
        simulated_s: outcome.ticks as f64 * sc.dt(),
    };
    pending.write(
        "metrics.json",
        &json_text("metrics.json", &report.metrics.to_json())?,
    )?;
    let manifest = loop_manifest(sc, &report, &sink, wall_s, command_line, iso, bridge);
    pending.write_manifest(&manifest)?;
    drop(sink);
    Ok((pending.commit()?, report))
}

/// Writes a live session (`somalab view`) as a run directory `PARENT/NAME-live-TIMESTAMP`:
/// `sc` is the session's scenario with its interactions as events (so `somalab run` on the
/// directory's `scenario.toml` replays it), `outcome` what it recorded; analyses and figures
/// run as for a headless run. `wall_s` is how long the session has been open.
pub fn save_live(
    sc: &Scenario,
    outcome: &RunOutcome,
    parent: &Path,
    command_line: &str,
    wall_s: f64,
) -> Result<PathBuf, Error> {
    let (stamp, iso) = timestamps();
    let pending = PendingDir::start(parent.join(format!("{}-live-{stamp}", sc.name)))?;
    pending.write("scenario.toml", sc.resolved_toml.as_bytes())?;
    let how = RanAs {
        command_line,
        created_utc: iso,
        wall_s,
    };
    let (dir, report) = commit_outcome(sc, pending, outcome, true, how, None)?;
    match report.analysis_error {
        Some(e) => Err(Error::Other(format!(
            "the run was saved in {} but its analysis failed: {e}",
            dir.display()
        ))),
        None => Ok(dir),
    }
}

/// Runs a parsed scenario and writes its run directory.
pub fn run(sc: &Scenario, opts: &RunOptions, command_line: &str) -> Result<RunSummary, Error> {
    let (stamp, iso) = timestamps();
    let pending = match &opts.out {
        Some(out) => PendingDir::start(out.clone())?,
        None => {
            // A path made from a name, not given by the user: it stays one directory under runs/.
            crate::rundir::check_dir_name("scenario.name", &sc.name)?;
            PendingDir::start_as(
                "scenario.name",
                PathBuf::from("runs").join(format!("{}-{stamp}", sc.name)),
            )?
        }
    };
    for p in &pending.stale {
        eprintln!(
            "note: {} is left from an earlier run of this directory that was killed; \
             somalab leaves it alone: remove it once you have looked inside",
            p.display()
        );
    }
    pending.write("scenario.toml", sc.resolved_toml.as_bytes())?;

    let bar = progress_bar(sc, opts);
    let duration = sc.duration();
    let started = Instant::now();
    let mut shown = false;
    let mut observer = OnProgress(|t: f64| {
        if let Some(b) = &bar {
            if !shown && started.elapsed().as_secs_f64() > 2.0 {
                b.set_draw_target(indicatif::ProgressDrawTarget::stderr());
                shown = true;
            }
            b.set_position((t * 10.0) as u64);
            b.set_message(format!("{t:.0}/{duration:.0}"));
        }
    });
    let mut sink = DirSink::new(&pending);
    let outcome = somalab_experiments::run(sc, &mut sink, &mut observer);
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let wall_s = started.elapsed().as_secs_f64();
    let report = match outcome {
        Ok(r) => r,
        // Input is refused before anything is kept; a run that failed keeps what it wrote,
        // with a manifest saying why (issue 18, class 6).
        Err(e) if e.is_input_error() => return Err(e),
        Err(e) => {
            let manifest = task_manifest(sc, Some(&e), &sink, wall_s, command_line, iso);
            pending.write("metrics.json", b"{}\n")?;
            pending.write_manifest(&manifest)?;
            drop(sink);
            let dir = pending.commit()?;
            return Ok(RunSummary {
                dir,
                metrics: Metrics::default(),
                complete: false,
                failure: Some(e.to_string()),
                wall_s,
                sim_s: 0.0,
            });
        }
    };
    pending.write(
        "metrics.json",
        &json_text("metrics.json", &report.metrics().to_json())?,
    )?;

    let (manifest, summary) = match &report {
        Report::Task(metrics) => (
            task_manifest(sc, None, &sink, wall_s, command_line, iso),
            (metrics.clone(), true, None, 0.0),
        ),
        Report::Loop(r) => (
            loop_manifest(sc, r, &sink, wall_s, command_line, iso, None),
            (
                r.metrics.clone(),
                r.failure.is_none(),
                r.failure.as_ref().map(|f| f.to_string()),
                r.simulated_s,
            ),
        ),
    };
    pending.write_manifest(&manifest)?;
    let dir = pending.commit()?;
    if let Report::Loop(r) = &report {
        if let Some(e) = &r.analysis_error {
            return Err(Error::Other(format!(
                "the run finished but its analysis failed: {e} (record kept in {})",
                dir.display()
            )));
        }
    }
    let (metrics, complete, failure, sim_s) = summary;
    Ok(RunSummary {
        dir,
        metrics,
        complete,
        failure,
        wall_s,
        sim_s,
    })
}

/// A sink writing straight into an existing run directory (for `somalab report`), each file
/// through a temporary name and a rename.
struct InPlace<'a> {
    dir: &'a Path,
    figures: Vec<String>,
}

impl InPlace<'_> {
    fn put(&self, rel: &str, bytes: &[u8]) -> Result<(), Error> {
        let p = self.dir.join(rel);
        if let Some(d) = p.parent() {
            std::fs::create_dir_all(d).map_err(|e| Error::io(d, e))?;
        }
        write_atomic(&p, bytes)
    }
}

impl somalab_core::Sink for InPlace<'_> {
    fn figure(&mut self, name: &str, png: &[u8]) -> Result<(), Error> {
        let rel = format!("figures/{name}.png");
        self.put(&rel, png)?;
        self.figures.push(rel);
        Ok(())
    }
    fn table(&mut self, name: &str, table: &somalab_core::Table) -> Result<(), Error> {
        self.put(&format!("{name}.csv"), &crate::dirsink::table_csv(table)?)
    }
    fn document(&mut self, name: &str, doc: &serde_json::Value) -> Result<(), Error> {
        self.put(&format!("{name}.json"), &json_text(name, doc)?)
    }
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
    let open = |rel: &str| {
        let p = dir.join(rel);
        std::fs::File::open(&p)
            .map(|f| std::io::BufReader::with_capacity(1 << 16, f))
            .map_err(|e| Error::BadFile {
                file: p.display().to_string(),
                reason: format!(
                    "cannot read it ({e}); is {} a somalab run directory?",
                    dir.display()
                ),
            })
    };
    let sc = Scenario::parse(&read("scenario.toml")?, "scenario.toml", &[])?;
    // An incomplete run's record stops where the run failed: its metrics would describe
    // another, shorter run, so it is not redrawn.
    let manifest: serde_json::Value =
        serde_json::from_str(&read("manifest.json")?).map_err(|e| Error::BadFile {
            file: dir.join("manifest.json").display().to_string(),
            reason: format!("not valid JSON ({e})"),
        })?;
    if manifest.get("complete") != Some(&serde_json::Value::Bool(true)) {
        let failure = manifest.get("failure");
        let why = failure
            .and_then(|f| Some((f.get("time_s")?.as_f64()?, f.get("reason")?.as_str()?)))
            .map(|(t, r)| format!(" (it failed at t = {t} s: {r})"))
            .unwrap_or_default();
        return Err(Error::BadFile {
            file: dir.join("manifest.json").display().to_string(),
            reason: format!(
                "the run is marked incomplete{why}; its record is partial, so report does not \
                 redraw it: rerun the scenario instead"
            ),
        });
    }
    let mut sink = InPlace {
        dir,
        figures: Vec::new(),
    };
    let metrics = if let Some(task) = &sc.task {
        // Tasks are deterministic for their seed: rerun them to redraw.
        let kind = somalab_experiments::kinds::task(&task.kind)?;
        (kind.run)(&sc, task, &mut sink)?
    } else {
        // Read back within the run's own memory budget: rows three quarters, matrices the rest.
        let budget = sc.record.memory_bytes;
        let mut rec = csvio::read_record_from(open("record.csv")?, "record.csv", budget / 4 * 3)?;
        let per_matrix = budget / 4 / sc.record.matrices.len().max(1);
        if rec.rows() == 0 {
            return Err(Error::BadFile {
                file: dir.join("record.csv").display().to_string(),
                reason: "the record has no rows; rerun the scenario".into(),
            });
        }
        for name in sc.record.matrices.iter() {
            let rel = format!("matrices/{name}.csv");
            if let Ok(input) = open(&rel) {
                rec.matrices
                    .push(csvio::read_matrix_from(name, input, &rel, per_matrix)?);
            }
        }
        for name in sc.record.constants.iter() {
            let rel = format!("matrices/{name}.csv");
            if let Ok(text) = read(&rel) {
                rec.constants.push(csvio::read_matrix(name, &text, &rel)?);
            }
        }
        closed_loop::report(&sc, &rec, &mut sink)?
    };
    write_atomic(
        &dir.join("metrics.json"),
        &json_text("metrics.json", &metrics.to_json())?,
    )?;
    Ok((metrics, sink.figures))
}
