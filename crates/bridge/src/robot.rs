//! The robot side of the bridge (docs/protocol.md §6): a simulated body of the catalog behind
//! the protocol, in its own process, so a brain server meets it exactly as it would meet
//! hardware. Lock-step waits for every answer (and reproduces `somalab run` bit for bit);
//! real time keeps the body's pace on the wall clock, applies the newest command that has
//! arrived, and a watchdog sends the body's safe command when commands stop coming.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use somalab_core::experiment::{fire_on_body, fire_on_wiring, LoggedEvent, RunOutcome};
use somalab_core::{Body, Error, Recording, Rng, Schedule, SimFailure};
use somalab_experiments::config::BridgeParams;
use somalab_experiments::kinds;
use somalab_experiments::Scenario;

use crate::anomaly::AnomalyLog;
use crate::protocol::{
    decode, encode, Header, Hello, Kind, Payload, FLAG_F64, FLAG_LOCKSTEP, MAX_PACKET,
};
use crate::session::new_session;
use crate::transport::Transport;

/// How the robot keeps time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pace {
    /// Each tick waits for its answer; the body stands still meanwhile.
    LockStep,
    /// Ticks follow the wall clock, `speed` times faster than real time (1 = real time).
    RealTime {
        /// Simulated seconds per wall-clock second.
        speed: f64,
    },
}

/// What the robot side leaves: its own record (the commands as applied, watchdog included),
/// its events and anomaly counts.
#[derive(Debug, Clone)]
pub struct RobotOutcome {
    /// Recording (no matrices: the brain is elsewhere), events, failure and ticks.
    pub outcome: RunOutcome,
    /// Anomalies by kind.
    pub counts: BTreeMap<String, u64>,
    /// Whether the run stopped on Ctrl-C.
    pub interrupted: bool,
}

enum Incoming {
    Motors { session: u32, seq: u32 },
    Ack { seq: u32, text: String },
    Timeout,
}

struct Wire<'a> {
    link: &'a mut dyn Transport,
    session: u32,
    flags: u8,
    hello: Vec<u8>,
    out: Vec<u8>,
    buf: Vec<u8>,
    motors: Vec<f64>,
    log: AnomalyLog,
    t: f64,
}

impl Wire<'_> {
    fn send(&mut self, kind: Kind, seq: u32, time: f64, payload: Payload<'_>) {
        let mut h = Header::new(kind, self.session, seq, time);
        h.flags = self.flags;
        if encode(&mut self.out, &h, payload).is_ok() {
            // A brain that is not (yet) listening loses the packet: the retries handle it.
            self.link.send(&self.out, None);
        }
    }

    fn send_hello(&mut self, time: f64) {
        let hello = std::mem::take(&mut self.hello);
        let mut h = Header::new(Kind::Hello, self.session, 0, time);
        h.flags = self.flags;
        if encode(&mut self.out, &h, Payload::Bytes(&hello)).is_ok() {
            self.link.send(&self.out, None);
        }
        self.hello = hello;
    }

    /// The next packet that matters, waiting until `deadline` at most. Motor values land in
    /// `self.motors`; hello requests are answered on the spot.
    fn receive(
        &mut self,
        deadline: Instant,
        events: &mut Vec<LoggedEvent>,
    ) -> Result<Incoming, Error> {
        loop {
            let now = Instant::now();
            if now >= deadline {
                return Ok(Incoming::Timeout);
            }
            let Some((n, _)) = self.link.recv(&mut self.buf, deadline - now)? else {
                continue;
            };
            let t = self.t;
            let p = match decode(&self.buf[..n]) {
                Ok(p) => p,
                Err(e) => {
                    self.log
                        .note(events, t, "malformed", 1, || format!("{n} bytes: {e}"));
                    continue;
                }
            };
            match p.header.kind {
                Kind::Motors => {
                    if p.n_values() != self.motors.len() {
                        let m = self.motors.len();
                        self.log.note(events, t, "shape", 1, || {
                            format!("{} motor values where the body has {m}", p.n_values())
                        });
                        continue;
                    }
                    let _ = p.read_values(&mut self.motors);
                    return Ok(Incoming::Motors {
                        session: p.header.session,
                        seq: p.header.seq,
                    });
                }
                Kind::Ack => {
                    return Ok(Incoming::Ack {
                        seq: p.header.seq,
                        text: p.text().unwrap_or("error: not UTF-8").to_string(),
                    })
                }
                Kind::Hello => {
                    self.log.note(events, t, "hello_requested", 1, || {
                        "the brain asked for a hello (it restarted): sent it".into()
                    });
                    let t = self.t;
                    self.send_hello(t);
                }
                Kind::Heartbeat => {}
                other => self.log.note(events, t, "unexpected", 1, || {
                    format!("a {other:?} packet from the brain")
                }),
            }
        }
    }
}

fn event(events: &mut Vec<LoggedEvent>, t: f64, what: &str, detail: String) {
    events.push(LoggedEvent {
        t,
        what: what.into(),
        detail,
    });
}

fn link_failure(t: f64, reason: String) -> SimFailure {
    SimFailure {
        time: t,
        channel: "link".into(),
        value: f64::NAN,
        reason,
    }
}

/// Runs the body of `sc` for its duration against the brain at the other end of `link`, at
/// `pace`. `on_progress` gets the simulated time about once a second.
pub fn run_robot(
    sc: &Scenario,
    link: &mut dyn Transport,
    pace: Pace,
    stop: &AtomicBool,
    mut on_progress: impl FnMut(f64),
) -> Result<RobotOutcome, Error> {
    let p: BridgeParams = sc.bridge.clone();
    let mut body: Box<dyn Body> = kinds::body(&sc.body_kind)?.build(&sc.body, sc.seed())?;
    somalab_experiments::closed_loop::check_against_body(sc, body.as_ref())?;
    let dt = sc.dt();
    let names = |c: &[somalab_core::Channel]| c.iter().map(|c| c.name.clone()).collect();
    let hello = Hello {
        control_hz: sc.run_params.control_hz,
        sensors: names(body.sensors()),
        motors: names(body.motors()),
        probes: names(body.probes()),
        ranges: body.sensors().iter().map(|c| c.range).collect(),
    };
    let (n_s, n_m, n_p) = (hello.sensors.len(), hello.motors.len(), hello.probes.len());
    let lockstep = pace == Pace::LockStep;
    let mut wire = Wire {
        link,
        session: new_session(),
        flags: FLAG_F64 | if lockstep { FLAG_LOCKSTEP } else { 0 },
        hello: hello.to_payload(),
        out: Vec::with_capacity(64 + 8 * (n_s + n_p)),
        buf: vec![0u8; MAX_PACKET + 1],
        motors: vec![0.0; n_m],
        log: AnomalyLog::new(sc.bridge.log_cap as u64),
        t: 0.0,
    };
    let mut events = Vec::new();

    // Hello until the brain answers.
    let give_up = Duration::from_secs_f64(p.give_up_s);
    let started = Instant::now();
    let welcome = loop {
        if stop.load(Ordering::SeqCst) {
            return Err(Error::Other("interrupted before the brain answered".into()));
        }
        if started.elapsed() > give_up {
            return Err(Error::Other(format!(
                "no brain answered at {} within bridge.give_up_s = {} s: is `somalab serve` \
                 listening there?",
                wire.link.describe(),
                p.give_up_s
            )));
        }
        wire.send_hello(0.0);
        let retry = Instant::now() + Duration::from_millis(200);
        match wire.receive(retry, &mut events)? {
            Incoming::Ack { seq: 0, text } if text.starts_with("ok") => break text,
            Incoming::Ack { seq: 0, text } => {
                return Err(Error::Other(format!(
                    "the brain refused this robot: {text}"
                )))
            }
            _ => {}
        }
    };
    event(&mut events, 0.0, "connected", welcome);
    let mut brain_session: Option<u32> = None;

    let ticks = (sc.duration() / dt).round() as u64;
    let decimate = sc.record.decimate.max(1) as u64;
    let mut recording = Recording::new(
        hello
            .sensors
            .iter()
            .chain(&hello.motors)
            .chain(&hello.probes)
            .cloned(),
    );
    // A hint only: a robot may run for days, and the record grows as it must.
    recording.reserve_rows((ticks / decimate + 1).min(1_000_000) as usize);
    let mut schedule = Schedule::new(
        sc.events
            .iter()
            .filter(|e| e.action.acts_on_body() || e.action.acts_on_wiring())
            .cloned()
            .collect(),
    );
    let mut rng = Rng::derive(sc.seed(), 1);
    // The robot adds the wiring's noise, so `run.sensor_noise` events fire here.
    let mut noise = sc.run_params.sensor_noise;
    let mut x = vec![0.0; n_s];
    let mut sent = vec![0.0; n_s + n_p];
    let mut y = vec![0.0; n_m];
    let mut safe = vec![0.0; n_m];
    body.safe_command(&mut safe);
    let mut row = vec![0.0; 1 + n_s + n_m + n_p];
    let mut failure = None;
    let mut done = 0;
    let mut interrupted = false;
    let progress_every = (1.0 / dt).round().max(1.0) as u64;

    let period = match pace {
        Pace::LockStep => Duration::ZERO,
        Pace::RealTime { speed } => Duration::from_secs_f64(dt / speed),
    };
    let watchdog = Duration::from_secs_f64(p.watchdog_ms * 1e-3);
    let retry = Duration::from_secs_f64(p.retry_ms * 1e-3);
    let clock0 = Instant::now();
    let mut last_motor = clock0;
    let mut last_applied: Option<u32> = None;
    let mut watchdog_on = false;

    'ticks: for k in 0..ticks {
        if stop.load(Ordering::SeqCst) {
            interrupted = true;
            break;
        }
        let t = k as f64 * dt;
        wire.t = t;
        let tick_start = clock0 + period.mul_f64(k as f64);
        if !lockstep && Instant::now() > tick_start + period {
            wire.log.note(&mut events, t, "overrun", 1, || {
                "the body fell behind the wall clock".into()
            });
        }
        while let Some(e) = schedule.pop_due(t, 0.5 * dt) {
            let action = e.action.clone();
            let logged = if action.acts_on_wiring() {
                fire_on_wiring(&action, t, &mut noise)?
            } else {
                fire_on_body(&action, t, body.as_mut())?
            };
            events.push(logged);
        }
        body.read_sensors(&mut x);
        if noise > 0.0 {
            for v in x.iter_mut() {
                *v += noise * rng.normal();
            }
        }
        if let Some(j) = x.iter().position(|v| !v.is_finite()) {
            failure = Some(SimFailure {
                time: t,
                channel: hello.sensors[j].clone(),
                value: x[j],
                reason: "a sensor value is not finite".into(),
            });
            break;
        }
        sent[..n_s].copy_from_slice(&x);
        body.read_probes(&mut sent[n_s..]);
        let seq = k as u32;
        wire.send(Kind::Sensors, seq, t, Payload::Values(&sent));

        if lockstep {
            let first_sent = Instant::now();
            let mut sent_at = first_sent;
            loop {
                match wire.receive(sent_at + retry, &mut events)? {
                    Incoming::Motors { session, seq: s } if s == seq => {
                        if brain_session.is_some_and(|b| b != session) {
                            event(
                                &mut events,
                                t,
                                "brain_restarted",
                                format!("session {session}"),
                            );
                        }
                        brain_session = Some(session);
                        y.copy_from_slice(&wire.motors);
                        break;
                    }
                    Incoming::Motors { seq: s, .. } => {
                        wire.log.note(&mut events, t, "stale_motor", 1, || {
                            format!("motors for seq {s} while waiting for {seq}")
                        });
                    }
                    Incoming::Ack { .. } => {}
                    Incoming::Timeout => {
                        if stop.load(Ordering::SeqCst) {
                            interrupted = true;
                            break 'ticks;
                        }
                        if first_sent.elapsed() > give_up {
                            failure = Some(link_failure(
                                t,
                                format!(
                                    "no answer from the brain for {} s (bridge.give_up_s)",
                                    p.give_up_s
                                ),
                            ));
                            break 'ticks;
                        }
                        wire.log.note(&mut events, t, "retry", 1, || {
                            format!(
                                "no answer to seq {seq} within {} ms: sent again",
                                p.retry_ms
                            )
                        });
                        wire.send(Kind::Sensors, seq, t, Payload::Values(&sent));
                        sent_at = Instant::now();
                    }
                }
            }
        } else {
            let deadline = (tick_start + period.mul_f64(0.6)).max(Instant::now());
            let mut got = false;
            loop {
                match wire.receive(deadline, &mut events)? {
                    Incoming::Motors { session, seq: s } => {
                        if brain_session.is_some_and(|b| b != session) {
                            event(
                                &mut events,
                                t,
                                "brain_restarted",
                                format!("session {session}"),
                            );
                            last_applied = None;
                        }
                        brain_session = Some(session);
                        if let Some(a) = last_applied.filter(|a| s <= *a) {
                            wire.log.note(&mut events, t, "stale_motor", 1, || {
                                format!("motors for seq {s} after those for seq {a}: dropped")
                            });
                            continue;
                        }
                        if s > seq {
                            wire.log.note(&mut events, t, "stale_motor", 1, || {
                                format!("motors for seq {s}, ahead of this tick {seq}: dropped")
                            });
                            continue;
                        }
                        if s < seq {
                            wire.log.note(&mut events, t, "late_motor", 1, || {
                                format!("motors for seq {s} arrived at seq {seq}: applied")
                            });
                        }
                        y.copy_from_slice(&wire.motors);
                        last_applied = Some(s);
                        last_motor = Instant::now();
                        got = true;
                        if s == seq {
                            break;
                        }
                    }
                    Incoming::Ack { .. } => {}
                    Incoming::Timeout => break,
                }
            }
            if got && watchdog_on {
                watchdog_on = false;
                event(
                    &mut events,
                    t,
                    "watchdog_released",
                    "motor packets again".into(),
                );
            }
            let quiet = Instant::now().saturating_duration_since(last_motor);
            if !got && quiet > watchdog {
                if !watchdog_on {
                    watchdog_on = true;
                    event(
                        &mut events,
                        t,
                        "watchdog",
                        format!(
                            "no motor packet for {:.1} ms (bridge.watchdog_ms = {}): the body's \
                             safe command",
                            quiet.as_secs_f64() * 1e3,
                            p.watchdog_ms
                        ),
                    );
                }
                y.copy_from_slice(&safe);
            }
        }
        for v in y.iter_mut() {
            *v = if v.is_finite() {
                v.clamp(-1.0, 1.0)
            } else {
                0.0
            };
        }
        body.set_motors(&y);
        if k % decimate == 0 {
            row[0] = t;
            row[1..1 + n_s].copy_from_slice(&x);
            row[1 + n_s..1 + n_s + n_m].copy_from_slice(&y);
            row[1 + n_s + n_m..].copy_from_slice(&sent[n_s..]);
            recording.push_row(&row);
        }
        if let Err(f) = body.step(dt) {
            failure = Some(f);
            done = k + 1;
            break;
        }
        done = k + 1;
        if k % progress_every == 0 {
            on_progress(t);
        }
        if !lockstep {
            let next = tick_start + period;
            let now = Instant::now();
            if next > now {
                std::thread::sleep(next - now);
            }
        }
    }
    on_progress(done as f64 * dt);

    // Bye, unless interrupted: a robot stopped by hand may come back, and the brain waits.
    let t_end = done as f64 * dt;
    wire.t = t_end;
    if !interrupted {
        for _ in 0..5 {
            wire.send(Kind::Bye, done as u32, t_end, Payload::Empty);
            let deadline = Instant::now() + Duration::from_millis(100);
            if let Incoming::Ack { .. } = wire.receive(deadline, &mut events)? {
                break;
            }
        }
    }
    wire.log.summarise(&mut events, t_end);
    Ok(RobotOutcome {
        counts: wire
            .log
            .counts()
            .iter()
            .map(|(k, v)| (k.to_string(), *v))
            .collect(),
        interrupted,
        outcome: RunOutcome {
            recording,
            events,
            snapshots: BTreeMap::new(),
            failure,
            ticks: done,
        },
    })
}
