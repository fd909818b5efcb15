//! ROS 2 as a transport (feature `ros2`, docs/protocol.md §9): each packet of the protocol
//! rides one `std_msgs/UInt8MultiArray` message, on the topic `NAMESPACE/to_brain` from the
//! robot and `NAMESPACE/to_robot` from the brain, through DDS (RustDDS, via `ros2-client`; no
//! ROS installation needed). Rules, sessions, the watchdog and lock-step are the protocol's,
//! so a served run over ROS 2 is the same as over UDP.

use std::time::{Duration, Instant};

use ros2_client::rustdds::policy::{Durability, History, Reliability};
use ros2_client::rustdds::{self, QosPolicies, QosPolicyBuilder};
use ros2_client::{
    Context, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher, Subscription,
};
use serde::{Deserialize, Serialize};
use somalab_core::Error;

use crate::transport::{Peer, Transport};

/// `std_msgs/MultiArrayDimension`.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct MultiArrayDimension {
    label: String,
    size: u32,
    stride: u32,
}

/// `std_msgs/MultiArrayLayout`.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct MultiArrayLayout {
    dim: Vec<MultiArrayDimension>,
    data_offset: u32,
}

/// `std_msgs/UInt8MultiArray`: one protocol packet in `data`.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct UInt8MultiArray {
    layout: MultiArrayLayout,
    data: Vec<u8>,
}

impl ros2_client::Message for UInt8MultiArray {}

/// Which end of the topic pair this is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// `somalab serve`: reads `to_brain`, writes `to_robot`.
    Brain,
    /// The robot: reads `to_robot`, writes `to_brain`.
    Robot,
}

/// A pair of ROS 2 topics under one namespace.
pub struct Ros2 {
    // The node owns the DDS entities; it lives as long as the transport.
    _node: Node,
    publisher: Publisher<UInt8MultiArray>,
    subscription: Subscription<UInt8MultiArray>,
    incoming: String,
    outgoing: String,
}

fn qos() -> QosPolicies {
    // Reliable with some depth, so a burst (an answer and a retry) is not cut to one.
    QosPolicyBuilder::new()
        .durability(Durability::Volatile)
        .reliability(Reliability::Reliable {
            max_blocking_time: rustdds::Duration::from_millis(100),
        })
        .history(History::KeepLast { depth: 64 })
        .build()
}

fn ros_error(what: &str, e: impl std::fmt::Debug) -> Error {
    Error::Other(format!("ROS 2: {what}: {e:?}"))
}

impl Ros2 {
    /// Joins the topics `NAMESPACE/to_brain` and `NAMESPACE/to_robot` (DDS domain
    /// `ROS_DOMAIN_ID`, else 0) as `side`.
    pub fn new(namespace: &str, side: Side) -> Result<Self, Error> {
        let bad = |e: ros2_client::names::NameError| Error::BadValue {
            key: "--ros2".into(),
            value: format!("\"{namespace}\""),
            expected: format!(
                "a ROS 2 namespace such as /somalab (letters, digits, _ and /): {e:?}"
            ),
        };
        let domain = std::env::var("ROS_DOMAIN_ID")
            .ok()
            .and_then(|d| d.parse().ok())
            .unwrap_or(0u16);
        let context = Context::with_options(ros2_client::ContextOptions::new().domain_id(domain))
            .map_err(|e| ros_error("cannot start DDS", e))?;
        let base = match side {
            Side::Brain => "somalab_serve",
            Side::Robot => "somalab_robot",
        };
        let mut node = context
            .new_node(
                NodeName::new(namespace, base).map_err(bad)?,
                NodeOptions::new(),
            )
            .map_err(|e| ros_error("cannot create the node", e))?;
        let (incoming, outgoing) = match side {
            Side::Brain => ("to_brain", "to_robot"),
            Side::Robot => ("to_robot", "to_brain"),
        };
        let kind = MessageTypeName::new("std_msgs", "UInt8MultiArray");
        let topic = |node: &mut Node, name: &str| {
            node.create_topic(
                &Name::new(namespace, name).map_err(bad)?,
                kind.clone(),
                &qos(),
            )
            .map_err(|e| ros_error("cannot create the topic", e))
        };
        let t_in = topic(&mut node, incoming)?;
        let t_out = topic(&mut node, outgoing)?;
        let subscription = node
            .create_subscription::<UInt8MultiArray>(&t_in, Some(qos()))
            .map_err(|e| ros_error("cannot subscribe", e))?;
        let publisher = node
            .create_publisher::<UInt8MultiArray>(&t_out, Some(qos()))
            .map_err(|e| ros_error("cannot publish", e))?;
        let full = |name: &str| format!("{}/{name}", namespace.trim_end_matches('/'));
        Ok(Self {
            _node: node,
            publisher,
            subscription,
            incoming: full(incoming),
            outgoing: full(outgoing),
        })
    }
}

impl Transport for Ros2 {
    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> Result<Option<(usize, Peer)>, Error> {
        let deadline = Instant::now() + timeout;
        loop {
            match self.subscription.take() {
                Ok(Some((m, _))) => {
                    // Longer than any packet: it cannot be one, and decoding will say so.
                    let n = m.data.len().min(buf.len());
                    buf[..n].copy_from_slice(&m.data[..n]);
                    return Ok(Some((n, Peer::Topic(self.incoming.clone()))));
                }
                Ok(None) => {}
                // A message that does not deserialize is a malformed packet: skip it.
                Err(_) => continue,
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(None);
            }
            std::thread::sleep((deadline - now).min(Duration::from_micros(200)));
        }
    }

    fn send(&mut self, bytes: &[u8], _to: Option<&Peer>) {
        let m = UInt8MultiArray {
            layout: MultiArrayLayout {
                dim: Vec::new(),
                data_offset: 0,
            },
            data: bytes.to_vec(),
        };
        let _ = self.publisher.publish(m);
    }

    fn describe(&self) -> String {
        format!("ROS 2 topics {} and {}", self.incoming, self.outgoing)
    }
}
