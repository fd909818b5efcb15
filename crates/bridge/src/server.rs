//! The brain side of the bridge (docs/protocol.md §5): a brain at the robot's pace. Each
//! sensor packet gets one motor packet; late, reordered, duplicated, non-finite and
//! out-of-range sensors are handled by the rules of `[bridge]` and counted; a silent robot
//! pauses learning, and after a hole in the data learning waits for fresh data. The state
//! machine ([`Server::handle`], [`Server::poll`]) knows no socket; [`serve`] drives it from one.

use std::collections::BTreeMap;
use std::fmt::Display;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use somalab_core::experiment::{fire_on_brain, LoggedEvent, RunOutcome};
use somalab_core::{Brain, Error, Recorder, Schedule, SimFailure, Snapshot};
use somalab_experiments::config::BridgeParams;
use somalab_experiments::kinds::{self, BrainContext};
use somalab_experiments::scenario::brain_assignment;
use somalab_experiments::Scenario;

use crate::anomaly::AnomalyLog;
use crate::protocol::{
    decode, encode, Header, Hello, Kind, Packet, Payload, FLAG_F64, FLAG_LOCKSTEP, MAX_PACKET,
};
use crate::session::new_session;
use crate::transport::Transport;

/// The robot at the other end, as its hello described it.
#[derive(Debug, Clone)]
struct Link {
    session: u32,
    hello: Hello,
    f64_values: bool,
    lockstep: bool,
}

/// How a serve ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Ending {
    /// The robot said bye.
    Bye,
    /// Ctrl-C or SIGTERM.
    Interrupted,
    /// The brain failed (a non-finite command).
    Failed(SimFailure),
}

/// What a serve leaves: the recording and events of the connection, the brain's snapshots
/// (`final` among them), the anomaly counts and how it ended.
#[derive(Debug, Clone)]
pub struct ServeOutcome {
    /// Recording, events, snapshots, failure and ticks, as an in-process run reports them.
    pub outcome: RunOutcome,
    /// Anomalies by kind.
    pub counts: BTreeMap<String, u64>,
    /// Ticks answered with a motor packet.
    pub answered: u64,
    /// Ticks the brain stepped through on held values, for packets lost in short gaps.
    pub filled: u64,
    /// How it ended.
    pub ending: Ending,
    /// The robot's hello, if one came.
    pub robot: Option<Hello>,
}

/// The brain server's state.
pub struct Server {
    sc: Scenario,
    p: BridgeParams,
    restore: Option<Snapshot>,
    session: u32,
    started: Instant,
    link: Option<Link>,
    brain: Option<Box<dyn Brain>>,
    dt: f64,
    schedule: Schedule,
    recorder: Option<Recorder>,
    events: Vec<LoggedEvent>,
    snapshots: BTreeMap<String, Snapshot>,
    log: AnomalyLog,
    vals: Vec<f64>,
    x: Vec<f64>,
    x_good: Vec<f64>,
    y: Vec<f64>,
    y_prev: Vec<f64>,
    probes: Vec<f64>,
    processed: u64,
    answered: u64,
    filled: u64,
    /// Seq and robot time of the last sensor packet taken, in the current robot session.
    last: Option<(u32, f64)>,
    /// Recorded time of the last tick.
    last_t: f64,
    offset: f64,
    rebase: bool,
    pending_refill: Option<String>,
    refill_until: Option<f64>,
    wanted_learning: bool,
    silent: bool,
    last_heard: Option<Instant>,
    out: Vec<u8>,
    reply_seq: Option<u32>,
    ending: Option<Ending>,
}

fn event(events: &mut Vec<LoggedEvent>, t: f64, what: &str, detail: String) {
    events.push(LoggedEvent {
        t,
        what: what.into(),
        detail,
    });
}

impl Server {
    /// A server for the brain of `sc` (its `[brain]`, `[record]`, brain events and `[bridge]`),
    /// started from `restore` when given. The brain is built when the robot says hello.
    pub fn new(sc: Scenario, restore: Option<Snapshot>) -> Result<Self, Error> {
        if sc.brain_kind.is_empty() {
            return Err(Error::missing(
                "somalab serve",
                "a [brain] table in the scenario",
                "add [brain] with its kind, e.g. kind = \"dep\"",
            ));
        }
        kinds::brain(&sc.brain_kind)?;
        let brain_events = sc
            .events
            .iter()
            // The robot fires the body's events and the wiring's (it adds the sensor noise).
            .filter(|e| !e.action.acts_on_body() && !e.action.acts_on_wiring())
            .cloned()
            .collect();
        Ok(Self {
            p: sc.bridge.clone(),
            log: AnomalyLog::new(sc.bridge.log_cap as u64),
            schedule: Schedule::new(brain_events),
            dt: sc.dt(),
            sc,
            restore,
            session: new_session(),
            started: Instant::now(),
            link: None,
            brain: None,
            recorder: None,
            events: Vec::new(),
            snapshots: BTreeMap::new(),
            vals: Vec::new(),
            x: Vec::new(),
            x_good: Vec::new(),
            y: Vec::new(),
            y_prev: Vec::new(),
            probes: Vec::new(),
            processed: 0,
            answered: 0,
            filled: 0,
            last: None,
            last_t: 0.0,
            offset: 0.0,
            rebase: false,
            pending_refill: None,
            refill_until: None,
            wanted_learning: true,
            silent: false,
            last_heard: None,
            out: Vec::with_capacity(1024),
            reply_seq: None,
            ending: None,
        })
    }

    /// This server's session number.
    pub fn session(&self) -> u32 {
        self.session
    }

    /// The packet to send back after [`Server::handle`] returned `true`.
    pub fn outgoing(&self) -> &[u8] {
        &self.out
    }

    /// How the serve ended, once it has.
    pub fn ending(&self) -> Option<&Ending> {
        self.ending.as_ref()
    }

    /// Ends the serve (Ctrl-C).
    pub fn interrupt(&mut self) {
        if self.ending.is_none() {
            self.ending = Some(Ending::Interrupted);
        }
    }

    /// Ticks served.
    pub fn ticks(&self) -> u64 {
        self.processed
    }

    /// The robot time of the last tick served, s.
    pub fn time(&self) -> f64 {
        self.last_t
    }

    /// Anomalies counted so far, all kinds together.
    pub fn anomalies(&self) -> u64 {
        self.log.counts().values().sum()
    }

    /// Anomalies counted so far, by kind.
    pub fn count(&self, kind: &str) -> u64 {
        self.log.count(kind)
    }

    /// The events so far.
    pub fn events(&self) -> &[LoggedEvent] {
        &self.events
    }

    fn clock(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    fn note(&mut self, kind: &'static str, n: u64, detail: impl FnOnce() -> String) {
        let t = self.last_t;
        self.log.note(&mut self.events, t, kind, n, detail);
    }

    fn reply(&mut self, kind: Kind, seq: u32, payload: Payload<'_>) -> bool {
        let mut h = Header::new(kind, self.session, seq, self.clock());
        if self.link.as_ref().is_some_and(|l| l.f64_values) {
            h.flags = FLAG_F64;
        }
        encode(&mut self.out, &h, payload).is_ok()
    }

    fn ack(&mut self, seq: u32, text: &str) -> bool {
        self.reply(Kind::Ack, seq, Payload::Bytes(text.as_bytes()))
    }

    /// Handles one datagram from `from` at wall time `now`; returns whether
    /// [`Server::outgoing`] holds an answer to send back to it.
    pub fn handle(&mut self, bytes: &[u8], from: &dyn Display, now: Instant) -> bool {
        let packet = match decode(bytes) {
            Ok(p) => p,
            Err(e) => {
                let name = match e.name() {
                    "short" => "malformed_short",
                    "magic" => "malformed_magic",
                    "version" => "malformed_version",
                    "kind" => "malformed_kind",
                    "length" => "malformed_length",
                    "checksum" => "malformed_checksum",
                    _ => "malformed_layout",
                };
                self.note(name, 1, || {
                    format!("{} bytes from {from}: {e}", bytes.len())
                });
                return false;
            }
        };
        match packet.header.kind {
            Kind::Hello => self.on_hello(&packet, from),
            Kind::Sensors => self.on_sensors(&packet, now),
            Kind::Param => self.on_param(&packet, from),
            Kind::Heartbeat => {
                if self
                    .link
                    .as_ref()
                    .is_some_and(|l| l.session == packet.header.session)
                {
                    self.last_heard = Some(now);
                }
                self.reply(Kind::Heartbeat, packet.header.seq, Payload::Empty)
            }
            Kind::Bye => {
                if self
                    .link
                    .as_ref()
                    .is_some_and(|l| l.session == packet.header.session)
                {
                    let t = self.last_t;
                    event(
                        &mut self.events,
                        t,
                        "bye",
                        format!("from the robot at {from}"),
                    );
                    self.ending = Some(Ending::Bye);
                    self.ack(packet.header.seq, "ok bye")
                } else {
                    self.ack(
                        packet.header.seq,
                        "error: bye from a session this server does not serve",
                    )
                }
            }
            Kind::Motors | Kind::Ack => {
                self.note("unexpected", 1, || {
                    format!("a {:?} packet from {from}", packet.header.kind)
                });
                false
            }
        }
    }

    fn on_hello(&mut self, packet: &Packet<'_>, from: &dyn Display) -> bool {
        let seq = packet.header.seq;
        let hello = match Hello::from_payload(packet.payload) {
            Ok(h) => h,
            Err(e) => {
                self.note("bad_hello", 1, || format!("from {from}: {e}"));
                return self.ack(seq, &format!("error: {e}"));
            }
        };
        let link = Link {
            session: packet.header.session,
            f64_values: packet.header.flags & FLAG_F64 != 0,
            lockstep: packet.header.flags & FLAG_LOCKSTEP != 0,
            hello,
        };
        let mode = if link.lockstep {
            "lock-step"
        } else {
            "real time"
        };
        match &self.link {
            Some(l) if l.session == link.session => {}
            Some(l) => {
                let same = l.hello.sensors == link.hello.sensors
                    && l.hello.motors == link.hello.motors
                    && l.hello.probes == link.hello.probes;
                if !same {
                    let why = format!(
                        "error: this brain serves a robot with {} sensors, {} motors and {} \
                         probes ({}…); restart somalab serve for another robot",
                        l.hello.sensors.len(),
                        l.hello.motors.len(),
                        l.hello.probes.len(),
                        l.hello.sensors[0]
                    );
                    self.note("bad_hello", 1, || format!("from {from}: another robot"));
                    return self.ack(seq, &why);
                }
                let t = self.last_t;
                event(
                    &mut self.events,
                    t,
                    "robot_restarted",
                    format!("a new session from {from} ({mode}); the brain carries on"),
                );
                self.link = Some(link);
                self.last = None;
                self.rebase = self.processed > 0;
                self.pending_refill = Some("the robot restarted".into());
                self.silent = false;
            }
            None => {
                if let Err(e) = self.build(&link.hello) {
                    self.note("bad_hello", 1, || format!("from {from}: {e}"));
                    return self.ack(seq, &format!("error: {e}"));
                }
                let h = &link.hello;
                let detail = format!(
                    "{} sensors, {} motors, {} probes at {} Hz ({mode}) from {from}",
                    h.sensors.len(),
                    h.motors.len(),
                    h.probes.len(),
                    h.control_hz
                );
                event(&mut self.events, 0.0, "hello", detail);
                if (h.control_hz - self.sc.run_params.control_hz).abs() > 1e-9 * h.control_hz {
                    let d = format!(
                        "the robot runs at {} Hz, the brain file says run.control_hz = {}: \
                         the brain's time constants use the robot's rate",
                        h.control_hz, self.sc.run_params.control_hz
                    );
                    event(&mut self.events, 0.0, "rate", d);
                }
                self.link = Some(link);
            }
        }
        let text = {
            let b = self
                .brain
                .as_ref()
                .map(|b| (b.kind(), b.n_inputs(), b.n_outputs()));
            let (k, i, o) = b.unwrap_or(("none", 0, 0));
            format!("ok brain {k}: {i} inputs, {o} outputs")
        };
        self.ack(seq, &text)
    }

    fn build(&mut self, hello: &Hello) -> Result<(), Error> {
        if self.brain.is_some() {
            return Ok(());
        }
        self.dt = 1.0 / hello.control_hz;
        let context = BrainContext {
            n_sensors: hello.sensors.len(),
            n_motors: Some(hello.motors.len()),
            dt: self.dt,
            seed: self.sc.seed(),
        };
        let mut brain = kinds::brain(&self.sc.brain_kind)?.build(&self.sc.brain, &context)?;
        if brain.n_outputs() != hello.motors.len() {
            return Err(Error::Shape {
                what: format!(
                    "motor values the brain writes for a robot with {} motors (set brain.motors = {})",
                    hello.motors.len(),
                    hello.motors.len()
                ),
                expected: hello.motors.len(),
                found: brain.n_outputs(),
            });
        }
        if let Some(s) = &self.restore {
            brain.restore(s)?;
        }
        for name in self
            .sc
            .record
            .matrices
            .iter()
            .chain(&self.sc.record.constants)
        {
            if brain.inspect(name).is_none() {
                return Err(Error::BadValue {
                    key: "record.matrices".into(),
                    value: format!("\"{name}\""),
                    expected: format!("one of {}", brain.inspectables().join(", ")),
                });
            }
        }
        // The same bounds as a run of this scenario at the robot's rate.
        somalab_core::limits::check_loop(
            self.sc.duration(),
            hello.control_hz,
            brain.as_ref(),
            hello.sensors.len() + hello.motors.len() + hello.probes.len(),
            &self.sc.record,
            false,
        )?;
        let channels = hello
            .sensors
            .iter()
            .chain(&hello.motors)
            .chain(&hello.probes)
            .cloned()
            .collect();
        let hint = (self.sc.duration() * hello.control_hz).min(1e6) as u64;
        self.recorder = Some(Recorder::new(
            channels,
            &self.sc.record,
            brain.as_ref(),
            hint,
        ));
        let (n_s, n_m, n_p) = (hello.sensors.len(), hello.motors.len(), hello.probes.len());
        self.vals = vec![0.0; n_s + n_p];
        self.x = vec![0.0; n_s];
        self.x_good = vec![0.0; n_s];
        self.y = vec![0.0; n_m];
        self.y_prev = vec![0.0; n_m];
        self.probes = vec![0.0; n_p];
        self.wanted_learning = brain.learning();
        self.brain = Some(brain);
        Ok(())
    }

    fn request_hello(&mut self, seq: u32) -> bool {
        self.reply(Kind::Hello, seq, Payload::Empty)
    }

    fn on_sensors(&mut self, packet: &Packet<'_>, now: Instant) -> bool {
        let h = packet.header;
        let Some(link) = &self.link else {
            self.note("no_hello", 1, || {
                "sensors before any hello: asked the robot for its hello".into()
            });
            return self.request_hello(h.seq);
        };
        if h.session != link.session {
            let serving = link.session;
            self.note("unknown_session", 1, || {
                format!(
                    "sensors from session {} while serving {serving}: asked for a hello",
                    h.session
                )
            });
            return self.request_hello(h.seq);
        }
        let (n_s, n_p) = (link.hello.sensors.len(), link.hello.probes.len());
        if packet.n_values() != n_s + n_p {
            self.note("shape", 1, || {
                format!(
                    "{} values where the hello declared {n_s} sensors and {n_p} probes",
                    packet.n_values()
                )
            });
            return false;
        }
        let (seq, t_robot) = (h.seq, h.time);
        if let Some((ls, lt)) = self.last {
            if seq == ls {
                self.note("duplicate", 1, || {
                    format!("seq {seq} again: answered again")
                });
                return self.reply_seq == Some(seq);
            }
            if seq < ls {
                self.note("out_of_order", 1, || {
                    format!("seq {seq} after {ls}: dropped")
                });
                return false;
            }
            let lost = (seq - ls - 1) as u64;
            if lost > 0 {
                self.note("lost", lost, || {
                    format!("{lost} sensor packets missing before seq {seq}")
                });
                if t_robot - lt > self.p.hole {
                    self.pending_refill = Some(format!(
                        "{:.3} s of robot time without data ({lost} packets lost)",
                        t_robot - lt
                    ));
                } else {
                    // A short gap: the brain steps through the missing ticks on the last
                    // values, so its tick clock (τ, time distance, delay) stays the robot's.
                    for _ in 0..lost {
                        let t = self.last_t + self.dt;
                        self.step_brain(seq, t, false);
                    }
                    self.filled += lost;
                }
            }
        }
        self.last_heard = Some(now);
        if self.silent {
            self.silent = false;
            let t = self.last_t;
            event(
                &mut self.events,
                t,
                "robot_back",
                format!("sensors again from seq {seq}"),
            );
        }
        if self.rebase {
            self.offset = self.last_t + self.dt - t_robot;
            self.rebase = false;
        }
        let t = t_robot + self.offset;
        let _ = packet.read_values(&mut self.vals);
        self.last = Some((seq, t_robot));

        // The rules of [bridge] for each sensor value.
        let mut drop = false;
        for j in 0..n_s {
            let v = self.vals[j];
            let (lo, hi) = self
                .link
                .as_ref()
                .map(|l| l.hello.ranges[j])
                .unwrap_or((0.0, 0.0));
            if !v.is_finite() {
                self.log.note(&mut self.events, t, "non_finite", 1, || {
                    format!("sensor {j} = {v} at seq {seq}")
                });
                if self.p.non_finite == "drop" {
                    drop = true;
                }
                self.x[j] = self.x_good[j];
            } else if v < lo || v > hi {
                self.log.note(&mut self.events, t, "out_of_range", 1, || {
                    format!("sensor {j} = {v} outside [{lo}, {hi}] at seq {seq}")
                });
                match self.p.out_of_range.as_str() {
                    "hold" => self.x[j] = self.x_good[j],
                    "clamp" => self.x[j] = v.clamp(lo, hi),
                    "drop" => drop = true,
                    _ => self.x[j] = v,
                }
            } else {
                self.x[j] = v;
                self.x_good[j] = v;
            }
        }
        if drop {
            // The robot still gets an answer: the command it had.
            let y = std::mem::take(&mut self.y_prev);
            let sent = self.reply(Kind::Motors, seq, Payload::Values(&y));
            self.y_prev = y;
            self.reply_seq = Some(seq);
            return sent;
        }
        self.probes.copy_from_slice(&self.vals[n_s..]);
        self.step_brain(seq, t, true)
    }

    /// One brain tick at recorded time `t` on `self.x`; with `answer`, the motor packet for
    /// `seq` is made ready.
    fn step_brain(&mut self, seq: u32, t: f64, answer: bool) -> bool {
        let Some(mut brain) = self.brain.take() else {
            return false;
        };
        if let Some(why) = self.pending_refill.take() {
            let until = t + self.p.refill;
            self.refill_until = Some(until);
            event(
                &mut self.events,
                t,
                "hole",
                format!("{why}: learning paused until t = {until} s, on fresh data"),
            );
        }
        // Scheduled brain events act on what the schedule wants; the bridge's pauses come after.
        if brain.learning() != self.wanted_learning {
            brain.set_learning(self.wanted_learning);
        }
        while let Some(e) = self.schedule.pop_due(t, 0.5 * self.dt) {
            let action = e.action.clone();
            match fire_on_brain(&action, t, brain.as_mut(), &mut self.snapshots) {
                Ok(logged) => self.events.push(logged),
                Err(err) => event(&mut self.events, t, "error", err.to_string()),
            }
        }
        self.wanted_learning = brain.learning();
        if self.refill_until.is_some_and(|u| t >= u) {
            self.refill_until = None;
            event(
                &mut self.events,
                t,
                "learning_resumed",
                "on fresh data".into(),
            );
        }
        let effective = self.wanted_learning && self.refill_until.is_none();
        if brain.learning() != effective {
            brain.set_learning(effective);
        }
        brain.step(&self.x, &mut self.y);
        if let Some(j) = self.y.iter().position(|v| !v.is_finite()) {
            let name = self
                .link
                .as_ref()
                .map(|l| l.hello.motors[j].clone())
                .unwrap_or_default();
            self.ending = Some(Ending::Failed(SimFailure {
                time: t,
                channel: name,
                value: self.y[j],
                reason: "the brain produced a non-finite command".into(),
            }));
            self.y.copy_from_slice(&self.y_prev);
        }
        let mut clamped = false;
        let max_step = self.p.motor_rate * self.dt;
        for (y, prev) in self.y.iter_mut().zip(&self.y_prev) {
            if y.abs() > 1.0 {
                clamped = true;
                *y = y.clamp(-1.0, 1.0);
            }
            if max_step > 0.0 {
                *y = prev + (*y - prev).clamp(-max_step, max_step);
            }
        }
        if clamped {
            self.log.note(&mut self.events, t, "motor_clamped", 1, || {
                format!("a command outside [-1, 1] at seq {seq}")
            });
        }
        if let Some(rec) = self.recorder.as_mut() {
            rec.tick(
                self.processed,
                t,
                &[&self.x, &self.y, &self.probes],
                brain.as_ref(),
            );
        }
        self.brain = Some(brain);
        self.processed += 1;
        self.last_t = t;
        self.y_prev.copy_from_slice(&self.y);
        if !answer {
            return false;
        }
        self.answered += 1;
        let y = std::mem::take(&mut self.y);
        let sent = self.reply(Kind::Motors, seq, Payload::Values(&y));
        self.y = y;
        self.reply_seq = Some(seq);
        sent
    }

    fn on_param(&mut self, packet: &Packet<'_>, from: &dyn Display) -> bool {
        let seq = packet.header.seq;
        let text = match packet.text() {
            Ok(t) => t.trim().to_string(),
            Err(e) => return self.ack(seq, &format!("error: {e}")),
        };
        let t = self.last_t;
        let Some(brain) = self.brain.as_mut() else {
            return self.ack(
                seq,
                "error: no robot has said hello yet, and the brain is built from its hello",
            );
        };
        if let Some(v) = text
            .strip_prefix("learning=")
            .or_else(|| text.strip_prefix("brain.learning="))
        {
            let on = match v.trim() {
                "on" | "true" => true,
                "off" | "false" => false,
                other => {
                    return self.ack(
                        seq,
                        &format!("error: learning={other}: expected on, off, true or false"),
                    )
                }
            };
            self.wanted_learning = on;
            let effective = on && self.refill_until.is_none() && !self.silent;
            brain.set_learning(effective);
            let what = if on { "unfreeze" } else { "freeze" };
            event(
                &mut self.events,
                t,
                what,
                format!("learning {v} (from {from})"),
            );
            return self.ack(seq, &format!("ok learning {}", v.trim()));
        }
        let result = brain_assignment(&self.sc.brain_kind, &text)
            .and_then(|(key, value)| brain.set_param(&key, &value).map(|_| (key, value)));
        match result {
            Ok((key, value)) => {
                event(
                    &mut self.events,
                    t,
                    "set",
                    format!("brain.{key} = {value} (from {from})"),
                );
                self.ack(seq, &format!("ok brain.{key} = {value}"))
            }
            Err(e) => {
                self.note("bad_param", 1, || format!("`{text}` from {from}: {e}"));
                self.ack(seq, &format!("error: {e}"))
            }
        }
    }

    /// Checks the clock: a robot silent for `bridge.silence_ms` is reported and learning
    /// pauses until it is back.
    pub fn poll(&mut self, now: Instant) {
        let (Some(heard), Some(_)) = (self.last_heard, &self.link) else {
            return;
        };
        let quiet = now.saturating_duration_since(heard);
        if !self.silent && quiet > Duration::from_secs_f64(self.p.silence_ms * 1e-3) {
            self.silent = true;
            if let Some(b) = self.brain.as_mut() {
                if b.learning() {
                    b.set_learning(false);
                }
            }
            let t = self.last_t;
            let ms = quiet.as_secs_f64() * 1e3;
            self.log.note(&mut self.events, t, "silent", 1, || {
                format!("no sensor packet for {ms:.0} ms: learning paused")
            });
        }
    }

    /// Ends the connection's record: the final snapshot, the counts as summary events.
    pub fn finish(mut self) -> ServeOutcome {
        let t = self.last_t;
        self.log.summarise(&mut self.events, t);
        if let Some(b) = &self.brain {
            self.snapshots.insert("final".into(), b.snapshot());
        }
        let ending = self.ending.clone().unwrap_or(Ending::Interrupted);
        let failure = match &ending {
            Ending::Failed(f) => Some(f.clone()),
            _ => None,
        };
        let recording = self
            .recorder
            .take()
            .map(Recorder::finish)
            .unwrap_or_default();
        ServeOutcome {
            counts: self
                .log
                .counts()
                .iter()
                .map(|(k, v)| (k.to_string(), *v))
                .collect(),
            robot: self.link.as_ref().map(|l| l.hello.clone()),
            answered: self.answered,
            filled: self.filled,
            ending,
            outcome: RunOutcome {
                recording,
                events: self.events,
                snapshots: self.snapshots,
                failure,
                ticks: self.processed,
            },
        }
    }
}

/// Serves on `transport` until the robot says bye, the brain fails, or `stop` is set
/// (Ctrl-C). `on_datagram` is called after each packet with the server (progress display).
pub fn serve(
    transport: &mut dyn Transport,
    server: &mut Server,
    stop: &AtomicBool,
    mut on_datagram: impl FnMut(&Server),
) -> Result<(), Error> {
    let mut buf = vec![0u8; MAX_PACKET + 1];
    while server.ending().is_none() {
        if stop.load(Ordering::SeqCst) {
            server.interrupt();
            break;
        }
        if let Some((n, from)) = transport.recv(&mut buf, Duration::from_millis(20))? {
            if server.handle(&buf[..n], &from, Instant::now()) {
                // A robot that vanished makes the send fail; the watchdog is its side's.
                transport.send(server.outgoing(), Some(&from));
            }
            on_datagram(server);
        }
        server.poll(Instant::now());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use somalab_experiments::scenario::Side;

    const FROM: &str = "127.0.0.1:5000";

    fn server(bridge: &str) -> Server {
        let text = format!(
            "[run]\ncontrol_hz = 100.0\n[brain]\nkind = \"dep\"\nkappa = 0.5\n[bridge]\n{bridge}\n"
        );
        let sc = Scenario::parse_side(&text, "b.toml", &[], Side::Brain).unwrap();
        Server::new(sc, None).unwrap()
    }

    fn hello(session: u32) -> Vec<u8> {
        let h = Hello {
            control_hz: 100.0,
            sensors: vec!["x0".into(), "x1".into()],
            motors: vec!["y0".into(), "y1".into()],
            probes: vec!["p".into()],
            ranges: vec![(-1.0, 1.0), (-1.0, 1.0)],
        };
        let mut head = Header::new(Kind::Hello, session, 0, 0.0);
        head.flags = FLAG_F64;
        let mut out = Vec::new();
        encode(&mut out, &head, Payload::Bytes(&h.to_payload())).unwrap();
        out
    }

    fn sensors(session: u32, seq: u32, x: [f64; 2]) -> Vec<u8> {
        let mut head = Header::new(Kind::Sensors, session, seq, seq as f64 * 0.01);
        head.flags = FLAG_F64;
        let mut out = Vec::new();
        encode(&mut out, &head, Payload::Values(&[x[0], x[1], 7.0])).unwrap();
        out
    }

    fn send(s: &mut Server, bytes: &[u8]) -> Option<(Kind, u32, Vec<u8>)> {
        s.handle(bytes, &FROM, Instant::now()).then(|| {
            let p = decode(s.outgoing()).unwrap();
            (p.header.kind, p.header.seq, p.payload.to_vec())
        })
    }

    fn connected(bridge: &str) -> Server {
        let mut s = server(bridge);
        let (kind, _, text) = send(&mut s, &hello(11)).unwrap();
        assert_eq!(kind, Kind::Ack);
        assert!(
            text.starts_with(b"ok brain dep"),
            "{}",
            String::from_utf8_lossy(&text)
        );
        s
    }

    fn rows(s: &Server) -> Vec<Vec<f64>> {
        let r = s.recorder.as_ref().unwrap().recording();
        (0..r.rows()).map(|i| r.row(i).to_vec()).collect()
    }

    #[test]
    fn sensors_before_a_hello_or_from_another_session_ask_for_one() {
        let mut s = server("");
        assert_eq!(
            send(&mut s, &sensors(11, 0, [0.0, 0.0])).unwrap().0,
            Kind::Hello
        );
        assert_eq!(s.count("no_hello"), 1);
        let mut s = connected("");
        assert_eq!(
            send(&mut s, &sensors(99, 0, [0.0, 0.0])).unwrap().0,
            Kind::Hello
        );
        assert_eq!(s.count("unknown_session"), 1);
        assert_eq!(s.ticks(), 0);
    }

    #[test]
    fn a_duplicate_gets_the_same_answer_and_a_late_packet_none() {
        let mut s = connected("");
        send(&mut s, &sensors(11, 0, [0.1, 0.2])).unwrap();
        let first = send(&mut s, &sensors(11, 1, [0.1, 0.2])).unwrap();
        assert_eq!(first.0, Kind::Motors);
        assert_eq!(first.1, 1);
        // The answer lost, the robot asks again: the same answer, no second brain step.
        assert_eq!(send(&mut s, &sensors(11, 1, [0.1, 0.2])).unwrap(), first);
        assert!(send(&mut s, &sensors(11, 0, [0.1, 0.2])).is_none());
        assert_eq!((s.count("duplicate"), s.count("out_of_order")), (1, 1));
        assert_eq!(s.ticks(), 2);
    }

    #[test]
    fn a_short_gap_is_stepped_through_and_a_hole_pauses_learning_until_fresh_data() {
        let mut s = connected("");
        send(&mut s, &sensors(11, 0, [0.1, 0.2])).unwrap();
        send(&mut s, &sensors(11, 3, [0.3, 0.4])).unwrap();
        // Ticks 1 and 2 were lost within bridge.hole = 0.05 s: stepped on held values.
        assert_eq!(s.ticks(), 4);
        assert_eq!(s.count("lost"), 2);
        let r = rows(&s);
        let t: Vec<f64> = r.iter().map(|row| row[0]).collect();
        assert_eq!(t.len(), 4);
        for (k, tk) in t.iter().enumerate() {
            assert!((tk - 0.01 * k as f64).abs() < 1e-12, "{t:?}");
        }
        assert_eq!((r[1][1], r[2][2]), (0.1, 0.2), "held sensors");
        assert!(s.brain.as_ref().unwrap().learning());
        // 0.97 s lost: a hole. Learning waits for bridge.refill = 1 s of fresh data.
        send(&mut s, &sensors(11, 100, [0.1, 0.1])).unwrap();
        assert_eq!(s.ticks(), 5, "no stepping through a hole");
        assert!(!s.brain.as_ref().unwrap().learning());
        assert!(s.events().iter().any(|e| e.what == "hole"));
        for seq in 101..200 {
            send(&mut s, &sensors(11, seq, [0.1, 0.1])).unwrap();
            assert!(!s.brain.as_ref().unwrap().learning(), "seq {seq}");
        }
        send(&mut s, &sensors(11, 200, [0.1, 0.1])).unwrap();
        assert!(s.brain.as_ref().unwrap().learning());
        assert!(s.events().iter().any(|e| e.what == "learning_resumed"));
    }

    #[test]
    fn non_finite_and_out_of_range_values_follow_the_rules() {
        let mut s = connected("out_of_range = \"hold\"");
        send(&mut s, &sensors(11, 0, [0.5, 0.2])).unwrap();
        send(&mut s, &sensors(11, 1, [f64::NAN, 5.0])).unwrap();
        let r = rows(&s);
        assert_eq!((r[1][1], r[1][2]), (0.5, 0.2));
        assert_eq!((s.count("non_finite"), s.count("out_of_range")), (1, 1));

        let mut s = connected("out_of_range = \"clamp\"");
        send(&mut s, &sensors(11, 0, [-3.0, 5.0])).unwrap();
        assert_eq!(&rows(&s)[0][1..3], &[-1.0, 1.0]);

        let mut s = connected("out_of_range = \"mark\"");
        send(&mut s, &sensors(11, 0, [-3.0, 0.0])).unwrap();
        assert_eq!(rows(&s)[0][1], -3.0);
        assert_eq!(s.count("out_of_range"), 1);

        let mut s = connected("non_finite = \"drop\"");
        let before = send(&mut s, &sensors(11, 0, [0.5, 0.2])).unwrap();
        let dropped = send(&mut s, &sensors(11, 1, [f64::INFINITY, 0.2])).unwrap();
        // Dropped: no brain step, and the robot keeps the command it had.
        assert_eq!(s.ticks(), 1);
        assert_eq!((dropped.0, dropped.1), (Kind::Motors, 1));
        assert_eq!(dropped.2, before.2);
    }

    #[test]
    fn motor_rate_limits_each_command_change_per_second() {
        // κ = 5 drives the commands hard; at most 2 per second is 0.02 per 10 ms tick.
        let mut s = connected("motor_rate = 2.0");
        s.brain
            .as_mut()
            .unwrap()
            .set_param("kappa", &somalab_core::Value::Num(5.0))
            .unwrap();
        let mut prev = [0.0, 0.0];
        let mut moved = 0.0f64;
        for seq in 0..200 {
            let x = (seq as f64 * 0.3).sin();
            let (_, _, payload) = send(&mut s, &sensors(11, seq, [x, -x])).unwrap();
            let y: Vec<f64> = payload
                .chunks(8)
                .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
                .collect();
            for j in 0..2 {
                assert!(
                    (y[j] - prev[j]).abs() <= 0.02 + 1e-12,
                    "seq {seq}: {y:?} after {prev:?}"
                );
                moved = moved.max((y[j] - prev[j]).abs());
                prev[j] = y[j];
            }
        }
        assert!(moved > 0.019, "the limit binds: largest step {moved}");
    }

    #[test]
    fn a_silent_robot_pauses_learning_until_it_is_back() {
        let mut s = connected("silence_ms = 100");
        send(&mut s, &sensors(11, 0, [0.1, 0.2])).unwrap();
        s.poll(Instant::now() + Duration::from_millis(150));
        assert!(!s.brain.as_ref().unwrap().learning());
        assert_eq!(s.count("silent"), 1);
        // Back without a loss: nothing stale to wait out, learning goes on at once.
        send(&mut s, &sensors(11, 1, [0.1, 0.2])).unwrap();
        assert!(s.brain.as_ref().unwrap().learning());
        assert!(s.events().iter().any(|e| e.what == "robot_back"));
    }

    #[test]
    fn parameters_change_while_serving_and_bad_ones_are_refused() {
        let mut s = connected("");
        let param = |text: &str| {
            let mut out = Vec::new();
            encode(
                &mut out,
                &Header::new(Kind::Param, 3, 9, 0.0),
                Payload::Bytes(text.as_bytes()),
            )
            .unwrap();
            out
        };
        let ok = send(&mut s, &param("brain.kappa=0.7")).unwrap();
        assert_eq!((ok.0, ok.1), (Kind::Ack, 9));
        assert_eq!(String::from_utf8(ok.2).unwrap(), "ok brain.kappa = 0.7");
        let bad = send(&mut s, &param("brain.kapa=0.7")).unwrap();
        let text = String::from_utf8(bad.2).unwrap();
        assert!(
            text.starts_with("error:") && text.contains("kappa"),
            "{text}"
        );
        let off = send(&mut s, &param("learning=off")).unwrap();
        assert_eq!(String::from_utf8(off.2).unwrap(), "ok learning off");
        send(&mut s, &sensors(11, 0, [0.1, 0.2])).unwrap();
        assert!(!s.brain.as_ref().unwrap().learning());
        assert_eq!(s.count("bad_param"), 1);
    }

    #[test]
    fn a_restarted_robot_continues_the_record_and_its_clock() {
        let mut s = connected("");
        for seq in 0..10 {
            send(&mut s, &sensors(11, seq, [0.1, 0.2])).unwrap();
        }
        assert_eq!(send(&mut s, &hello(12)).unwrap().0, Kind::Ack);
        send(&mut s, &sensors(12, 0, [0.1, 0.2])).unwrap();
        let r = rows(&s);
        assert!((r[10][0] - 0.10).abs() < 1e-12, "{}", r[10][0]);
        assert!(s.events().iter().any(|e| e.what == "robot_restarted"));
        assert!(!s.brain.as_ref().unwrap().learning());
        // Another robot (other channels) is refused; this one goes on.
        let mut other = hello(13);
        let h = Hello::from_payload(decode(&other).unwrap().payload).unwrap();
        let mut h2 = h.clone();
        h2.sensors = vec!["a".into(), "b".into()];
        let mut head = Header::new(Kind::Hello, 13, 0, 0.0);
        head.flags = FLAG_F64;
        encode(&mut other, &head, Payload::Bytes(&h2.to_payload())).unwrap();
        let refused = send(&mut s, &other).unwrap();
        assert!(refused.2.starts_with(b"error:"));
        assert!(send(&mut s, &sensors(12, 1, [0.1, 0.2])).is_some());
    }

    #[test]
    fn bye_ends_the_serve_with_the_final_snapshot() {
        let mut s = connected("");
        send(&mut s, &sensors(11, 0, [0.1, 0.2])).unwrap();
        let mut bye = Vec::new();
        encode(
            &mut bye,
            &Header::new(Kind::Bye, 11, 1, 0.01),
            Payload::Empty,
        )
        .unwrap();
        assert_eq!(send(&mut s, &bye).unwrap().0, Kind::Ack);
        assert_eq!(s.ending(), Some(&Ending::Bye));
        let out = s.finish();
        assert!(out.outcome.snapshots.contains_key("final"));
        assert_eq!(out.outcome.recording.rows(), 1);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(300))]

        /// Any stream of valid, damaged and invented datagrams leaves the server standing,
        /// its record's time increasing.
        #[test]
        fn no_datagram_stream_panics_the_server(
            ops in proptest::collection::vec((0u8..6, 0u32..40, proptest::prelude::any::<u16>(), -1e3f64..1e3), 1..120)
        ) {
            let mut s = connected("");
            for (op, seq, noise, v) in ops {
                let mut p = match op {
                    0 => sensors(11, seq, [v, -v]),
                    1 => sensors(11, seq, [f64::NAN, v]),
                    2 => hello(11 + (seq % 3)),
                    3 => {
                        let mut out = Vec::new();
                        let text = format!("brain.kappa={v}");
                        encode(&mut out, &Header::new(Kind::Param, 1, seq, 0.0), Payload::Bytes(text.as_bytes())).unwrap();
                        out
                    }
                    _ => sensors(12, seq, [v, v]),
                };
                if op == 5 || noise % 7 == 0 {
                    let at = noise as usize % p.len();
                    p[at] ^= (noise >> 8) as u8 | 1;
                }
                s.handle(&p, &FROM, Instant::now());
                s.poll(Instant::now());
            }
            if let Some(rec) = s.recorder.as_ref() {
                let r = rec.recording();
                let t: Vec<f64> = (0..r.rows()).map(|i| r.row(i)[0]).collect();
                proptest::prop_assert!(t.windows(2).all(|w| w[1] > w[0]), "{:?}", t);
            }
        }
    }
}
