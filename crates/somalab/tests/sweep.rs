//! `somalab sweep` from the command line (issue 16): a 200-run grid over DEP's κ and τ on the
//! two oscillators, times ten seeds, on two threads; interrupted with Ctrl-C and killed halfway,
//! resumed, and compared row for row with a fresh sweep; bad specs refused before any run.

mod support;

use std::path::Path;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

use support::{run, somalab, tmp};

const GRID: [&str; 4] = [
    "--grid",
    "brain.kappa=0.2:0.47:0.03",
    "--grid",
    "brain.tau=0.5,1",
];

fn sweep_args(out: &Path) -> Vec<String> {
    let mut a: Vec<String> = ["sweep", "dep-oscillators"].map(String::from).to_vec();
    a.extend(GRID.map(String::from));
    a.extend(
        [
            "--seeds",
            "1..10",
            "--set",
            "run.duration=60",
            "--jobs",
            "2",
            "--quiet",
            "--out",
        ]
        .map(String::from),
    );
    a.push(out.to_str().unwrap().to_string());
    a
}

fn finished_runs(out: &Path) -> usize {
    std::fs::read_dir(out.join("runs"))
        .map(|r| {
            r.filter_map(Result::ok)
                .filter(|e| e.path().join("manifest.json").is_file())
                .count()
        })
        .unwrap_or(0)
}

fn partials(out: &Path) -> usize {
    std::fs::read_dir(out.join("runs"))
        .map(|r| {
            r.filter_map(Result::ok)
                .filter(|e| e.file_name().to_string_lossy().contains(".partial-"))
                .count()
        })
        .unwrap_or(0)
}

/// Starts the sweep and stops it with `signal` once at least `at` runs have finished.
fn start_and_stop(out: &Path, at: usize, signal: &str) -> std::process::Output {
    let child: Child = somalab()
        .args(sweep_args(out))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while finished_runs(out) < at {
        assert!(
            started.elapsed() < Duration::from_secs(300),
            "the sweep made no progress"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let status = std::process::Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    child.wait_with_output().unwrap()
}

/// sweep.csv without its wall-time column (the only one that differs between two sweeps).
fn table_without_wall_time(out: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let wall = head.iter().position(|h| *h == "wall_s").unwrap();
    std::iter::once(text.lines().next().unwrap().to_string())
        .chain(lines.map(|l| {
            l.split(',')
                .enumerate()
                .filter(|(i, _)| *i != wall)
                .map(|(_, v)| v)
                .collect::<Vec<_>>()
                .join(",")
        }))
        .collect()
}

#[test]
fn a_200_run_sweep_survives_ctrl_c_and_a_kill_and_matches_a_fresh_one() {
    let d = tmp("sweep");
    let out = d.join("resumed");

    // Ctrl-C: no new run starts, the ones in flight finish, sweep.csv holds what is done.
    let o = start_and_stop(&out, 50, "-INT");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    let done = finished_runs(&out);
    assert!((50..200).contains(&done), "{done} runs after Ctrl-C");
    assert_eq!(partials(&out), 0, "Ctrl-C lets the runs in flight finish");
    let rows = std::fs::read_to_string(out.join("sweep.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    assert_eq!(rows, done, "sweep.csv holds every finished run");

    // A kill (no chance to clean up) halfway through the rest.
    let o = start_and_stop(&out, 120, "-KILL");
    assert_eq!(o.status.code(), None, "killed");
    let before = finished_runs(&out);
    assert!((120..200).contains(&before), "{before}");

    // The same command goes on: finished runs are kept, the rest run, nothing is redone.
    let mut args = sweep_args(&out);
    args.retain(|a| a != "--quiet");
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let (code, stdout, err) = run(&refs);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains(&format!("{} now, {before} already there", 200 - before)),
        "{stdout}"
    );
    assert_eq!(finished_runs(&out), 200);
    // The killed runs' partial directories stay, named, until the user asks them removed.
    let left = partials(&out);
    if left > 0 {
        assert!(err.contains("--clean-partials"), "{err}");
    }
    let mut args = sweep_args(&out);
    args.push("--clean-partials".into());
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let (code, _, err) = run(&refs);
    assert_eq!(code, 0, "{err}");
    assert_eq!(err.matches("removed ").count(), left, "{err}");
    assert_eq!(partials(&out), 0, "--clean-partials removes them");

    // A fresh sweep of the same spec gives the same table, row for row.
    let fresh = d.join("fresh");
    let args = sweep_args(&fresh);
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let (code, _, err) = run(&refs);
    assert_eq!(code, 0, "{err}");
    let (a, b) = (
        table_without_wall_time(&out),
        table_without_wall_time(&fresh),
    );
    assert_eq!(a.len(), 201);
    assert_eq!(a, b);

    // The report: a map over κ and τ, and the best point is the largest seed mean.
    let (code, stdout, err) = run(&[
        "sweep",
        "report",
        fresh.to_str().unwrap(),
        "--metric",
        "activity.rms",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(fresh
        .join("figures/map_activity_rms__brain_kappa_brain_tau.png")
        .is_file());
    let best = std::fs::read_to_string(fresh.join("best_activity_rms.csv")).unwrap();
    let top: Vec<&str> = best.lines().nth(1).unwrap().split(',').collect();
    // Above κ_c = 0.315 the mode grows with κ: the largest κ swept wins.
    assert_eq!(top[0], "0.47", "{best}");
    assert_eq!(top[4], "10", "ten seeds per cell: {best}");
    assert!(stdout.contains("brain.kappa=0.47"), "{stdout}");
    let (code, stdout, _) = run(&["sweep", "status", fresh.to_str().unwrap()]);
    assert_eq!(code, 0);
    assert!(
        stdout.contains("200 of 200 runs finished (0 incomplete)"),
        "{stdout}"
    );
}

#[test]
fn bad_sweep_specs_are_clear_errors_before_any_run() {
    let d = tmp("sweep-bad");
    for (i, (grid, says)) in [
        ("brain.no_such_key=1,2", "no_such_key"),
        ("brain.kappa=", "non-empty"),
        ("brain.kappa=0.1:0.5:0", "other than 0"),
        ("brain.kappa=0.5:0.1:0.1", "STOP ≥ START"),
        ("brain.kappa=-1,0.3", "brain.kappa"),
        ("brain.kappa=0:1:0.0001", "without --yes"),
    ]
    .iter()
    .enumerate()
    {
        let out = d.join(format!("s{i}"));
        let (code, _, err) = run(&[
            "sweep",
            "dep-oscillators",
            "--grid",
            grid,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 2, "{grid}: {err}");
        assert!(err.contains(says), "{grid}: {err}");
        assert!(!out.exists(), "{grid}: nothing written before the check");
    }
    // A directory that is not this sweep's is never written into.
    let foreign = d.join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), "mine").unwrap();
    let (code, _, err) = run(&[
        "sweep",
        "dep-oscillators",
        "--grid",
        "brain.kappa=0.2,0.4",
        "--out",
        foreign.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("notes.txt"), "{err}");
    assert_eq!(std::fs::read_dir(&foreign).unwrap().count(), 1);
    // Another sweep's directory is not resumed with a different spec.
    let other = d.join("other");
    let base = [
        "sweep",
        "dep-oscillators",
        "--set",
        "run.duration=2",
        "--quiet",
        "--out",
        other.to_str().unwrap(),
        "--grid",
    ];
    let (code, _, err) = run(&[&base[..], &["brain.kappa=0.2,0.4"]].concat());
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = run(&[&base[..], &["brain.kappa=0.2,0.5"]].concat());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("another sweep"), "{err}");
}

#[test]
fn slurm_dry_run_writes_a_job_array_within_the_default_max_array_size() {
    // 31 κ values × 40 seeds = 1240 runs: more than Slurm's default MaxArraySize (1001), so
    // the array has 1000 tasks, each running a contiguous chunk of one or two points.
    let d = tmp("sweep-slurm");
    let out = d.join("s");
    let (code, stdout, err) = run(&[
        "sweep",
        "dep-oscillators",
        "--grid",
        "brain.kappa=0.2:0.5:0.01",
        "--seeds",
        "1..40",
        "--set",
        "run.duration=2",
        "--yes",
        "--slurm",
        "--dry-run",
        "--array-parallelism",
        "8",
        "--time",
        "0:10:00",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("1240 runs in 1000 array tasks"), "{stdout}");
    let script = std::fs::read_to_string(out.join("slurm/sweep.sbatch")).unwrap();
    assert!(script.contains("#SBATCH --array=0-999%8"), "{script}");
    assert!(script.contains("#SBATCH --time=0:10:00"), "{script}");
    assert!(script.contains("sweep chunk"), "{script}");
    assert_eq!(finished_runs(&out), 0, "a dry run runs nothing");
    // What array task 999 runs: the last point alone.
    let (code, stdout, err) = run(&[
        "sweep",
        "chunk",
        out.to_str().unwrap(),
        "--index",
        "999",
        "--of",
        "1000",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("1 runs"), "{stdout}");
    assert!(out.join("runs/p00030-s40/manifest.json").is_file());
    // A shell word that Slurm would misread is refused.
    let (code, _, err) = run(&[
        "sweep",
        "dep-oscillators",
        "--grid",
        "brain.kappa=0.2,0.4",
        "--slurm",
        "--dry-run",
        "--partition",
        "a b",
        "--out",
        d.join("t").to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--partition"), "{err}");
    assert!(!d.join("t").exists(), "refused before anything is written");
}

#[test]
fn a_sweep_file_is_the_same_sweep_as_its_flags() {
    let d = tmp("sweep-file");
    let file = d.join("osc.toml");
    std::fs::write(
        &file,
        "[sweep]\ntarget = \"dep-oscillators\"\nsets = [\"run.duration=2\"]\nseeds = [1, 2]\n\
         [[sweep.grid]]\nkey = \"brain.kappa\"\nvalues = [0.2, 0.4]\n",
    )
    .unwrap();
    let out = d.join("s");
    let (code, stdout, err) = run(&[
        "sweep",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("4 runs (4 now, 0 already there)"),
        "{stdout}"
    );
    // The same sweep given by flags resumes it: nothing is run again.
    let (code, stdout, err) = run(&[
        "sweep",
        "dep-oscillators",
        "--set",
        "run.duration=2",
        "--seeds",
        "1..2",
        "--grid",
        "brain.kappa=0.2,0.4",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("4 runs (0 now, 4 already there)"),
        "{stdout}"
    );
    // A sweep file without a target says what it needs.
    std::fs::write(&file, "[sweep]\nseeds = [1]\n").unwrap();
    let (code, _, err) = run(&[
        "sweep",
        file.to_str().unwrap(),
        "--out",
        d.join("t").to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("sweep.target"), "{err}");
}

#[test]
fn random_sweeps_draw_the_same_points_for_the_same_sample_seed() {
    let d = tmp("sweep-random");
    let points = |name: &str, sample_seed: &str| {
        let out = d.join(name);
        let (code, stdout, err) = run(&[
            "sweep",
            "dep-oscillators",
            "--random",
            "6",
            "--range",
            "brain.kappa=0.2:0.4",
            "--range",
            "brain.tau=0.5:2",
            "--sample-seed",
            sample_seed,
            "--set",
            "run.duration=2",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(stdout.contains("6 runs (6 now"), "{stdout}");
        std::fs::read_to_string(out.join("points.csv")).unwrap()
    };
    let (a, b, c) = (points("a", "7"), points("b", "7"), points("c", "8"));
    assert_eq!(a, b, "one sample seed, one set of points");
    assert_ne!(a, c);
    for line in a.lines().skip(1) {
        let f: Vec<f64> = line
            .split(',')
            .skip(3)
            .map(|v| v.parse().unwrap())
            .collect();
        assert!(
            (0.2..=0.4).contains(&f[0]) && (0.5..=2.0).contains(&f[1]),
            "{line}"
        );
    }
    // A grid and random sampling together are refused.
    let (code, _, err) = run(&[
        "sweep",
        "dep-oscillators",
        "--random",
        "3",
        "--range",
        "brain.kappa=0.2:0.4",
        "--grid",
        "brain.tau=1,2",
        "--out",
        d.join("x").to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--random"), "{err}");
}
