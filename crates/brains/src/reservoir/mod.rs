//! Physical reservoir computing (Eder, Hisch & Hauser 2018; docs/model/reservoir.md §1–§3, §7): the body's
//! sensors, linearly combined, are fed back as its commands. Targets ([`trajectory`]), the
//! Cartesian → pressure mapping ([`mapping`]), and the readouts ([`readout`]: SVD
//! pseudoinverse, reservoirpy-style ridge, RLS and NLMS). Nothing here knows the body: a readout
//! maps any sensor vector to a 2-D output.

pub mod brain;
pub mod mapping;
pub mod readout;
pub mod trajectory;

pub use brain::{Pattern, ReadoutBrain, ReadoutBrainConfig, ReadoutMode};
pub use mapping::{CommandMap, MapKind};
pub use readout::{Diagnostics, Nlms, Readout, ReadoutFit, Rls, Scaler};
pub use trajectory::Trajectory;
