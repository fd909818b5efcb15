//! The vocabulary of the sensorimotor loop (docs/architecture.md).
//!
//! A [`Body`] produces sensor values, a [`Brain`] turns them into motor values while it learns,
//! the [`Experiment`] loop ticks both at the control rate, fires scheduled [`Event`]s and keeps a
//! [`Recording`]. Everything here is engine- and algorithm-free: a brain written against these
//! traits runs unchanged on a real robot that implements [`Body`].

pub mod body;
pub mod brain;
pub mod channel;
pub mod error;
pub mod experiment;
pub mod inspect;
pub mod limits;
pub mod metrics;
pub mod observer;
pub mod param;
pub mod record;
pub mod recorder;
pub mod rng;
pub mod scene;
pub mod schedule;
pub mod sink;
pub mod snapshot;
pub mod spool;
pub mod suggest;

pub use body::Body;
pub use brain::Brain;
pub use channel::Channel;
pub use error::{Error, SimFailure};
pub use experiment::{Experiment, Live, RunOutcome};
pub use inspect::{Inspect, Inspection};
pub use metrics::Metrics;
pub use observer::{Observer, OnProgress, Quiet, Tick};
pub use param::{Kind, ParamSpec, Params, Registry, Value};
pub use record::Recording;
pub use recorder::Recorder;
pub use rng::{Rng, RNG_ALGORITHM};
pub use scene::{Role, Scene, Shape};
pub use schedule::{Action, Event, Schedule, Target};
pub use sink::{Cell, MemorySink, NullSink, Sink, Table};
pub use snapshot::Snapshot;
pub use spool::Spool;
