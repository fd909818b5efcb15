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

/// Chains the backends' tests share, so each engine is checked on the same bodies.
#[cfg(test)]
pub(crate) mod fixtures {
    use super::{ChainSpec, JointSpec, LinkSpec, Physics};

    /// The period of the [`pendulum`] in `p` at 1 ms steps after a 5 ms push of 2 N along x
    /// (0.02 m/s: an amplitude of 3.5 mm, 0.012 rad), from its upward zero crossings, each
    /// interpolated linearly, over 20 s.
    pub fn pendulum_period(p: &mut dyn Physics) -> f64 {
        let mut crossings = Vec::new();
        let mut prev = 0.0;
        for k in 0..20_000 {
            p.clear_forces();
            if k < 5 {
                let at = p.point_world(1, [0.0; 3]);
                p.add_force(1, at, [2.0, 0.0, 0.0]);
            }
            p.step();
            let x = p.point_world(1, [0.0; 3])[0];
            if k > 10 && prev < 0.0 && x >= 0.0 {
                crossings.push((k as f64 - x / (x - prev)) * 0.001);
            }
            prev = x;
        }
        (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64
    }

    /// The [`slider`] of mass `m` on our own spring of rate `k` in `p`, under gravity: checks
    /// that its coordinate is its height, and returns the period of its ringing about the sag
    /// k s = −m g (the joint coordinate is signed along the axis), for comparison with 2π √(m/k).
    pub fn slider_period(p: &mut dyn Physics, m: f64, k: f64) -> f64 {
        let sag = -m * 9.81 / k;
        let (mut ups, mut prev) = (Vec::new(), 0.0);
        for step in 0..5000 {
            let (s, _) = p.joint_state(1);
            let z = p.point_world(1, [0.0; 3])[2];
            assert!((s - z).abs() < 1e-9, "coordinate {s} vs position {z}");
            p.clear_forces();
            p.add_force(1, [0.0, 0.0, z], [0.0, 0.0, -k * s]);
            p.step();
            if step > 0 && prev < sag && s >= sag {
                ups.push(step as f64 * 0.001);
            }
            prev = s;
        }
        (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64
    }

    /// A 0.5 kg bob (a 2 cm ball's inertia) on a 0.3 m spherical joint below the fixed base,
    /// undamped.
    pub fn pendulum(dt: f64) -> ChainSpec {
        let r = 0.02f64;
        ChainSpec {
            links: vec![LinkSpec {
                parent: 0,
                joint: JointSpec::Spherical,
                anchor_parent: [0.0; 3],
                anchor_child: [0.0, 0.0, 0.3],
                mass: 0.5,
                com: [0.0; 3],
                inertia: [0.4 * 0.5 * r * r; 3],
                damping: 0.0,
                initial_angle: 0.0,
            }],
            dt,
            gravity: 9.81,
            solver_iterations: 4,
        }
    }

    /// A point-like mass `m` sliding along z from the base, undamped, at 1 ms steps.
    pub fn slider(m: f64) -> ChainSpec {
        ChainSpec {
            links: vec![LinkSpec {
                parent: 0,
                joint: JointSpec::Prismatic {
                    axis: [0.0, 0.0, 1.0],
                },
                anchor_parent: [0.0; 3],
                anchor_child: [0.0; 3],
                mass: m,
                com: [0.0; 3],
                inertia: [1e-6; 3],
                damping: 0.0,
                initial_angle: 0.0,
            }],
            dt: 0.001,
            gravity: 9.81,
            solver_iterations: 4,
        }
    }
}
