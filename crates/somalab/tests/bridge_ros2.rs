//! The bridge over ROS 2 topics (feature `ros2`; run with `cargo test -p somalab --features
//! ros2 --test bridge_ros2`): `somalab robot --ros2` against `somalab serve --ros2`, two
//! processes on loopback through DDS, in lock-step, give the in-process record bit for bit.
#![cfg(feature = "ros2")]

mod support;

use std::time::{Duration, Instant};

use somalab_bridge::ros2::{Ros2, Side};
use somalab_bridge::Transport;
use support::bridge::Serve;
use support::{run, tmp};

/// Whether DDS discovery works here: two participants in this process find each other and
/// one packet crosses. Without multicast on loopback it does not, and that is the
/// environment's, not somalab's.
fn dds_works(namespace: &str) -> bool {
    let (Ok(mut a), Ok(mut b)) = (
        Ros2::new(namespace, Side::Robot),
        Ros2::new(namespace, Side::Brain),
    ) else {
        return false;
    };
    let start = Instant::now();
    let mut buf = [0u8; 64];
    while start.elapsed() < Duration::from_secs(20) {
        a.send(b"probe", None);
        if let Ok(Some((n, _))) = b.recv(&mut buf, Duration::from_millis(200)) {
            return &buf[..n] == b"probe";
        }
    }
    false
}

#[test]
fn lock_step_over_ros2_gives_the_in_process_record() {
    let ns = format!("/somalab_test_{}", std::process::id());
    if !dds_works(&format!("{ns}_probe")) {
        eprintln!(
            "SKIPPED: DDS discovery does not complete on this machine (RustDDS needs UDP \
             multicast on an interface); the ROS 2 transport cannot be tested here"
        );
        return;
    }
    let d = tmp("ros2");
    let sets = ["--set", "run.duration=20"];
    let inproc = d.join("run");
    let (code, out, err) = run(&[
        "run",
        "dep-oscillators",
        sets[0],
        sets[1],
        "--out",
        inproc.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 0, "{out}{err}");
    let served = d.join("serve");
    let serve = Serve::start(&[
        "--brain",
        "dep-oscillators",
        sets[0],
        sets[1],
        "--ros2",
        &ns,
        "--out",
        served.to_str().unwrap(),
    ]);
    let (code, out, err) = run(&[
        "robot",
        "dep-oscillators",
        sets[0],
        sets[1],
        "--set",
        "bridge.give_up_s=60",
        "--ros2",
        &ns,
        "--out",
        d.join("robot").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "robot: {out}{err}");
    let (code, log) = serve.wait(Duration::from_secs(60));
    assert_eq!(code, 0, "serve: {log}");
    let read = |p: std::path::PathBuf| std::fs::read_to_string(p).unwrap();
    assert_eq!(
        read(served.join("record.csv")),
        read(inproc.join("record.csv")),
        "the record over ROS 2 differs from the in-process one"
    );
    assert_eq!(
        read(served.join("matrices/C_hat.csv")),
        read(inproc.join("matrices/C_hat.csv"))
    );
    let manifest = read(served.join("manifest.json"));
    assert!(manifest.contains("ROS 2 topics"), "{manifest}");
}
