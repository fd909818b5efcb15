//! Running a sweep's points on this machine: a fixed number of worker threads take the next
//! unfinished point until none is left, each writing an ordinary run directory. Ctrl-C stops
//! handing out points; the runs in flight finish, so the directory stays consistent.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

use somalab_core::Error;
use somalab_experiments::sweep::Point;

use super::Plan;
use crate::run::{run, RunOptions};

/// How a sweep's execution ended.
pub struct SweepOutcome {
    /// Runs of the sweep.
    pub total: usize,
    /// Runs that had finished before this call (skipped).
    pub skipped: usize,
    /// Runs made by this call.
    pub ran: usize,
    /// Runs made by this call that did not complete (their manifest says why).
    pub incomplete: usize,
    /// Points whose run could not even be written, with the error.
    pub errors: Vec<(String, String)>,
    /// Whether Ctrl-C stopped the sweep before every point was handed out.
    pub interrupted: bool,
}

/// Ctrl-C presses since the sweep started (the handler is installed once per process).
fn presses() -> Arc<AtomicUsize> {
    static COUNT: OnceLock<Arc<AtomicUsize>> = OnceLock::new();
    COUNT
        .get_or_init(|| {
            let count = Arc::new(AtomicUsize::new(0));
            let c = count.clone();
            let handler = move || {
                if c.fetch_add(1, Ordering::SeqCst) == 0 {
                    eprintln!(
                        "\nstopping: no new runs start; the ones in flight finish (Ctrl-C again \
                         to leave now: their partial directories are then left behind; \
                         --clean-partials on the next resume removes them)"
                    );
                } else {
                    std::process::exit(130);
                }
            };
            if let Err(e) = ctrlc::set_handler(handler) {
                eprintln!(
                    "warning: cannot catch Ctrl-C ({e}); an interrupt ends the sweep at once"
                );
            }
            count
        })
        .clone()
}

/// Whether `point`'s run directory is there: committed runs are finished, whether or not they
/// completed (a failed run is a row with `complete = false`, and would fail the same again).
pub fn finished(plan: &Plan, point: &Point) -> bool {
    plan.run_dir(point).join("manifest.json").is_file()
}

/// Whether a Slurm job of the sweep in `dir` may still be writing from other hosts: one is
/// recorded and `squeue` lists it (or cannot be asked).
pub fn slurm_job_active(dir: &std::path::Path) -> bool {
    if !dir.join("slurm/job_id").is_file() {
        return false;
    }
    match super::slurm::queue_states(dir) {
        Some(states) => !states.is_empty(),
        None => true,
    }
}

/// Runs every unfinished point of `plan` on `jobs` threads, with one progress bar. Partial
/// directories that killed runs of its points left are reported, and removed only when
/// `clean_partials` asks (those of other hosts only when no Slurm job of the sweep is queued
/// or running).
pub fn run_points(
    plan: &Plan,
    jobs: usize,
    quiet: bool,
    clean_partials: bool,
) -> Result<SweepOutcome, Error> {
    let runs = plan.dir.join("runs");
    let ids: std::collections::BTreeSet<String> = plan.points.iter().map(|p| p.id()).collect();
    if clean_partials {
        let other_hosts = !slurm_job_active(&plan.dir);
        let done = crate::rundir::clean_partials(&runs, Some(&ids), other_hosts);
        for p in &done.removed {
            eprintln!("removed {}", p.display());
        }
        for (p, why) in &done.kept {
            eprintln!("kept {}: {why}", p.display());
        }
    } else if !quiet {
        let left: Vec<_> = crate::rundir::partials_in(&runs, None)
            .into_iter()
            .filter(|p| ids.contains(&p.target_name))
            .filter(|p| p.liveness() != crate::rundir::Liveness::Alive)
            .collect();
        if !left.is_empty() {
            eprintln!(
                "note: {} partial run director{} of this sweep's points are left from runs that \
                 were killed or run elsewhere (e.g. {}); their points run again, and the \
                 directories stay: add --clean-partials to remove them",
                left.len(),
                if left.len() == 1 { "y" } else { "ies" },
                left[0].path.display()
            );
        }
    }
    let todo: Vec<&Point> = plan.points.iter().filter(|p| !finished(plan, p)).collect();
    let total = plan.points.len();
    let skipped = total - todo.len();
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(todo.len() as u64),
        if !quiet && std::io::stderr().is_terminal() {
            indicatif::ProgressDrawTarget::stderr()
        } else {
            indicatif::ProgressDrawTarget::hidden()
        },
    );
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} runs  {elapsed_precise} elapsed, ~{eta} left  {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let stop = presses();
    let next = AtomicUsize::new(0);
    let incomplete = AtomicUsize::new(0);
    let ran = AtomicUsize::new(0);
    let errors = Mutex::new(Vec::new());
    let line = format!("somalab sweep (point of {})", plan.dir.display());
    std::thread::scope(|s| {
        for _ in 0..jobs.max(1).min(todo.len().max(1)) {
            s.spawn(|| loop {
                if stop.load(Ordering::SeqCst) > 0 {
                    break;
                }
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some(p) = todo.get(i) else { break };
                let result = plan.scenario(p).and_then(|sc| {
                    run(
                        &sc,
                        &RunOptions {
                            out: Some(plan.run_dir(p)),
                            progress: false,
                            quiet: true,
                        },
                        &line,
                    )
                });
                match result {
                    Ok(summary) => {
                        ran.fetch_add(1, Ordering::SeqCst);
                        if !summary.complete {
                            incomplete.fetch_add(1, Ordering::SeqCst);
                            bar.set_message(format!(
                                "{} incomplete",
                                incomplete.load(Ordering::SeqCst)
                            ));
                        }
                    }
                    Err(e) => {
                        if let Ok(mut v) = errors.lock() {
                            v.push((p.id(), e.to_string()));
                        }
                    }
                }
                bar.inc(1);
            });
        }
    });
    bar.finish_and_clear();
    let handed_out = next.load(Ordering::SeqCst).min(todo.len());
    Ok(SweepOutcome {
        total,
        skipped,
        ran: ran.load(Ordering::SeqCst),
        incomplete: incomplete.load(Ordering::SeqCst),
        errors: errors.into_inner().unwrap_or_default(),
        interrupted: handed_out < todo.len(),
    })
}
