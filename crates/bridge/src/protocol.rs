//! The wire protocol of docs/protocol.md: one UDP datagram is one packet, a fixed 32-byte
//! little-endian header, a payload, and a CRC-32 of everything before it. Decoding borrows the
//! datagram and allocates nothing; encoding reuses the caller's buffer.

use std::fmt;

use crate::crc32::crc32;

/// The first four bytes of every packet.
pub const MAGIC: [u8; 4] = *b"SOMA";
/// The protocol version this crate speaks.
pub const VERSION: u8 = 1;
/// Bytes before the payload.
pub const HEADER_LEN: usize = 32;
/// Bytes after the payload (the CRC-32).
pub const TRAILER_LEN: usize = 4;
/// The largest datagram (the UDP payload limit over IPv4).
pub const MAX_PACKET: usize = 65_507;
/// The largest payload.
pub const MAX_PAYLOAD: usize = MAX_PACKET - HEADER_LEN - TRAILER_LEN;

/// Header flag: the values are f64 (else f32).
pub const FLAG_F64: u8 = 1;
/// Hello flag: the robot waits for each answer before it moves on (lock-step).
pub const FLAG_LOCKSTEP: u8 = 2;

/// What a packet says (docs/protocol.md §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Kind {
    /// Robot → brain: channel names, counts, sensor ranges and rate. Brain → robot, empty:
    /// "say hello first".
    Hello = 1,
    /// Robot → brain: sensor values, then probe values, at the robot's time.
    Sensors = 2,
    /// Brain → robot: motor commands in [−1, 1], answering the sensor packet of the same seq.
    Motors = 3,
    /// Anyone → brain: `KEY=VALUE` text, a parameter change.
    Param = 4,
    /// Either way: "still here"; answered by a heartbeat of the same seq.
    Heartbeat = 5,
    /// Robot → brain: the run is over.
    Bye = 6,
    /// Brain → sender: `ok …` or `error: …` text, answering the hello, param or bye of the same seq.
    Ack = 7,
}

impl Kind {
    fn from_u8(b: u8) -> Option<Kind> {
        Some(match b {
            1 => Kind::Hello,
            2 => Kind::Sensors,
            3 => Kind::Motors,
            4 => Kind::Param,
            5 => Kind::Heartbeat,
            6 => Kind::Bye,
            7 => Kind::Ack,
            _ => return None,
        })
    }

    /// Whether the payload is a vector of numbers (else bytes).
    pub fn carries_values(self) -> bool {
        matches!(self, Kind::Sensors | Kind::Motors)
    }
}

/// The fixed header of a packet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Header {
    /// Message kind.
    pub kind: Kind,
    /// [`FLAG_F64`], [`FLAG_LOCKSTEP`].
    pub flags: u8,
    /// A number the sender draws at start-up: a new one means the sender restarted.
    pub session: u32,
    /// Sequence number (sensors: the robot's tick; answers: the seq answered).
    pub seq: u32,
    /// The sender's clock, s (the robot: its time since start).
    pub time: f64,
    /// Number of values (vector kinds) or payload bytes (text kinds).
    pub count: u16,
}

impl Header {
    /// A header of `kind` with no flags and no payload.
    pub fn new(kind: Kind, session: u32, seq: u32, time: f64) -> Self {
        Self {
            kind,
            flags: 0,
            session,
            seq,
            time,
            count: 0,
        }
    }

    /// Bytes per value of this packet.
    pub fn value_size(&self) -> usize {
        if self.flags & FLAG_F64 != 0 {
            8
        } else {
            4
        }
    }
}

/// Why a datagram is no packet.
#[derive(Debug, Clone, PartialEq)]
pub enum DecodeError {
    /// Shorter than header and checksum.
    TooShort(usize),
    /// The first four bytes are not `SOMA`.
    Magic,
    /// Another protocol version.
    Version(u8),
    /// An unknown message kind.
    Kind(u8),
    /// The datagram's length disagrees with its header.
    Length {
        /// From the header.
        expected: usize,
        /// Received.
        found: usize,
    },
    /// The CRC-32 does not match.
    Checksum,
    /// The payload breaks its kind's layout.
    Layout(String),
}

impl DecodeError {
    /// A short name for counters: `short`, `magic`, `version`, `kind`, `length`, `checksum`, `layout`.
    pub fn name(&self) -> &'static str {
        match self {
            DecodeError::TooShort(_) => "short",
            DecodeError::Magic => "magic",
            DecodeError::Version(_) => "version",
            DecodeError::Kind(_) => "kind",
            DecodeError::Length { .. } => "length",
            DecodeError::Checksum => "checksum",
            DecodeError::Layout(_) => "layout",
        }
    }
}

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DecodeError::TooShort(n) => write!(
                f,
                "{n} bytes, shorter than the {} of header and checksum",
                HEADER_LEN + TRAILER_LEN
            ),
            DecodeError::Magic => write!(f, "wrong magic (not a somalab packet)"),
            DecodeError::Version(v) => {
                write!(f, "protocol version {v}, this side speaks {VERSION}")
            }
            DecodeError::Kind(k) => write!(f, "unknown message kind {k}"),
            DecodeError::Length { expected, found } => {
                write!(f, "{found} bytes where the header announces {expected}")
            }
            DecodeError::Checksum => write!(f, "checksum mismatch"),
            DecodeError::Layout(why) => write!(f, "bad payload: {why}"),
        }
    }
}

impl std::error::Error for DecodeError {}

/// A decoded packet, borrowing its datagram.
#[derive(Debug, Clone, Copy)]
pub struct Packet<'a> {
    /// The header.
    pub header: Header,
    /// The payload bytes.
    pub payload: &'a [u8],
}

fn u16_at(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

fn f64_at(b: &[u8], at: usize) -> f64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[at..at + 8]);
    f64::from_le_bytes(a)
}

/// Decodes one datagram; every malformed input is an error, none a panic.
pub fn decode(bytes: &[u8]) -> Result<Packet<'_>, DecodeError> {
    if bytes.len() < HEADER_LEN + TRAILER_LEN {
        return Err(DecodeError::TooShort(bytes.len()));
    }
    if bytes[0..4] != MAGIC {
        return Err(DecodeError::Magic);
    }
    if bytes[4] != VERSION {
        return Err(DecodeError::Version(bytes[4]));
    }
    let kind = Kind::from_u8(bytes[5]).ok_or(DecodeError::Kind(bytes[5]))?;
    let header = Header {
        kind,
        flags: bytes[6],
        session: u32_at(bytes, 8),
        seq: u32_at(bytes, 12),
        time: f64_at(bytes, 16),
        count: u16_at(bytes, 24),
    };
    let payload_len = if kind.carries_values() {
        header.count as usize * header.value_size()
    } else {
        header.count as usize
    };
    let expected = HEADER_LEN + payload_len + TRAILER_LEN;
    if bytes.len() != expected {
        return Err(DecodeError::Length {
            expected,
            found: bytes.len(),
        });
    }
    let body = &bytes[..HEADER_LEN + payload_len];
    if crc32(body) != u32_at(bytes, HEADER_LEN + payload_len) {
        return Err(DecodeError::Checksum);
    }
    if matches!(kind, Kind::Heartbeat | Kind::Bye) && payload_len != 0 {
        return Err(DecodeError::Layout(format!(
            "a {kind:?} carries no payload, this one has {payload_len} bytes"
        )));
    }
    if !header.time.is_finite() {
        return Err(DecodeError::Layout("the timestamp is not finite".into()));
    }
    Ok(Packet {
        header,
        payload: &bytes[HEADER_LEN..HEADER_LEN + payload_len],
    })
}

impl<'a> Packet<'a> {
    /// Number of values in a vector packet.
    pub fn n_values(&self) -> usize {
        if self.header.kind.carries_values() {
            self.header.count as usize
        } else {
            0
        }
    }

    /// Value `i` of a vector packet, as f64.
    pub fn value(&self, i: usize) -> f64 {
        if self.header.value_size() == 8 {
            f64_at(self.payload, 8 * i)
        } else {
            let b = &self.payload[4 * i..4 * i + 4];
            f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64
        }
    }

    /// Writes the values into `out`, which must have exactly [`Packet::n_values`] places.
    pub fn read_values(&self, out: &mut [f64]) -> Result<(), DecodeError> {
        if out.len() != self.n_values() {
            return Err(DecodeError::Layout(format!(
                "{} values where {} are declared",
                self.n_values(),
                out.len()
            )));
        }
        for (i, v) in out.iter_mut().enumerate() {
            *v = self.value(i);
        }
        Ok(())
    }

    /// The payload of a text kind as UTF-8.
    pub fn text(&self) -> Result<&'a str, DecodeError> {
        std::str::from_utf8(self.payload)
            .map_err(|_| DecodeError::Layout("the text is not UTF-8".into()))
    }
}

/// A packet's payload for [`encode`].
#[derive(Debug, Clone, Copy)]
pub enum Payload<'a> {
    /// None (heartbeat, bye, hello request).
    Empty,
    /// Numbers, written as f64 or f32 after the header's [`FLAG_F64`].
    Values(&'a [f64]),
    /// Bytes (hello, text).
    Bytes(&'a [u8]),
}

/// Encodes a packet into `out` (cleared first; its capacity is reused). The header's `count`
/// is set from the payload. Payloads over [`MAX_PAYLOAD`] are an error.
pub fn encode(out: &mut Vec<u8>, header: &Header, payload: Payload<'_>) -> Result<(), String> {
    let (count, len) = match payload {
        Payload::Empty => (0, 0),
        Payload::Values(v) => (v.len(), v.len() * header.value_size()),
        Payload::Bytes(b) => (b.len(), b.len()),
    };
    if len > MAX_PAYLOAD || count > u16::MAX as usize {
        return Err(format!(
            "a payload of {count} items ({len} bytes) does not fit one packet (at most {} \
             items, {MAX_PAYLOAD} bytes)",
            u16::MAX
        ));
    }
    out.clear();
    out.extend_from_slice(&MAGIC);
    out.push(VERSION);
    out.push(header.kind as u8);
    out.push(header.flags);
    out.push(0);
    out.extend_from_slice(&header.session.to_le_bytes());
    out.extend_from_slice(&header.seq.to_le_bytes());
    out.extend_from_slice(&header.time.to_le_bytes());
    out.extend_from_slice(&(count as u16).to_le_bytes());
    out.extend_from_slice(&[0u8; 6]);
    match payload {
        Payload::Empty => {}
        Payload::Values(v) => {
            if header.value_size() == 8 {
                for x in v {
                    out.extend_from_slice(&x.to_le_bytes());
                }
            } else {
                for x in v {
                    out.extend_from_slice(&(*x as f32).to_le_bytes());
                }
            }
        }
        Payload::Bytes(b) => out.extend_from_slice(b),
    }
    let c = crc32(out);
    out.extend_from_slice(&c.to_le_bytes());
    Ok(())
}

/// The payload of a robot's hello (docs/protocol.md §4).
#[derive(Debug, Clone, PartialEq)]
pub struct Hello {
    /// The robot's control rate, Hz.
    pub control_hz: f64,
    /// Sensor names, in packet order.
    pub sensors: Vec<String>,
    /// Motor names.
    pub motors: Vec<String>,
    /// Probe names (recorded, not fed to the brain; a real robot usually has none).
    pub probes: Vec<String>,
    /// The declared range `(min, max)` of each sensor; infinite bounds declare none.
    pub ranges: Vec<(f64, f64)>,
}

const HELLO_FIXED: usize = 16;

impl Hello {
    /// The payload bytes.
    pub fn to_payload(&self) -> Vec<u8> {
        let mut b = Vec::new();
        b.extend_from_slice(&(self.sensors.len() as u16).to_le_bytes());
        b.extend_from_slice(&(self.motors.len() as u16).to_le_bytes());
        b.extend_from_slice(&(self.probes.len() as u16).to_le_bytes());
        b.extend_from_slice(&0u16.to_le_bytes());
        b.extend_from_slice(&self.control_hz.to_le_bytes());
        for (lo, hi) in &self.ranges {
            b.extend_from_slice(&lo.to_le_bytes());
            b.extend_from_slice(&hi.to_le_bytes());
        }
        let names: Vec<&str> = self
            .sensors
            .iter()
            .chain(&self.motors)
            .chain(&self.probes)
            .map(String::as_str)
            .collect();
        b.extend_from_slice(names.join("\n").as_bytes());
        b
    }

    /// Reads and checks a hello payload.
    pub fn from_payload(p: &[u8]) -> Result<Hello, DecodeError> {
        let bad = |why: String| DecodeError::Layout(format!("hello: {why}"));
        if p.len() < HELLO_FIXED {
            return Err(bad(format!(
                "{} bytes, shorter than its {HELLO_FIXED}-byte start",
                p.len()
            )));
        }
        let n_s = u16_at(p, 0) as usize;
        let n_m = u16_at(p, 2) as usize;
        let n_p = u16_at(p, 4) as usize;
        let control_hz = f64_at(p, 8);
        use somalab_core::limits::{CONTROL_HZ_MAX, CONTROL_HZ_MIN};
        if !(CONTROL_HZ_MIN..=CONTROL_HZ_MAX).contains(&control_hz) {
            return Err(bad(format!(
                "control rate {control_hz} Hz is outside [{CONTROL_HZ_MIN}, {CONTROL_HZ_MAX}] Hz,                  the rates run.control_hz takes"
            )));
        }
        if n_s == 0 || n_m == 0 {
            return Err(bad(format!(
                "{n_s} sensors and {n_m} motors: a robot needs at least one of each"
            )));
        }
        let names_at = HELLO_FIXED + 16 * n_s;
        if p.len() < names_at {
            return Err(bad(format!(
                "{} bytes cannot hold the ranges of {n_s} sensors",
                p.len()
            )));
        }
        let mut ranges = Vec::with_capacity(n_s);
        for j in 0..n_s {
            let lo = f64_at(p, HELLO_FIXED + 16 * j);
            let hi = f64_at(p, HELLO_FIXED + 16 * j + 8);
            if lo.is_nan() || hi.is_nan() || lo > hi {
                return Err(bad(format!("sensor {j} has the range [{lo}, {hi}]")));
            }
            ranges.push((lo, hi));
        }
        let text = std::str::from_utf8(&p[names_at..])
            .map_err(|_| bad("the channel names are not UTF-8".into()))?;
        let names: Vec<&str> = text.split('\n').collect();
        if names.len() != n_s + n_m + n_p {
            return Err(bad(format!(
                "{} names for {n_s} sensors, {n_m} motors and {n_p} probes",
                names.len()
            )));
        }
        let mut seen = std::collections::BTreeSet::new();
        for n in &names {
            if n.is_empty() || *n == "t" || n.chars().any(char::is_control) {
                return Err(bad(format!(
                    "the channel name {n:?} is empty, `t` or holds control characters"
                )));
            }
            if !seen.insert(*n) {
                return Err(bad(format!("the channel name {n:?} appears twice")));
            }
        }
        let owned = |r: &[&str]| r.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        Ok(Hello {
            control_hz,
            sensors: owned(&names[..n_s]),
            motors: owned(&names[n_s..n_s + n_m]),
            probes: owned(&names[n_s + n_m..]),
            ranges,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn sensors(flags: u8, values: &[f64]) -> Vec<u8> {
        let mut h = Header::new(Kind::Sensors, 7, 42, 0.25);
        h.flags = flags;
        let mut out = Vec::new();
        encode(&mut out, &h, Payload::Values(values)).unwrap();
        out
    }

    #[test]
    fn a_packet_round_trips_in_both_precisions() {
        let v = [0.1, -2.5, 1e-300];
        let b = sensors(FLAG_F64, &v);
        assert_eq!(b.len(), HEADER_LEN + 24 + TRAILER_LEN);
        let p = decode(&b).unwrap();
        assert_eq!(
            (p.header.kind, p.header.session, p.header.seq),
            (Kind::Sensors, 7, 42)
        );
        assert_eq!(p.header.time, 0.25);
        let mut out = [0.0; 3];
        p.read_values(&mut out).unwrap();
        assert_eq!(out, v);
        let b = sensors(0, &v);
        let p = decode(&b).unwrap();
        assert_eq!(p.n_values(), 3);
        // f32 carries the value rounded to the nearest f32.
        assert_eq!(p.value(1), -2.5);
        assert_eq!(p.value(0), 0.1f32 as f64);
    }

    #[test]
    fn every_kind_of_damage_is_named() {
        let good = sensors(FLAG_F64, &[1.0, 2.0]);
        assert!(decode(&good).is_ok());
        assert_eq!(decode(&good[..10]).unwrap_err().name(), "short");
        let mut b = good.clone();
        b[0] = b'X';
        assert_eq!(decode(&b).unwrap_err(), DecodeError::Magic);
        let mut b = good.clone();
        b[4] = 9;
        assert_eq!(decode(&b).unwrap_err(), DecodeError::Version(9));
        let mut b = good.clone();
        b[5] = 99;
        assert_eq!(decode(&b).unwrap_err(), DecodeError::Kind(99));
        let mut b = good.clone();
        b.push(0);
        assert_eq!(decode(&b).unwrap_err().name(), "length");
        let mut b = good.clone();
        b[HEADER_LEN + 3] ^= 0x10;
        assert_eq!(decode(&b).unwrap_err(), DecodeError::Checksum);
    }

    #[test]
    fn hello_round_trips_and_refuses_bad_names() {
        let h = Hello {
            control_hz: 100.0,
            sensors: vec!["x0".into(), "x1".into()],
            motors: vec!["y0".into()],
            probes: vec!["bob_x".into()],
            ranges: vec![(-1.0, 1.0), (f64::NEG_INFINITY, f64::INFINITY)],
        };
        assert_eq!(Hello::from_payload(&h.to_payload()).unwrap(), h);
        let mut twice = h.clone();
        twice.probes = vec!["x0".into()];
        let e = Hello::from_payload(&twice.to_payload()).unwrap_err();
        assert!(e.to_string().contains("twice"), "{e}");
        let mut backwards = h.clone();
        backwards.ranges[0] = (1.0, -1.0);
        assert!(Hello::from_payload(&backwards.to_payload()).is_err());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(4000))]

        /// Random bytes never panic the decoder, and almost never pass its checksum.
        #[test]
        fn random_bytes_are_refused_without_panic(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
            if let Ok(p) = decode(&bytes) {
                let _ = p.text();
                for i in 0..p.n_values() { let _ = p.value(i); }
                if p.header.kind == Kind::Hello { let _ = Hello::from_payload(p.payload); }
            }
        }

        /// Any damage of a valid packet (one to four bytes changed, or a cut) is detected:
        /// CRC-32 detects every burst error of up to 32 bits.
        #[test]
        fn damaged_packets_are_detected(
            values in proptest::collection::vec(-1e3f64..1e3, 1..40),
            at in 0usize..10_000,
            flip in 1u8..=255,
            width in 1usize..=4,
            cut in 0usize..10_000,
            f64_flag in any::<bool>(),
        ) {
            let good = sensors(if f64_flag { FLAG_F64 } else { 0 }, &values);
            let mut b = good.clone();
            let at = at % (b.len() - width + 1);
            for k in 0..width { b[at + k] ^= flip; }
            prop_assert!(decode(&b).is_err());
            let cut = cut % good.len();
            prop_assert!(decode(&good[..cut]).is_err());
        }

        /// A hello payload of random bytes inside a valid packet never panics.
        #[test]
        fn random_hello_payloads_never_panic(payload in proptest::collection::vec(any::<u8>(), 0..300)) {
            let _ = Hello::from_payload(&payload);
        }
    }
}
