//! Self-organizing maps (Barreto, Araújo & Ritter 2003, §2; implemented as
//! docs/model/som.md §0–§2.1 and §6): lattices, neighbourhood kernels, schedules, the online
//! Kohonen map with MiniSom-exact conventions, VQTAM associative recall, neural gas and TRN,
//! the ITM, local linear maps, the PSOM, error-driven (Arras) annealing, and the map-quality
//! metrics.
//!
//! Conventions (docs/model/som.md §0): node `i = a·cols + b` (MiniSom's C order); winner search by squared
//! Euclidean distance with ties to the lowest index; time is external (`update(x, t, t_max)`).

pub mod arras;
pub mod gas;
pub mod itm;
pub mod lattice;
pub mod llm;
pub mod map;
pub mod metrics;
pub mod minisom;
pub mod neighborhood;
pub mod psom;
pub mod pulses;
pub mod reach_brain;
pub mod schedule;
pub mod vqtam;

pub use lattice::{Lattice, Topology};
pub use map::{Som, SomConfig};
pub use neighborhood::Neighborhood;
pub use reach_brain::LlmReachBrain;
pub use schedule::Schedule;
