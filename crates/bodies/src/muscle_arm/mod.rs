//! A muscle-tendon arm modelled on the Myorobotics arm–shoulder of Der & Martius 2017 (§3,
//! Figs. 2–3; concretely docs/model/muscle-arm.md): a 3-DOF shoulder built from three
//! revolute joints, a hinged elbow, 11 series-elastic muscles (two shoulder muscles disconnected
//! by default), position control of the tendon rest lengths, sensors `x_i = l_i + β f_i`
//! (paper Eq. 9), gravity, and the paper's objects (§4 of the spec): a pendulum, a half-filled
//! bottle, a crank wheel, a brush on a table, a hand, and a camera watching the tip.

pub mod bottle;
pub mod brush;
pub mod geometry;
pub mod hand;
pub mod params;
mod scene;
pub mod vision;
pub mod wheel;

pub use params::registry;

use nalgebra::{DMatrix, DVector};
use somalab_core::{
    Body, Channel, Error, Inspect, Inspection, ParamSpec, Params, Scene, SimFailure, Value,
};

use crate::backend::{ChainSpec, JointSpec, LinkSpec, Physics};
use crate::nnls::nnls;
use crate::tendon::{Tendon, TendonParams};
use nalgebra::Vector3;

use crate::backend::V3;
use geometry::{link, muscles, FORE_LEN, JOINTS, UPPER_LEN};

/// A muscle in the simulation: its path and its tendon unit.
#[derive(Debug, Clone)]
struct Muscle {
    name: &'static str,
    path: Vec<(usize, V3)>,
    tendon: Tendon,
    /// Path length and rate at the last evaluation.
    len: f64,
    len_dot: f64,
    /// Per-segment world points and unit vectors (at most 3 points).
    points: [V3; 3],
    units: [V3; 2],
}

/// An external push in progress.
#[derive(Debug, Clone, Copy)]
struct Push {
    link: usize,
    local: V3,
    force: V3,
    until: f64,
}

/// The muscle-tendon arm body.
pub struct MuscleArm {
    physics: Box<dyn Physics>,
    tendon: TendonParams,
    beta: f64,
    muscles: Vec<Muscle>,
    y: Vec<f64>,
    substeps: usize,
    physics_dt: f64,
    t: f64,
    has_bob: bool,
    bob_local: V3,
    pendulum_length: f64,
    push: Option<Push>,
    /// Viscous hold on the bob relative to the tip, N·s/m (a hand stopping it; 0: free).
    bob_hold: f64,
    /// The handshake: spring to a point moving as A sin(2π f t) along an axis.
    hand: hand::Hand,
    /// The crank wheel joined to the tip, if any.
    wheel: Option<wheel::Wheel>,
    /// The half-filled bottle under the tip, if any.
    bottle: Option<bottle::Bottle>,
    /// The brush on the tip and its table, if any.
    brush: Option<brush::Brush>,
    /// The camera watching the tip, if any.
    vision: Option<vision::Vision>,
    sensors: Vec<Channel>,
    motors: Vec<Channel>,
    probes: Vec<Channel>,
    /// Tensions at the start-up equilibrium, N.
    pub initial_tensions: Vec<f64>,
    q: [f64; 4],
    qd: [f64; 4],
    tensions: Vec<f64>,
}

const TIP: V3 = [0.0, 0.0, -FORE_LEN];

impl MuscleArm {
    /// Builds the arm in its rest pose and tensions every tendon (docs/model/muscle-arm.md §3.5).
    pub fn new(p: &Params, seed: u64) -> Result<Self, Error> {
        let p = &params::MuscleArmParams::from_params(p)?;
        let q_rest = [0.0, 0.0, 0.0, p.elbow_rest.to_radians()];
        let poses = geometry::forward_kinematics(&q_rest);
        let has_bob = p.object.as_str() == "pendulum";
        let pend_len = p.pendulum_length;
        let pend_mass = p.pendulum_mass;
        let hub = |parent, axis, limits| LinkSpec {
            parent,
            joint: JointSpec::Revolute {
                axis,
                limits: Some(limits),
            },
            anchor_parent: [0.0; 3],
            anchor_child: [0.0; 3],
            mass: 0.02,
            com: [0.0; 3],
            inertia: [1e-5; 3],
            damping: p.joint_damping,
            initial_angle: 0.0,
        };
        let mut links = vec![
            hub(link::TORSO, JOINTS[0].0, JOINTS[0].1),
            hub(link::HUB1, JOINTS[1].0, JOINTS[1].1),
            LinkSpec {
                // Upper arm: 1.6 kg capsule, 0.30 m × r 0.04 m, as a solid cylinder.
                mass: 1.6,
                com: [0.0, 0.0, -0.15],
                inertia: [0.01264, 0.01264, 0.00128],
                ..hub(link::HUB2, JOINTS[2].0, JOINTS[2].1)
            },
            LinkSpec {
                // Forearm 1.0 kg (0.28 m × r 0.035 m) plus a 0.2 kg tip mount at the tip.
                anchor_parent: [0.0, 0.0, -UPPER_LEN],
                mass: 1.2,
                com: [0.0, 0.0, -0.163_333],
                inertia: [0.010_105, 0.010_105, 0.000_685],
                initial_angle: q_rest[3],
                ..hub(link::UPPER, JOINTS[3].0, JOINTS[3].1)
            },
        ];
        // The bob hangs straight down in the rest pose: its anchor, seen from the bob, is the
        // world vector (0, 0, L) expressed in the forearm frame (zero spherical coordinates).
        let rf = poses[link::FORE].0;
        let up_in_f = [
            rf[(2, 0)] * pend_len,
            rf[(2, 1)] * pend_len,
            rf[(2, 2)] * pend_len,
        ];
        let world_in_f = |k: usize| [rf[(k, 0)], rf[(k, 1)], rf[(k, 2)]];
        let bottle = match p.object.as_str() {
            "bottle_horizontal" | "bottle_across" | "bottle_vertical" => {
                let mount = match p.object.as_str() {
                    "bottle_vertical" => bottle::Mount::Vertical,
                    "bottle_across" => bottle::Mount::Across,
                    _ => bottle::Mount::Horizontal,
                };
                let down = world_in_f(2).map(|x| -x);
                let losses = bottle::SloshDamping {
                    mode_zeta: p.slosh_zeta,
                    contact_zeta: p.slosh_contact_zeta,
                };
                let (mut b, slosh) = bottle::Bottle::build(
                    mount,
                    losses,
                    p.gravity,
                    link::FORE,
                    links.len() + 1,
                    TIP,
                    down,
                    world_in_f(0),
                    world_in_f(1),
                );
                if p.slosh {
                    lump(&mut links[link::FORE - 1], b.fixed.0, b.fixed.1);
                    links.extend(slosh);
                } else {
                    // Frozen water: the same masses, rigidly at their rest positions.
                    for (m, at) in &b.loads {
                        lump(&mut links[link::FORE - 1], *m, *at);
                    }
                    b.dofs.clear();
                }
                Some(b)
            }
            _ => None,
        };
        let brush = (p.object.as_str() == "brush").then(|| {
            // A 0.1 kg head on a 5 cm stalk pointing down; the bristle tips 8 cm under the tip.
            let down = world_in_f(2).map(|x| -x);
            let at = |d: f64| [0, 1, 2].map(|k| TIP[k] + d * down[k]);
            lump(&mut links[link::FORE - 1], 0.1, at(0.065));
            brush::Brush::new(at(0.08), p.table_height, p.table_rise, p.table_friction)
        });
        if has_bob {
            let r = 0.02f64;
            let i = 0.4 * pend_mass * r * r;
            links.push(LinkSpec {
                parent: link::FORE,
                joint: JointSpec::Spherical,
                anchor_parent: TIP,
                anchor_child: up_in_f,
                mass: pend_mass,
                com: [0.0; 3],
                inertia: [i; 3],
                damping: p.pendulum_damping,
                initial_angle: 0.0,
            });
        }
        let spec = ChainSpec {
            links,
            dt: p.physics_dt,
            gravity: p.gravity,
            solver_iterations: p.solver_iterations as usize,
        };
        let physics = crate::backend::build(&spec, p.backend.as_str())?;
        let tendon = TendonParams {
            stiffness: p.stiffness,
            damping: p.tendon_damping,
            travel: p.travel,
            stroke: p.stroke,
            rho: p.rho,
            servo_tau: p.servo_tau,
            servo_vmax: p.servo_vmax,
            stall: p.stall,
        };
        let connect_all = p.connect_all;
        let specs: Vec<_> = muscles()
            .into_iter()
            .filter(|m| m.active || connect_all)
            .map(|m| geometry::with_rotator_lever(m, p.rotator_lever))
            .collect();

        // Start-up tensioning: every tendon at least at pretension, gravity balanced (NNLS).
        let paths: Vec<&[(usize, V3)]> = specs.iter().map(|m| m.path.as_slice()).collect();
        let arms = geometry::moment_arms(&q_rest, &paths);
        let mut loads = match &bottle {
            Some(b) => b.loads.clone(),
            None if has_bob => vec![(pend_mass, TIP)],
            None => Vec::new(),
        };
        if let Some(b) = &brush {
            let d: V3 = (Vector3::from(b.head_f) - Vector3::from(TIP)).into();
            loads.push((0.1, [0, 1, 2].map(|k| TIP[k] + d[k] * 0.065 / 0.08)));
        }
        let tau_g = gravity_torque(&q_rest, p.gravity, &loads);
        let n = specs.len();
        let a = DMatrix::from_fn(4, n, |j, i| arms[i][j]);
        let f_pre = tendon.stiffness * tendon.rho * tendon.travel;
        let rhs = DVector::from_fn(4, |j, _| -tau_g[j]) - &a * DVector::from_element(n, f_pre);
        let df = nnls(&a, &rhs, 100);
        let residual = (&a * &df - &rhs).norm();
        if residual > 1e-6 {
            // The body's keys ask for a pose it cannot stand in: an input to change, refused
            // by `check` (exit 2) like any other.
            return Err(Error::Unsupported {
                what: "the rest pose that body.elbow_rest and the objects set"
                    .into(),
                reason: format!(
                    "they cannot hold the rest pose against gravity (torque residual \
                     {residual:.3e} N·m); use fewer or lighter objects, or set body.connect_all = true"
                ),
            });
        }
        let forces: Vec<f64> = (0..n).map(|i| f_pre + df[i]).collect();
        let mut muscles_out = Vec::with_capacity(n);
        for (i, m) in specs.iter().enumerate() {
            let len = geometry::path_length(&q_rest, &m.path);
            let ell = len - forces[i] / tendon.stiffness;
            muscles_out.push(Muscle {
                name: m.name,
                path: m.path.clone(),
                tendon: Tendon::new(ell),
                len,
                len_dot: 0.0,
                points: [[0.0; 3]; 3],
                units: [[0.0; 3]; 2],
            });
        }
        let mut sensors: Vec<Channel> = (0..n)
            .map(|i| Channel::new(format!("x{i}"), "1", (-1.5, 1.5)))
            .collect();
        if p.dummy.as_str() != "none" {
            return Err(Error::BadValue {
                key: "body.dummy".into(),
                value: format!("\"{}\"", p.dummy.as_str()),
                expected: "\"none\" at the start: a dummy replays the path the marker has made, so switch it on with a `set` event during the run".into(),
            });
        }
        let vision = p.camera.then(|| {
            let mut v = vision::Vision::new(
                (p.dummy_memory * 100.0).round() as usize,
                p.camera_roll_rate.to_radians(),
                seed,
            );
            v.roll = p.camera_roll.to_radians();
            v.roll_target = v.roll;
            v.covered = p.camera_covered;
            v.noise_px = p.camera_noise;
            v.noise_area = p.camera_area_noise;
            v
        });
        if vision.is_some() {
            for c in ["cam_x", "cam_y", "cam_z"] {
                sensors.push(Channel::new(c, "1", (-1.0, 1.0)));
            }
        }
        let motors = (0..n)
            .map(|i| Channel::unit_range(format!("y{i}")))
            .collect();
        let mut probes = Vec::new();
        for i in 0..n {
            probes.push(Channel::new(format!("f{i}"), "1", (-0.1, 1.0)));
        }
        for i in 0..n {
            probes.push(Channel::new(format!("tension{i}"), "N", (0.0, 300.0)));
        }
        for (_, _, name) in JOINTS {
            probes.push(Channel::new(name, "rad", (-3.2, 3.2)));
        }
        for c in ["tip_x", "tip_y", "tip_z"] {
            probes.push(Channel::new(c, "m", (-1.0, 1.0)));
        }
        if has_bob {
            for c in ["bob_x", "bob_y", "bob_z"] {
                probes.push(Channel::new(c, "m", (-2.0, 2.0)));
            }
        }
        let has_wheel = p.object.as_str().starts_with("wheel");
        if has_wheel {
            probes.push(Channel::new("wheel_angle", "rad", (-1e4, 1e4)));
            probes.push(Channel::new("wheel_speed", "rad/s", (-100.0, 100.0)));
        }
        if brush.is_some() {
            for (c, u) in [
                ("brush_x", "m"),
                ("brush_y", "m"),
                ("brush_z", "m"),
                ("table_z", "m"),
                ("normal_force", "N"),
                ("friction_x", "N"),
                ("friction_y", "N"),
            ] {
                probes.push(Channel::new(c, u, (-100.0, 100.0)));
            }
        }
        if let Some(b) = &bottle {
            for i in 0..b.channels {
                probes.push(Channel::new(format!("slosh{i}"), "m", (-0.3, 0.3)));
            }
        }
        if vision.is_some() {
            for c in [
                "cam_true_x",
                "cam_true_y",
                "cam_true_z",
                "marker_x",
                "marker_y",
                "marker_z",
            ] {
                probes.push(Channel::new(c, "1", (-1.0, 1.0)));
            }
            probes.push(Channel::new("camera_roll", "deg", (-360.0, 360.0)));
        }
        probes.push(Channel::new("slack", "1", (0.0, n as f64)));
        // The hand may take the tip at any time (an event, the live lab), so it is always
        // recorded: its stiffness (0: no hand) and its point (the tip while it holds nothing).
        probes.push(Channel::new("hand_k", "N/m", (0.0, 1e5)));
        for c in ["hand_x", "hand_y", "hand_z"] {
            probes.push(Channel::new(c, "m", (-2.0, 2.0)));
        }
        let physics_dt = p.physics_dt;
        let mut arm = MuscleArm {
            physics,
            tendon,
            beta: p.beta,
            muscles: muscles_out,
            y: vec![0.0; n],
            substeps: 1,
            physics_dt,
            t: 0.0,
            has_bob,
            bob_local: [0.0; 3],
            pendulum_length: pend_len,
            push: None,
            bob_hold: p.bob_hold,
            bottle,
            brush,
            vision,
            wheel: match p.object.as_str() {
                "wheel_frontal" | "wheel_parallel" => Some(wheel::Wheel {
                    parallel: p.object.as_str() == "wheel_parallel",
                    inertia: p.wheel_inertia,
                    radius: p.crank_radius,
                    friction: p.wheel_friction,
                    coulomb: p.wheel_coulomb,
                    stiffness: p.crank_stiffness,
                    damping: p.crank_damping,
                    torque: p.wheel_torque,
                    guide_speed: p.wheel_guide_speed,
                    guide_gain: p.wheel_guide_gain,
                    angle: 0.0,
                    speed: 0.0,
                    axle: None,
                }),
                _ => None,
            },
            hand: hand::Hand {
                stiffness: p.hand_stiffness,
                damping: p.hand_damping,
                amplitude: p.hand_amplitude,
                frequency: p.hand_frequency,
                axis: match p.hand_axis.as_str() {
                    "x" => 0,
                    "z" => 2,
                    _ => 1,
                },
                origin: None,
            },
            sensors,
            motors,
            probes,
            initial_tensions: forces,
            q: q_rest,
            qd: [0.0; 4],
            tensions: vec![0.0; n],
        };
        if let Some(b) = arm.brush.as_mut() {
            b.rest_z = Some(arm.physics.point_world(link::FORE, b.head_f)[2]);
        }
        arm.evaluate_paths();
        for m in arm.muscles.iter_mut() {
            m.tendon.force(&arm.tendon, m.len, m.len_dot);
        }
        arm.read_joints();
        Ok(arm)
    }

    /// Names of the connected muscles, in sensor order.
    pub fn muscle_names(&self) -> Vec<&'static str> {
        self.muscles.iter().map(|m| m.name).collect()
    }

    /// Joint angles (flexion, abduction, rotation, elbow), rad.
    pub fn joint_angles(&self) -> [f64; 4] {
        self.q
    }

    /// World position of the forearm tip.
    pub fn tip(&self) -> V3 {
        self.physics.point_world(link::FORE, TIP)
    }

    /// World position of the brush head's bristle tips, if a brush is attached.
    pub fn brush_head(&self) -> Option<V3> {
        self.brush
            .as_ref()
            .map(|b| self.physics.point_world(link::FORE, b.head_f))
    }

    /// World position of the bob, if a pendulum is attached.
    pub fn bob(&self) -> Option<V3> {
        self.has_bob
            .then(|| self.physics.point_world(link::BOB, self.bob_local))
    }

    /// World velocity of the bob, if a pendulum is attached.
    pub fn bob_velocity(&self) -> Option<V3> {
        self.has_bob
            .then(|| self.physics.point_velocity(link::BOB, self.bob_local))
    }

    /// Pendulum string length, m.
    pub fn pendulum_length(&self) -> f64 {
        self.pendulum_length
    }

    /// Current tendon tensions, N.
    pub fn tensions(&self) -> Vec<f64> {
        self.muscles.iter().map(|m| m.tendon.tension).collect()
    }

    /// A hash-friendly copy of the whole mechanical state.
    pub fn state(&self) -> Vec<f64> {
        let mut s = Vec::new();
        self.physics.state(&mut s);
        s.extend(
            self.muscles
                .iter()
                .flat_map(|m| [m.tendon.ell, m.tendon.ell_dot]),
        );
        s
    }

    fn evaluate_paths(&mut self) {
        for m in self.muscles.iter_mut() {
            let n = m.path.len();
            let mut len = 0.0;
            let mut len_dot = 0.0;
            let mut vel = [[0.0; 3]; 3];
            for k in 0..n {
                let (l, local) = m.path[k];
                m.points[k] = self.physics.point_world(l, local);
                vel[k] = self.physics.point_velocity(l, local);
            }
            for k in 0..n - 1 {
                let d = Vector3::from(m.points[k + 1]) - Vector3::from(m.points[k]);
                let dl = d.norm();
                let u = d * (1.0 / dl.max(1e-12));
                m.units[k] = u.into();
                len += dl;
                len_dot += u.dot(&(Vector3::from(vel[k + 1]) - Vector3::from(vel[k])));
            }
            m.len = len;
            m.len_dot = len_dot;
        }
    }

    fn read_joints(&mut self) {
        for j in 0..4 {
            let (q, qd) = self.physics.joint_state(j + 1);
            self.q[j] = q;
            self.qd[j] = qd;
        }
    }

    fn substep(&mut self) {
        let h = self.physics_dt;
        self.evaluate_paths();
        self.physics.clear_forces();
        for (i, m) in self.muscles.iter_mut().enumerate() {
            m.tendon.servo(&self.tendon, self.y[i], h);
            let f = m.tendon.force(&self.tendon, m.len, m.len_dot);
            if f > 0.0 {
                for k in 0..m.path.len() - 1 {
                    let fu = m.units[k].map(|x| x * f);
                    self.physics.add_force(m.path[k].0, m.points[k], fu);
                    self.physics
                        .add_force(m.path[k + 1].0, m.points[k + 1], fu.map(|x| -x));
                }
            }
        }
        if let Some(w) = self.wheel.as_mut() {
            w.apply(self.physics.as_mut(), link::FORE, TIP, h);
        }
        if self.hand.stiffness > 0.0 {
            self.hand
                .apply(self.physics.as_mut(), link::FORE, TIP, self.t);
        }
        if self.bob_hold > 0.0 && self.has_bob {
            let vb = self.physics.point_velocity(link::BOB, self.bob_local);
            let vt = self.physics.point_velocity(link::FORE, TIP);
            let at = self.physics.point_world(link::BOB, self.bob_local);
            let f = [0, 1, 2].map(|k| -self.bob_hold * (vb[k] - vt[k]));
            self.physics.add_force(link::BOB, at, f);
        }
        if let Some(b) = &self.bottle {
            b.apply(self.physics.as_mut(), link::FORE);
        }
        if let Some(b) = self.brush.as_mut() {
            let at = self.physics.point_world(link::FORE, b.head_f);
            let v = self.physics.point_velocity(link::FORE, b.head_f);
            let f = b.force(self.t, at, v);
            if f != [0.0; 3] {
                self.physics.add_force(link::FORE, at, f);
            }
        }
        if let Some(push) = self.push {
            if self.t < push.until {
                let at = self.physics.point_world(push.link, push.local);
                self.physics.add_force(push.link, at, push.force);
            } else {
                self.push = None;
            }
        }
        self.physics.step();
        self.t += h;
    }

    fn check(&mut self) -> Result<(), SimFailure> {
        let fail = |channel: String, value: f64, reason: &str| SimFailure {
            time: self.t,
            channel,
            value,
            reason: reason.into(),
        };
        for (j, (q, qd)) in self.q.iter().zip(&self.qd).enumerate() {
            if !q.is_finite() || !qd.is_finite() || qd.abs() > 200.0 {
                return Err(fail(
                    JOINTS[j].2.into(),
                    *qd,
                    "joint state non-finite or faster than 200 rad/s",
                ));
            }
        }
        for m in &self.muscles {
            if !m.tendon.tension.is_finite() || m.tendon.tension > 20.0 * self.tendon.stall {
                return Err(fail(
                    format!("tension of {}", m.name),
                    m.tendon.tension,
                    "tendon tension non-finite or beyond 20× the motor stall force",
                ));
            }
        }
        if let Some(b) = &self.bottle {
            for (i, s) in b.displacements(self.physics.as_ref()).enumerate() {
                if !s.is_finite() || s.abs() > 0.5 {
                    return Err(fail(
                        format!("slosh{i}"),
                        s,
                        "slosh mass non-finite or more than 0.5 m from its rest inside a 0.25 m bottle",
                    ));
                }
            }
        }
        if let Some(v) = self.bob_velocity() {
            let s = Vector3::from(v).norm();
            if !s.is_finite() || s > 50.0 {
                return Err(fail("bob speed".into(), s, "pendulum faster than 50 m/s"));
            }
        }
        Ok(())
    }
}

/// Adds a point mass `m` at `p` (link frame) to a link: mass, centre of mass and the
/// parallel-axis terms of the principal inertia (off-diagonal products are dropped).
fn lump(l: &mut LinkSpec, m: f64, p: V3) {
    let total = l.mass + m;
    let com = [0, 1, 2].map(|k| (l.mass * l.com[k] + m * p[k]) / total);
    let d_old = Vector3::from(l.com) - Vector3::from(com);
    let d_new = Vector3::from(p) - Vector3::from(com);
    for k in 0..3 {
        let (a, b) = ((k + 1) % 3, (k + 2) % 3);
        l.inertia[k] += l.mass * (d_old[a].powi(2) + d_old[b].powi(2))
            + m * (d_new[a].powi(2) + d_new[b].powi(2));
    }
    l.mass = total;
    l.com = com;
}

/// Generalised gravity force `−∂V/∂q` at `q` (N·m) for the arm plus point loads on the forearm
/// (kg, forearm-frame point).
fn gravity_torque(q: &[f64; 4], g: f64, loads: &[(f64, V3)]) -> [f64; 4] {
    let mut masses: Vec<(usize, f64, V3)> = vec![
        (link::UPPER, 1.6, [0.0, 0.0, -0.15]),
        (link::FORE, 1.2, [0.0, 0.0, -0.163_333]),
    ];
    masses.extend(loads.iter().map(|(m, p)| (link::FORE, *m, *p)));
    let potential = |q: &[f64; 4]| -> f64 {
        masses
            .iter()
            .map(|(l, m, c)| m * g * geometry::point_at(q, *l, *c)[2])
            .sum()
    };
    let h = 1e-6;
    let mut tau = [0.0; 4];
    for (j, t) in tau.iter_mut().enumerate() {
        let mut qp = *q;
        let mut qm = *q;
        qp[j] += h;
        qm[j] -= h;
        *t = -(potential(&qp) - potential(&qm)) / (2.0 * h);
    }
    tau
}

impl Inspect for MuscleArm {
    fn inspectables(&self) -> Vec<&'static str> {
        vec!["q", "qdot", "tension"]
    }

    fn inspect(&self, name: &str) -> Option<Inspection<'_>> {
        match name {
            "q" => Some(Inspection::Vector(&self.q)),
            "qdot" => Some(Inspection::Vector(&self.qd)),
            "tension" => Some(Inspection::Vector(&self.tensions)),
            _ => None,
        }
    }
}

impl Body for MuscleArm {
    fn sensors(&self) -> &[Channel] {
        &self.sensors
    }

    fn motors(&self) -> &[Channel] {
        &self.motors
    }

    fn probes(&self) -> &[Channel] {
        &self.probes
    }

    fn read_sensors(&self, out: &mut [f64]) {
        for (o, m) in out.iter_mut().zip(&self.muscles) {
            *o = m.tendon.sensor(&self.tendon, self.beta);
        }
        if let Some(v) = &self.vision {
            let n = self.muscles.len();
            out[n..n + 3].copy_from_slice(&v.sensors());
        }
    }

    fn read_probes(&self, out: &mut [f64]) {
        let n = self.muscles.len();
        for (i, m) in self.muscles.iter().enumerate() {
            out[i] = m.tendon.spring(&self.tendon);
            out[n + i] = m.tendon.tension;
        }
        let mut k = 2 * n;
        for q in self.q {
            out[k] = q;
            k += 1;
        }
        for c in self.tip() {
            out[k] = c;
            k += 1;
        }
        if let Some(b) = self.bob() {
            for c in b {
                out[k] = c;
                k += 1;
            }
        }
        if let Some(w) = &self.wheel {
            out[k] = w.angle;
            out[k + 1] = w.speed;
            k += 2;
        }
        if let Some(b) = &self.brush {
            let at = self.physics.point_world(link::FORE, b.head_f);
            let vals = [
                at[0],
                at[1],
                at[2],
                b.table_z(self.t),
                b.normal,
                b.friction[0],
                b.friction[1],
            ];
            out[k..k + 7].copy_from_slice(&vals);
            k += 7;
        }
        if let Some(b) = &self.bottle {
            // Frozen water (slosh = false) keeps its channels, at rest.
            out[k..k + b.channels].fill(0.0);
            for s in b.displacements(self.physics.as_ref()) {
                out[k] = s;
                k += 1;
            }
            k += b.channels - b.dofs.len();
        }
        if let Some(v) = &self.vision {
            out[k..k + 3].copy_from_slice(&v.truth);
            out[k + 3..k + 6].copy_from_slice(&v.marker());
            out[k + 6] = v.roll.to_degrees();
            k += 7;
        }
        out[k] = self
            .muscles
            .iter()
            .filter(|m| m.tendon.tension == 0.0)
            .count() as f64;
        let hand = self.hand.point(self.t);
        out[k + 1] = if hand.is_some() {
            self.hand.stiffness
        } else {
            0.0
        };
        out[k + 2..k + 5].copy_from_slice(&hand.unwrap_or_else(|| self.tip()));
    }

    fn set_motors(&mut self, commands: &[f64]) {
        for (y, c) in self.y.iter_mut().zip(commands) {
            *y = c.clamp(-1.0, 1.0);
        }
    }

    fn step(&mut self, dt: f64) -> Result<(), SimFailure> {
        self.substeps = (dt / self.physics_dt).round().max(1.0) as usize;
        for _ in 0..self.substeps {
            self.substep();
        }
        // Sensors see the state after the last substep.
        self.evaluate_paths();
        for (m, t) in self.muscles.iter_mut().zip(self.tensions.iter_mut()) {
            *t = m.tendon.force(&self.tendon, m.len, m.len_dot);
        }
        self.read_joints();
        if self.vision.is_some() {
            let tip = self.tip();
            if let Some(v) = self.vision.as_mut() {
                v.tick(self.t, dt, tip);
            }
        }
        self.check()
    }

    fn time(&self) -> f64 {
        self.t
    }

    fn push(&mut self, part: &str, force: [f64; 3], duration: f64) -> Result<(), Error> {
        let (l, local) = match part {
            "tip" => (link::FORE, TIP),
            "elbow" => (link::FORE, [0.0; 3]),
            "bob" if self.has_bob => (link::BOB, self.bob_local),
            _ => {
                return Err(Error::BadValue {
                    key: "event.part".into(),
                    value: format!("\"{part}\""),
                    expected: if self.has_bob {
                        "tip, elbow or bob"
                    } else {
                        "tip or elbow"
                    }
                    .into(),
                })
            }
        };
        self.push = Some(Push {
            link: l,
            local,
            force,
            until: self.t + duration,
        });
        Ok(())
    }

    fn scene(&self, probes: &[f64], out: &mut Scene) {
        self.draw(probes, out);
    }

    fn live_params(&self) -> Vec<ParamSpec> {
        let reg = registry();
        let axis = ["x", "y", "z"][self.hand.axis.min(2)];
        let mut now = vec![
            ("beta", Value::Num(self.beta)),
            ("hand_stiffness", Value::Num(self.hand.stiffness)),
            ("hand_amplitude", Value::Num(self.hand.amplitude)),
            ("hand_frequency", Value::Num(self.hand.frequency)),
            ("hand_axis", Value::Text(axis.into())),
        ];
        if self.has_bob {
            now.push(("bob_hold", Value::Num(self.bob_hold)));
        }
        if let Some(w) = &self.wheel {
            now.push(("wheel_torque", Value::Num(w.torque)));
            now.push(("wheel_guide_speed", Value::Num(w.guide_speed)));
            now.push(("wheel_guide_gain", Value::Num(w.guide_gain)));
        }
        if let Some(v) = &self.vision {
            now.push(("camera_roll", Value::Num(v.roll_target.to_degrees())));
            now.push(("camera_covered", Value::Bool(v.covered)));
        }
        now.into_iter()
            .filter_map(|(k, v)| reg.spec(k).map(|s| s.clone().with_value(v)))
            .collect()
    }

    fn parts(&self) -> Vec<(String, [f64; 3])> {
        let mut parts = vec![
            ("tip".to_string(), self.tip()),
            (
                "elbow".to_string(),
                self.physics.point_world(link::FORE, [0.0; 3]),
            ),
        ];
        if let Some(b) = self.bob() {
            parts.push(("bob".to_string(), b));
        }
        parts
    }

    fn set_param(&mut self, key: &str, value: &Value) -> Result<(), Error> {
        match (key, value) {
            ("beta", Value::Num(b)) if *b >= 0.0 => {
                self.beta = *b;
                Ok(())
            }
            ("wheel_torque", Value::Num(t)) if t.is_finite() && self.wheel.is_some() => {
                if let Some(w) = self.wheel.as_mut() {
                    w.torque = *t;
                }
                Ok(())
            }
            ("wheel_guide_speed", Value::Num(v)) if v.abs() <= 100.0 && self.wheel.is_some() => {
                if let Some(w) = self.wheel.as_mut() {
                    w.guide_speed = *v;
                }
                Ok(())
            }
            ("wheel_guide_gain", Value::Num(g))
                if (0.0..=1000.0).contains(g) && self.wheel.is_some() => {
                if let Some(w) = self.wheel.as_mut() {
                    w.guide_gain = *g;
                }
                Ok(())
            }
            ("hand_stiffness", Value::Num(k)) if *k >= 0.0 && k.is_finite() => {
                if self.hand.stiffness == 0.0 {
                    // A new grasp: the hand's motion is centred where it takes the tip.
                    self.hand.origin = None;
                }
                self.hand.stiffness = *k;
                Ok(())
            }
            ("camera_roll", Value::Num(d)) if d.is_finite() && self.vision.is_some() => {
                if let Some(v) = self.vision.as_mut() {
                    v.roll_target = d.to_radians();
                }
                Ok(())
            }
            ("camera_covered", Value::Bool(c)) if self.vision.is_some() => {
                if let Some(v) = self.vision.as_mut() {
                    v.covered = *c;
                }
                Ok(())
            }
            ("dummy", Value::Text(d)) if self.vision.is_some() && vision::Dummy::parse(d).is_some() => {
                if let (Some(v), Some(mode)) = (self.vision.as_mut(), vision::Dummy::parse(d)) {
                    v.set_dummy(mode);
                }
                Ok(())
            }
            ("hand_axis", Value::Text(a)) if ["x", "y", "z"].contains(&a.as_str()) => {
                self.hand.axis = match a.as_str() {
                    "x" => 0,
                    "z" => 2,
                    _ => 1,
                };
                Ok(())
            }
            ("hand_amplitude", Value::Num(a)) if *a >= 0.0 && a.is_finite() => {
                self.hand.amplitude = *a;
                Ok(())
            }
            ("hand_frequency", Value::Num(f)) if *f > 0.0 && f.is_finite() => {
                self.hand.frequency = *f;
                Ok(())
            }
            ("bob_hold", Value::Num(c)) if *c >= 0.0 && c.is_finite() && self.has_bob => {
                self.bob_hold = *c;
                Ok(())
            }
            _ => Err(Error::BadValue {
                key: format!("body.{key}"),
                value: value.to_string(),
                expected:
                    "a run-time change of `beta` (≥ 0), `hand_stiffness` (≥ 0 N/m; 0 releases the hand, a positive value grasps the tip where it is), `hand_axis` (\"x\", \"y\" or \"z\"), `hand_frequency` (> 0 Hz), `hand_amplitude` (≥ 0 m; 0 with a stiff hand holds the tip still), with the wheel `wheel_torque` (N·m), `wheel_guide_speed` (−100 to 100 rad/s) and `wheel_guide_gain` (0 to 1000 N·m·s/rad), with the pendulum `bob_hold` (≥ 0 N·s/m), or with the camera `camera_roll` (deg), `camera_covered` (true/false) and `dummy` (\"none\", \"learned\", \"reversed\", \"unrelated\"); other arm parameters are fixed at build"
                        .into(),
            }),
        }
    }
}

#[cfg(test)]
mod tests;
