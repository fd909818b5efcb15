//! The bridge under a hostile network, in real time: a proxy between `somalab robot
//! dep-pendulum --realtime` and `somalab serve` loses 5 % of the packets each way, delays,
//! reorders, duplicates and corrupts others, invents some, and goes silent for 2 s. Neither
//! side may fail, the watchdog must fire within its period, every anomaly must be counted, and
//! the pendulum mode must still form. Alone in its test binary: it runs for a minute and a half
//! of wall time, and nothing else should compete for the cores meanwhile.

mod support;

use std::time::Duration;

use support::bridge::{count, events, Faults, Proxy, Serve};
use support::{metric, run, scenario, tmp};

#[test]
fn a_hostile_network_neither_breaks_the_loop_nor_the_pendulum_mode() {
    let d = tmp("faults");
    // 90 s: the flagship's circle forms through a precessing ellipse at 0.84 Hz, and the 2 s
    // silence at 20 s delays it past 60 s (as a 2 s freeze and a push do in process;
    // docs/dep-pendulum.md), so the last 30 s of a 60 s run would still hold the ellipse.
    let duration = "run.duration=90";
    // The mode as it forms in process, for the same 90 s.
    let inproc = scenario("dep-pendulum", &d.join("run"), &[duration]);

    let served = d.join("serve");
    let robot = d.join("robot");
    let serve = Serve::start(&[
        "--brain",
        "dep-pendulum",
        "--set",
        duration,
        "--listen",
        "127.0.0.1:0",
        "--out",
        served.to_str().unwrap(),
    ]);
    let proxy = Proxy::start(
        serve.addr,
        Faults {
            drop: 0.05,
            duplicate: 0.02,
            delay: 0.02,
            reorder: 0.02,
            corrupt: 0.01,
            garbage: 0.01,
            delay_by: Duration::from_millis(35),
            silence: Some((Duration::from_secs(20), Duration::from_secs(22))),
            after: Duration::from_secs(1),
        },
    );
    let (code, out, err) = run(&[
        "robot",
        "dep-pendulum",
        "--set",
        duration,
        "--connect",
        &proxy.addr.to_string(),
        "--realtime",
        "--out",
        robot.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "robot: {out}{err}");
    let (code, text) = serve.wait(Duration::from_secs(30));
    let (up, down) = proxy.stop();
    assert_eq!(code, 0, "serve: {text}");
    eprintln!("proxy robot → brain {up:?}\nproxy brain → robot {down:?}");

    // The robot side: the watchdog fired once the brain fell silent, within its period
    // (bridge.watchdog_ms = 100) plus one control tick of check granularity and one tick of
    // scheduling slack, and let go when commands came back.
    let rev = events(&robot);
    let dog: Vec<_> = rev.iter().filter(|e| e.1 == "watchdog").collect();
    assert!(!dog.is_empty(), "no watchdog: {rev:?}");
    for e in &dog {
        let ms: f64 =
            e.2.strip_prefix("no motor packet for ")
                .and_then(|s| s.split(' ').next())
                .unwrap()
                .parse()
                .unwrap();
        assert!(ms > 100.0 && ms <= 100.0 + 2.0 * 10.0, "{e:?}");
    }
    // The 2 s silence starts 20 s after the proxy, which starts with the robot's hello.
    assert!(
        dog.iter().any(|e| (19.0..23.0).contains(&e.0)),
        "the silence must trip the watchdog: {dog:?}"
    );
    assert!(rev.iter().any(|e| e.1 == "watchdog_released"), "{rev:?}");

    // Every anomaly is counted, as the proxy's tally says it happened. Only what arrives after
    // a side has stopped reading goes uncounted: the robot sends its bye up to 5 times, and
    // each may bring one corrupted copy or one invented packet, and one duplicate.
    let within = |counted: u64, done: u64, what: &str| {
        assert!(
            counted <= done && counted + 10 >= done,
            "{what}: counted {counted}, the proxy did {done}"
        );
    };
    within(
        count(&served, "duplicate"),
        up.duplicated,
        "duplicated sensor packets",
    );
    let malformed_served: u64 = [
        "short", "magic", "version", "kind", "length", "checksum", "layout",
    ]
    .iter()
    .map(|k| count(&served, &format!("malformed_{k}")))
    .sum();
    within(
        malformed_served,
        up.corrupted + up.garbage,
        "malformed at the brain",
    );
    within(
        count(&robot, "malformed"),
        down.corrupted + down.garbage,
        "malformed at the robot",
    );
    assert!(count(&served, "out_of_order") >= 1);
    assert!(count(&robot, "stale_motor") + 10 >= down.duplicated);
    // Each tick's sensor packet is answered or counted lost, up to the last one answered; the
    // brain stepped through short gaps on held values, so its record has a row for every
    // tick but those of the silence.
    let ticks = 9000u64;
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(served.join("manifest.json")).unwrap())
            .unwrap();
    let b = &manifest["bridge"];
    let (answered, filled) = (
        b["ticks_answered"].as_u64().unwrap(),
        b["ticks_filled"].as_u64().unwrap(),
    );
    let lost = count(&served, "lost");
    assert!(
        answered + lost <= ticks && answered + lost + 10 >= ticks,
        "answered {answered} + lost {lost} of {ticks}"
    );
    assert_eq!(
        manifest["timings"]["ticks"].as_u64().unwrap(),
        answered + filled
    );
    let in_holes = lost - filled;
    assert!(
        (up.silenced..=up.silenced + 10).contains(&in_holes),
        "{in_holes} packets lost in holes; the silence took {}",
        up.silenced
    );
    // The brain side noticed the silence, paused learning, and waited for fresh data.
    let sev = events(&served);
    for what in ["silent", "robot_back", "hole", "learning_resumed"] {
        assert!(sev.iter().any(|e| e.1 == what), "no `{what}`: {sev:?}");
    }

    // The pendulum mode still forms: a swing of the locked regime (the decaying regime stays
    // under 3°, docs/dep-pendulum.md) at the in-process frequency, within the spectral
    // resolution 1/(30 s) of the analysis window.
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(served.join("metrics.json")).unwrap())
            .unwrap();
    let swing = metric(&m, "pendulum.swing_amplitude_deg");
    assert!(swing > 10.0, "swing {swing}°");
    let (f, f0) = (
        metric(&m, "pendulum.frequency_hz"),
        metric(&inproc, "pendulum.frequency_hz"),
    );
    assert!(
        (f - f0).abs() <= 1.0 / 30.0 + 1e-9,
        "{f} Hz against {f0} Hz in process"
    );
}
