//! Both sides of the network bridge as real processes, and a UDP proxy between them that
//! loses, delays, reorders, duplicates, corrupts and invents packets, and can go silent.

use std::collections::VecDeque;
use std::io::{BufRead, BufReader, Read};
use std::net::{SocketAddr, UdpSocket};
use std::process::{Child, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::somalab;

/// A running `somalab serve`, its address, and its output so far.
pub struct Serve {
    /// The process.
    pub child: Child,
    /// Where it listens.
    pub addr: SocketAddr,
    out: Arc<Mutex<String>>,
    drain: Option<JoinHandle<()>>,
}

impl Serve {
    /// Starts `somalab serve ARGS` (which must include --listen) and waits for its address.
    pub fn start(args: &[&str]) -> Serve {
        let mut child = somalab()
            .arg("serve")
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut lines = BufReader::new(child.stdout.take().unwrap());
        let mut first = String::new();
        lines.read_line(&mut first).unwrap();
        let at = first
            .trim()
            .strip_prefix("somalab serve: listening on ")
            .unwrap_or_else(|| {
                let mut err = String::new();
                let _ = child.stderr.take().unwrap().read_to_string(&mut err);
                panic!("serve did not start: {first:?} {err}")
            });
        // ROS 2 topics have no address.
        let addr = at.parse().unwrap_or_else(|_| "0.0.0.0:0".parse().unwrap());
        let out = Arc::new(Mutex::new(String::new()));
        let o = out.clone();
        let mut stderr = child.stderr.take().unwrap();
        let drain = std::thread::spawn(move || {
            let mut s = String::new();
            let _ = lines.read_to_string(&mut s);
            let mut e = String::new();
            let _ = stderr.read_to_string(&mut e);
            o.lock().unwrap().push_str(&(s + &e));
        });
        Serve {
            child,
            addr,
            out,
            drain: Some(drain),
        }
    }

    /// Waits for the end (at most `limit`): exit code and everything it printed.
    pub fn wait(mut self, limit: Duration) -> (i32, String) {
        let start = Instant::now();
        let code = loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                break s.code().unwrap_or(-1);
            }
            if start.elapsed() > limit {
                let _ = self.child.kill();
                panic!("serve still running after {limit:?}");
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        if let Some(d) = self.drain.take() {
            d.join().unwrap();
        }
        let out = self.out.lock().unwrap().clone();
        (code, out)
    }
}

/// A free UDP port on the loopback interface (bound, read, released).
pub fn free_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// The faults the proxy injects, as probabilities per packet (exclusive, in this order).
#[derive(Clone, Copy, Debug)]
pub struct Faults {
    /// Lost.
    pub drop: f64,
    /// Sent twice.
    pub duplicate: f64,
    /// Held back `delay` and sent then (later packets overtake it).
    pub delay: f64,
    /// Held until the next packet has gone (one swap).
    pub reorder: f64,
    /// One byte flipped.
    pub corrupt: f64,
    /// After this packet, also random bytes.
    pub garbage: f64,
    /// How long a delayed packet waits.
    pub delay_by: Duration,
    /// Wall-clock window, from the proxy's start, in which nothing passes.
    pub silence: Option<(Duration, Duration)>,
    /// Faults begin this long after the proxy starts (the hello passes clean).
    pub after: Duration,
}

/// What the proxy did in one direction.
#[derive(Clone, Copy, Debug, Default)]
pub struct Tally {
    /// Packets received.
    pub seen: u64,
    /// Dropped, silenced included.
    pub dropped: u64,
    /// Silenced.
    pub silenced: u64,
    /// Duplicated.
    pub duplicated: u64,
    /// Delayed.
    pub delayed: u64,
    /// Reordered.
    pub reordered: u64,
    /// Corrupted.
    pub corrupted: u64,
    /// Garbage datagrams sent.
    pub garbage: u64,
}

/// A proxy between a robot (which connects to [`Proxy::addr`]) and a brain at `upstream`.
pub struct Proxy {
    /// Where the robot connects.
    pub addr: SocketAddr,
    stop: Arc<AtomicBool>,
    threads: Vec<JoinHandle<Tally>>,
}

struct Rand(u64);

impl Rand {
    fn next(&mut self) -> f64 {
        // xorshift64*: fixed seed, so a failure replays.
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn byte(&mut self) -> u8 {
        (self.next() * 256.0) as u8
    }
}

impl Proxy {
    /// Starts the proxy; each direction has its own thread and random stream.
    pub fn start(upstream: SocketAddr, faults: Faults) -> Proxy {
        let front = UdpSocket::bind("127.0.0.1:0").unwrap();
        let back = UdpSocket::bind("127.0.0.1:0").unwrap();
        back.connect(upstream).unwrap();
        let addr = front.local_addr().unwrap();
        let robot: Arc<Mutex<Option<SocketAddr>>> = Arc::new(Mutex::new(None));
        let stop = Arc::new(AtomicBool::new(false));
        let t0 = Instant::now();
        let mut threads = Vec::new();
        for up in [true, false] {
            let (rx, tx) = (front.try_clone().unwrap(), back.try_clone().unwrap());
            let (rx, tx) = if up { (rx, tx) } else { (tx, rx) };
            let robot = robot.clone();
            let stop = stop.clone();
            threads.push(std::thread::spawn(move || {
                let mut rng = Rand(if up {
                    0x9E37_79B9_7F4A_7C15
                } else {
                    0xD1B5_4A32_D192_ED03
                });
                let mut tally = Tally::default();
                let mut delayed: VecDeque<(Instant, Vec<u8>)> = VecDeque::new();
                let mut held: Option<Vec<u8>> = None;
                rx.set_read_timeout(Some(Duration::from_millis(1))).unwrap();
                let mut buf = vec![0u8; 70_000];
                let send = |bytes: &[u8]| {
                    if up {
                        let _ = tx.send(bytes);
                    } else if let Some(r) = *robot.lock().unwrap() {
                        let _ = tx.send_to(bytes, r);
                    }
                };
                while !stop.load(Ordering::SeqCst) {
                    let now = Instant::now();
                    while delayed.front().is_some_and(|(at, _)| *at <= now) {
                        let (_, b) = delayed.pop_front().unwrap();
                        send(&b);
                    }
                    let got = if up {
                        rx.recv_from(&mut buf).map(|(n, from)| {
                            *robot.lock().unwrap() = Some(from);
                            n
                        })
                    } else {
                        rx.recv(&mut buf)
                    };
                    let Ok(n) = got else { continue };
                    let packet = buf[..n].to_vec();
                    tally.seen += 1;
                    let since = t0.elapsed();
                    if let Some((a, b)) = faults.silence {
                        if since >= a && since < b {
                            tally.dropped += 1;
                            tally.silenced += 1;
                            continue;
                        }
                    }
                    if since < faults.after {
                        send(&packet);
                        continue;
                    }
                    let r = rng.next();
                    let mut edge = faults.drop;
                    if r < edge {
                        tally.dropped += 1;
                    } else if r < {
                        edge += faults.duplicate;
                        edge
                    } {
                        tally.duplicated += 1;
                        send(&packet);
                        send(&packet);
                    } else if r < {
                        edge += faults.delay;
                        edge
                    } {
                        tally.delayed += 1;
                        delayed.push_back((now + faults.delay_by, packet));
                    } else if r < {
                        edge += faults.reorder;
                        edge
                    } && held.is_none()
                    {
                        tally.reordered += 1;
                        held = Some(packet);
                        continue;
                    } else if r < {
                        edge += faults.corrupt;
                        edge
                    } {
                        tally.corrupted += 1;
                        let mut p = packet;
                        let at = (rng.next() * p.len() as f64) as usize % p.len();
                        p[at] ^= 1 + rng.byte() % 255;
                        send(&p);
                    } else {
                        send(&packet);
                    }
                    if let Some(h) = held.take() {
                        send(&h);
                    }
                    if rng.next() < faults.garbage {
                        tally.garbage += 1;
                        let len = 1 + (rng.next() * 120.0) as usize;
                        let mut g: Vec<u8> = (0..len).map(|_| rng.byte()).collect();
                        if rng.next() < 0.5 && g.len() >= 4 {
                            // Some garbage starts like a packet, to reach the later checks.
                            g[..4].copy_from_slice(b"SOMA");
                        }
                        send(&g);
                    }
                }
                tally
            }));
        }
        Proxy {
            addr,
            stop,
            threads,
        }
    }

    /// Stops the proxy: what it did robot → brain, and brain → robot.
    pub fn stop(self) -> (Tally, Tally) {
        self.stop.store(true, Ordering::SeqCst);
        let mut t = self.threads.into_iter().map(|h| h.join().unwrap());
        (t.next().unwrap(), t.next().unwrap())
    }
}

/// Reads `events.csv` of a run directory: (t, event, detail) rows.
pub fn events(dir: &std::path::Path) -> Vec<(f64, String, String)> {
    let text = std::fs::read_to_string(dir.join("events.csv")).unwrap();
    let mut r = csv::Reader::from_reader(text.as_bytes());
    r.records()
        .map(|row| {
            let row = row.unwrap();
            (
                row[0].parse().unwrap(),
                row[1].to_string(),
                row[2].to_string(),
            )
        })
        .collect()
}

/// The summary count of `kind` in a run directory's events (0 when none was counted).
pub fn count(dir: &std::path::Path, kind: &str) -> u64 {
    events(dir)
        .iter()
        .filter(|e| e.1 == "count")
        .find_map(|e| {
            let (k, n) = e.2.split_once(" = ")?;
            (k == kind).then(|| n.parse().unwrap())
        })
        .unwrap_or(0)
}
