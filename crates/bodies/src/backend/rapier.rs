//! The rapier3d-f64 backend: a reduced-coordinate multibody (exact joints, energy-conserving
//! spherical pendulum: the test below checks its energy). Links carry explicit mass properties and no
//! colliders, so the tree has no self-contacts.

use rapier3d_f64::prelude::*;

use super::V3;
use super::{ChainSpec, JointSpec, LinkId, Physics};

fn v(a: V3) -> Vector {
    Vector::new(a[0], a[1], a[2])
}

fn a(x: Vector) -> V3 {
    [x.x, x.y, x.z]
}

/// A multibody tree in a rapier world.
pub struct RapierChain {
    world: PhysicsWorld,
    /// Rigid body of each link (index 0: the fixed base).
    bodies: Vec<RigidBodyHandle>,
    /// Joint handle of each moving link (index 0 unused).
    joints: Vec<Option<MultibodyJointHandle>>,
    /// Whether each link's joint slides (its coordinate is a translation).
    prismatic: Vec<bool>,
}

impl RapierChain {
    /// Builds the tree; returns an error text if rapier refuses a joint.
    pub fn build(spec: &ChainSpec) -> Result<Self, String> {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -spec.gravity);
        world.integration_parameters.dt = spec.dt;
        world.integration_parameters.num_solver_iterations = spec.solver_iterations.max(1);
        let base = world.insert_body(RigidBodyBuilder::fixed().build());
        let mut bodies = vec![base];
        let mut joints = vec![None];
        let mut prismatic = vec![false];
        for (i, l) in spec.links.iter().enumerate() {
            let mprops = MassProperties::new(v(l.com), l.mass, v(l.inertia));
            let rb = RigidBodyBuilder::dynamic()
                .additional_mass_properties(mprops)
                .can_sleep(false)
                .build();
            let h = world.insert_body(rb);
            let parent = *bodies
                .get(l.parent)
                .ok_or_else(|| format!("link {} names missing parent {}", i + 1, l.parent))?;
            let joint: GenericJoint = match &l.joint {
                JointSpec::Revolute { axis, limits } => {
                    let mut b = RevoluteJointBuilder::new(v(*axis))
                        .local_anchor1(v(l.anchor_parent))
                        .local_anchor2(v(l.anchor_child));
                    if let Some(lim) = limits {
                        b = b.limits(*lim);
                    }
                    b.build().into()
                }
                JointSpec::Prismatic { axis } => PrismaticJointBuilder::new(v(*axis))
                    .local_anchor1(v(l.anchor_parent))
                    .local_anchor2(v(l.anchor_child))
                    .build()
                    .into(),
                JointSpec::Spherical => SphericalJointBuilder::new()
                    .local_anchor1(v(l.anchor_parent))
                    .local_anchor2(v(l.anchor_child))
                    .build()
                    .into(),
            };
            let jh = world
                .multibody_joints
                .insert(parent, h, joint, true)
                .ok_or_else(|| format!("rapier refused the joint of link {}", i + 1))?;
            bodies.push(h);
            joints.push(Some(jh));
            prismatic.push(matches!(l.joint, JointSpec::Prismatic { .. }));
        }
        let mut chain = Self {
            world,
            bodies,
            joints,
            prismatic,
        };
        // A zero-length step lets the root collapse to 0 DOF before damping is set (gotcha 2).
        chain.world.integration_parameters.dt = 0.0;
        chain.world.step();
        chain.world.integration_parameters.dt = spec.dt;
        chain.configure(spec);
        Ok(chain)
    }

    fn configure(&mut self, spec: &ChainSpec) {
        let Some(first) = self.joints.get(1).copied().flatten() else {
            return;
        };
        let mut disp = Vec::new();
        let mut damping = Vec::new();
        if let Some((mb, _)) = self.world.multibody_joints.get(first) {
            let n = mb.ndofs();
            disp = vec![0.0; n];
            damping = vec![0.0; n];
            for (i, l) in spec.links.iter().enumerate() {
                let Some(jh) = self.joints[i + 1] else {
                    continue;
                };
                let Some((_, id)) = self.world.multibody_joints.get(jh) else {
                    continue;
                };
                let Some(link) = mb.link(id) else { continue };
                let start = link.assembly_id();
                let ndofs = link.joint().ndofs();
                for k in 0..ndofs {
                    damping[start + k] = l.damping;
                }
                if matches!(l.joint, JointSpec::Revolute { .. }) {
                    disp[start] = l.initial_angle;
                }
            }
        }
        if let Some((mb, _)) = self.world.multibody_joints.get_mut(first) {
            for (d, x) in mb.damping_mut().iter_mut().zip(&damping) {
                *d = *x;
            }
            mb.apply_displacements(&disp);
            mb.forward_kinematics(&self.world.bodies, false);
            mb.update_rigid_bodies(&mut self.world.bodies, true);
        }
    }

    fn rb(&self, link: LinkId) -> Option<&RigidBody> {
        self.world.bodies.get(*self.bodies.get(link)?)
    }
}

impl Physics for RapierChain {
    fn point_world(&self, link: LinkId, local: V3) -> V3 {
        match self.rb(link) {
            Some(rb) => a(rb.position().transform_point(v(local))),
            None => [f64::NAN; 3],
        }
    }

    fn point_velocity(&self, link: LinkId, local: V3) -> V3 {
        match self.rb(link) {
            Some(rb) => a(rb.velocity_at_point(rb.position().transform_point(v(local)))),
            None => [f64::NAN; 3],
        }
    }

    fn add_force(&mut self, link: LinkId, point: V3, force: V3) {
        if link == 0 {
            return;
        }
        if let Some(h) = self.bodies.get(link) {
            if let Some(rb) = self.world.bodies.get_mut(*h) {
                rb.add_force_at_point(v(force), v(point), false);
            }
        }
    }

    fn add_torque(&mut self, link: LinkId, torque: V3) {
        if link == 0 {
            return;
        }
        if let Some(h) = self.bodies.get(link) {
            if let Some(rb) = self.world.bodies.get_mut(*h) {
                rb.add_torque(v(torque), false);
            }
        }
    }

    fn angular_velocity(&self, link: LinkId) -> V3 {
        match self.rb(link) {
            Some(rb) => a(rb.angvel()),
            None => [f64::NAN; 3],
        }
    }

    fn clear_forces(&mut self) {
        for h in &self.bodies[1..] {
            if let Some(rb) = self.world.bodies.get_mut(*h) {
                rb.reset_forces(false);
                rb.reset_torques(false);
            }
        }
    }

    fn step(&mut self) {
        self.world.step();
    }

    fn joint_state(&self, link: LinkId) -> (f64, f64) {
        let Some(Some(jh)) = self.joints.get(link) else {
            return (f64::NAN, f64::NAN);
        };
        match self.world.multibody_joints.get(*jh) {
            Some((mb, id)) => match mb.link(id) {
                // Joint coordinates are [translations; rotations] of the joint frame, whose
                // first axis is the free one.
                Some(l) => {
                    let k = if self.prismatic[link] { 0 } else { 3 };
                    (l.joint().coords()[k], mb.joint_velocity(l)[0])
                }
                None => (f64::NAN, f64::NAN),
            },
            None => (f64::NAN, f64::NAN),
        }
    }

    fn state(&self, out: &mut Vec<f64>) {
        out.clear();
        for h in &self.bodies[1..] {
            if let Some(rb) = self.world.bodies.get(*h) {
                out.extend(a(rb.translation()));
                out.extend(a(rb.linvel()));
                out.extend(a(rb.angvel()));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shared pendulum ([`super::super::fixtures::pendulum`]) in rapier.
    fn pendulum(dt: f64) -> RapierChain {
        RapierChain::build(&super::super::fixtures::pendulum(dt)).unwrap()
    }

    fn energy(p: &RapierChain) -> f64 {
        let x = p.point_world(1, [0.0; 3]);
        let v = p.point_velocity(1, [0.0; 3]);
        let w = p.rb(1).unwrap().angvel();
        let i = 0.4 * 0.5 * 0.02f64.powi(2);
        0.5 * 0.5 * nalgebra::Vector3::from(v).norm_squared()
            + 0.5 * i * w.dot(w)
            + 0.5 * 9.81 * x[2]
    }

    #[test]
    fn small_angle_period_within_one_percent() {
        let mut p = pendulum(0.001);
        let measured = super::super::fixtures::pendulum_period(&mut p);
        let ideal = 2.0 * std::f64::consts::PI * (0.3f64 / 9.81).sqrt();
        assert!(
            (measured / ideal - 1.0).abs() < 0.01,
            "{measured} vs {ideal}"
        );
    }

    #[test]
    fn undamped_energy_bounded_over_60_s() {
        let mut p = pendulum(0.001);
        // A 0.1 s sideways-and-forward push starts a 3-D swing of about 0.3 rad.
        for k in 0..60_000 {
            p.clear_forces();
            if k < 100 {
                let at = p.point_world(1, [0.0; 3]);
                p.add_force(1, at, [4.0, 2.0, 0.0]);
            }
            p.step();
            if k == 1000 {
                break;
            }
        }
        let e0 = energy(&p);
        let swing = e0 - energy_at_rest();
        let mut worst: f64 = 0.0;
        for _ in 0..59_000 {
            p.step();
            worst = worst.max((energy(&p) - e0).abs());
        }
        // Rapier's multibody integrator keeps a pendulum's energy to a bounded wobble (0.25 % at
        // 1 ms when the backend was chosen); allow 1 % of the swing.
        assert!(worst < 0.01 * swing, "worst {worst} of swing {swing}");
    }

    #[test]
    fn prismatic_slider_on_a_spring_sags_and_rings_as_a_mass_spring() {
        // 0.4 kg sliding along z under gravity on our own 40 N/m spring: it settles where
        // k s = −m g (the joint coordinate is signed along the axis) and rings at √(k/m).
        let (m, k) = (0.4, 40.0);
        let mut p = RapierChain::build(&super::super::fixtures::slider(m)).unwrap();
        let period = super::super::fixtures::slider_period(&mut p, m, k);
        let ideal = std::f64::consts::TAU * (m / k).sqrt();
        assert!((period / ideal - 1.0).abs() < 0.01, "{period} vs {ideal}");
    }

    fn energy_at_rest() -> f64 {
        0.5 * 9.81 * -0.3
    }
}
