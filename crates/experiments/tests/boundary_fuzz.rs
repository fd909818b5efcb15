//! The boundary-value fuzz of the hardening issue (README.md, "Reliability"): every documented
//! key of a closed-loop catalog scenario's `[run]`, `[body]`, `[brain]` and `[record]` at an
//! end of its range (numbers at their bounds, choices at their first or last word, flags
//! flipped), one to three at a time; the scenario is checked as `check` would, then run for
//! 0.3 s (at least five ticks). Each case must end in a clean input error, a reported simulation failure, or a
//! complete run whose metrics are finite or say why they have none: never a panic, an abort
//! or a case past 60 s.
//!
//! `cargo test` runs 200 cases; `SOMALAB_FUZZ_CASES=2000 cargo test --release -p
//! somalab-experiments --test boundary_fuzz` runs the 2,000.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::mpsc;
use std::time::Duration;

use proptest::prelude::*;
use somalab_core::param::Kind;
use somalab_core::{Error, NullSink, Quiet, Registry};
use somalab_experiments::config::{RecordParams, RunParams};
use somalab_experiments::scenario::Scenario;
use somalab_experiments::{catalog, closed_loop, kinds};

fn cases() -> u32 {
    std::env::var("SOMALAB_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(200)
}

/// A closed-loop catalog scenario: name, text, file name and its documented keys
/// (`section.key`, kind).
type Keyed = (String, String, String, Vec<(String, Kind)>);

/// The closed-loop catalog scenarios with their keys.
fn keyed_scenarios() -> Vec<Keyed> {
    catalog::list()
        .into_iter()
        .filter_map(|(name, _)| {
            let (text, file) = catalog::load(&name).ok()?;
            let sc = Scenario::parse(&text, &file, &[]).ok()?;
            if sc.task.is_some() {
                return None;
            }
            let mut keys = Vec::new();
            let mut add = |section: &str, reg: Registry| {
                for s in reg
                    .specs
                    .iter()
                    .filter(|s| !s.translated && s.name != "kind")
                {
                    // `seed` and the duration are the run's own, set below.
                    if section == "run" && (s.name == "seed" || s.name == "duration") {
                        continue;
                    }
                    keys.push((format!("{section}.{}", s.name), s.kind.clone()));
                }
            };
            add("run", RunParams::registry());
            add("record", RecordParams::registry());
            add("body", (kinds::body(&sc.body_kind).ok()?.params)());
            add("brain", (kinds::brain(&sc.brain_kind).ok()?.params)());
            Some((name, text, file, keys))
        })
        .collect()
}

/// A key's value at an end of its range: `high` picks the top.
fn end_of(kind: &Kind, high: bool) -> Option<String> {
    Some(match kind {
        Kind::Num { min, max } => format!("{:e}", if high { *max } else { *min }),
        Kind::Int { min, max } => format!("{}", if high { *max } else { *min }),
        Kind::Bool => format!("{high}"),
        Kind::Choice(words) => {
            let w = if high { words.last()? } else { words.first()? };
            format!("\"{w}\"")
        }
        _ => return None,
    })
}

/// What one case ended in.
enum Outcome {
    Refused(Error),
    Failed,
    Complete,
}

/// Checks (as `check` does: parse and build) and runs 0.3 s of `text` with `sets`.
fn exercise(text: &str, file: &str, sets: &[String]) -> Result<Outcome, String> {
    let sc = match Scenario::parse(text, file, sets) {
        Ok(sc) => sc,
        Err(e) => return Ok(Outcome::Refused(e)),
    };
    if let Err(e) = closed_loop::build(&sc) {
        return Ok(Outcome::Refused(e));
    }
    let mut short = sets.to_vec();
    // 0.3 s, and at least five ticks at a slow rate.
    let short_s = (5.0 / sc.run_params.control_hz).max(0.3);
    short.push(format!("run.duration={}", sc.duration().min(short_s)));
    // An analysis window past the shortened run is refused for the shortening alone.
    let shortening = |e: &Error| e.to_string().contains("run.duration");
    let sc = match Scenario::parse(text, file, &short) {
        Ok(sc) => sc,
        Err(e) if shortening(&e) => return Ok(Outcome::Refused(e)),
        Err(e) => return Err(format!("accepted at full length, refused short: {e}")),
    };
    match somalab_experiments::run(&sc, &mut NullSink, &mut Quiet) {
        Err(e) if shortening(&e) => Ok(Outcome::Refused(e)),
        Err(e) if e.is_input_error() => Err(format!("check accepted what run refused: {e}")),
        Err(_) => Ok(Outcome::Failed),
        Ok(somalab_experiments::Report::Loop(r)) => {
            if r.failure.is_some() || r.analysis_error.is_some() {
                return Ok(Outcome::Failed);
            }
            for (name, why) in r.metrics.undefined() {
                if why.is_none() {
                    return Err(format!("metric {name} has no value and no reason"));
                }
            }
            Ok(Outcome::Complete)
        }
        Ok(_) => Ok(Outcome::Complete),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn documented_keys_at_the_ends_of_their_ranges_are_refused_or_run_cleanly(
        pick in any::<usize>(),
        ends in proptest::collection::vec((any::<usize>(), any::<bool>()), 1..=3),
    ) {
        let all = keyed_scenarios();
        let (name, text, file, keys) = all[pick % all.len()].clone();
        let mut sets: Vec<String> = Vec::new();
        for (k, high) in ends {
            let (key, kind) = &keys[k % keys.len()];
            if let Some(v) = end_of(kind, high) {
                if !sets.iter().any(|s| s.starts_with(&format!("{key}="))) {
                    sets.push(format!("{key}={v}"));
                }
            }
        }
        let (tx, rx) = mpsc::channel();
        let case = sets.clone();
        std::thread::spawn(move || {
            let r = catch_unwind(AssertUnwindSafe(|| exercise(&text, &file, &case)));
            let _ = tx.send(r);
        });
        match rx.recv_timeout(Duration::from_secs(60)) {
            Err(_) => return Err(TestCaseError::fail(format!("{name} with {sets:?}: past 60 s"))),
            Ok(Err(_)) => return Err(TestCaseError::fail(format!("{name} with {sets:?}: panic"))),
            Ok(Ok(Err(why))) => return Err(TestCaseError::fail(format!("{name} with {sets:?}: {why}"))),
            Ok(Ok(Ok(Outcome::Refused(e)))) => {
                prop_assert!(e.is_input_error(), "{name} with {sets:?}: refused with {e:?}");
            }
            Ok(Ok(Ok(Outcome::Failed | Outcome::Complete))) => {}
        }
    }
}
