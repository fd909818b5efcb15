//! The hardening issue's classes as a user meets them (README.md, "Reliability"): every
//! hostile input ends in a clean refusal (exit 2, before anything runs) or a correct result,
//! and the user's files, links and partial directories are where they were, byte for byte.

mod support;
use support::*;

use std::collections::BTreeMap;
use std::os::unix::fs::symlink;
use std::path::Path;

/// Every entry under `dir` with what it is: a file's bytes, a link's target, or a kind.
fn tree(dir: &Path) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let e = e.unwrap();
            let rel = e.path().strip_prefix(dir).unwrap().display().to_string();
            let t = e.file_type().unwrap();
            let what = if t.is_symlink() {
                format!(
                    "link -> {}",
                    std::fs::read_link(e.path()).unwrap().display()
                )
            } else if t.is_dir() {
                todo.push(e.path());
                "dir".into()
            } else if t.is_file() {
                format!("file {:?}", std::fs::read(e.path()).unwrap())
            } else {
                "special".into()
            };
            out.insert(rel, what);
        }
    }
    out
}

fn short_run(out: &Path, extra: &[&str]) -> (i32, String, String) {
    let out = out.to_str().unwrap();
    let mut args = vec![
        "run",
        "dep-oscillators",
        "--set",
        "run.duration=1",
        "--quiet",
        "--out",
        out,
    ];
    args.extend_from_slice(extra);
    run(&args)
}

#[test]
fn class_1_out_onto_a_file_fifo_link_or_dot_is_refused_and_nothing_moves() {
    let d = tmp("out-targets");
    std::fs::write(d.join("notes.txt"), "mine\n").unwrap();
    symlink("notes.txt", d.join("link")).unwrap();
    symlink("nowhere", d.join("dangling")).unwrap();
    std::fs::create_dir(d.join("real")).unwrap();
    symlink("real", d.join("dirlink")).unwrap();
    let fifo = std::process::Command::new("mkfifo")
        .arg(d.join("fifo"))
        .status()
        .is_ok_and(|s| s.success());
    let before = tree(&d);
    let mut targets = vec![
        "notes.txt",
        "link",
        "dangling",
        "dirlink",
        ".",
        "..",
        "real/.",
    ];
    if fifo {
        targets.push("fifo");
    } else {
        eprintln!("!! mkfifo is missing: the FIFO target is not tried");
    }
    for t in targets {
        let (code, _, err) = short_run(&d.join(t), &[]);
        assert_eq!(code, 2, "--out {t}: {err}");
        assert!(err.contains("--out"), "--out {t}: {err}");
    }
    assert_eq!(tree(&d), before, "every file, link and FIFO where it was");
    // The same for `/dev/null`, a device.
    let (code, _, err) = short_run(Path::new("/dev/null"), &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("a device"), "{err}");
}

#[test]
fn class_1_an_earlier_run_is_replaced_only_when_its_manifest_lists_every_entry() {
    let d = tmp("replace");
    let out = d.join("run");
    let (code, _, err) = short_run(&out, &[]);
    assert_eq!(code, 0, "{err}");
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    let written: Vec<&str> = manifest["written"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    for f in [
        "manifest.json",
        "record.csv",
        "snapshots/final.json",
        "scenario.toml",
    ] {
        assert!(written.contains(&f), "{written:?}");
    }
    // A file of the user's in snapshots/ (even one named like the run's), a directory named
    // like a snapshot, a link: each keeps the run from being replaced.
    type Make<'a> = &'a dyn Fn(&Path);
    let user_things: [(&str, Make); 3] = [
        ("snapshots/mine.json", &|p| {
            std::fs::write(p, "{\"mine\": 1}").unwrap()
        }),
        ("snapshots/dir.json", &|p| std::fs::create_dir(p).unwrap()),
        ("figures/link.png", &|p| {
            symlink("/etc/hostname", p).unwrap()
        }),
    ];
    for (rel, make) in user_things {
        make(&out.join(rel));
        let before = tree(&d);
        let (code, _, err) = short_run(&out, &[]);
        assert_eq!(code, 2, "{rel}: {err}");
        assert!(err.contains(rel), "{rel}: {err}");
        assert_eq!(tree(&d), before, "{rel}: the earlier run as it was");
        let p = out.join(rel);
        if p.is_dir() && !p.is_symlink() {
            std::fs::remove_dir(&p).unwrap();
        } else {
            std::fs::remove_file(&p).unwrap();
        }
    }
    // Only the run's own files: replaced, and nothing but the new run is left.
    let (code, _, err) = short_run(&out, &[]);
    assert_eq!(code, 0, "{err}");
    let names: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        ["run"],
        "no partial or moved-aside directory is left"
    );
}

#[test]
fn class_1_partial_directories_of_others_are_never_deleted() {
    let d = tmp("partials");
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_string())
        .unwrap_or_else(|_| "localhost".into());
    // A killed run's partial under every PID the next run could get (in a container every
    // run starts at the same low PID), one of another host, one of an older somalab.
    for pid in 1..64 {
        let p = d.join(format!(".run.partial-{pid}"));
        std::fs::create_dir(&p).unwrap();
        std::fs::write(p.join("record.csv"), format!("t\n{pid}\n")).unwrap();
    }
    let other = d.join(".run.partial-7-00000000deadbeef");
    std::fs::create_dir(&other).unwrap();
    std::fs::write(other.join(".somalab-partial"), "node17 7\n").unwrap();
    let gone = (4_000_000..4_100_000)
        .find(|p| !Path::new(&format!("/proc/{p}")).exists())
        .unwrap();
    let dead = d.join(format!(".run.partial-{gone}-0000000000000001"));
    std::fs::create_dir(&dead).unwrap();
    std::fs::write(dead.join(".somalab-partial"), format!("{host} {gone}\n")).unwrap();
    let before = tree(&d);
    let (code, _, err) = short_run(&d.join("run"), &[]);
    assert_eq!(code, 0, "{err}");
    let mut after = tree(&d);
    after.retain(|k, _| !(k == "run" || k.starts_with("run/")));
    assert_eq!(after, before, "every partial directory as it was");
    assert!(err.contains(".run.partial-"), "named on stderr: {err}");

    // `somalab clean` removes what it can prove is a killed somalab run's, and says so.
    let (code, out, err) = run(&["clean", d.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(!dead.exists(), "{out}");
    assert!(
        out.contains(&format!("removed {}", dead.display())),
        "{out}"
    );
    assert!(other.is_dir() && out.contains("node17"), "{out}");
    assert!(d.join(".run.partial-5").is_dir(), "no owner file: kept");
    assert!(out.contains("no .somalab-partial"), "{out}");
}

#[test]
fn class_1_a_scenario_name_cannot_lead_outside_runs() {
    let d = tmp("name");
    for name in ["../../x", "/tmp/x", ".hidden", "a/b", ""] {
        let file = d.join("evil.toml");
        std::fs::write(
            &file,
            format!(
                "[scenario]\nname = {name:?}\n[run]\nduration = 1\n[body]\nkind = \"oscillators\"\n\
                 [brain]\nkind = \"dep\"\n"
            ),
        )
        .unwrap();
        if name.is_empty() {
            // An empty name falls back to the file's stem.
            continue;
        }
        for args in [
            vec!["check", file.to_str().unwrap()],
            vec!["run", file.to_str().unwrap(), "--quiet"],
        ] {
            let out = somalab().args(&args).current_dir(&d).output().unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{args:?} {name}: {err}");
            assert!(err.contains("scenario.name"), "{err}");
        }
        assert!(!d.join("runs").exists() && !d.parent().unwrap().join("x").exists());
    }
}

#[test]
fn class_3_sizes_check_accepts_are_ones_memory_and_time_can_hold() {
    // DEP-RL mode's window at 10 kHz: 13 GiB of history.
    let (code, _, err) = run(&[
        "check",
        "dep-pendulum",
        "--set",
        "brain.mode=deprl",
        "--set",
        "brain.tau=10000",
        "--set",
        "run.control_hz=10000",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("brain.tau") && err.contains("past the bound"),
        "{err}"
    );
    // 1000 oscillators: DEP's tick and the spectra of every recorded Ĉ.
    let (code, _, err) = run(&[
        "check",
        "dep-oscillators",
        "--set",
        "body.n=1000",
        "--set",
        "record.matrix_every=1",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("record.matrix_every"), "{err}");
    // An endless file.
    let (code, _, err) = run(&["check", "/dev/zero"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("16 MiB"), "{err}");
}

#[test]
fn class_3_allow_large_raises_the_bounds_explicitly() {
    // 3 GiB of DEP-RL window on four oscillators: past 2 GiB, within 64 × 2 GiB.
    let sets = [
        "check",
        "dep-oscillators",
        "--set",
        "body.n=4",
        "--set",
        "brain.mode=deprl",
        "--set",
        "brain.tau=10000",
        "--set",
        "run.control_hz=10000",
    ];
    let (code, _, err) = run(&sets);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--allow-large"), "{err}");
    let mut raised = sets.to_vec();
    raised.push("--allow-large");
    let (code, out, err) = run(&raised);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("tau = 10000"), "{out}");
}

#[test]
fn class_3_sweeps_too_large_to_expand_are_refused_before_anything_is_written() {
    let d = tmp("sweep-size");
    let out = d.join("sw");
    let o = out.to_str().unwrap();
    let (code, _, err) = run(&[
        "sweep",
        "dep-oscillators",
        "--random",
        "1000000000000",
        "--range",
        "brain.kappa=0.1:0.5",
        "--yes",
        "--out",
        o,
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("past the bound"), "{err}");
    // Three axes of 100,000 values each.
    let axes = [
        "brain.kappa=0:99999:1",
        "body.gamma=0:99999:1",
        "body.kick=0:99999:1",
    ];
    let mut args = vec!["sweep", "dep-oscillators", "--yes", "--out", o];
    for a in &axes {
        args.push("--grid");
        args.push(a);
    }
    let (code, _, err) = run(&args);
    assert_eq!(code, 2, "{}", &err[..err.len().min(500)]);
    assert!(err.contains("1.000e15"), "{}", &err[..err.len().min(500)]);
    assert!(!out.exists(), "nothing written");
}

#[test]
fn class_3_render_refuses_frames_a_damaged_recording_implies() {
    let d = tmp("render-size");
    let out = d.join("run");
    let (code, _, err) = short_run(&out, &[]);
    assert_eq!(code, 0, "{err}");
    // The last recorded time damaged to 1e12 s.
    let rec = std::fs::read_to_string(out.join("record.csv")).unwrap();
    let mut lines: Vec<String> = rec.lines().map(String::from).collect();
    let last = lines.pop().unwrap();
    let rest = last.split_once(',').unwrap().1;
    lines.push(format!("1e12,{rest}"));
    std::fs::write(out.join("record.csv"), lines.join("\n") + "\n").unwrap();
    let (code, _, err) = run(&["render", out.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("frames") || err.contains("--to"), "{err}");
    // A 4096² video at 240 fps over 10 s: 4e10 pixels.
    let std = d.join("std");
    let (code, _, err) = run(&[
        "run",
        "dep-oscillators",
        "--set",
        "run.duration=10",
        "--quiet",
        "--out",
        std.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = run(&[
        "render",
        std.to_str().unwrap(),
        "--fps",
        "240",
        "--width",
        "4096",
        "--height",
        "4096",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("pixels"), "{err}");
}

#[test]
fn class_5_check_refuses_what_run_would_fail_at_t_0() {
    // The soft arm at another control rate than its body.control_dt.
    let (code, _, err) = run(&["check", "dep-soft-arm", "--set", "run.control_hz=50"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("run.control_hz") && err.contains("body.control_dt"),
        "{err}"
    );
    // ε = 0 would be 0/0 while C = 0.
    let (code, _, err) = run(&["check", "dep-oscillators", "--set", "brain.epsilon=0"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("brain.epsilon"), "{err}");
    // A brain event that the brain refuses mid-run.
    let d = tmp("event");
    let file = d.join("ev.toml");
    std::fs::write(
        &file,
        "[run]\nduration = 2\n[body]\nkind = \"oscillators\"\n[brain]\nkind = \"dep\"\n\
         [[event]]\nat = 1.0\naction = \"set\"\nkey = \"brain.delay\"\nvalue = 0.3\n",
    )
    .unwrap();
    let (code, _, err) = run(&["check", file.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("event[0]") && err.contains("brain.delay"),
        "{err}"
    );
}

#[test]
fn class_6_sweep_files_keep_what_the_command_line_said() {
    let d = tmp("sweep-lies");
    let out = d.join("sw");
    let (code, _, err) = run(&[
        "sweep",
        "dep-oscillators",
        "--grid",
        "brain.c0=0:1e-13:1e-14",
        "--set",
        "run.duration=1",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 0, "{err}");
    let points = std::fs::read_to_string(out.join("points.csv")).unwrap();
    let values: std::collections::BTreeSet<&str> = points
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').nth(1))
        .collect();
    assert_eq!(values.len(), 11, "eleven distinct values: {points}");

    // The largest sample seed round-trips through the sweep file.
    let out2 = d.join("sw2");
    let args = [
        "sweep",
        "dep-oscillators",
        "--random",
        "2",
        "--range",
        "brain.kappa=0.1:0.5",
        "--sample-seed",
        "18446744073709551615",
        "--set",
        "run.duration=1",
        "--out",
        out2.to_str().unwrap(),
        "--quiet",
    ];
    let (code, _, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    let spec = std::fs::read_to_string(out2.join("sweep.toml")).unwrap();
    assert!(spec.contains("18446744073709551615"), "{spec}");
    // Run again from the sweep file alone: the same points.
    let (code, _, err) = run(&[
        "sweep",
        out2.join("sweep.toml").to_str().unwrap(),
        "--out",
        out2.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 0, "{err}");

    // --slurm with a directory its script cannot name: refused before anything is written.
    let spaced = d.join("with space");
    let (code, _, err) = run(&[
        "sweep",
        "dep-oscillators",
        "--grid",
        "brain.kappa=0.2,0.3",
        "--slurm",
        "--dry-run",
        "--out",
        spaced.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(!spaced.exists(), "nothing written");
}
