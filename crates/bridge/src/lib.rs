//! somalab's brains and bodies across a network (docs/protocol.md): the UDP wire protocol, the
//! brain server that answers each sensor packet with a motor packet, and the robot side that
//! puts any simulated body of the catalog behind the same protocol, with its watchdog.
//!
//! Module graph: `crc32` ← `protocol` ← `server`, `robot`; `anomaly` counts what goes wrong;
//! `transport` carries packets (UDP, or ROS 2 topics with the `ros2` feature). The server's
//! state machine knows no transport and is tested without one.

pub mod anomaly;
pub mod crc32;
pub mod protocol;
pub mod robot;
#[cfg(feature = "ros2")]
pub mod ros2;
pub mod server;
pub mod session;
pub mod transport;

pub use protocol::{decode, encode, DecodeError, Header, Hello, Kind, Packet, Payload};
pub use robot::{run_robot, Pace, RobotOutcome};
pub use server::{serve, Ending, ServeOutcome, Server};
pub use transport::{Peer, Transport, Udp};
