//! Any MuJoCo model as a body (`body.kind = "mjcf"`, a build with the `mujoco` feature;
//! docs/mujoco.md): its actuators are the motors, its joint angles, tendon lengths and actuator
//! forces (or its own `<sensor>`s) the sensors. A command y ∈ [−1, 1] spans an actuator's
//! control range [c₀, c₁]: `ctrl = (c₀ + c₁)/2 + y (c₁ − c₀)/2`; an actuator without a range
//! gets `ctrl = y`. A control period is
//! a whole number of the model's own time steps (`mj_step`), then `mj_forward`, so that the
//! sensors and probes read the state the period ended in.

use somalab_core::{Error, Params, Registry};

somalab_core::typed_params! {
    /// The parameters of an MJCF body.
    pub struct MjcfParams in "body" {
        kind: String = choice("mjcf", &["mjcf"]), "body kind";
        model: String = path(""), "the MJCF file (.xml), relative to the scenario's folder (given by --set: to the current folder); its includes and meshes relative to it";
        sensors: String = choice("joints+tendons", SENSOR_SETS), "what the brain senses: the hinge and slide joints' coordinates (rad, m), the tendons' lengths (m), the actuators' forces (N), or the model's own <sensor> readings";
    }
}

/// The choices of `body.sensors`.
pub const SENSOR_SETS: &[&str] = &[
    "joints",
    "tendons",
    "forces",
    "joints+tendons",
    "joints+forces",
    "tendons+forces",
    "joints+tendons+forces",
    "sensordata",
];

/// The parameters' registry (see [`MjcfParams`]).
pub fn registry() -> Registry {
    MjcfParams::registry()
}

/// Builds the body from resolved parameters (the seed is unused: MuJoCo is deterministic).
pub fn build(p: &Params) -> Result<Box<dyn somalab_core::Body>, Error> {
    let p = MjcfParams::from_params(p)?;
    if p.model.trim().is_empty() {
        return Err(Error::missing(
            "an MJCF body",
            "body.model, the model's file",
            "add model = \"arm.xml\" to [body] (relative to the scenario's folder)",
        ));
    }
    #[cfg(feature = "mujoco")]
    {
        Ok(Box::new(imp::MjcfBody::new(&p)?))
    }
    #[cfg(not(feature = "mujoco"))]
    {
        Err(Error::Unsupported {
            what: format!("body.kind = \"mjcf\" ({})", p.model),
            reason: "this build has no MuJoCo: run scripts/setup-mujoco.sh, then build with \
                     --features mujoco (docs/mujoco.md)"
                .into(),
        })
    }
}

#[cfg(feature = "mujoco")]
mod imp {
    use std::ffi::{CStr, CString};

    use mujoco_rs::mujoco_c::{
        mjData, mjModel, mj_deleteData, mj_forward, mj_id2name, mj_makeData, mj_step,
    };
    use mujoco_rs::wrappers::mj_model::MjModel;
    use somalab_core::{Body, Channel, Error, Inspect, Inspection, Role, Scene, Shape, SimFailure};

    use super::MjcfParams;
    use crate::backend::mujoco::MUJOCO_VERSION;

    const OBJ_BODY: i32 = 1;
    const OBJ_JOINT: i32 = 3;
    const OBJ_TENDON: i32 = 18;
    const OBJ_ACTUATOR: i32 = 19;
    const OBJ_SENSOR: i32 = 20;
    const JNT_SLIDE: i32 = 2;
    const JNT_HINGE: i32 = 3;

    /// Where a sensor channel reads.
    #[derive(Debug, Clone, Copy)]
    enum Source {
        Qpos(usize),
        TendonLength(usize),
        ActuatorForce(usize),
        SensorData(usize),
    }

    /// A MuJoCo model behind the [`Body`] trait.
    pub struct MjcfBody {
        model: MjModel,
        data: *mut mjData,
        sensors: Vec<Channel>,
        sources: Vec<Source>,
        motors: Vec<Channel>,
        /// `(centre, half width)` of each actuator's control range, or `(0, 1)` without one.
        ctrl_map: Vec<(f64, f64)>,
        probes: Vec<Channel>,
        /// Whether the probes start with the actuators' forces (they do unless those are sensors).
        force_probes: bool,
        /// Body ids drawn and pushable (every body but the world), with their names.
        bodies: Vec<(i32, String)>,
        /// A push: body id, force (N, world), until when.
        push: Option<(i32, [f64; 3], f64)>,
        substeps: usize,
    }

    // SAFETY: the data is owned by this value alone and only touched through `&self`/`&mut self`.
    unsafe impl Send for MjcfBody {}

    impl Drop for MjcfBody {
        fn drop(&mut self) {
            // SAFETY: `data` came from `mj_makeData` and is freed once, here.
            unsafe { mj_deleteData(self.data) };
        }
    }

    fn name(m: *const mjModel, kind: i32, id: usize, fallback: &str) -> String {
        // SAFETY: a valid model; MuJoCo returns null or a NUL-terminated name.
        let p = unsafe { mj_id2name(m, kind, id as i32) };
        if p.is_null() {
            return format!("{fallback}{id}");
        }
        // SAFETY: non-null, NUL-terminated, owned by the model.
        let s = unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned();
        if s.is_empty() {
            format!("{fallback}{id}")
        } else {
            s
        }
    }

    impl MjcfBody {
        /// Loads the model and lays out the channels.
        pub fn new(p: &MjcfParams) -> Result<Self, Error> {
            let found = mujoco_rs::get_mujoco_version();
            if found != MUJOCO_VERSION {
                return Err(Error::Unsupported {
                    what: format!("MuJoCo {found}"),
                    reason: format!(
                        "the bindings are for MuJoCo {MUJOCO_VERSION}: run \
                         scripts/setup-mujoco.sh and rebuild (docs/mujoco.md)"
                    ),
                });
            }
            if !std::path::Path::new(&p.model).is_file() {
                return Err(Error::BadValue {
                    key: "body.model".into(),
                    value: format!("\"{}\"", p.model),
                    expected: "an MJCF file that exists (a relative path in a scenario \
                               starts at its folder, one given by --set at the current folder)"
                        .into(),
                });
            }
            if CString::new(p.model.as_str()).is_err() {
                return Err(Error::BadValue {
                    key: "body.model".into(),
                    value: format!("\"{}\"", p.model),
                    expected: "a path without NUL characters".into(),
                });
            }
            let model = MjModel::from_xml(&p.model).map_err(|e| Error::BadFile {
                file: p.model.clone(),
                reason: format!("MuJoCo cannot load it: {e}"),
            })?;
            let m: *const mjModel = model.ffi();
            let mm = model.ffi();
            let (nu, nbody, njnt, ntendon) = (
                mm.nu as usize,
                mm.nbody as usize,
                mm.njnt as usize,
                mm.ntendon as usize,
            );
            if nu == 0 {
                return Err(Error::BadFile {
                    file: p.model.clone(),
                    reason: "it has no <actuator>: a brain needs at least one motor".into(),
                });
            }
            // SAFETY: every array below holds the counts the model states.
            let (ctrl_map, mut motors) = unsafe {
                let limited = std::slice::from_raw_parts(mm.actuator_ctrllimited, nu);
                let range = std::slice::from_raw_parts(mm.actuator_ctrlrange, 2 * nu);
                let map: Vec<(f64, f64)> = (0..nu)
                    .map(|i| {
                        let (lo, hi) = (range[2 * i], range[2 * i + 1]);
                        if limited[i] != 0 && hi > lo {
                            (0.5 * (lo + hi), 0.5 * (hi - lo))
                        } else {
                            (0.0, 1.0)
                        }
                    })
                    .collect();
                let motors = (0..nu)
                    .map(|i| Channel::unit_range(name(m, OBJ_ACTUATOR, i, "actuator")))
                    .collect();
                (map, motors)
            };
            let want = |part: &str| p.sensors.split('+').any(|s| s == part);
            let mut sensors = Vec::new();
            let mut sources = Vec::new();
            // SAFETY: as above.
            unsafe {
                if want("joints") {
                    let types = std::slice::from_raw_parts(mm.jnt_type, njnt);
                    let adr = std::slice::from_raw_parts(mm.jnt_qposadr, njnt);
                    for j in 0..njnt {
                        let unit = match types[j] {
                            JNT_HINGE => "rad",
                            JNT_SLIDE => "m",
                            _ => continue,
                        };
                        sensors.push(Channel::new(
                            name(m, OBJ_JOINT, j, "joint"),
                            unit,
                            (-3.2, 3.2),
                        ));
                        sources.push(Source::Qpos(adr[j] as usize));
                    }
                }
                if want("tendons") {
                    for t in 0..ntendon {
                        sensors.push(Channel::new(
                            format!("{}_length", name(m, OBJ_TENDON, t, "tendon")),
                            "m",
                            (0.0, 10.0),
                        ));
                        sources.push(Source::TendonLength(t));
                    }
                }
                if want("forces") {
                    for a in 0..nu {
                        sensors.push(Channel::new(
                            format!("{}_force", name(m, OBJ_ACTUATOR, a, "actuator")),
                            "N",
                            (-1e4, 1e4),
                        ));
                        sources.push(Source::ActuatorForce(a));
                    }
                }
                if p.sensors == "sensordata" {
                    let nsensor = mm.nsensor as usize;
                    let adr = std::slice::from_raw_parts(mm.sensor_adr, nsensor);
                    let dim = std::slice::from_raw_parts(mm.sensor_dim, nsensor);
                    for s in 0..nsensor {
                        let base = name(m, OBJ_SENSOR, s, "sensor");
                        for k in 0..dim[s] as usize {
                            let label = if dim[s] == 1 {
                                base.clone()
                            } else {
                                format!("{base}_{k}")
                            };
                            sensors.push(Channel::new(label, "1", (-1e3, 1e3)));
                            sources.push(Source::SensorData(adr[s] as usize + k));
                        }
                    }
                }
            }
            if sensors.is_empty() {
                return Err(Error::BadValue {
                    key: "body.sensors".into(),
                    value: format!("\"{}\"", p.sensors),
                    expected: format!(
                        "a choice this model has something for (it has {njnt} joints, \
                         {ntendon} tendons, {nu} actuators and {} <sensor>s)",
                        mm.nsensor
                    ),
                });
            }
            let bodies: Vec<(i32, String)> = (1..nbody)
                .map(|b| (b as i32, name(m, OBJ_BODY, b, "body")))
                .collect();
            let force_probes = !want("forces");
            let mut probes = Vec::new();
            if force_probes {
                for a in 0..nu {
                    probes.push(Channel::new(
                        format!("{}_force", name(m, OBJ_ACTUATOR, a, "actuator")),
                        "N",
                        (-1e4, 1e4),
                    ));
                }
            }
            for (_, n) in &bodies {
                for c in ["x", "y", "z"] {
                    probes.push(Channel::new(format!("{n}_{c}"), "m", (-10.0, 10.0)));
                }
            }
            // MuJoCo names each kind of element apart (a joint and its actuator may share a
            // name); a record's columns must differ, so a repeated name says what it is.
            let mut taken = std::collections::HashSet::new();
            for (list, what) in [
                (&mut sensors, "sensor"),
                (&mut motors, "actuator"),
                (&mut probes, "probe"),
            ] {
                for c in list.iter_mut() {
                    let mut n = c.name.clone();
                    let mut k = 1;
                    while taken.contains(&n) {
                        n = if k == 1 {
                            format!("{}_{what}", c.name)
                        } else {
                            format!("{}_{what}{k}", c.name)
                        };
                        k += 1;
                    }
                    taken.insert(n.clone());
                    c.name = n;
                }
            }
            // SAFETY: `m` is valid; the data is freed in Drop.
            let data = unsafe { mj_makeData(m) };
            if data.is_null() {
                return Err(Error::Numerical {
                    what: "allocating MuJoCo's data".into(),
                    reason: format!("the model {} is too large", p.model),
                });
            }
            let body = Self {
                model,
                data,
                sensors,
                sources,
                motors,
                ctrl_map,
                probes,
                force_probes,
                bodies,
                push: None,
                substeps: 1,
            };
            // SAFETY: valid model and data.
            unsafe { mj_forward(body.model.ffi(), body.data) };
            Ok(body)
        }

        fn d(&self) -> &mjData {
            // SAFETY: `data` is valid for the life of `self`.
            unsafe { &*self.data }
        }

        fn xpos(&self, b: i32) -> [f64; 3] {
            // SAFETY: `b` is a body id of this model.
            unsafe {
                let p = std::slice::from_raw_parts(self.d().xpos.add(3 * b as usize), 3);
                [p[0], p[1], p[2]]
            }
        }

        fn xipos(&self, b: i32) -> [f64; 3] {
            // SAFETY: as in `xpos`.
            unsafe {
                let p = std::slice::from_raw_parts(self.d().xipos.add(3 * b as usize), 3);
                [p[0], p[1], p[2]]
            }
        }

        /// Where the bodies' positions start among the probes.
        fn force_offset(&self) -> usize {
            if self.force_probes {
                self.motors.len()
            } else {
                0
            }
        }

        /// The model's time step, s.
        pub fn timestep(&self) -> f64 {
            self.model.ffi().opt.timestep
        }
    }

    impl Inspect for MjcfBody {
        fn inspectables(&self) -> Vec<&'static str> {
            Vec::new()
        }

        fn inspect(&self, _name: &str) -> Option<Inspection<'_>> {
            None
        }
    }

    impl Body for MjcfBody {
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
            let d = self.d();
            for (o, s) in out.iter_mut().zip(&self.sources) {
                // SAFETY: every index was taken from the model's own address tables.
                *o = unsafe {
                    match *s {
                        Source::Qpos(i) => *d.qpos.add(i),
                        Source::TendonLength(i) => *d.ten_length.add(i),
                        Source::ActuatorForce(i) => *d.actuator_force.add(i),
                        Source::SensorData(i) => *d.sensordata.add(i),
                    }
                };
            }
        }

        fn read_probes(&self, out: &mut [f64]) {
            let nu = self.force_offset();
            // SAFETY: actuator_force holds at least nu values.
            unsafe {
                out[..nu].copy_from_slice(std::slice::from_raw_parts(self.d().actuator_force, nu));
            }
            for (k, (b, _)) in self.bodies.iter().enumerate() {
                out[nu + 3 * k..nu + 3 * k + 3].copy_from_slice(&self.xpos(*b));
            }
        }

        fn set_motors(&mut self, commands: &[f64]) {
            // SAFETY: ctrl holds nu values.
            let ctrl =
                unsafe { std::slice::from_raw_parts_mut((*self.data).ctrl, self.motors.len()) };
            for ((c, y), (mid, half)) in ctrl.iter_mut().zip(commands).zip(&self.ctrl_map) {
                *c = mid + half * y.clamp(-1.0, 1.0);
            }
        }

        fn step(&mut self, dt: f64) -> Result<(), SimFailure> {
            self.substeps = (dt / self.timestep()).round().max(1.0) as usize;
            for _ in 0..self.substeps {
                let nbody = self.model.ffi().nbody as usize;
                // SAFETY: xfrc_applied holds 6 values per body.
                let xfrc =
                    unsafe { std::slice::from_raw_parts_mut((*self.data).xfrc_applied, 6 * nbody) };
                xfrc.fill(0.0);
                if let Some((b, f, until)) = self.push {
                    if self.d().time < until {
                        xfrc[6 * b as usize..6 * b as usize + 3].copy_from_slice(&f);
                    } else {
                        self.push = None;
                    }
                }
                // SAFETY: valid model and data.
                unsafe { mj_step(self.model.ffi(), self.data) };
            }
            // SAFETY: valid model and data.
            unsafe { mj_forward(self.model.ffi(), self.data) };
            let d = self.d();
            let nq = self.model.ffi().nq as usize;
            // SAFETY: qpos holds nq values.
            let qpos = unsafe { std::slice::from_raw_parts(d.qpos, nq) };
            if let Some(i) = qpos.iter().position(|q| !q.is_finite()) {
                return Err(SimFailure {
                    time: d.time,
                    channel: format!("qpos[{i}]"),
                    value: qpos[i],
                    reason: "MuJoCo's state is no longer finite".into(),
                });
            }
            // mjWARN_BADQACC (index 6): MuJoCo reset the state after a bad acceleration.
            if d.warning[6].number > 0 {
                return Err(SimFailure {
                    time: d.time,
                    channel: "qacc".into(),
                    value: f64::NAN,
                    reason: "MuJoCo found a bad acceleration and reset the simulation".into(),
                });
            }
            Ok(())
        }

        fn time(&self) -> f64 {
            self.d().time
        }

        /// A force at a body's centre of mass (xfrc_applied), N in the world frame.
        fn push(&mut self, part: &str, force: [f64; 3], duration: f64) -> Result<(), Error> {
            let Some((b, _)) = self.bodies.iter().find(|(_, n)| n == part) else {
                return Err(Error::BadValue {
                    key: "event.part".into(),
                    value: format!("\"{part}\""),
                    expected: format!(
                        "one of the model's bodies: {}",
                        self.bodies
                            .iter()
                            .map(|(_, n)| n.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                });
            };
            self.push = Some((*b, force, self.d().time + duration));
            Ok(())
        }

        fn parts(&self) -> Vec<(String, [f64; 3])> {
            self.bodies
                .iter()
                .map(|(b, n)| (n.clone(), self.xipos(*b)))
                .collect()
        }

        /// Each body as a ball at its frame, joined to its parent's by a rod (bodies on the
        /// world stand alone).
        fn scene(&self, probes: &[f64], out: &mut Scene) {
            out.clear();
            let nu = self.force_offset();
            if probes.len() != self.probes.len() {
                return;
            }
            let at = |k: usize| {
                [
                    probes[nu + 3 * k],
                    probes[nu + 3 * k + 1],
                    probes[nu + 3 * k + 2],
                ]
            };
            let mm = self.model.ffi();
            // SAFETY: body_parentid holds nbody values.
            let parent = unsafe { std::slice::from_raw_parts(mm.body_parentid, mm.nbody as usize) };
            for (k, (b, _)) in self.bodies.iter().enumerate() {
                let p = parent[*b as usize];
                if p > 0 {
                    out.push(Shape::Rod {
                        a: at(p as usize - 1),
                        b: at(k),
                        radius: 0.01,
                        role: Role::Link,
                    });
                }
                out.push(Shape::Ball {
                    center: at(k),
                    radius: 0.015,
                    role: Role::Object,
                });
            }
        }
    }
}

#[cfg(all(test, feature = "mujoco"))]
mod tests {
    use std::collections::BTreeMap;

    use somalab_core::{Body, Error, Params, Value};

    use super::build;

    /// The example arm of `examples/mjcf`: two point masses, 1 kg at 0.3 m below the shoulder
    /// and 0.5 kg at 0.25 m below the elbow, position servos kp = 8 and 2 N·m/rad.
    fn example() -> String {
        format!(
            "{}/../../examples/mjcf/two-link.xml",
            env!("CARGO_MANIFEST_DIR")
        )
    }

    fn body(model: &str, sensors: &str) -> Result<Box<dyn Body>, Error> {
        let mut values = BTreeMap::new();
        values.insert("model".to_string(), Value::Text(model.into()));
        values.insert("sensors".to_string(), Value::Text(sensors.into()));
        let p = super::registry().resolve(&values)?;
        build(&Params {
            section: "body".into(),
            values: p.values,
        })
    }

    fn names(c: &[somalab_core::Channel]) -> Vec<&str> {
        c.iter().map(|c| c.name.as_str()).collect()
    }

    fn sensors(b: &dyn Body) -> Vec<f64> {
        let mut x = vec![0.0; b.sensors().len()];
        b.read_sensors(&mut x);
        x
    }

    fn probes(b: &dyn Body) -> Vec<f64> {
        let mut p = vec![0.0; b.probes().len()];
        b.read_probes(&mut p);
        p
    }

    #[test]
    fn the_channels_are_the_models_joints_tendons_and_actuators() {
        let b = body(&example(), "joints+tendons+forces").unwrap();
        assert_eq!(
            names(b.sensors()),
            [
                "shoulder",
                "elbow",
                "hand_angle_length",
                "shoulder_servo_force",
                "elbow_servo_force"
            ]
        );
        assert_eq!(names(b.motors()), ["shoulder_servo", "elbow_servo"]);
        // The forces are sensors here, so the probes are the bodies' positions alone.
        assert_eq!(
            names(b.probes()),
            ["upper_x", "upper_y", "upper_z", "fore_x", "fore_y", "fore_z"]
        );
        let b = body(&example(), "joints").unwrap();
        assert_eq!(
            names(b.probes())[..2],
            ["shoulder_servo_force", "elbow_servo_force"]
        );
        // At rest the frames are where the model puts them.
        let p = probes(b.as_ref());
        assert_eq!(p[2..], [0.0, 0.0, 1.0, 0.0, 0.0, 0.7]);
    }

    #[test]
    fn the_servos_hold_the_commanded_angles_against_gravity() {
        // y spans each control range: shoulder [−1, 1] → c = 0.4 rad, elbow [−0.5, 1.5] → c =
        // 0.5 − 0.3 = 0.2 rad. At rest each servo's force kp (c − q) equals the gravity torque
        // on what it carries: elbow m₂ g l₂ sin(q₁ + q₂), shoulder that plus
        // g (m₁ l₁ + m₂ l₁) sin q₁ (the masses hang along −z; a hinge about +y turns them to −x).
        let mut b = body(&example(), "joints+tendons+forces").unwrap();
        b.set_motors(&[0.4, -0.3]);
        // The slower of the two modes decays as e^(−0.5 t): 60 s leave ~1e-13 rad/s.
        for _ in 0..6000 {
            b.step(0.01).unwrap();
        }
        let x = sensors(b.as_ref());
        let (q1, q2) = (x[0], x[1]);
        let g = 9.81;
        let elbow = 0.5 * g * 0.25 * (q1 + q2).sin();
        let shoulder = elbow + g * (1.0 * 0.3 + 0.5 * 0.3) * q1.sin();
        assert!((x[3] - 8.0 * (0.4 - q1)).abs() < 1e-6, "{x:?}");
        assert!((x[4] - 2.0 * (0.2 - q2)).abs() < 1e-6, "{x:?}");
        assert!(
            (x[3] - shoulder).abs() < 1e-6,
            "shoulder {} vs {shoulder}",
            x[3]
        );
        assert!((x[4] - elbow).abs() < 1e-6, "elbow {} vs {elbow}", x[4]);
        // The fixed tendon is the sum of the angles.
        assert!((x[2] - (q1 + q2)).abs() < 1e-12);
        assert!((b.time() - 60.0).abs() < 1e-9);
        // Commands beyond ±1 are clipped to the ranges' ends: the same motion as ±1.
        let clipped = |y: [f64; 2]| {
            let mut b = body(&example(), "joints").unwrap();
            b.set_motors(&y);
            b.step(0.1).unwrap();
            sensors(b.as_ref())
        };
        assert_eq!(clipped([5.0, -5.0]), clipped([1.0, -1.0]));
        assert_ne!(clipped([0.9, -0.9]), clipped([1.0, -1.0]));
    }

    #[test]
    fn a_push_moves_the_part_and_a_rerun_is_bit_identical() {
        let run = || {
            let mut b = body(&example(), "joints").unwrap();
            b.push("fore", [5.0, 0.0, 0.0], 0.1).unwrap();
            let mut path = Vec::new();
            for k in 0..100 {
                b.set_motors(&[(k as f64 * 0.1).sin(), 0.0]);
                b.step(0.01).unwrap();
                path.extend(sensors(b.as_ref()));
                path.extend(probes(b.as_ref()));
            }
            path
        };
        let (a, b) = (run(), run());
        assert_eq!(
            a.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            b.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        // 0.5 N·s along +x on the forearm swings it forwards: fore_x (index 2 + 3) goes positive
        // at first, while nothing is commanded yet to move it.
        let mut b = body(&example(), "joints").unwrap();
        b.push("fore", [5.0, 0.0, 0.0], 0.1).unwrap();
        for _ in 0..10 {
            b.step(0.01).unwrap();
        }
        let mut parts = b.parts();
        let fore = parts.pop().unwrap();
        assert_eq!(fore.0, "fore");
        assert!(fore.1[0] > 0.005, "{fore:?}");
        let e = b
            .push("hand", [1.0, 0.0, 0.0], 0.1)
            .unwrap_err()
            .to_string();
        assert!(e.contains("upper, fore"), "{e}");
    }

    #[test]
    fn bad_models_are_refused_with_the_reason() {
        let e = body("/nonexistent/arm.xml", "joints")
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("body.model") && e.contains("exists"), "{e}");
        let e = body("", "joints").err().unwrap().to_string();
        assert!(e.contains("body.model"), "{e}");
        let dir = std::env::temp_dir().join(format!("somalab-mjcf-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let write = |name: &str, xml: &str| {
            let f = dir.join(name);
            std::fs::write(&f, xml).unwrap();
            f.display().to_string()
        };
        let idle = write(
            "idle.xml",
            r#"<mujoco><worldbody><body><joint type="hinge"/><geom size="0.1"/></body></worldbody></mujoco>"#,
        );
        let e = body(&idle, "joints").err().unwrap().to_string();
        assert!(e.contains("no <actuator>"), "{e}");
        let broken = write("broken.xml", "<mujoco><worldbody><body>");
        let e = body(&broken, "joints").err().unwrap().to_string();
        assert!(e.contains("MuJoCo cannot load it"), "{e}");
        let e = body(&idle.replace("idle", "none"), "joints")
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("exists"), "{e}");
        // MuJoCo lets a joint and its motor share a name; the record's columns may not.
        let same = write(
            "same.xml",
            r#"<mujoco><worldbody><body><joint name="hip" type="hinge"/><geom size="0.1"/></body></worldbody>
               <actuator><motor name="hip" joint="hip"/></actuator></mujoco>"#,
        );
        let b = body(&same, "joints").unwrap();
        assert_eq!(names(b.sensors()), ["hip"]);
        assert_eq!(names(b.motors()), ["hip_actuator"]);
        let e = body(&same, "tendons").err().unwrap().to_string();
        assert!(e.contains("body.sensors") && e.contains("0 tendons"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
