//! The rapier3d-f64 backend: a reduced-coordinate multibody (exact joints, energy-conserving
//! spherical pendulum; physics-engines.md §2). Links carry explicit mass properties and no
//! colliders, so the tree has no self-contacts.

use rapier3d_f64::prelude::*;

use super::{ChainSpec, JointSpec, LinkId, Physics};
use crate::vec3::V3;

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
}

impl RapierChain {
    /// Builds the tree; returns an error text if rapier refuses a joint.
    pub fn build(spec: &ChainSpec) -> Result<Self, String> {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -spec.gravity);
        world.integration_parameters.dt = spec.dt;
        let base = world.insert_body(RigidBodyBuilder::fixed().build());
        let mut bodies = vec![base];
        let mut joints = vec![None];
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
        }
        let mut chain = Self {
            world,
            bodies,
            joints,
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
                let Some(jh) = self.joints[i + 1] else { continue };
                let Some((_, id)) = self.world.multibody_joints.get(jh) else { continue };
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
                Some(l) => (l.joint().coords()[3], mb.joint_velocity(l)[0]),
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
