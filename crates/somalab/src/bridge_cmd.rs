//! `somalab serve`, `somalab robot` and `somalab param`: the network bridge of
//! docs/protocol.md from the command line. Both sides write ordinary run directories.

use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};

use somalab_bridge::protocol::{decode, encode, Header, Kind, Payload, MAX_PACKET};
use somalab_bridge::{run_robot, serve, Ending, Pace, Server, Transport, Udp};
use somalab_core::{Error, SimFailure, Snapshot};
use somalab_experiments::{LoopReport, Scenario};

use crate::run::{commit_outcome, RanAs};
use crate::rundir::{timestamps, PendingDir};

/// The process's Ctrl-C / SIGTERM flag, installed once.
fn interrupt_flag() -> Arc<AtomicBool> {
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let f = flag.clone();
        // Without a handler Ctrl-C still ends the process, only without storing the brain.
        if let Err(e) = ctrlc::set_handler(move || f.store(true, Ordering::SeqCst)) {
            eprintln!("warning: cannot catch Ctrl-C ({e}); an interrupt will not store the brain");
        }
        flag
    })
    .clone()
}

fn address(flag: &str, text: &str) -> Result<SocketAddr, Error> {
    let bad = |why: String| Error::BadValue {
        key: flag.into(),
        value: format!("\"{text}\""),
        expected: why,
    };
    text.to_socket_addrs()
        .map_err(|e| bad(format!("ADDR:PORT, e.g. 127.0.0.1:9870 ({e})")))?
        .next()
        .ok_or_else(|| bad("ADDR:PORT that resolves to an address".into()))
}

fn pending(out: Option<PathBuf>, default_name: String) -> Result<PendingDir, Error> {
    let (stamp, _) = timestamps();
    let p = match out {
        Some(out) => PendingDir::start(out)?,
        None => {
            crate::rundir::check_dir_name("scenario.name", &default_name)?;
            PendingDir::start_as(
                "scenario.name",
                PathBuf::from("runs").join(format!("{default_name}-{stamp}")),
            )?
        }
    };
    for s in &p.stale {
        eprintln!(
            "note: {} is left from an earlier run of this directory that was killed; \
             somalab leaves it alone: remove it once you have looked inside",
            s.display()
        );
    }
    Ok(p)
}

/// What carries the packets.
pub enum Carrier {
    /// UDP: the address to listen on (serve) or connect to (robot).
    Udp(String),
    /// ROS 2 topics under this namespace.
    Ros2(String),
}

#[cfg(feature = "ros2")]
fn ros2_transport(
    namespace: &str,
    side: somalab_bridge::ros2::Side,
) -> Result<Box<dyn Transport>, Error> {
    Ok(Box::new(somalab_bridge::ros2::Ros2::new(namespace, side)?))
}

#[cfg(not(feature = "ros2"))]
fn ros2_transport(namespace: &str, _side: ()) -> Result<Box<dyn Transport>, Error> {
    Err(Error::Unsupported {
        what: format!("--ros2 {namespace}"),
        reason: "this somalab was built without ROS 2; build it with \
                 `cargo build --release --features ros2` (docs/protocol.md §9)"
            .into(),
    })
}

#[cfg(feature = "ros2")]
const BRAIN_SIDE: somalab_bridge::ros2::Side = somalab_bridge::ros2::Side::Brain;
#[cfg(not(feature = "ros2"))]
const BRAIN_SIDE: () = ();
#[cfg(feature = "ros2")]
const ROBOT_SIDE: somalab_bridge::ros2::Side = somalab_bridge::ros2::Side::Robot;
#[cfg(not(feature = "ros2"))]
const ROBOT_SIDE: () = ();

/// What a side of the bridge reports back.
pub struct BridgeSummary {
    /// The run directory.
    pub dir: PathBuf,
    /// The closed loop's report (metrics on the brain side).
    pub report: LoopReport,
    /// How it ended, in words.
    pub ending: String,
    /// Anomalies by kind.
    pub counts: std::collections::BTreeMap<String, u64>,
}

/// `somalab serve`: serves the brain of `sc` on `at` until the robot says bye or Ctrl-C;
/// `on_listen` gets where it listens (for UDP port 0, the port picked).
pub fn serve_brain(
    sc: &Scenario,
    at: &Carrier,
    restore: Option<&Path>,
    out: Option<PathBuf>,
    command_line: &str,
    on_listen: impl FnOnce(&str),
) -> Result<BridgeSummary, Error> {
    use std::io::IsTerminal;
    let status = std::io::stderr().is_terminal();
    let restore = restore
        .map(|p| {
            let text = std::fs::read_to_string(p).map_err(|e| Error::BadFile {
                file: p.display().to_string(),
                reason: format!("cannot read it ({e})"),
            })?;
            Snapshot::from_json(&text, &p.display().to_string())
        })
        .transpose()?;
    let mut server = Server::new(sc.clone(), restore)?;
    let mut transport: Box<dyn Transport> = match at {
        Carrier::Udp(listen) => {
            let addr = address("--listen", listen)?;
            let socket = UdpSocket::bind(addr).map_err(|e| Error::BadValue {
                key: "--listen".into(),
                value: format!("\"{listen}\""),
                expected: format!("an address this machine can listen on, with a free port ({e})"),
            })?;
            Box::new(Udp::listen(socket))
        }
        Carrier::Ros2(ns) => ros2_transport(ns, BRAIN_SIDE)?,
    };
    let bound = transport.describe();
    let pending = pending(out, format!("{}-serve", sc.name))?;
    pending.write("scenario.toml", sc.resolved_toml.as_bytes())?;
    let (_, iso) = timestamps();
    let stop = interrupt_flag();
    on_listen(&bound);
    let started = Instant::now();
    let mut shown = Instant::now();
    serve(transport.as_mut(), &mut server, &stop, |s| {
        // On a terminal, one status line a second: what the link is doing.
        if status && shown.elapsed() > Duration::from_secs(1) {
            shown = Instant::now();
            eprint!(
                "\r{} ticks served, robot time {:.1} s, {} anomalies   ",
                s.ticks(),
                s.time(),
                s.anomalies()
            );
        }
    })?;
    if status {
        eprintln!();
    }
    let wall_s = started.elapsed().as_secs_f64();
    let served = server.finish();
    let Some(robot) = served.robot.clone() else {
        return Err(Error::Other(format!(
            "no robot said hello on {bound} before the serve ended; nothing was written"
        )));
    };
    let ending = match &served.ending {
        Ending::Bye => "the robot said bye".to_string(),
        Ending::Interrupted => {
            "interrupted (Ctrl-C): the brain is stored as snapshots/final.json".into()
        }
        Ending::Failed(f) => f.to_string(),
    };
    let bridge = serde_json::json!({
        "role": "serve",
        "listen": bound,
        "ending": ending,
        "robot": {
            "control_hz": robot.control_hz,
            "sensors": robot.sensors,
            "motors": robot.motors,
            "probes": robot.probes,
        },
        "ticks_answered": served.answered,
        "ticks_filled": served.filled,
        "anomalies": served.counts,
    });
    let how = RanAs {
        command_line,
        created_utc: iso,
        wall_s,
    };
    let (dir, report) = commit_outcome(sc, pending, &served.outcome, true, how, Some(bridge))?;
    Ok(BridgeSummary {
        dir,
        report,
        ending,
        counts: served.counts,
    })
}

/// `somalab robot`: the body of `sc` behind the protocol, against the brain at `at`.
pub fn robot(
    sc: &Scenario,
    at: &Carrier,
    pace: Pace,
    out: Option<PathBuf>,
    command_line: &str,
) -> Result<BridgeSummary, Error> {
    if sc.body_kind.is_empty() {
        return Err(Error::missing(
            "somalab robot",
            "a [body] table in the scenario",
            "add [body] with its kind, e.g. kind = \"muscle_arm\"",
        ));
    }
    if let Pace::RealTime { speed } = pace {
        if !(speed.is_finite() && (0.01..=100.0).contains(&speed)) {
            return Err(Error::BadValue {
                key: "--speed".into(),
                value: speed.to_string(),
                expected: "a factor of real time from 0.01 to 100".into(),
            });
        }
    }
    let mut transport: Box<dyn Transport> = match at {
        Carrier::Udp(connect) => {
            let peer = address("--connect", connect)?;
            let local = if peer.is_ipv4() {
                "0.0.0.0:0"
            } else {
                "[::]:0"
            };
            let socket = UdpSocket::bind(local)
                .and_then(|s| s.connect(peer).map(|_| s))
                .map_err(|e| Error::BadValue {
                    key: "--connect".into(),
                    value: format!("\"{connect}\""),
                    expected: format!("an address this machine can reach ({e})"),
                })?;
            Box::new(Udp::connected(socket)?)
        }
        Carrier::Ros2(ns) => ros2_transport(ns, ROBOT_SIDE)?,
    };
    let peer = transport.describe();
    let pending = pending(out, format!("{}-robot", sc.name))?;
    pending.write("scenario.toml", sc.resolved_toml.as_bytes())?;
    let (_, iso) = timestamps();
    let stop = interrupt_flag();
    let started = Instant::now();
    let mut ran = run_robot(sc, transport.as_mut(), pace, &stop, |_| {})?;
    let wall_s = started.elapsed().as_secs_f64();
    if ran.interrupted && ran.outcome.failure.is_none() {
        ran.outcome.failure = Some(SimFailure {
            time: ran.outcome.ticks as f64 * sc.dt(),
            channel: "link".into(),
            value: f64::NAN,
            reason: "interrupted (Ctrl-C) before the run's end".into(),
        });
    }
    let ending = match &ran.outcome.failure {
        None => "the run reached its end".to_string(),
        Some(f) => f.to_string(),
    };
    let pace_text = match pace {
        Pace::LockStep => "lock-step".to_string(),
        Pace::RealTime { speed } => format!("real time ×{speed}"),
    };
    let bridge = serde_json::json!({
        "role": "robot",
        "connect": peer,
        "pace": pace_text,
        "ending": ending,
        "anomalies": ran.counts,
    });
    let how = RanAs {
        command_line,
        created_utc: iso,
        wall_s,
    };
    let (dir, report) = commit_outcome(sc, pending, &ran.outcome, false, how, Some(bridge))?;
    Ok(BridgeSummary {
        dir,
        report,
        ending,
        counts: ran.counts,
    })
}

/// `somalab param ADDR KEY=VALUE`: changes a parameter of a running brain; returns its answer.
pub fn param(to: &str, assignment: &str) -> Result<String, Error> {
    if !assignment.contains('=') {
        return Err(Error::BadValue {
            key: "param".into(),
            value: format!("\"{assignment}\""),
            expected: "KEY=VALUE, e.g. brain.kappa=0.3 or learning=off".into(),
        });
    }
    let peer = address("ADDR", to)?;
    let local = if peer.is_ipv4() {
        "0.0.0.0:0"
    } else {
        "[::]:0"
    };
    let socket = UdpSocket::bind(local)
        .and_then(|s| s.connect(peer).map(|_| s))
        .map_err(|e| Error::Other(format!("cannot reach {peer}: {e}")))?;
    socket
        .set_read_timeout(Some(Duration::from_millis(300)))
        .map_err(|e| Error::Other(e.to_string()))?;
    let session = somalab_bridge::session::new_session();
    let mut out = Vec::new();
    encode(
        &mut out,
        &Header::new(Kind::Param, session, 1, 0.0),
        Payload::Bytes(assignment.as_bytes()),
    )
    .map_err(Error::Other)?;
    let mut buf = vec![0u8; MAX_PACKET + 1];
    for _ in 0..5 {
        let _ = socket.send(&out);
        let deadline = Instant::now() + Duration::from_millis(300);
        while Instant::now() < deadline {
            let Ok(n) = socket.recv(&mut buf) else { break };
            let Ok(p) = decode(&buf[..n]) else { continue };
            if p.header.kind == Kind::Ack && p.header.seq == 1 {
                let text = p.text().unwrap_or("").to_string();
                return match text.strip_prefix("error: ") {
                    Some(why) => Err(Error::BadValue {
                        key: "param".into(),
                        value: format!("\"{assignment}\""),
                        expected: format!("what the brain accepts: {why}"),
                    }),
                    None => Ok(text),
                };
            }
        }
    }
    Err(Error::Other(format!(
        "no answer from a brain at {peer} within 1.5 s: is `somalab serve` running there?"
    )))
}
