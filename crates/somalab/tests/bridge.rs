//! The network bridge with real processes on loopback: `somalab robot` against `somalab
//! serve` in lock-step reproduces `somalab run` bit for bit; either side restarts without the
//! other; malformed packets are counted and ignored; parameters change while it runs.

mod support;

use std::net::UdpSocket;
use std::process::Command;
use std::time::Duration;

use support::bridge::{count, events, free_port, Serve};
use support::{run, tmp};

fn read(p: &std::path::Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn lock_step_gives_the_in_process_record_bit_for_bit() {
    let d = tmp("lockstep");
    let (inproc, served, robot) = (d.join("run"), d.join("serve"), d.join("robot"));
    let (code, out, err) = run(&[
        "run",
        "dep-pendulum",
        "--out",
        inproc.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 0, "{out}{err}");
    let serve = Serve::start(&[
        "--brain",
        "dep-pendulum",
        "--listen",
        "127.0.0.1:0",
        "--out",
        served.to_str().unwrap(),
    ]);
    let addr = serve.addr.to_string();
    let (code, out, err) = run(&[
        "robot",
        "dep-pendulum",
        "--connect",
        &addr,
        "--out",
        robot.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "robot: {out}{err}");
    let (code, out) = serve.wait(Duration::from_secs(60));
    assert_eq!(code, 0, "serve: {out}");
    assert_eq!(
        read(&served.join("record.csv")),
        read(&inproc.join("record.csv")),
        "the served record differs from the in-process one"
    );
    for m in ["matrices/C_hat.csv", "matrices/M.csv", "metrics.json"] {
        assert_eq!(read(&served.join(m)), read(&inproc.join(m)), "{m} differs");
    }
    // The robot's own record holds the same sensors and the commands it applied.
    assert_eq!(
        read(&robot.join("record.csv")),
        read(&inproc.join("record.csv"))
    );
    // The brain side stores its final state; nothing went wrong on a clean link.
    assert!(served.join("snapshots/final.json").is_file());
    assert!(
        events(&served).iter().all(|e| e.1 != "count"),
        "anomalies on a clean link: {:?}",
        events(&served)
    );
}

/// A `run.sensor_noise` event in a lock-step session fires on the robot, which adds the noise:
/// the served record is the in-process run's bit for bit, noise switched off mid-run included.
#[test]
fn the_noise_changes_on_the_robot_side_as_in_process() {
    let d = tmp("noise-event");
    let scenario = d.join("noisy.toml");
    let base = read(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios/dep-oscillators.toml"),
    );
    std::fs::write(
        &scenario,
        format!(
            "{base}\n[[event]]\nat = 1.0\naction = \"set\"\nkey = \"run.sensor_noise\"\n\
             value = 0.0\n"
        ),
    )
    .unwrap();
    let file = scenario.to_str().unwrap();
    let (inproc, served, robot) = (d.join("run"), d.join("serve"), d.join("robot"));
    let short = "run.duration=3";
    let (code, out, err) = run(&[
        "run",
        file,
        "--set",
        short,
        "--out",
        inproc.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 0, "{out}{err}");
    let serve = Serve::start(&[
        "--brain",
        file,
        "--set",
        short,
        "--listen",
        "127.0.0.1:0",
        "--out",
        served.to_str().unwrap(),
    ]);
    let addr = serve.addr.to_string();
    let (code, out, err) = run(&[
        "robot",
        file,
        "--set",
        short,
        "--connect",
        &addr,
        "--out",
        robot.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "robot: {out}{err}");
    let (code, out) = serve.wait(Duration::from_secs(60));
    assert_eq!(code, 0, "serve: {out}");
    let record = read(&inproc.join("record.csv"));
    assert_eq!(read(&served.join("record.csv")), record);
    assert_eq!(read(&robot.join("record.csv")), record);
    assert!(events(&robot)
        .iter()
        .any(|e| e.1 == "set" && e.2.contains("run.sensor_noise = 0")));
    assert!(events(&served).iter().all(|e| e.1 != "set"));
}

#[test]
fn either_side_restarts_and_the_other_carries_on() {
    let d = tmp("restart");
    let port = free_port();
    let listen = format!("127.0.0.1:{port}");
    let sets = ["--set", "run.duration=20"];
    let brain_args = |out: &std::path::Path| {
        vec![
            "--brain".to_string(),
            "dep-oscillators".into(),
            "--listen".into(),
            listen.clone(),
            "--out".into(),
            out.to_str().unwrap().into(),
        ]
    };
    let first = d.join("serve1");
    let a1 = brain_args(&first);
    let serve1 = Serve::start(&a1.iter().map(String::as_str).collect::<Vec<_>>());
    let robot_dir = d.join("robot");
    let robot = support::somalab()
        .args([
            "robot",
            "dep-oscillators",
            "--connect",
            &listen,
            "--realtime",
            "--speed",
            "4",
        ])
        .args(sets)
        .args(["--set", "bridge.give_up_s=30"])
        .args(["--out", robot_dir.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Ctrl-C on the brain: it stores itself and leaves; a new serve on the same port starts
    // from that snapshot, and the robot, which never stopped, re-introduces itself.
    std::thread::sleep(Duration::from_millis(1500));
    let pid = serve1.child.id().to_string();
    assert!(Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .unwrap()
        .success());
    let _ = serve1.wait(Duration::from_secs(20));
    let snapshot = first.join("snapshots/final.json");
    assert!(snapshot.is_file(), "Ctrl-C must store the brain");
    // Long enough for the robot's watchdog (100 ms).
    std::thread::sleep(Duration::from_millis(400));
    let second = d.join("serve2");
    let mut a2 = brain_args(&second);
    a2.extend([
        "--restore".to_string(),
        snapshot.to_str().unwrap().to_string(),
    ]);
    let serve2 = Serve::start(&a2.iter().map(String::as_str).collect::<Vec<_>>());
    let out = robot.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "robot: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let (code, text) = serve2.wait(Duration::from_secs(30));
    assert_eq!(code, 0, "{text}");
    let ev = events(&robot_dir);
    let kinds: Vec<&str> = ev.iter().map(|e| e.1.as_str()).collect();
    assert!(kinds.contains(&"watchdog"), "{ev:?}");
    assert!(kinds.contains(&"watchdog_released"), "{ev:?}");
    assert!(kinds.contains(&"brain_restarted"), "{ev:?}");
    assert!(count(&robot_dir, "hello_requested") >= 1, "{ev:?}");
    // The second brain served the rest of the run: from about 2 s (×4 speed: 8 s) to 20 s.
    let rec = read(&second.join("record.csv"));
    let t_first: f64 = rec
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let t_last: f64 = rec
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(t_first > 2.0 && t_first < 15.0, "{t_first}");
    assert!(t_last > 19.9, "{t_last}");
    // The second brain went on from the first one's state, not from C = 0.
    let norm = |line: &str| -> f64 {
        line.split(',')
            .skip(1)
            .map(|v| v.parse::<f64>().unwrap().powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let c1 = read(&first.join("matrices/C_hat.csv"));
    let c2 = read(&second.join("matrices/C_hat.csv"));
    let (end1, start2) = (
        norm(c1.lines().last().unwrap()),
        norm(c2.lines().nth(1).unwrap()),
    );
    assert!(end1 > 0.1, "the first brain learned: ‖Ĉ‖ = {end1}");
    assert!(
        start2 > 0.5 * end1,
        "restored ‖Ĉ‖ {start2} against stored {end1}"
    );

    // Now the robot restarts under one brain: the brain keeps its state and its clock.
    let third = d.join("serve3");
    let a3 = brain_args(&third);
    let serve3 = Serve::start(&a3.iter().map(String::as_str).collect::<Vec<_>>());
    let mut r1 = support::somalab()
        .args([
            "robot",
            "dep-oscillators",
            "--connect",
            &listen,
            "--realtime",
        ])
        .args([
            "--set",
            "run.duration=1000",
            "--out",
            d.join("r1").to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    r1.kill().unwrap();
    let _ = r1.wait();
    let (code, out, err) = run(&[
        "robot",
        "dep-oscillators",
        "--connect",
        &listen,
        "--set",
        "run.duration=5",
        "--out",
        d.join("r2").to_str().unwrap(),
    ]);
    if code != 0 {
        let mut s3 = serve3;
        let _ = s3.child.kill();
        let (_, text) = s3.wait(Duration::from_secs(5));
        panic!("the restarted robot failed: {out}{err}\nserve: {text}");
    }
    let (code, text) = serve3.wait(Duration::from_secs(30));
    assert_eq!(code, 0, "{text}");
    let ev = events(&third);
    assert!(ev.iter().any(|e| e.1 == "robot_restarted"), "{ev:?}");
    assert!(
        ev.iter().any(|e| e.1 == "hole"),
        "learning must pause on the new robot: {ev:?}"
    );
    let rec = read(&third.join("record.csv"));
    let times: Vec<f64> = rec
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(
        times.windows(2).all(|w| w[1] > w[0]),
        "the record's time must go on across the robot's restart"
    );
}

#[test]
fn malformed_packets_are_counted_and_ignored_and_parameters_change_live() {
    let d = tmp("malformed");
    let served = d.join("serve");
    let serve = Serve::start(&[
        "--brain",
        "dep-oscillators",
        "--listen",
        "127.0.0.1:0",
        "--out",
        served.to_str().unwrap(),
    ]);
    let addr = serve.addr;
    let mut robot = support::somalab()
        .args(["robot", "dep-oscillators", "--connect", &addr.to_string()])
        .args(["--realtime", "--speed", "2", "--set", "run.duration=8"])
        .args(["--out", d.join("robot").to_str().unwrap()])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(800));
    let junk = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut good = Vec::new();
    somalab_bridge::encode(
        &mut good,
        &somalab_bridge::Header::new(somalab_bridge::Kind::Heartbeat, 5, 1, 0.0),
        somalab_bridge::Payload::Empty,
    )
    .unwrap();
    let mut wrong_magic = good.clone();
    wrong_magic[0] = b'X';
    let mut wrong_version = good.clone();
    wrong_version[4] = 2;
    let mut wrong_sum = good.clone();
    let last = wrong_sum.len() - 1;
    wrong_sum[last] ^= 0xFF;
    let mut wrong_length = good.clone();
    wrong_length.push(0);
    for p in [
        &wrong_magic,
        &wrong_version,
        &wrong_sum,
        &wrong_length,
        &good[..7].to_vec(),
    ] {
        junk.send_to(p, addr).unwrap();
    }
    // Live parameter changes: one accepted, one refused with its reason.
    let (code, out, err) = run(&["param", &addr.to_string(), "brain.kappa=1.2"]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("kappa"), "{out}");
    let (code, _, err) = run(&["param", &addr.to_string(), "brain.kapa=1"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("kappa"),
        "the refusal names the nearest key: {err}"
    );
    assert!(robot.wait().unwrap().success());
    let (code, text) = serve.wait(Duration::from_secs(30));
    assert_eq!(code, 0, "{text}");
    for kind in [
        "malformed_magic",
        "malformed_version",
        "malformed_checksum",
        "malformed_length",
        "malformed_short",
    ] {
        assert_eq!(count(&served, kind), 1, "{kind}: {:?}", events(&served));
    }
    let set = events(&served)
        .into_iter()
        .find(|e| e.1 == "set")
        .expect("a set event");
    assert!(set.2.starts_with("brain.kappa = 1.2"), "{set:?}");
    assert!(set.0 > 0.5 && set.0 < 8.0, "{set:?}");
}

#[test]
fn bad_bridge_input_is_a_clear_error_before_anything_runs() {
    let d = tmp("bad-input");
    let out = d.join("never");
    let out_s = out.to_str().unwrap();
    let cases: [(&[&str], &str); 6] = [
        (
            &[
                "serve",
                "--brain",
                "dep-oscillators",
                "--listen",
                "nowhere",
                "--out",
                out_s,
            ],
            "--listen",
        ),
        (
            &[
                "serve",
                "--brain",
                "dep-oscillators",
                "--listen",
                "127.0.0.1:1",
                "--set",
                "bridge.silence_ms=0",
                "--out",
                out_s,
            ],
            "bridge.silence_ms",
        ),
        (
            &[
                "robot",
                "dep-oscillators",
                "--connect",
                "127.0.0.1:9",
                "--realtime",
                "--speed",
                "0",
                "--out",
                out_s,
            ],
            "--speed",
        ),
        (
            &[
                "robot",
                "dep-oscillators",
                "--connect",
                "127.0.0.1:9",
                "--set",
                "bridge.out_of_range=ignore",
                "--out",
                out_s,
            ],
            "bridge.out_of_range",
        ),
        (&["param", "127.0.0.1:9", "kappa"], "KEY=VALUE"),
        (
            &[
                "serve",
                "--brain",
                "dep-oscillators",
                "--listen",
                "127.0.0.1:0",
                "--set",
                "bridge.watchdog=5",
                "--out",
                out_s,
            ],
            "watchdog_ms",
        ),
    ];
    for (args, names) in cases {
        let (code, stdout, err) = run(args);
        assert_eq!(code, 2, "{args:?}: {stdout}{err}");
        assert!(err.contains(names), "{args:?} must name {names}: {err}");
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
    // A brain file without a [brain], a robot file without a [body].
    let brainless = d.join("brainless.toml");
    std::fs::write(&brainless, "[body]\nkind = \"oscillators\"\n").unwrap();
    let (code, _, err) = run(&[
        "serve",
        "--brain",
        brainless.to_str().unwrap(),
        "--listen",
        "127.0.0.1:0",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("[brain]"), "{err}");
    let bodiless = d.join("bodiless.toml");
    std::fs::write(&bodiless, "[brain]\nkind = \"dep\"\n").unwrap();
    let (code, _, err) = run(&[
        "robot",
        bodiless.to_str().unwrap(),
        "--connect",
        "127.0.0.1:9",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("[body]"), "{err}");
}
