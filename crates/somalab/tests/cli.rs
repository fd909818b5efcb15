//! The command line as a user meets it: exit codes, messages, run directories, determinism.

mod support;
use support::*;

use std::path::Path;

#[test]
fn list_shows_the_catalog() {
    let (code, out, _) = run(&["list"]);
    assert_eq!(code, 0);
    for name in [
        "dep-pendulum",
        "dep-rest",
        "dep-oscillators",
        "dep-delay-oscillators",
    ] {
        assert!(out.contains(name), "{out}");
    }
}

#[test]
fn unknown_key_is_exit_2_with_suggestion() {
    let (code, _, err) = run(&[
        "run",
        "dep-oscillators",
        "--set",
        "brain.kapa=0.3",
        "--quiet",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("`kapa`") && err.contains("did you mean `kappa`"),
        "{err}"
    );
}

#[test]
fn out_of_range_value_is_exit_2_with_bounds() {
    let (code, _, err) = run(&[
        "run",
        "dep-pendulum",
        "--set",
        "body.pendulum_length=7",
        "--quiet",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("body.pendulum_length") && err.contains("[0.05, 2]"),
        "{err}"
    );
}

#[test]
fn unknown_scenario_suggests_nearest() {
    let (code, _, err) = run(&["run", "dep-pendulm"]);
    assert_eq!(code, 2);
    assert!(err.contains("dep-pendulum"), "{err}");
}

#[test]
fn run_directory_has_every_file_and_redraws() {
    let d = tmp("rundir");
    let out = d.join("osc");
    let (code, stdout, err) = run(&[
        "run",
        "dep-oscillators",
        "--set",
        "run.duration=20",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("osc.dominant_frequency_hz"));
    for f in [
        "manifest.json",
        "scenario.toml",
        "record.csv",
        "events.csv",
        "metrics.json",
        "matrices/C_hat.csv",
        "matrices/M.csv",
        "snapshots/final.json",
    ] {
        assert!(out.join(f).exists(), "missing {f}");
    }
    assert!(std::fs::read_dir(out.join("figures")).unwrap().count() >= 4);
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["complete"], true);
    assert_eq!(manifest["seed"], 1);
    assert!(manifest["rng"].as_str().unwrap().contains("ChaCha8"));
    assert!(manifest["git_revision"].is_string());
    assert!(manifest["config"]["brain"]["kappa"].is_number());
    // No partial directory is left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("partial"))
        .collect();
    assert!(leftovers.is_empty());
    // `report` redraws the same metrics from the recording.
    let before = std::fs::read_to_string(out.join("metrics.json")).unwrap();
    std::fs::remove_dir_all(out.join("figures")).unwrap();
    let (code, _, err) = run(&["report", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        before,
        std::fs::read_to_string(out.join("metrics.json")).unwrap()
    );
    assert!(out.join("figures/timeseries.png").exists());
    // Re-running into the same directory replaces it; a foreign directory is refused.
    let (code, _, _) = run(&[
        "run",
        "dep-oscillators",
        "--set",
        "run.duration=5",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 0);
    let foreign = d.join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), "mine").unwrap();
    let (code, _, err) = run(&[
        "run",
        "dep-oscillators",
        "--set",
        "run.duration=5",
        "--out",
        foreign.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(
        std::fs::read_to_string(foreign.join("notes.txt")).unwrap(),
        "mine"
    );
}

#[test]
fn one_seed_gives_identical_records() {
    let d = tmp("determinism");
    let mut records = Vec::new();
    for k in 0..2 {
        let out = d.join(format!("r{k}"));
        let (code, _, err) = run(&[
            "run",
            "dep-pendulum",
            "--set",
            "run.duration=4",
            "--seed",
            "7",
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        assert!(code == 0 || err.contains("analysis"), "{err}");
        records.push(std::fs::read(out.join("record.csv")).unwrap());
    }
    assert_eq!(records[0], records[1]);
    let out = d.join("other-seed");
    run(&[
        "run",
        "dep-pendulum",
        "--set",
        "run.duration=4",
        "--seed",
        "8",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_ne!(records[0], std::fs::read(out.join("record.csv")).unwrap());
}

#[test]
fn exploding_simulation_keeps_record_and_marks_incomplete() {
    // The oscillators swing to |q| ≈ 3.4 at κ = 0.5; a limit of 1 makes the run fail there.
    let d = tmp("explode");
    let out = d.join("run");
    let (code, _, err) = run(&[
        "run",
        "dep-oscillators",
        "--set",
        "body.limit=1",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("simulation failed at t =") && err.contains("channel `x"),
        "{err}"
    );
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["complete"], false);
    let t_fail = manifest["failure"]["time_s"].as_f64().unwrap();
    assert!(t_fail > 0.5 && t_fail < 120.0, "{t_fail}");
    let rec = std::fs::read_to_string(out.join("record.csv")).unwrap();
    let last: f64 = rec
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((last - t_fail).abs() < 0.02, "{last} vs {t_fail}");
    // report does not redraw a partial record as if it were a whole run (issue 18, class 3).
    let read = |f: &str| std::fs::read(out.join(f)).ok();
    let before = (read("manifest.json"), read("metrics.json"));
    let (code, _, err) = run(&["report", out.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("incomplete") && err.contains("rerun"), "{err}");
    assert_eq!(
        (read("manifest.json"), read("metrics.json")),
        before,
        "report wrote nothing"
    );
}

/// A DEP brain file for `brain run` in `dir`.
fn dep_brain(dir: &Path) -> std::path::PathBuf {
    let brain = dir.join("dep.toml");
    write(
        &brain,
        "[run]\ncontrol_hz = 100\n[brain]\nkind = \"dep\"\nkappa = 0.5\n",
    );
    brain
}

fn write(path: &Path, text: &str) {
    std::fs::write(path, text).unwrap();
}

#[test]
fn brain_run_rejects_nan_and_corrupt_snapshot() {
    let d = tmp("brain-errors");
    let brain = dep_brain(&d);
    let sensors = d.join("in.csv");
    write(&sensors, "a,b\n0.1,0.2\n0.2,NaN\n");
    let out = d.join("out.csv");
    let (code, _, err) = run(&[
        "brain",
        "run",
        "--brain",
        brain.to_str().unwrap(),
        "--sensors",
        sensors.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("line 3") && err.contains("`b`") && err.contains("not finite"),
        "{err}"
    );
    assert!(!out.exists());

    write(&sensors, "a,b\n0.1,0.2\n0.2,0.3\n");
    let snap = d.join("snap.json");
    let (code, _, err) = run(&[
        "brain",
        "run",
        "--brain",
        brain.to_str().unwrap(),
        "--sensors",
        sensors.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--save",
        snap.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&snap).unwrap();
    write(&snap, &text.replacen("0.", "1.", 1));
    let (code, _, err) = run(&[
        "brain",
        "run",
        "--brain",
        brain.to_str().unwrap(),
        "--sensors",
        sensors.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--restore",
        snap.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("snap.json") && (err.contains("checksum") || err.contains("not a readable")),
        "{err}"
    );
    write(&snap, &text[..text.len() / 2]);
    let (code, _, err) = run(&[
        "brain",
        "run",
        "--brain",
        brain.to_str().unwrap(),
        "--sensors",
        sensors.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--restore",
        snap.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("not a readable brain snapshot"), "{err}");
}

#[test]
fn bad_scenario_file_is_exit_2() {
    let d = tmp("badfile");
    let f = d.join("s.toml");
    write(&f, "[run]\nduration = \n");
    let (code, _, err) = run(&["run", f.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("not valid TOML"), "{err}");
    write(&f, "[run]\nduration = 1\n[body]\nkind = \"oscillators\"\nfrequncy = 2\n[brain]\nkind = \"dep\"\n");
    let (code, _, err) = run(&["run", f.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("did you mean `frequency`"), "{err}");
}

#[test]
fn task_scenarios_are_deterministic_for_a_seed() {
    let d = tmp("task-determinism");
    let mut out = Vec::new();
    for k in 0..2 {
        let dir = d.join(format!("r{k}"));
        let (code, _, err) = run(&[
            "run",
            "som-contact",
            "--out",
            dir.to_str().unwrap(),
            "--quiet",
        ]);
        assert_eq!(code, 0, "{err}");
        out.push(std::fs::read(dir.join("metrics.json")).unwrap());
    }
    assert_eq!(out[0], out[1]);
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("r0/manifest.json")).unwrap())
            .unwrap();
    assert_eq!(manifest["task"], "som-contact");
    assert_eq!(manifest["complete"], true);
}

#[test]
fn camera_events_on_an_arm_without_a_camera_are_named_errors() {
    let d = tmp("no-camera");
    let out = d.join("run");
    let (code, _, err) = run(&[
        "run",
        "dep-camera-rotate",
        "--set",
        "body.camera=false",
        "--set",
        "brain.motors=0",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("body.camera_roll") && err.contains("with the camera"),
        "{err}"
    );
    assert!(
        !out.join("manifest.json").exists(),
        "a failed run left a manifest"
    );
    let (code, _, err) = run(&["check", "dep-dummy-fist", "--set", "body.dummy=sideways"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("body.dummy") && err.contains("learned"),
        "{err}"
    );
}

#[test]
fn report_reads_back_a_recording_with_absent_probes() {
    // Without an object, the developmental arm's object probes read NaN; `report` must still
    // redraw the run from its record and give the metrics the run gave.
    let d = tmp("nan-probes");
    let m = scenario("dep-dev-arm", &d, &["body.object=none", "run.duration=20"]);
    let record = std::fs::read_to_string(d.join("record.csv")).unwrap();
    assert!(record.contains("NaN"), "the absent object's probes are NaN");
    let (code, _, err) = run(&["report", d.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let again: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(metric(&again, "activity.rms"), metric(&m, "activity.rms"));
}

#[test]
fn class_2_out_replaces_an_earlier_run_but_never_a_directory_with_files_of_its_own() {
    let d = tmp("ownership");
    let out = d.join("run");
    let args = |o: &Path| {
        vec![
            "run".to_string(),
            "dep-oscillators".into(),
            "--set".into(),
            "run.duration=2".into(),
            "--quiet".into(),
            "--out".into(),
            o.display().to_string(),
        ]
    };
    let go = |o: &Path| {
        let a = args(o);
        run(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    assert_eq!(go(&out).0, 0);
    // Rerunning into an earlier run directory replaces it.
    assert_eq!(go(&out).0, 0);
    // A file the run did not write makes the directory someone else's: refused, kept.
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let (code, _, err) = go(&out);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("notes.txt"), "{err}");
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    assert!(
        out.join("record.csv").is_file(),
        "the earlier run is untouched"
    );
    // A manifest.json that somalab did not write does not make a run directory either.
    let other = d.join("other");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("manifest.json"), "{\"name\": \"not ours\"}").unwrap();
    let (code, _, err) = go(&other);
    assert_eq!(code, 2, "{err}");
    assert_eq!(
        std::fs::read_to_string(other.join("manifest.json")).unwrap(),
        "{\"name\": \"not ours\"}"
    );
}

#[test]
fn class_5_a_figure_file_outside_the_run_directory_is_refused_by_check() {
    let d = tmp("escape");
    let file = d.join("escape.toml");
    write(
        &file,
        "[scenario]\nname = \"e\"\n[body]\nkind = \"oscillators\"\n[brain]\nkind = \"dep\"\n\
         [[figure]]\nkind = \"timeseries\"\nfile = [\"../../escaped\"]\n",
    );
    for args in [vec!["check"], vec!["run", "--quiet"]] {
        let cmd = args[0];
        let mut args = args.clone();
        args.insert(1, file.to_str().unwrap());
        let (code, _, err) = run(&args);
        assert_eq!(code, 2, "{cmd}: {err}");
        assert!(err.contains("figure.file"), "{err}");
    }
    assert!(!d.join("../escaped.png").exists() && !d.join("escaped.png").exists());
}

#[test]
fn class_3_brain_run_writes_no_non_finite_result() {
    // Sensor values at the edge of f64 overflow the velocities DEP learns from; the motors go
    // NaN. Issue 18, class 3: an error (exit 1), and neither the motors nor a snapshot written.
    let d = tmp("brain-overflow");
    let brain = dep_brain(&d);
    let sensors = d.join("in.csv");
    let mut text = String::from("a,b\n");
    for k in 0..50 {
        let s = if k % 2 == 0 { 1.7e308 } else { -1.7e308 };
        text.push_str(&format!("{s},{}\n", -s));
    }
    write(&sensors, &text);
    let (out, snap) = (d.join("out.csv"), d.join("snap.json"));
    let (code, _, err) = run(&[
        "brain",
        "run",
        "--brain",
        brain.to_str().unwrap(),
        "--sensors",
        sensors.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--save",
        snap.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("not finite") || err.contains("NaN"), "{err}");
    assert!(!out.exists() && !snap.exists(), "nothing written");
}

#[test]
fn class_6_a_killed_run_s_partial_directory_is_reported_and_kept() {
    // Issue 18, class 6: a `.NAME.partial-PID` whose process is gone is named on stderr and
    // left in place (it may hold what the user wants).
    let d = tmp("stale");
    let pid = (4_000_000..4_100_000)
        .find(|p| !Path::new(&format!("/proc/{p}")).exists())
        .unwrap();
    let stale = d.join(format!(".run.partial-{pid}"));
    std::fs::create_dir_all(&stale).unwrap();
    std::fs::write(stale.join("record.csv"), "t\n0\n").unwrap();
    let out = d.join("run");
    let (code, _, err) = run(&[
        "run",
        "dep-oscillators",
        "--set",
        "run.duration=1",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    if Path::new("/proc").is_dir() {
        assert!(err.contains(&format!(".run.partial-{pid}")), "{err}");
    }
    assert!(stale.join("record.csv").is_file(), "kept");
}

#[test]
fn class_6_a_failed_task_leaves_a_manifest_saying_why() {
    // Issue 18, class 6: a [task] whose simulation fails keeps its directory, with a manifest
    // that says complete: false and why, and report will not redraw it. The soft arm with the
    // strongest volume coupling, ten times the pressure gain and the fewest substeps leaves its
    // physical range in the first control period.
    let d = tmp("task-fails");
    let out = d.join("run");
    let (code, _, err) = run(&[
        "run",
        "soft-circle",
        "--set",
        "task.seeds=[1]",
        "--set",
        "task.volume_coupling=100",
        "--set",
        "task.gain=10",
        "--set",
        "task.substeps=25",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("simulation failed"), "{err}");
    assert!(err.contains(out.to_str().unwrap()), "says where: {err}");
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["complete"], false);
    assert_eq!(manifest["task"], "soft-circle");
    assert!(manifest["error"]
        .as_str()
        .unwrap()
        .contains("left its physical range"));
    assert!(manifest["failure"]["channel"]
        .as_str()
        .unwrap()
        .contains("segment"));
    assert!(out.join("scenario.toml").is_file());
    let (code, _, err) = run(&["report", out.to_str().unwrap()]);
    assert_ne!(code, 0, "report redraws no incomplete run: {err}");
}

#[test]
fn check_refuses_what_run_would_refuse_before_it_starts() {
    // Issue 18, class 4 (in part): the closed loop is built by check too, so a brain that does
    // not fit its body, or an inspectable it does not have, is exit 2 from check as from run.
    let d = tmp("check-build");
    for (extra, key) in [
        ("motors = 5\n", "brain.motors"),
        ("[record]\nmatrices = [\"nope\"]\n", "record.matrices"),
    ] {
        let file = d.join("c.toml");
        write(
            &file,
            &format!(
                "[scenario]\nname = \"c\"\n[body]\nkind = \"oscillators\"\n[brain]\nkind = \"dep\"\n{extra}"
            ),
        );
        let out = d.join("run");
        for args in [
            vec!["check"],
            vec!["run", "--quiet", "--out", out.to_str().unwrap()],
        ] {
            let mut args = args.clone();
            args.insert(1, file.to_str().unwrap());
            let (code, _, err) = run(&args);
            assert_eq!(code, 2, "{args:?}: {err}");
            assert!(err.contains(key), "{args:?}: {err}");
        }
        assert!(!out.exists(), "a refused run leaves no directory");
    }
}

/// Issue 18, class 1: sizes that `check` used to accept and that overflowed or aborted on
/// allocation are refused before anything is allocated, naming the key.
#[test]
fn class_1_sizes_beyond_memory_are_refused_before_allocating() {
    let d = tmp("class-1");
    let data = d.join("d.csv");
    std::fs::write(&data, "a,b\n1,2\n3,4\n").unwrap();
    let out = d.join("cb.csv");
    let (code, _, err) = run(&[
        "som",
        "train",
        "--data",
        data.to_str().unwrap(),
        "--rows",
        "100000",
        "--cols",
        "100000",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("rows × cols"), "{err}");
    assert!(!out.exists());
    for (name, set, key) in [
        ("som-ik-psom", "task.grids=[1000000]", "task.grids"),
        ("som-ik-psom", "task.grids=[1]", "task.grids"),
        ("som-ik-vqtam", "task.sides=[1e9]", "task.sides"),
        ("som-ik-vqtam", "task.sides=[2.5]", "task.sides"),
    ] {
        let (code, _, err) = run(&["check", name, "--set", set]);
        assert_eq!(code, 2, "{set}: {err}");
        assert!(err.contains(key), "{set}: {err}");
    }
}

/// Issue 18, class 4: what only the body can tell (channel names of analyses and figures, the
/// part a push names) and spans that run backwards are refused by `check`, as by `run`,
/// before anything runs.
#[test]
fn class_4_check_refuses_unknown_channels_parts_and_backward_spans() {
    let d = tmp("class-4");
    let base = "[scenario]\nname = \"c4\"\n[run]\nduration = 2.0\n\
                [body]\nkind = \"oscillators\"\n[brain]\nkind = \"dep\"\n";
    let cases = [
        (
            "[[analysis]]\nkind = \"frequency\"\nchannels = [\"x9\"]\n",
            "analysis[0].channels",
        ),
        (
            "[[figure]]\nkind = \"timeseries\"\nfile = \"ts\"\nchannels = [\"speed\"]\n",
            "figure[0].channels",
        ),
        (
            "[[event]]\nat = 0.5\naction = \"push\"\npart = \"elbow\"\nforce = [1.0, 0.0, 0.0]\nduration = 0.1\n",
            "event[0].part",
        ),
        (
            "[[analysis]]\nkind = \"window\"\nfrom = 1.5\nto = 1.0\n",
            "analysis.from",
        ),
        (
            "[[analysis]]\nkind = \"activity\"\nchannels = []\n",
            "analysis[0].channels",
        ),
    ];
    for (i, (extra, key)) in cases.iter().enumerate() {
        let f = d.join(format!("c{i}.toml"));
        std::fs::write(&f, format!("{base}{extra}")).unwrap();
        for verb in ["check", "run"] {
            let out = d.join(format!("run{i}"));
            let mut args = vec![verb, f.to_str().unwrap()];
            if verb == "run" {
                args.extend(["--out", out.to_str().unwrap(), "--quiet"]);
            }
            let (code, _, err) = run(&args);
            assert_eq!(code, 2, "{verb} {extra}: {err}");
            assert!(err.contains(key), "{verb} must name {key}: {err}");
            assert!(!out.exists(), "{verb} wrote a run for {extra}");
        }
    }
    // The names that are there still pass: an exact name, and a numbered prefix.
    let f = d.join("ok.toml");
    std::fs::write(
        &f,
        format!("{base}[[analysis]]\nkind = \"frequency\"\nchannels = [\"x\", \"y1\"]\n"),
    )
    .unwrap();
    let (code, _, err) = run(&["check", f.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn a_closed_pipe_on_stdout_ends_quietly() {
    // `somalab list | head -1`: the reader goes away before somalab writes; no panic report.
    let mut child = somalab()
        .arg("list")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        matches!(out.status.code(), Some(0) | Some(141)),
        "{:?}",
        out.status
    );
}

#[test]
fn view_checks_its_input_and_says_how_to_get_the_window() {
    // A typo is named first, whatever the build.
    let (code, _, err) = run(&["view", "dep-pendulumm"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("did you mean `dep-pendulum`"), "{err}");
    let (code, _, err) = run(&["view", "dep-pendulum", "--speed", "1000"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--speed") && err.contains("max"), "{err}");
    // The default build has no window, and says which build has.
    if !cfg!(feature = "view") {
        let (code, _, err) = run(&["view", "dep-pendulum"]);
        assert_ne!(code, 0);
        assert!(err.contains("--features view"), "{err}");
    }
}

#[test]
fn params_lists_the_sections_without_kinds_too() {
    let (code, out, err) = run(&["params", "record"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("memory_mb") && out.contains("decimate"),
        "{out}"
    );
    let (code, out, _) = run(&["params", "run"]);
    assert_eq!(code, 0);
    assert!(
        out.contains("duration") && out.contains("control_hz"),
        "{out}"
    );
    let (code, _, err) = run(&["params", "brain"]);
    assert_eq!(code, 2);
    assert!(err.contains("somalab kinds brain"), "{err}");
}
