//! `load` events: a brain state read from a snapshot file when the scenario is read, restored at
//! its time, and kept as a stored snapshot; refused before the run when the file, the name or
//! the brain does not fit.

use somalab_core::{Error, MemorySink, Quiet};
use somalab_experiments::scenario::Scenario;
use somalab_experiments::Report;

const BASE: &str = "[scenario]\nname = \"l\"\n[run]\nduration = 2.0\ncontrol_hz = 50.0\n\
                    [body]\nkind = \"oscillators\"\n[brain]\nkind = \"dep\"\n\
                    [record]\nmatrices = [\"C\"]\nmatrix_every = 1\n";

fn dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("somalab-load-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(sc: &Scenario) -> MemorySink {
    let mut sink = MemorySink::default();
    let report = somalab_experiments::run(sc, &mut sink, &mut Quiet).unwrap();
    let Report::Loop(lr) = report else {
        panic!("a closed loop")
    };
    assert!(lr.failure.is_none() && lr.analysis_error.is_none());
    sink
}

#[test]
fn a_loaded_state_acts_from_its_tick_and_is_kept_as_a_snapshot() {
    // The state stored at 0.5 s of one run, loaded at 1.5 s of another: from that tick on the
    // second run's C is the first run's C at 0.5 s (then learning moves it on).
    let d = dir("ok");
    let first = Scenario::parse(
        &format!("{BASE}[[event]]\nat = 0.5\naction = \"store\"\nname = \"early\"\n"),
        "first.toml",
        &[],
    )
    .unwrap();
    let sink = run(&first);
    let early = sink.outcome.as_ref().unwrap().snapshots["early"].clone();
    std::fs::write(d.join("early.json"), early.to_json()).unwrap();

    let text = format!(
        "{BASE}[[event]]\nat = 1.5\naction = \"load\"\nname = \"back\"\npath = \"early.json\"\n"
    );
    // The path is relative to the scenario file's folder.
    let file = d.join("second.toml");
    let second = Scenario::parse(&text, &file.display().to_string(), &[]).unwrap();
    assert!(
        second.resolved_toml.contains("snapshots/back.json"),
        "the run directory's scenario names the copy it keeps"
    );
    let out = run(&second);
    let outcome = out.outcome.as_ref().unwrap();
    assert_eq!(outcome.snapshots["back"], early);
    let c = outcome.recording.matrix("C").unwrap();
    let k = c.times.iter().position(|t| (t - 1.5).abs() < 1e-9).unwrap();
    let early_c = &early.arrays["C"].data;
    assert_eq!(
        &c.at(k)[..],
        &early_c[..],
        "C at the load's tick is the loaded C"
    );
    assert_ne!(&c.at(k - 1)[..], &early_c[..]);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_load_that_cannot_work_is_refused_before_the_run() {
    let d = dir("bad");
    let file = d.join("s.toml").display().to_string();
    let load = |name: &str, path: &str| {
        format!(
            "{BASE}[[event]]\nat = 1.0\naction = \"load\"\nname = \"{name}\"\npath = \"{path}\"\n"
        )
    };
    // No such file: the key, the path and where it was looked for.
    match Scenario::parse(&load("x", "missing.json"), &file, &[]) {
        Err(Error::BadValue { key, expected, .. }) => {
            assert_eq!(key, "event[0].path");
            assert!(
                expected.contains("relative to the scenario file's folder"),
                "{expected}"
            );
        }
        other => panic!("expected a bad event[0].path, got {other:?}"),
    }
    // A name that would write outside snapshots/.
    std::fs::write(d.join("b.json"), "{}").unwrap();
    match Scenario::parse(&load("../x", "b.json"), &file, &[]) {
        Err(Error::BadValue { key, .. }) => assert_eq!(key, "event[0].name"),
        other => panic!("expected a bad event[0].name, got {other:?}"),
    }
    // A snapshot of another brain's shape: refused when the experiment is built.
    let other = Scenario::parse(
        &format!("{BASE}[[event]]\nat = 0.5\naction = \"store\"\nname = \"s\"\n").replace(
            "kind = \"oscillators\"\n",
            "kind = \"oscillators\"\nn = 3\n",
        ),
        "o.toml",
        &[],
    )
    .unwrap();
    let small = run(&other).outcome.unwrap().snapshots["s"].clone();
    std::fs::write(d.join("small.json"), small.to_json()).unwrap();
    let sc = Scenario::parse(&load("s", "small.json"), &file, &[]).unwrap();
    match somalab_experiments::run(&sc, &mut MemorySink::default(), &mut Quiet) {
        Err(Error::BadValue { key, .. }) => assert_eq!(key, "event[0].path"),
        other => panic!("expected the snapshot refused as event[0].path, got {other:?}"),
    }
    let _ = std::fs::remove_dir_all(&d);
}
