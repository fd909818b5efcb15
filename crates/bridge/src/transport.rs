//! Where packets travel: a UDP socket (docs/protocol.md §2), or, with the `ros2` feature, a pair
//! of ROS 2 topics (§9). The server and the robot see only this trait, so the rules, the
//! watchdog and lock-step behave the same on every transport.

use std::fmt;
use std::io::ErrorKind;
use std::net::{SocketAddr, UdpSocket};
use std::time::Duration;

use somalab_core::Error;

/// Where a packet came from, so that an answer can go back.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Peer {
    /// A UDP address.
    Udp(SocketAddr),
    /// A ROS 2 topic (the one other side of the pair).
    Topic(String),
}

impl fmt::Display for Peer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Peer::Udp(a) => write!(f, "{a}"),
            Peer::Topic(t) => write!(f, "topic {t}"),
        }
    }
}

/// A carrier of packets, each delivered whole or not at all.
pub trait Transport {
    /// The next packet into `buf`, waiting at most `timeout`: its length and its sender, or
    /// `None` when nothing came. Only a broken transport is an error.
    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> Result<Option<(usize, Peer)>, Error>;
    /// Sends one packet to `to`, or to the transport's own peer when `None`. Sending is best
    /// effort, as UDP is: a lost packet is the protocol's to handle.
    fn send(&mut self, bytes: &[u8], to: Option<&Peer>);
    /// Where it talks, in words.
    fn describe(&self) -> String;
}

fn quiet(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        ErrorKind::WouldBlock
            | ErrorKind::TimedOut
            | ErrorKind::Interrupted
            // ICMP "port unreachable" for an earlier send: nobody listening yet.
            | ErrorKind::ConnectionRefused
            | ErrorKind::ConnectionReset
    )
}

/// A UDP socket; connected (the robot side) or not (the brain side, answering each sender).
pub struct Udp {
    socket: UdpSocket,
    peer: Option<SocketAddr>,
}

impl Udp {
    /// A bound socket that answers whoever sends (the brain side).
    pub fn listen(socket: UdpSocket) -> Self {
        Self { socket, peer: None }
    }

    /// A socket connected to `peer` (the robot side).
    pub fn connected(socket: UdpSocket) -> Result<Self, Error> {
        let peer = socket
            .peer_addr()
            .map_err(|e| Error::Other(format!("the socket has no peer: {e}")))?;
        Ok(Self {
            socket,
            peer: Some(peer),
        })
    }
}

impl Transport for Udp {
    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> Result<Option<(usize, Peer)>, Error> {
        let _ = self
            .socket
            .set_read_timeout(Some(timeout.max(Duration::from_micros(100))));
        match self.socket.recv_from(buf) {
            Ok((n, from)) => Ok(Some((n, Peer::Udp(from)))),
            Err(e) if quiet(&e) => {
                if e.kind() == ErrorKind::ConnectionRefused {
                    // Returned at once: wait a little so a retry loop does not spin.
                    std::thread::sleep(timeout.min(Duration::from_millis(5)));
                }
                Ok(None)
            }
            Err(e) => Err(Error::Other(format!("receiving on the UDP socket: {e}"))),
        }
    }

    fn send(&mut self, bytes: &[u8], to: Option<&Peer>) {
        let _ = match (to, self.peer) {
            (Some(Peer::Udp(a)), _) => self.socket.send_to(bytes, a),
            (_, Some(_)) => self.socket.send(bytes),
            _ => return,
        };
    }

    fn describe(&self) -> String {
        match (self.peer, self.socket.local_addr()) {
            (Some(p), _) => p.to_string(),
            (None, Ok(a)) => a.to_string(),
            (None, Err(_)) => "a UDP socket".into(),
        }
    }
}
