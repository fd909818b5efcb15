//! Learning rules for self-organizing sensorimotor control, as pure maths over `&[f64]`.
//!
//! No rule here knows of a physics engine: each implements [`somalab_core::Brain`], so the same
//! code drives a simulated body or a real robot.

pub mod dep;
pub mod develop;
pub mod plan;
pub mod reservoir;
pub mod som;

pub use dep::{Dep, DepConfig};
