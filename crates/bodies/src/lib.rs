//! Simulated bodies for somalab: a muscle-tendon arm modelled on the Myorobotics arm of Der &
//! Martius 2017 with attachable objects, and the damped servo-oscillators of docs/model/dep.md §9 as a fast
//! reference plant. The physics engine (rapier3d-f64) is hidden in [`backend`]; actuator and
//! sensor physics ([`tendon`]) are engine-neutral.

pub(crate) mod backend;
pub mod camera;
pub mod dev_arm;
pub mod kinematic_arm;
pub mod kinematics;
pub mod mass_spring;
pub mod mjcf;
pub mod muscle_arm;
pub mod nnls;
pub mod oscillators;
pub mod peg_contact;
pub mod planar_dynamics;
pub mod pulse_arm;
pub mod soft_arm;
pub mod tendon;
