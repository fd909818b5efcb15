//! The network side of the hardening issue (README.md, "Reliability"): a brain server facing a
//! robot network answers every malformed or hostile packet with a refusal (or silence) and
//! keeps serving the robot it serves. Sequences of valid-looking packets (hellos with absurd
//! rates and sizes, sensors and byes from other sessions, parameter changes past the bounds,
//! truncated and bit-flipped datagrams) are interleaved with a well-behaved robot's ticks; the
//! robot must get its motor packet, finite, for every tick.
//!
//! `cargo test` runs 10,000 sequences; `SOMALAB_FUZZ_CASES=N` runs N.

use std::time::Instant;

use proptest::prelude::*;
use somalab_bridge::protocol::FLAG_F64;
use somalab_bridge::{decode, encode, Header, Hello, Kind, Payload, Server};
use somalab_experiments::scenario::{Scenario, Side};

const FROM: &str = "127.0.0.1:5000";
const GOOD: u32 = 11;

fn cases() -> u32 {
    std::env::var("SOMALAB_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10_000)
}

fn server() -> Server {
    let text = "[run]\ncontrol_hz = 100.0\nduration = 60.0\n[brain]\nkind = \"dep\"\n\
                kappa = 0.5\ndelay = 0.1\n[record]\nmatrices = [\"C_hat\"]\n";
    let sc = Scenario::parse_side(text, "b.toml", &[], Side::Brain).unwrap();
    Server::new(sc, None).unwrap()
}

fn packet(kind: Kind, session: u32, seq: u32, time: f64, payload: Payload<'_>) -> Vec<u8> {
    let mut head = Header::new(kind, session, seq, time);
    head.flags = FLAG_F64;
    let mut out = Vec::new();
    encode(&mut out, &head, payload).unwrap();
    out
}

fn hello_packet(session: u32, h: &Hello) -> Vec<u8> {
    packet(
        Kind::Hello,
        session,
        0,
        0.0,
        Payload::Bytes(&h.to_payload()),
    )
}

fn good_hello() -> Hello {
    Hello {
        control_hz: 100.0,
        sensors: vec!["x0".into(), "x1".into()],
        motors: vec!["y0".into(), "y1".into()],
        probes: vec![],
        ranges: vec![(-1.0, 1.0), (-1.0, 1.0)],
    }
}

/// Rates a hostile or broken robot might announce.
fn rate() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(1e9),
        Just(1e300),
        Just(f64::MAX),
        Just(f64::MIN_POSITIVE),
        Just(5e-324),
        Just(0.0),
        Just(-100.0),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(1.0 - 1e-12),
        Just(1e4 + 1e-9),
        (1e4f64..1e12),
        (1e-300f64..0.999),
    ]
}

/// One packet of a hostile peer.
#[derive(Debug, Clone)]
enum Hostile {
    /// A hello from another session with a rate past the bounds and `n` sensors.
    Hello { session: u32, hz: f64, n: u16 },
    /// A well-formed hello from another session for another robot (other channels).
    OtherRobot { session: u32, n: u16 },
    /// A hello whose counts disagree with its names.
    LyingHello { session: u32, n_s: u16, n_m: u16 },
    /// Sensors from a session the server does not serve, any length.
    Sensors {
        session: u32,
        seq: u32,
        n: u8,
        v: f64,
    },
    /// Sensors of the served session that repeat or go back (a replay).
    Replay { back: u32 },
    /// A parameter change, valid-looking, often past its bounds.
    Param { key: usize, value: f64 },
    /// A bye from another session.
    Bye { session: u32 },
    /// Raw bytes.
    Bytes(Vec<u8>),
    /// A valid packet of the good robot, truncated or with a bit flipped.
    Damaged { at: u16, flip: u8, cut: bool },
}

const KEYS: &[&str] = &[
    "brain.kappa",
    "brain.tau",
    "brain.time_dist",
    "brain.delay",
    "brain.bias_rate",
    "brain.epsilon",
    "brain.eigen_every",
    "learning",
    "brain.nope",
    "body.kappa",
];

fn other_session() -> impl Strategy<Value = u32> {
    any::<u32>().prop_filter("another session", |s| *s != GOOD)
}

fn hostile() -> impl Strategy<Value = Hostile> {
    prop_oneof![
        (other_session(), rate(), 1u16..2500).prop_map(|(session, hz, n)| Hostile::Hello {
            session,
            hz,
            n
        }),
        (other_session(), 1u16..2000).prop_map(|(session, n)| Hostile::OtherRobot { session, n }),
        (other_session(), any::<u16>(), any::<u16>())
            .prop_map(|(session, n_s, n_m)| Hostile::LyingHello { session, n_s, n_m }),
        (other_session(), any::<u32>(), any::<u8>(), any::<f64>())
            .prop_map(|(session, seq, n, v)| Hostile::Sensors { session, seq, n, v }),
        (0u32..5).prop_map(|back| Hostile::Replay { back }),
        (
            0..KEYS.len(),
            prop_oneof![
                Just(1e300),
                Just(-1e300),
                Just(f64::NAN),
                Just(1e9),
                Just(0.0),
                Just(-1.0),
                (-1e4f64..1e4)
            ]
        )
            .prop_map(|(key, value)| Hostile::Param { key, value }),
        other_session().prop_map(|session| Hostile::Bye { session }),
        proptest::collection::vec(any::<u8>(), 0..300).prop_map(Hostile::Bytes),
        (any::<u16>(), 1u8..=255, any::<bool>()).prop_map(|(at, flip, cut)| Hostile::Damaged {
            at,
            flip,
            cut
        }),
    ]
}

fn names(prefix: &str, n: usize) -> Vec<String> {
    (0..n).map(|i| format!("{prefix}{i}")).collect()
}

fn bytes_of(h: &Hostile, good_seq: u32) -> Vec<u8> {
    match h {
        Hostile::Hello { session, hz, n } => {
            let n = *n as usize;
            let h = Hello {
                control_hz: *hz,
                sensors: names("s", n),
                motors: names("m", n.min(20)),
                probes: vec![],
                ranges: vec![(-1.0, 1.0); n],
            };
            hello_packet(*session, &h)
        }
        Hostile::OtherRobot { session, n } => {
            let n = *n as usize;
            let h = Hello {
                control_hz: 100.0,
                sensors: names("other", n),
                motors: names("m", n),
                probes: vec![],
                ranges: vec![(f64::NEG_INFINITY, f64::INFINITY); n],
            };
            hello_packet(*session, &h)
        }
        Hostile::LyingHello { session, n_s, n_m } => {
            let mut p = good_hello().to_payload();
            p[0..2].copy_from_slice(&n_s.to_le_bytes());
            p[2..4].copy_from_slice(&n_m.to_le_bytes());
            packet(Kind::Hello, *session, 0, 0.0, Payload::Bytes(&p))
        }
        Hostile::Sensors { session, seq, n, v } => {
            let vals = vec![*v; *n as usize];
            packet(
                Kind::Sensors,
                *session,
                *seq,
                *seq as f64 * 0.01,
                Payload::Values(&vals),
            )
        }
        Hostile::Replay { back } => {
            let seq = good_seq.saturating_sub(*back);
            packet(
                Kind::Sensors,
                GOOD,
                seq,
                seq as f64 * 0.01,
                Payload::Values(&[0.1, 0.2]),
            )
        }
        Hostile::Param { key, value } => {
            let text = format!("{}={value}", KEYS[*key]);
            packet(Kind::Param, 999, 1, 0.0, Payload::Bytes(text.as_bytes()))
        }
        Hostile::Bye { session } => packet(Kind::Bye, *session, 1, 0.0, Payload::Empty),
        Hostile::Bytes(b) => b.clone(),
        Hostile::Damaged { at, flip, cut } => {
            let mut p = packet(
                Kind::Sensors,
                GOOD,
                good_seq,
                good_seq as f64 * 0.01,
                Payload::Values(&[0.3, -0.3]),
            );
            let at = *at as usize % p.len();
            if *cut {
                p.truncate(at);
            } else {
                p[at] ^= flip;
            }
            p
        }
    }
}

/// The good robot's tick `seq`: it must be answered with its motor packet, finite.
fn good_tick(s: &mut Server, seq: u32) -> Result<(), TestCaseError> {
    let x = (seq as f64 * 0.3).sin();
    let p = packet(
        Kind::Sensors,
        GOOD,
        seq,
        seq as f64 * 0.01,
        Payload::Values(&[x, -x]),
    );
    prop_assert!(s.handle(&p, &FROM, Instant::now()), "tick {seq} unanswered");
    let reply = decode(s.outgoing()).map_err(|e| TestCaseError::fail(e.to_string()))?;
    prop_assert_eq!(reply.header.kind, Kind::Motors, "tick {}", seq);
    prop_assert_eq!(reply.header.seq, seq);
    prop_assert!(reply
        .payload
        .chunks(8)
        .all(|b| f64::from_le_bytes(b.try_into().unwrap()).is_finite()));
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    /// Hostile packets before any robot, then between a robot's ticks: the server never panics
    /// or aborts, refuses what it cannot serve, and answers the well-behaved robot every tick.
    #[test]
    fn hostile_packet_sequences_never_stop_the_server_serving_a_good_robot(
        before in proptest::collection::vec(hostile(), 0..4),
        bursts in proptest::collection::vec(proptest::collection::vec(hostile(), 0..4), 1..6),
    ) {
        let mut s = server();
        let now = Instant::now();
        // Before the good robot: nothing hostile may become the served robot by a bad hello.
        for h in before.iter().filter(|h| !matches!(h, Hostile::OtherRobot { .. })) {
            s.handle(&bytes_of(h, 0), &FROM, now);
        }
        prop_assert!(s.handle(&hello_packet(GOOD, &good_hello()), &FROM, now));
        let ack = decode(s.outgoing()).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(ack.header.kind, Kind::Ack);
        prop_assert!(ack.payload.starts_with(b"ok brain dep"), "{}", String::from_utf8_lossy(ack.payload));
        let mut seq = 0;
        good_tick(&mut s, seq)?;
        for burst in &bursts {
            for h in burst {
                if s.handle(&bytes_of(h, seq), &FROM, Instant::now()) {
                    // Every answer the server sends is a packet it can read back.
                    prop_assert!(decode(s.outgoing()).is_ok());
                }
                s.poll(Instant::now());
            }
            prop_assert!(s.ending().is_none(), "a hostile packet ended the serve: {:?}", s.ending());
            seq += 1;
            good_tick(&mut s, seq)?;
        }
    }
}

#[test]
fn a_hello_at_an_absurd_rate_is_refused_and_the_next_robot_is_served() {
    for hz in [1e9, 1e300, f64::MAX, 5e-324, 0.5, 10_000.5] {
        let mut s = server();
        let mut h = good_hello();
        h.control_hz = hz;
        assert!(s.handle(&hello_packet(5, &h), &FROM, Instant::now()));
        let ack = decode(s.outgoing()).unwrap();
        let text = String::from_utf8_lossy(ack.payload).into_owned();
        assert!(
            text.starts_with("error:") && text.contains("control rate"),
            "{hz}: {text}"
        );
        assert!(s.handle(&hello_packet(GOOD, &good_hello()), &FROM, Instant::now()));
        assert!(decode(s.outgoing())
            .unwrap()
            .payload
            .starts_with(b"ok brain"));
    }
}

#[test]
fn a_hello_whose_brain_would_pass_the_memory_or_work_bound_is_refused() {
    // 2000 sensors at the top rate: DEP's C is 2000 × 4000 (delay copies), 8e6 multiply-adds
    // a tick, 4.8e12 a simulated minute.
    let mut s = server();
    let n = 2000;
    let h = Hello {
        control_hz: 1e4,
        sensors: names("s", n),
        motors: names("m", n),
        probes: vec![],
        ranges: vec![(-1.0, 1.0); n],
    };
    assert!(s.handle(&hello_packet(5, &h), &FROM, Instant::now()));
    let text = String::from_utf8_lossy(decode(s.outgoing()).unwrap().payload).into_owned();
    assert!(
        text.starts_with("error:") && text.contains("past the bound"),
        "{text}"
    );
    assert!(s.handle(&hello_packet(GOOD, &good_hello()), &FROM, Instant::now()));
    assert!(decode(s.outgoing())
        .unwrap()
        .payload
        .starts_with(b"ok brain"));
}
