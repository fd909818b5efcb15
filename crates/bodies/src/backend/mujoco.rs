//! The MuJoCo backend (cargo feature `mujoco`): the same kinematic tree as [`super::rapier`],
//! written as an MJCF model and stepped by MuJoCo 3.3.5 through the `mujoco-rs` bindings. Links
//! carry explicit mass properties and no geoms, so there are no contacts; every force a body
//! applies goes through `mj_applyFT` into `qfrc_applied`. The integrator is MuJoCo's
//! semi-implicit Euler (joint damping implicit), at the chain's time step. A step is
//! `mj_step2` (forces, integration) then `mj_step1` (kinematics and velocities of the new
//! state), so that what a body reads between steps is the state the next step starts from:
//! `mj_step` alone leaves the positions one step behind the coordinates.

use std::ffi::CString;
use std::fmt::Write as _;

use mujoco_rs::mujoco_c::{
    mjData, mjModel, mj_applyFT, mj_deleteData, mj_makeData, mj_name2id, mj_objectVelocity,
    mj_step1, mj_step2,
};
use mujoco_rs::wrappers::mj_model::MjModel;

use super::V3;
use super::{ChainSpec, JointSpec, LinkId, Physics};

/// MuJoCo's object types used here (mjtObj).
const OBJ_BODY: i32 = 1;
const OBJ_JOINT: i32 = 3;

/// The MuJoCo version the bindings were generated for; the library loaded must be this one.
pub const MUJOCO_VERSION: &str = "3.3.5";

/// A kinematic tree in MuJoCo.
pub struct MujocoChain {
    model: MjModel,
    data: *mut mjData,
    /// MuJoCo body id of each link (index 0: the world).
    body: Vec<i32>,
    /// `(qpos address, dof address, slides)` of each link's joint (index 0 unused).
    joint: Vec<(usize, usize, bool)>,
}

// SAFETY: the data is owned by this value alone and only touched through `&self`/`&mut self`.
unsafe impl Send for MujocoChain {}

impl Drop for MujocoChain {
    fn drop(&mut self) {
        // SAFETY: `data` came from `mj_makeData` and is freed once, here.
        unsafe { mj_deleteData(self.data) };
    }
}

fn num3(v: V3) -> String {
    format!("{:e} {:e} {:e}", v[0], v[1], v[2])
}

/// The MJCF text of `spec`: link `i` is body `l{i}` with joint `j{i}`, nested under its parent.
pub fn mjcf(spec: &ChainSpec) -> String {
    let mut xml = String::new();
    let _ = write!(
        xml,
        "<mujoco model=\"somalab-chain\">\n  <compiler angle=\"radian\"/>\n  \
         <option timestep=\"{:e}\" gravity=\"0 0 {:e}\" integrator=\"Euler\"/>\n  <worldbody>\n",
        spec.dt, -spec.gravity
    );
    fn children(spec: &ChainSpec, parent: LinkId, depth: usize, xml: &mut String) {
        for (i, l) in spec.links.iter().enumerate() {
            if l.parent != parent {
                continue;
            }
            let id = i + 1;
            let pad = "  ".repeat(depth + 2);
            let pos = [0, 1, 2].map(|k| l.anchor_parent[k] - l.anchor_child[k]);
            let _ = writeln!(xml, "{pad}<body name=\"l{id}\" pos=\"{}\">", num3(pos));
            let _ = writeln!(
                xml,
                "{pad}  <inertial pos=\"{}\" mass=\"{:e}\" diaginertia=\"{}\"/>",
                num3(l.com),
                l.mass,
                num3(l.inertia)
            );
            let joint = match &l.joint {
                JointSpec::Revolute { axis, limits } => {
                    let range = match limits {
                        // A stiffer limit than MuJoCo's default 20 ms, as rapier's are hard.
                        Some([lo, hi]) => format!(
                            " limited=\"true\" range=\"{lo:e} {hi:e}\" solreflimit=\"0.004 1\""
                        ),
                        None => " limited=\"false\"".into(),
                    };
                    format!("type=\"hinge\" axis=\"{}\"{range}", num3(*axis))
                }
                JointSpec::Spherical => "type=\"ball\" limited=\"false\"".into(),
                JointSpec::Prismatic { axis } => {
                    format!("type=\"slide\" axis=\"{}\" limited=\"false\"", num3(*axis))
                }
            };
            let _ = writeln!(
                xml,
                "{pad}  <joint name=\"j{id}\" {joint} pos=\"{}\" damping=\"{:e}\"/>",
                num3(l.anchor_child),
                l.damping
            );
            children(spec, id, depth + 1, xml);
            let _ = writeln!(xml, "{pad}</body>");
        }
    }
    children(spec, 0, 0, &mut xml);
    xml.push_str("  </worldbody>\n</mujoco>\n");
    xml
}

impl MujocoChain {
    /// Builds the tree; returns an error text if MuJoCo refuses the model or is another version.
    pub fn build(spec: &ChainSpec) -> Result<Self, String> {
        let found = mujoco_rs::get_mujoco_version();
        if found != MUJOCO_VERSION {
            return Err(format!(
                "the MuJoCo library loaded is {found}, the bindings are for {MUJOCO_VERSION}: \
                 point MUJOCO_DYNAMIC_LINK_DIR and LD_LIBRARY_PATH at MuJoCo {MUJOCO_VERSION} \
                 (scripts/setup-mujoco.sh)"
            ));
        }
        for (i, l) in spec.links.iter().enumerate() {
            if l.parent > i {
                return Err(format!("link {} names a later parent {}", i + 1, l.parent));
            }
        }
        let model = MjModel::from_xml_string(&mjcf(spec))
            .map_err(|e| format!("MuJoCo refused the chain: {e}"))?;
        let m: *const mjModel = model.ffi();
        // SAFETY: `m` is a valid model; the data is freed in Drop.
        let data = unsafe { mj_makeData(m) };
        if data.is_null() {
            return Err("MuJoCo could not allocate the simulation data".into());
        }
        let mut chain = Self {
            model,
            data,
            body: vec![0],
            joint: vec![(0, 0, false)],
        };
        for (i, l) in spec.links.iter().enumerate() {
            let id = i + 1;
            let body = chain.id(OBJ_BODY, &format!("l{id}"))?;
            let jnt = chain.id(OBJ_JOINT, &format!("j{id}"))? as usize;
            let mm = chain.m();
            // SAFETY: the joint id is in range, checked by the name lookup.
            let (qa, da) = unsafe {
                (
                    *mm.jnt_qposadr.add(jnt) as usize,
                    *mm.jnt_dofadr.add(jnt) as usize,
                )
            };
            chain.body.push(body);
            chain
                .joint
                .push((qa, da, matches!(l.joint, JointSpec::Prismatic { .. })));
            if matches!(l.joint, JointSpec::Revolute { .. }) {
                // SAFETY: the address is the joint's own coordinate.
                unsafe { *(*chain.data).qpos.add(qa) = l.initial_angle };
            }
        }
        // SAFETY: valid model and data.
        unsafe { mj_step1(chain.m(), chain.data) };
        Ok(chain)
    }

    fn m(&self) -> &mjModel {
        self.model.ffi()
    }

    fn d(&self) -> &mjData {
        // SAFETY: `data` is valid for the life of `self`.
        unsafe { &*self.data }
    }

    fn id(&self, kind: i32, name: &str) -> Result<i32, String> {
        let c = CString::new(name).map_err(|e| e.to_string())?;
        // SAFETY: valid model and a NUL-terminated name.
        let id = unsafe { mj_name2id(self.m(), kind, c.as_ptr()) };
        if id < 0 {
            return Err(format!("MuJoCo lost `{name}` from the generated model"));
        }
        Ok(id)
    }

    /// World position and rotation (row-major) of a link's frame.
    fn frame(&self, link: LinkId) -> Option<(V3, [f64; 9])> {
        let b = *self.body.get(link)? as usize;
        let d = self.d();
        // SAFETY: `b` is a body id of this model; xpos/xmat hold 3 and 9 values per body.
        unsafe {
            let p = std::slice::from_raw_parts(d.xpos.add(3 * b), 3);
            let r = std::slice::from_raw_parts(d.xmat.add(9 * b), 9);
            Some(([p[0], p[1], p[2]], r.try_into().ok()?))
        }
    }

    /// `[ω; v]` of a link at its centre of mass (world orientation), and that centre.
    fn velocity(&self, link: LinkId) -> Option<([f64; 6], V3)> {
        let b = *self.body.get(link)?;
        let mut res = [0.0; 6];
        let d = self.d();
        // SAFETY: valid model, data and body id; `res` holds 6 values. For a body, MuJoCo
        // reports the velocity at its centre of mass (`xipos`).
        let com = unsafe {
            mj_objectVelocity(self.m(), self.data, OBJ_BODY, b, res.as_mut_ptr(), 0);
            let c = std::slice::from_raw_parts(d.xipos.add(3 * b as usize), 3);
            [c[0], c[1], c[2]]
        };
        Some((res, com))
    }

    /// A force at a world point and a torque on `link`'s body, into qfrc_applied (mj_applyFT);
    /// the base (link 0) takes none.
    fn apply(&mut self, link: LinkId, point: V3, force: V3, torque: V3) {
        if link == 0 {
            return;
        }
        let Some(&b) = self.body.get(link) else {
            return;
        };
        // SAFETY: valid model, data and body id; qfrc_applied holds nv values.
        unsafe {
            mj_applyFT(
                self.m(),
                self.data,
                force.as_ptr(),
                torque.as_ptr(),
                point.as_ptr(),
                b,
                (*self.data).qfrc_applied,
            )
        };
    }
}

impl Physics for MujocoChain {
    fn point_world(&self, link: LinkId, local: V3) -> V3 {
        match self.frame(link) {
            Some((p, r)) => [0, 1, 2].map(|i| {
                p[i] + r[3 * i] * local[0] + r[3 * i + 1] * local[1] + r[3 * i + 2] * local[2]
            }),
            None => [f64::NAN; 3],
        }
    }

    fn point_velocity(&self, link: LinkId, local: V3) -> V3 {
        let Some((vel, com)) = self.velocity(link) else {
            return [f64::NAN; 3];
        };
        let p = self.point_world(link, local);
        let r = [p[0] - com[0], p[1] - com[1], p[2] - com[2]];
        let w = [vel[0], vel[1], vel[2]];
        [
            vel[3] + w[1] * r[2] - w[2] * r[1],
            vel[4] + w[2] * r[0] - w[0] * r[2],
            vel[5] + w[0] * r[1] - w[1] * r[0],
        ]
    }

    fn add_force(&mut self, link: LinkId, point: V3, force: V3) {
        self.apply(link, point, force, [0.0; 3]);
    }

    fn add_torque(&mut self, link: LinkId, torque: V3) {
        if link == 0 {
            return;
        }
        let point = self.point_world(link, [0.0; 3]);
        self.apply(link, point, [0.0; 3], torque);
    }

    fn angular_velocity(&self, link: LinkId) -> V3 {
        match self.velocity(link) {
            Some((v, _)) => [v[0], v[1], v[2]],
            None => [f64::NAN; 3],
        }
    }

    fn clear_forces(&mut self) {
        let nv = self.m().nv as usize;
        // SAFETY: qfrc_applied holds nv values.
        unsafe { std::slice::from_raw_parts_mut((*self.data).qfrc_applied, nv).fill(0.0) };
    }

    fn step(&mut self) {
        // SAFETY: valid model and data; step1 ran for the current state.
        unsafe {
            mj_step2(self.m(), self.data);
            mj_step1(self.m(), self.data);
        }
    }

    fn joint_state(&self, link: LinkId) -> (f64, f64) {
        match self.joint.get(link) {
            Some(&(qa, da, _)) if link > 0 => {
                let d = self.d();
                // SAFETY: the addresses are this joint's.
                unsafe { (*d.qpos.add(qa), *d.qvel.add(da)) }
            }
            _ => (f64::NAN, f64::NAN),
        }
    }

    fn state(&self, out: &mut Vec<f64>) {
        out.clear();
        let (nq, nv) = (self.m().nq as usize, self.m().nv as usize);
        let d = self.d();
        // SAFETY: qpos holds nq values, qvel nv.
        unsafe {
            out.extend_from_slice(std::slice::from_raw_parts(d.qpos, nq));
            out.extend_from_slice(std::slice::from_raw_parts(d.qvel, nv));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::rapier::RapierChain;
    use super::super::LinkSpec;
    use super::*;

    /// The rapier backend's test pendulum ([`super::super::fixtures::pendulum`]) at 1 ms.
    fn pendulum_spec() -> ChainSpec {
        super::super::fixtures::pendulum(0.001)
    }

    #[test]
    fn the_small_angle_period_is_the_pendulum_formula_within_one_percent() {
        let mut p = MujocoChain::build(&pendulum_spec()).unwrap();
        assert!((p.point_world(1, [0.0; 3])[2] + 0.3).abs() < 1e-12);
        let measured = super::super::fixtures::pendulum_period(&mut p);
        // The compound pendulum: T = 2π √(I_pivot / (m g L)), I_pivot = m L² + I_bob.
        let (m, l, i) = (0.5, 0.3f64, 0.4 * 0.5 * 0.02f64.powi(2));
        let ideal = std::f64::consts::TAU * ((m * l * l + i) / (m * 9.81 * l)).sqrt();
        assert!(
            (measured / ideal - 1.0).abs() < 0.01,
            "{measured} vs {ideal}"
        );
    }

    #[test]
    fn a_point_moves_at_the_velocity_its_joint_gives_it() {
        // A link spinning freely about y through the origin (no gravity, no damping): a point
        // at r from the axis moves at q̇ · r, along axis × r, and the link turns at q̇ about y.
        let spec = ChainSpec {
            links: vec![LinkSpec {
                parent: 0,
                joint: JointSpec::Revolute {
                    axis: [0.0, 1.0, 0.0],
                    limits: None,
                },
                anchor_parent: [0.0; 3],
                anchor_child: [0.0; 3],
                mass: 1.0,
                com: [0.0, 0.0, -0.15],
                inertia: [0.01, 0.01, 0.002],
                damping: 0.0,
                initial_angle: 0.6,
            }],
            dt: 0.001,
            gravity: 0.0,
            solver_iterations: 4,
        };
        let mut p = MujocoChain::build(&spec).unwrap();
        assert!((p.joint_state(1).0 - 0.6).abs() < 1e-15);
        for k in 0..200 {
            p.clear_forces();
            if k < 10 {
                p.add_torque(1, [0.0, 0.5, 0.0]);
            }
            p.step();
        }
        let (q, qd) = p.joint_state(1);
        assert!(qd > 0.1 && q > 0.6, "{q} {qd}");
        let local = [0.1, 0.03, -0.2];
        let at = p.point_world(1, local);
        let v = p.point_velocity(1, local);
        // ω × r with ω = q̇ ŷ and r = at (the axis passes through the origin).
        let expect = [qd * at[2], 0.0, -qd * at[0]];
        for k in 0..3 {
            assert!((v[k] - expect[k]).abs() < 1e-12 * qd, "{v:?} vs {expect:?}");
        }
        let w = p.angular_velocity(1);
        assert!((w[1] - qd).abs() < 1e-12 && w[0].abs() < 1e-12 && w[2].abs() < 1e-12);
        // The position read is the state's: the local point turned by q about y.
        let (c, s) = (q.cos(), q.sin());
        let turned = [0.1 * c - 0.2 * s, 0.03, -0.1 * s - 0.2 * c];
        for k in 0..3 {
            assert!((at[k] - turned[k]).abs() < 1e-12, "{at:?} vs {turned:?}");
        }
    }

    #[test]
    fn the_same_chain_in_rapier_and_mujoco_swings_alike() {
        // Two engines, one tree: a pushed pendulum's position after 2 s agrees to well under
        // its 1 cm swing (the integrators differ at O(dt)).
        let spec = pendulum_spec();
        let mut a = MujocoChain::build(&spec).unwrap();
        let mut b = RapierChain::build(&spec).unwrap();
        for k in 0..2000 {
            for p in [&mut a as &mut dyn Physics, &mut b] {
                p.clear_forces();
                if k < 20 {
                    let at = p.point_world(1, [0.0; 3]);
                    p.add_force(1, at, [1.0, 0.5, 0.0]);
                }
                p.step();
            }
        }
        let (pa, pb) = (a.point_world(1, [0.0; 3]), b.point_world(1, [0.0; 3]));
        let d = (0..3).map(|k| (pa[k] - pb[k]).powi(2)).sum::<f64>().sqrt();
        let swing = pa[0].hypot(pa[1]);
        assert!(swing > 1e-3, "{pa:?}");
        assert!(d < 0.02 * swing, "mujoco {pa:?}, rapier {pb:?}");
    }

    #[test]
    fn a_slider_on_our_spring_rings_as_a_mass_spring() {
        let (m, k) = (0.4, 40.0);
        let mut p = MujocoChain::build(&super::super::fixtures::slider(m)).unwrap();
        let period = super::super::fixtures::slider_period(&mut p, m, k);
        let ideal = std::f64::consts::TAU * (m / k).sqrt();
        assert!((period / ideal - 1.0).abs() < 0.01, "{period} vs {ideal}");
    }
}
