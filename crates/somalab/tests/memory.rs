//! Bounded memory (issue 19, item 6): a recording larger than `record.memory_mb` keeps only its
//! newest values in memory and the rest in a temporary file, and the run writes the same files,
//! byte for byte, as one held wholly in memory.

use std::path::{Path, PathBuf};

use somalab::run::{run, RunOptions};
use somalab_core::Quiet;
use somalab_experiments::catalog;
use somalab_experiments::closed_loop;
use somalab_experiments::scenario::Scenario;

fn scenario(sets: &[&str]) -> Scenario {
    let (text, file) = catalog::load("dep-pendulum").unwrap();
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scenario::parse(&text, &file, &sets).unwrap()
}

fn run_into(sets: &[&str], tag: &str) -> PathBuf {
    let out = std::env::temp_dir().join(format!("somalab-memory-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let opts = RunOptions {
        out: Some(out.clone()),
        progress: false,
        quiet: true,
    };
    let s = run(&scenario(sets), &opts, "test").unwrap();
    assert!(s.complete, "{tag}: {:?}", s.failure);
    out
}

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(files(&p));
        } else {
            out.push(p);
        }
    }
    out.sort();
    out
}

/// 60 s of the flagship record 60 s × 100 Hz × 48 columns × 8 B ≈ 2.3 MB of rows and 0.8 MB of
/// Ĉ snapshots: with a 1 MiB budget most of both spill.
const SHORT: &str = "run.duration=60";

#[test]
fn a_spilled_recording_keeps_its_budget_and_every_value() {
    let sc = scenario(&[SHORT, "record.memory_mb=1"]);
    let mut exp = closed_loop::build(&sc).unwrap();
    let outcome = exp.run(sc.duration(), &mut Quiet).unwrap();
    let rec = &outcome.recording;
    assert!(rec.data.spilled(), "the rows should have spilled");
    assert!(rec.matrix("C_hat").unwrap().data.spilled());
    // The budget plus the chunk being filled and one finished chunk per stream (256 KiB each).
    let streams = 1 + rec.matrices.len();
    let allowance = (1 << 20) + streams * 2 * (256 << 10);
    assert!(
        rec.resident_bytes() <= allowance,
        "{} bytes resident, allowance {allowance}",
        rec.resident_bytes()
    );

    let sc_free = scenario(&[SHORT]);
    let mut free = closed_loop::build(&sc_free).unwrap();
    let whole = free.run(sc_free.duration(), &mut Quiet).unwrap().recording;
    assert!(!whole.data.spilled());
    assert_eq!(rec.rows(), whole.rows());
    for (a, b) in rec.data.to_vec().iter().zip(whole.data.to_vec()) {
        assert_eq!(a.to_bits(), b.to_bits());
    }
    assert_eq!(
        rec.matrix("C_hat").unwrap().data.to_vec(),
        whole.matrix("C_hat").unwrap().data.to_vec()
    );
    // Windows read back across spilled chunks.
    let w = rec.window(10.0, 12.0);
    let ww = whole.window(10.0, 12.0);
    assert_eq!(w.rows(), 201);
    assert_eq!(w.data.to_vec(), ww.data.to_vec());
    assert_eq!(rec.column("bob_x"), whole.column("bob_x"));
}

#[test]
fn a_run_over_its_memory_budget_writes_the_same_files() {
    let small = run_into(&[SHORT, "record.memory_mb=1"], "small");
    let large = run_into(&[SHORT], "large");
    let (a, b) = (files(&small), files(&large));
    let rel = |d: &Path, p: &Path| p.strip_prefix(d).unwrap().to_path_buf();
    assert_eq!(
        a.iter().map(|p| rel(&small, p)).collect::<Vec<_>>(),
        b.iter().map(|p| rel(&large, p)).collect::<Vec<_>>()
    );
    let mut compared = 0;
    for (p, q) in a.iter().zip(&b) {
        let name = rel(&small, p);
        // The manifest has times, the resolved scenario the budget itself.
        if name == Path::new("manifest.json") || name == Path::new("scenario.toml") {
            continue;
        }
        assert!(
            std::fs::read(p).unwrap() == std::fs::read(q).unwrap(),
            "{} differs",
            name.display()
        );
        compared += 1;
    }
    assert!(compared >= 10, "only {compared} files compared");
    let toml = std::fs::read_to_string(small.join("scenario.toml")).unwrap();
    assert!(toml.contains("memory_mb = 1"), "{toml}");
    // `somalab report` reads the record back within the same budget (spilling again) and
    // recomputes the same metrics and figures.
    let metrics = std::fs::read(small.join("metrics.json")).unwrap();
    let figure = std::fs::read(small.join("figures/force_motor_lag.png")).unwrap();
    somalab::run::report(&small).unwrap();
    assert!(std::fs::read(small.join("metrics.json")).unwrap() == metrics);
    assert!(std::fs::read(small.join("figures/force_motor_lag.png")).unwrap() == figure);
    let _ = std::fs::remove_dir_all(small);
    let _ = std::fs::remove_dir_all(large);
}
