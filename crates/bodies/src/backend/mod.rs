//! The physics backend behind a small, point-based interface (docs/model/muscle-arm.md §1.4 says why bodies keep to it). Bodies
//! describe a kinematic tree in engine-neutral terms ([`ChainSpec`]); a backend builds it, moves
//! it, and applies forces at points. Engine types never leave this module.

#[cfg(feature = "mujoco")]
pub(crate) mod mujoco;
pub(crate) mod rapier;
pub(crate) mod table;

use somalab_core::Error;

/// A point or vector in metres (or m/s, N …), world or link frame as the caller states: the
/// plain array the engine-neutral interface passes; arithmetic on it uses nalgebra.
pub type V3 = [f64; 3];

/// Index of a link in a [`ChainSpec`]; link 0 is the fixed base.
pub type LinkId = usize;

/// A joint between a link and its parent.
#[derive(Debug, Clone, PartialEq)]
pub enum JointSpec {
    /// One rotational DOF about `axis` (unit, in both link frames, right-hand positive).
    Revolute {
        /// Rotation axis.
        axis: V3,
        /// Angle limits `[lo, hi]` in rad.
        limits: Option<[f64; 2]>,
    },
    /// Three rotational DOFs (no limits; angles are not read from it).
    Spherical,
    /// One translational DOF along `axis` (unit, in both link frames); stops are left to the
    /// body, which applies its own contact forces.
    Prismatic {
        /// Sliding axis.
        axis: V3,
    },
}

/// One moving link.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkSpec {
    /// Parent link.
    pub parent: LinkId,
    /// Joint to the parent.
    pub joint: JointSpec,
    /// Joint anchor in the parent's frame.
    pub anchor_parent: V3,
    /// Joint anchor in this link's frame.
    pub anchor_child: V3,
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in this link's frame.
    pub com: V3,
    /// Principal inertia about the centre of mass (link axes), kg·m².
    pub inertia: V3,
    /// Viscous damping on each joint DOF, N·m·s/rad.
    pub damping: f64,
    /// Initial joint angle (revolute only), rad.
    pub initial_angle: f64,
}

/// A kinematic tree hanging from a fixed base at the world origin.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainSpec {
    /// Moving links; `links[i]` is link `i + 1`.
    pub links: Vec<LinkSpec>,
    /// Physics time step, s.
    pub dt: f64,
    /// Gravity along −Z, m/s².
    pub gravity: f64,
    /// Constraint-solver iterations per physics step (rapier's default 4; each one rebuilds
    /// the multibody's mass matrix, the step's main cost).
    pub solver_iterations: usize,
}

/// Builds `spec` in the engine named `backend` (`rapier`, or `mujoco` in a build with the
/// `mujoco` feature).
pub fn build(spec: &ChainSpec, backend: &str) -> Result<Box<dyn Physics>, Error> {
    let built: Result<Box<dyn Physics>, String> = match backend {
        "rapier" => rapier::RapierChain::build(spec).map(|c| Box::new(c) as Box<dyn Physics>),
        #[cfg(feature = "mujoco")]
        "mujoco" => mujoco::MujocoChain::build(spec).map(|c| Box::new(c) as Box<dyn Physics>),
        #[cfg(not(feature = "mujoco"))]
        "mujoco" => {
            return Err(Error::Unsupported {
                what: "body.backend = \"mujoco\"".into(),
                reason: "this build has no MuJoCo backend: run scripts/setup-mujoco.sh, then \
                         build with --features mujoco (docs/mujoco.md)"
                    .into(),
            })
        }
        other => {
            return Err(Error::BadValue {
                key: "body.backend".into(),
                value: format!("\"{other}\""),
                expected: "\"rapier\" or \"mujoco\"".into(),
            })
        }
    };
    built.map_err(|reason| Error::Numerical {
        what: format!("building the links and joints in {backend}"),
        reason,
    })
}

/// What a body needs from a physics engine.
pub trait Physics: Send {
    /// World position of a point given in a link's frame.
    fn point_world(&self, link: LinkId, local: V3) -> V3;
    /// World velocity of a point given in a link's frame.
    fn point_velocity(&self, link: LinkId, local: V3) -> V3;
    /// Adds a world-frame force at a world point for the next step (ignored on the base).
    fn add_force(&mut self, link: LinkId, point: V3, force: V3);
    /// Adds a world-frame torque to a link for the next step (ignored on the base).
    fn add_torque(&mut self, link: LinkId, torque: V3);
    /// World angular velocity of a link.
    fn angular_velocity(&self, link: LinkId) -> V3;
    /// Clears the forces added so far.
    fn clear_forces(&mut self);
    /// One physics step of the spec's `dt`.
    fn step(&mut self);
    /// Coordinate and rate of a revolute (angle) or prismatic (displacement) link's joint.
    fn joint_state(&self, link: LinkId) -> (f64, f64);
    /// Every generalized coordinate and velocity, for state hashes and failure checks.
    fn state(&self, out: &mut Vec<f64>);
}
