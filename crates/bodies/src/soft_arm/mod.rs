//! The 4-segment pneumatic soft arm of docs/model/reservoir.md §4 (after Eder, Hisch & Hauser 2018): plates
//! joined by constant-curvature segments, each moved by three McKibben muscles at 120° against
//! three preloaded springs, with first-order pressure dynamics, gravity, an optional tip payload,
//! and the 48 body sensors of §4.6 (per segment 3 stretch, 3 pressure, 3 accelerometer, 3 gyro).
//!
//! The model is an in-house 3n-DOF Lagrangian chain (§4.5): M(q) q̈ = τ, with the mass matrix
//! built from closed-form plate Jacobians (the left Jacobian of SO(3)) and every line force
//! mapped by virtual work.
//! The velocity-product terms h(q, q̇) are dropped (allowed by §4.5: centripetal terms are about
//! 2 % of g at the arm's speeds); the tests show that the unforced arm still loses energy
//! monotonically.

pub mod body;
mod geometry;
#[cfg(test)]
mod tests;

pub use geometry::{
    forward, left_jacobian, line_length, on_plate, rotation, segment_pose,
    segment_pose_derivatives, Pose, Tangent,
};

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use somalab_core::{Error, Rng, SimFailure};

/// Standard gravity, m/s².
pub const G: f64 = 9.81;
/// Sensors per segment (3 stretch, 3 pressure, 3 accelerometer, 3 gyro).
pub const SENSORS_PER_SEGMENT: usize = 12;
/// Muscle angles on the plate (φ₁ = 90°, φ₂ = 210°, φ₃ = 330°; docs/model/reservoir.md §3.1).
pub const MUSCLE_ANGLES_DEG: [f64; 3] = [90.0, 210.0, 330.0];
/// Spring angles on the plate (between the muscles).
pub const SPRING_ANGLES_DEG: [f64; 3] = [30.0, 150.0, 270.0];

/// How the base is mounted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mount {
    /// Base on top, the arm hangs tip-down (default; fits the paper's tracker below the arm).
    Hanging,
    /// Base at the bottom, the arm stands up against gravity.
    Upright,
}

/// Parameters of the arm (defaults: docs/model/reservoir.md §4.2).
#[derive(Debug, Clone, PartialEq)]
pub struct SoftArmConfig {
    /// Number of segments.
    pub segments: usize,
    /// Total length, m (split equally into segment chords ℓ₀).
    pub length: f64,
    /// Mass of each distal plate, kg.
    pub plate_mass: f64,
    /// Plate radius for the thin-disc inertia, m.
    pub plate_radius: f64,
    /// Muscle attachment radius r_m, m.
    pub muscle_radius: f64,
    /// Spring attachment radius, m.
    pub spring_radius: f64,
    /// Spring stiffness k_s, N/m.
    pub spring_stiffness: f64,
    /// Spring free length beyond ℓ₀ (compression preload), m.
    pub spring_preload: f64,
    /// Muscle bladder radius r₀, m (A₀ = π r₀²).
    pub pam_radius: f64,
    /// Braid angle α₀ of the McKibben muscle, degrees.
    pub pam_braid_deg: f64,
    /// Lowest pressure, bar (commands are clipped here).
    pub p_min: f64,
    /// Highest pressure, bar.
    pub p_max: f64,
    /// Pressure time constant τ_p, s.
    pub tau_p: f64,
    /// Pressure slew limit, bar/s (0: none).
    pub slew_limit: f64,
    /// Volume coupling β of ṗ −= β p L̇/ℓ₀ (0: none).
    pub volume_coupling: f64,
    /// Bending damping, N·m·s/rad (10: a step overshoots by 5 %; docs/model/reservoir.md §4.2's 2 rings
    /// with 29 % overshoot, which is no low-pass body).
    pub damping_bend: f64,
    /// Axial damping, N·s/m.
    pub damping_axial: f64,
    /// Soft limit of the bend angle ‖κ‖ per segment, rad.
    pub bend_limit: f64,
    /// Lower soft limit of the extension e, m.
    pub extension_min: f64,
    /// Upper soft limit of the extension e, m.
    pub extension_max: f64,
    /// Mounting.
    pub mount: Mount,
    /// Relative Gaussian spread of each muscle gain, each τ_p and each spring stiffness.
    pub heterogeneity: f64,
    /// Integrator substeps per control period.
    pub substeps: usize,
    /// Control (sampling) period Δ, s.
    pub control_dt: f64,
    /// Point mass at the tip plate, kg.
    pub payload: f64,
    /// Multiplier of every sensor-noise σ and bias (1: the §4.6 values, 0: noise-free).
    pub sensor_noise: f64,
    /// Seed of the heterogeneity and the sensor noise.
    pub seed: u64,
}

impl Default for SoftArmConfig {
    fn default() -> Self {
        Self {
            segments: 4,
            length: 1.05,
            plate_mass: 1.2,
            plate_radius: 0.08,
            muscle_radius: 0.06,
            spring_radius: 0.06,
            spring_stiffness: 6000.0,
            spring_preload: 0.03,
            pam_radius: 0.006,
            pam_braid_deg: 25.0,
            p_min: 1.0,
            p_max: 3.0,
            tau_p: 0.3,
            slew_limit: 0.0,
            volume_coupling: 0.0,
            damping_bend: 10.0,
            damping_axial: 60.0,
            bend_limit: 0.6,
            extension_min: -0.08,
            extension_max: 0.03,
            mount: Mount::Hanging,
            heterogeneity: 0.03,
            substeps: 100,
            control_dt: 0.1,
            payload: 0.0,
            sensor_noise: 1.0,
            seed: 1,
        }
    }
}

impl SoftArmConfig {
    /// Checks every value; errors name the key (as in a scenario's `[task]` table) and the fix.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |key: &str, value: f64, expected: &str| {
            Err(Error::BadValue {
                key: key.into(),
                value: value.to_string(),
                expected: expected.into(),
            })
        };
        let positive = [
            ("length", self.length),
            ("plate_mass", self.plate_mass),
            ("plate_radius", self.plate_radius),
            ("muscle_radius", self.muscle_radius),
            ("spring_radius", self.spring_radius),
            ("spring_stiffness", self.spring_stiffness),
            ("pam_radius", self.pam_radius),
            ("tau_p", self.tau_p),
            ("control_dt", self.control_dt),
            ("bend_limit", self.bend_limit),
        ];
        for (k, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return bad(k, v, "a finite number > 0");
            }
        }
        if self.segments == 0 || self.segments > 16 {
            return bad("segments", self.segments as f64, "1 to 16 segments");
        }
        if !(self.p_min >= 0.0 && self.p_max > self.p_min) {
            return bad(
                "p_max",
                self.p_max,
                &format!("a pressure above p_min = {} bar", self.p_min),
            );
        }
        if !(self.pam_braid_deg > 5.0 && self.pam_braid_deg < 54.0) {
            return bad(
                "pam_braid_deg",
                self.pam_braid_deg,
                "a braid angle in (5°, 54°); above 54.7° a McKibben muscle cannot contract",
            );
        }
        if !(self.extension_min < 0.0 && self.extension_max > 0.0) {
            return bad(
                "extension_min",
                self.extension_min,
                "extension_min < 0 < extension_max",
            );
        }
        for (k, v) in [
            ("payload", self.payload),
            ("heterogeneity", self.heterogeneity),
            ("slew_limit", self.slew_limit),
            ("volume_coupling", self.volume_coupling),
            ("damping_bend", self.damping_bend),
            ("damping_axial", self.damping_axial),
            ("sensor_noise", self.sensor_noise),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(k, v, "a finite number ≥ 0");
            }
        }
        if self.heterogeneity > 0.3 {
            return bad(
                "heterogeneity",
                self.heterogeneity,
                "a relative spread ≤ 0.3 (30 %); larger spreads make negative gains possible",
            );
        }
        if self.substeps == 0 || self.control_dt / self.substeps as f64 > 0.004 {
            return bad(
                "substeps",
                self.substeps as f64,
                "enough substeps for an integrator step ≤ 4 ms (the axial modes are near 40 Hz)",
            );
        }
        Ok(())
    }

    /// Segment chord length ℓ₀, m.
    pub fn chord(&self) -> f64 {
        self.length / self.segments as f64
    }
}

/// A stiff spring–damper holding the tip's horizontal position (docs/model/reservoir.md §4.7, E3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clamp {
    /// World (x, y) the tip is held at, m.
    pub target: [f64; 2],
    /// Stiffness, N/m.
    pub stiffness: f64,
    /// Damping, N·s/m.
    pub damping: f64,
}

/// Noise σ of each sensor group (docs/model/reservoir.md §4.6), in the units the sensors report.
struct Noise {
    stretch: f64,
    pressure: f64,
    acc: f64,
    acc_bias: f64,
    gyro: f64,
    tracker: f64,
}

/// Buffers the integrator reuses every substep, so that it allocates nothing.
struct Work {
    tau: DVector<f64>,
    damping: DMatrix<f64>,
    mass: DMatrix<f64>,
    tmp: DMatrix<f64>,
    q: Vec<f64>,
    segments: Vec<(Matrix3<f64>, Vector3<f64>)>,
    /// How each segment's pose moves with its three coordinates ([`segment_pose_derivatives`]),
    /// and the q they were made at: the next substep's line forces use the same ones.
    tangents: Vec<[Tangent; 3]>,
    at: Vec<f64>,
    /// 1 − exp(−dt/τ_k) of each muscle's pressure lag, and the dt it was made for.
    lag_step: Vec<f64>,
    lag_dt: f64,
}

impl Work {
    fn new(segments: usize) -> Self {
        let dof = 3 * segments;
        Self {
            tau: DVector::zeros(dof),
            damping: DMatrix::zeros(dof, dof),
            mass: DMatrix::zeros(dof, dof),
            tmp: DMatrix::zeros(3, dof),
            q: vec![0.0; dof],
            segments: Vec::with_capacity(segments),
            tangents: Vec::with_capacity(segments),
            at: Vec::with_capacity(dof),
            lag_step: Vec::with_capacity(dof),
            lag_dt: f64::NAN,
        }
    }
}

/// The simulated arm.
pub struct SoftArm {
    cfg: SoftArmConfig,
    chord: f64,
    base: Matrix3<f64>,
    q: DVector<f64>,
    qd: DVector<f64>,
    pressure: Vec<f64>,
    command: Vec<f64>,
    gain: Vec<f64>,
    tau: Vec<f64>,
    spring_k: Vec<f64>,
    pam_a: f64,
    pam_b: f64,
    area: f64,
    clamp: Option<Clamp>,
    time: f64,
    poses: Vec<(Vector3<f64>, Matrix3<f64>)>,
    jv: Vec<DMatrix<f64>>,
    jw: Vec<DMatrix<f64>>,
    last_v: Vec<Vector3<f64>>,
    acc_mean: Vec<Vector3<f64>>,
    gyro_mean: Vec<Vector3<f64>>,
    acc_bias: Vec<Vector3<f64>>,
    muscle_rate: Vec<f64>,
    /// Where the three muscles, then the three springs, meet each plate (plate frame).
    line_points: [Vector3<f64>; 6],
    noise: Noise,
    work: Work,
    rng_stretch: Rng,
    rng_pressure: Rng,
    rng_imu: Rng,
    rng_tracker: Rng,
}

/// Plate poses into `out` (indices as [`forward`]'s) from each segment's own pose, starting at
/// the base.
fn compose(
    segs: &[(Matrix3<f64>, Vector3<f64>)],
    base: &Matrix3<f64>,
    out: &mut Vec<(Vector3<f64>, Matrix3<f64>)>,
) {
    out.clear();
    let (mut p, mut r) = (Vector3::zeros(), *base);
    for &(rot, d) in segs {
        p += r * d;
        r *= rot;
        out.push((p, r));
    }
}
const BEND_LIMIT_STIFFNESS: f64 = 500.0;
const EXTENSION_LIMIT_STIFFNESS: f64 = 1e5;

impl SoftArm {
    /// A straight arm at rest with every pressure at the centre of the range.
    pub fn new(cfg: SoftArmConfig) -> Result<Self, Error> {
        cfg.validate()?;
        let n = cfg.segments;
        let muscles = 3 * n;
        let mut het = Rng::derive(cfg.seed, 101);
        let spread = |rng: &mut Rng| (1.0 + cfg.heterogeneity * rng.normal()).max(0.1);
        let gain: Vec<f64> = (0..muscles).map(|_| spread(&mut het)).collect();
        let tau: Vec<f64> = (0..muscles).map(|_| cfg.tau_p * spread(&mut het)).collect();
        let spring_k: Vec<f64> = (0..muscles)
            .map(|_| cfg.spring_stiffness * spread(&mut het))
            .collect();
        let alpha = cfg.pam_braid_deg.to_radians();
        let mut rng_imu = Rng::derive(cfg.seed, 104);
        let s = cfg.sensor_noise;
        let noise = Noise {
            stretch: 0.2e-3 * 10.0 * s,
            pressure: 0.005 * s,
            acc: 0.02 / G * s,
            acc_bias: 0.05 / G * s,
            gyro: 0.005 * s,
            tracker: 0.5e-3 * s,
        };
        let acc_bias = (0..n)
            .map(|_| {
                Vector3::new(rng_imu.normal(), rng_imu.normal(), rng_imu.normal()) * noise.acc_bias
            })
            .collect();
        let base = match cfg.mount {
            Mount::Hanging => Matrix3::identity(),
            Mount::Upright => Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0)),
        };
        let mid = 0.5 * (cfg.p_min + cfg.p_max);
        let mut arm = Self {
            chord: cfg.chord(),
            base,
            q: DVector::zeros(3 * n),
            qd: DVector::zeros(3 * n),
            pressure: vec![mid; muscles],
            command: vec![mid; muscles],
            gain,
            tau,
            spring_k,
            pam_a: 3.0 / alpha.tan().powi(2),
            pam_b: 1.0 / alpha.sin().powi(2),
            area: std::f64::consts::PI * cfg.pam_radius * cfg.pam_radius,
            clamp: None,
            time: 0.0,
            poses: Vec::with_capacity(n),
            jv: vec![DMatrix::zeros(3, 3 * n); n],
            jw: vec![DMatrix::zeros(3, 3 * n); n],
            last_v: vec![Vector3::zeros(); n],
            acc_mean: vec![Vector3::zeros(); n],
            gyro_mean: vec![Vector3::zeros(); n],
            acc_bias,
            muscle_rate: vec![0.0; muscles],
            line_points: [
                on_plate(cfg.muscle_radius, MUSCLE_ANGLES_DEG[0].to_radians()),
                on_plate(cfg.muscle_radius, MUSCLE_ANGLES_DEG[1].to_radians()),
                on_plate(cfg.muscle_radius, MUSCLE_ANGLES_DEG[2].to_radians()),
                on_plate(cfg.spring_radius, SPRING_ANGLES_DEG[0].to_radians()),
                on_plate(cfg.spring_radius, SPRING_ANGLES_DEG[1].to_radians()),
                on_plate(cfg.spring_radius, SPRING_ANGLES_DEG[2].to_radians()),
            ],
            noise,
            work: Work::new(n),
            rng_stretch: Rng::derive(cfg.seed, 102),
            rng_pressure: Rng::derive(cfg.seed, 103),
            rng_imu,
            rng_tracker: Rng::derive(cfg.seed, 105),
            cfg,
        };
        arm.kinematics();
        arm.static_imu();
        Ok(arm)
    }

    /// The configuration the arm was built with.
    pub fn config(&self) -> &SoftArmConfig {
        &self.cfg
    }

    /// Number of sensors (12 per segment, 48 for the default arm).
    pub fn n_sensors(&self) -> usize {
        SENSORS_PER_SEGMENT * self.cfg.segments
    }

    /// Sensor names in output order: `s{k}.stretch{i}`, `s{k}.pressure{i}`, `s{k}.acc_{x,y,z}`,
    /// `s{k}.gyro_{x,y,z}` for segment k = 1..n and muscle i = 1..3 (docs/model/reservoir.md §4.6).
    pub fn sensor_names(&self) -> Vec<String> {
        let mut v = Vec::with_capacity(self.n_sensors());
        for s in 1..=self.cfg.segments {
            for i in 1..=3 {
                v.push(format!("s{s}.stretch{i}"));
            }
            for i in 1..=3 {
                v.push(format!("s{s}.pressure{i}"));
            }
            for a in ["x", "y", "z"] {
                v.push(format!("s{s}.acc_{a}"));
            }
            for a in ["x", "y", "z"] {
                v.push(format!("s{s}.gyro_{a}"));
            }
        }
        v
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Generalised coordinates (a, b, e) per segment.
    pub fn q(&self) -> &[f64] {
        self.q.as_slice()
    }

    /// Generalised velocities.
    pub fn qd(&self) -> &[f64] {
        self.qd.as_slice()
    }

    /// Measured-free pressure states p_{s,i}, bar (segment-major).
    pub fn pressures(&self) -> &[f64] {
        &self.pressure
    }

    /// Commands the same three pressures (bar) to every segment; they are clipped to the range.
    pub fn command(&mut self, m: [f64; 3]) {
        let (lo, hi) = (self.cfg.p_min, self.cfg.p_max);
        for (k, c) in self.command.iter_mut().enumerate() {
            *c = m[k % 3].clamp(lo, hi);
        }
    }

    /// Every segment's end plate centre in the world, base first, tip last, m.
    pub fn plate_centres(&self) -> impl Iterator<Item = Vector3<f64>> + '_ {
        self.poses.iter().map(|p| p.0)
    }

    /// Tip plate centre in the world, m.
    pub fn tip(&self) -> Vector3<f64> {
        self.poses[self.cfg.segments - 1].0
    }

    /// Tracker reading: the tip's horizontal position with 0.5 mm noise (evaluation only).
    pub fn tracker(&mut self) -> [f64; 2] {
        let t = self.tip();
        let s = self.noise.tracker;
        [
            t.x + s * self.rng_tracker.normal(),
            t.y + s * self.rng_tracker.normal(),
        ]
    }

    /// The tip payload now, kg.
    pub fn payload(&self) -> f64 {
        self.cfg.payload
    }

    /// Sets the tip payload, kg (adding or removing mass at any step).
    pub fn set_payload(&mut self, mass: f64) -> Result<(), Error> {
        if !(mass.is_finite() && mass >= 0.0) {
            return Err(Error::BadValue {
                key: "payload".into(),
                value: mass.to_string(),
                expected: "a mass ≥ 0 kg".into(),
            });
        }
        self.cfg.payload = mass;
        Ok(())
    }

    /// Holds (or releases, with `None`) the tip.
    pub fn set_clamp(&mut self, clamp: Option<Clamp>) {
        self.clamp = clamp;
    }

    /// An impulse `j` (N·s, world frame) on the tip: Δq̇ = M⁻¹ J_Pᵀ j.
    pub fn impulse(&mut self, j: [f64; 3]) -> Result<(), Error> {
        let tip = self.cfg.segments - 1;
        let gen = self.jv[tip].transpose() * DVector::from_column_slice(&j);
        let m = self.mass_matrix();
        let dq = m
            .cholesky()
            .ok_or_else(|| Error::Numerical {
                what: "the soft arm's step".into(),
                reason: "the mass matrix is not positive definite".into(),
            })?
            .solve(&gen);
        self.qd += dq;
        Ok(())
    }

    /// The 3n sensor readings of the last control interval, with noise (docs/model/reservoir.md §4.6).
    pub fn sense(&mut self) -> Vec<f64> {
        let mut out = vec![0.0; self.n_sensors()];
        self.sense_into(&mut out);
        out
    }

    /// [`SoftArm::sense`] into `out` (of [`SoftArm::n_sensors`] values), without allocating.
    pub fn sense_into(&mut self, out: &mut [f64]) {
        let n = self.cfg.segments;
        let mut k = 0;
        let mut put = |v: f64| {
            out[k] = v;
            k += 1;
        };
        for s in 0..n {
            for i in 0..3 {
                let l = self.muscle_length(s, i) * 10.0;
                put(l + self.noise.stretch * self.rng_stretch.normal());
            }
            for i in 0..3 {
                let p = self.pressure[3 * s + i];
                put(p + self.noise.pressure * self.rng_pressure.normal());
            }
            let acc = self.acc_mean[s] / G + self.acc_bias[s];
            for a in 0..3 {
                put(acc[a] + self.noise.acc * self.rng_imu.normal());
            }
            for a in 0..3 {
                put(self.gyro_mean[s][a] + self.noise.gyro * self.rng_imu.normal());
            }
        }
    }

    /// Length of muscle `i` of segment `s`, m.
    pub fn muscle_length(&self, s: usize, i: usize) -> f64 {
        let q = &self.q.as_slice()[3 * s..3 * s + 3];
        line_length(
            q[0],
            q[1],
            q[2],
            self.chord,
            self.cfg.muscle_radius,
            MUSCLE_ANGLES_DEG[i].to_radians(),
        )
    }

    /// Advances one control period Δ; fails when the state goes non-finite or far out of range.
    pub fn advance(&mut self) -> Result<(), SimFailure> {
        let steps = self.cfg.substeps;
        let dt = self.cfg.control_dt / steps as f64;
        let n = self.cfg.segments;
        let mut acc_sum = vec![Vector3::zeros(); n];
        let mut gyro_sum = vec![Vector3::zeros(); n];
        for _ in 0..steps {
            self.substep(dt, &mut acc_sum, &mut gyro_sum);
        }
        for s in 0..n {
            self.acc_mean[s] = acc_sum[s] / steps as f64;
            self.gyro_mean[s] = gyro_sum[s] / steps as f64;
        }
        for (k, v) in self.q.iter().enumerate() {
            let limit = if k % 3 == 2 { 0.5 } else { 3.0 };
            if !v.is_finite() || v.abs() > limit {
                return Err(SimFailure {
                    time: self.time,
                    channel: format!(
                        "segment {} {}",
                        k / 3 + 1,
                        ["bend a", "bend b", "extension"][k % 3]
                    ),
                    value: *v,
                    reason: "the arm left its physical range; lower the payload or the \
                             pressures, or raise substeps"
                        .into(),
                });
            }
        }
        Ok(())
    }

    /// Total mechanical energy at the current pressures, J: kinetic, gravity, springs, and the
    /// muscles' potential U = p A₀ (a L³/(3ℓ₀²) − b L) (the McKibben force is conservative at a
    /// fixed pressure).
    pub fn energy(&self) -> f64 {
        let m = self.mass_matrix();
        let kinetic = 0.5 * self.qd.dot(&(&m * &self.qd));
        let mut v = 0.0;
        for (b, (p, _)) in self.poses.iter().enumerate() {
            v += self.body_mass(b) * G * p.z;
        }
        for s in 0..self.cfg.segments {
            let q = &self.q.as_slice()[3 * s..3 * s + 3];
            for i in 0..3 {
                let ls = line_length(
                    q[0],
                    q[1],
                    q[2],
                    self.chord,
                    self.cfg.spring_radius,
                    SPRING_ANGLES_DEG[i].to_radians(),
                );
                let d = self.chord + self.cfg.spring_preload - ls;
                v += 0.5 * self.spring_k[3 * s + i] * d * d;
                let lm = self.muscle_length(s, i);
                let pa = self.gain[3 * s + i] * self.pressure[3 * s + i] * 1e5 * self.area;
                let l0 = self.chord;
                let u = |l: f64| pa * (self.pam_a * l * l * l / (3.0 * l0 * l0) - self.pam_b * l);
                let slack = l0 * (self.pam_b / self.pam_a).sqrt();
                v += u(lm.max(slack));
            }
        }
        kinetic + v
    }

    fn body_mass(&self, b: usize) -> f64 {
        self.cfg.plate_mass
            + if b + 1 == self.cfg.segments {
                self.cfg.payload
            } else {
                0.0
            }
    }

    /// Plate poses and their Jacobians, in closed form.
    ///
    /// Moving q_j (segment s = j/3) moves plate s and every plate after it rigidly with segment
    /// s's distal plate. With Q the orientation of the plate before segment s and (ω_j, δ_j) how
    /// the segment's own pose moves ([`segment_pose_derivatives`]), plate b ≥ s moves by
    /// Q δ_j + (Q ω_j) × (p_b − p_s) and turns by Q ω_j; the plates before s do not move.
    fn kinematics(&mut self) {
        let n = self.cfg.segments;
        let mut q = std::mem::take(&mut self.work.q);
        let mut segs = std::mem::take(&mut self.work.segments);
        let mut tangents = std::mem::take(&mut self.work.tangents);
        q.clear();
        q.extend_from_slice(self.q.as_slice());
        segs.clear();
        tangents.clear();
        for c in q.chunks(3) {
            let (pose, t) = segment_pose_derivatives(c[0], c[1], c[2], self.chord);
            segs.push(pose);
            tangents.push(t);
        }
        compose(&segs, &self.base, &mut self.poses);
        for j in 0..3 * n {
            let s = j / 3;
            let before = if s == 0 {
                self.base
            } else {
                self.poses[s - 1].1
            };
            let (w, shift) = tangents[s][j % 3];
            let (w, shift) = (before * w, before * shift);
            let ps = self.poses[s].0;
            for b in 0..n {
                let (dv, dw) = if b < s {
                    (Vector3::zeros(), Vector3::zeros())
                } else {
                    (shift + w.cross(&(self.poses[b].0 - ps)), w)
                };
                self.jv[b].set_column(j, &dv);
                self.jw[b].set_column(j, &dw);
            }
        }
        self.work.at.clear();
        self.work.at.extend_from_slice(&q);
        self.work.q = q;
        self.work.segments = segs;
        self.work.tangents = tangents;
    }

    /// M = Σ_b m_b J_vᵀJ_v + J_ωᵀ (R I Rᵀ) J_ω into `m`, with `tmp` (3 × dof) as scratch.
    ///
    /// Plate b moves only with the coordinates of segments 0..=b, so it adds to the leading
    /// 3(b + 1) × 3(b + 1) block only; the lower triangle is summed column pair by column pair
    /// (the matrices are small: loops beat general products here) and mirrored.
    fn fill_mass_matrix(&self, m: &mut DMatrix<f64>, tmp: &mut DMatrix<f64>) {
        let r = self.cfg.plate_radius;
        let mp = self.cfg.plate_mass;
        let inertia = Matrix3::from_diagonal(&Vector3::new(
            mp * r * r / 4.0,
            mp * r * r / 4.0,
            mp * r * r / 2.0,
        ));
        let dof = m.nrows();
        m.fill(0.0);
        let out = m.as_mut_slice();
        let col = |c: &[f64], i: usize| Vector3::new(c[3 * i], c[3 * i + 1], c[3 * i + 2]);
        for b in 0..self.cfg.segments {
            let rot = self.poses[b].1;
            let iw = rot * inertia * rot.transpose();
            let mass = self.body_mass(b);
            let k = 3 * (b + 1);
            let (jv, jw) = (self.jv[b].as_slice(), self.jw[b].as_slice());
            let turned = tmp.as_mut_slice();
            for j in 0..k {
                let t = iw * col(jw, j);
                turned[3 * j..3 * j + 3].copy_from_slice(t.as_slice());
            }
            for j in 0..k {
                let (vj, tj) = (col(jv, j), col(turned, j));
                for i in j..k {
                    out[j * dof + i] += mass * col(jv, i).dot(&vj) + col(jw, i).dot(&tj);
                }
            }
        }
        for j in 0..dof {
            for i in j + 1..dof {
                out[i * dof + j] = out[j * dof + i];
            }
        }
    }

    fn mass_matrix(&self) -> DMatrix<f64> {
        let dof = 3 * self.cfg.segments;
        let mut m = DMatrix::zeros(dof, dof);
        let mut tmp = DMatrix::zeros(3, dof);
        self.fill_mass_matrix(&mut m, &mut tmp);
        m
    }

    /// Generalised forces of the lines of segment `s` (muscles pull, springs push), by virtual
    /// work with ∂L/∂q_j = n̂ · (δ_j + ω_j × R x) for a line from x on the proximal plate to x on
    /// the distal one along the unit vector n̂ ([`segment_pose_derivatives`]); also records the
    /// muscles' L̇.
    fn line_forces(&mut self, s: usize, tau: &mut DVector<f64>) {
        let q = [self.q[3 * s], self.q[3 * s + 1], self.q[3 * s + 2]];
        let qd = [self.qd[3 * s], self.qd[3 * s + 1], self.qd[3 * s + 2]];
        // The pose and tangents the last kinematics made, when made at this q (they are after
        // every substep); otherwise made here, by the same function.
        let cached = self
            .work
            .at
            .get(3 * s..3 * s + 3)
            .is_some_and(|a| a.iter().zip(&q).all(|(x, y)| x.to_bits() == y.to_bits()));
        let ((rot, shift), tangents) = if cached {
            (self.work.segments[s], self.work.tangents[s])
        } else {
            segment_pose_derivatives(q[0], q[1], q[2], self.chord)
        };
        let mut centre = [0.0; 6];
        let mut grad = [[0.0; 3]; 6];
        for (l, x) in self.line_points.iter().enumerate() {
            let turned = rot * x;
            let span = shift + turned - x;
            let length = span.norm();
            centre[l] = length;
            let along = span / length;
            for (j, (w, delta)) in tangents.iter().enumerate() {
                grad[l][j] = along.dot(&(delta + w.cross(&turned)));
            }
        }
        let l0 = self.chord;
        for l in 0..6 {
            let rate: f64 = (0..3).map(|j| grad[l][j] * qd[j]).sum();
            let force = if l < 3 {
                let k = 3 * s + l;
                self.muscle_rate[k] = rate;
                let stretch = centre[l] / l0;
                let pa = self.gain[k] * self.pressure[k] * 1e5 * self.area;
                -(pa * (self.pam_a * stretch * stretch - self.pam_b)).max(0.0)
            } else {
                self.spring_k[3 * s + l - 3] * (l0 + self.cfg.spring_preload - centre[l])
            };
            for j in 0..3 {
                tau[3 * s + j] += force * grad[l][j];
            }
        }
    }

    fn substep(&mut self, dt: f64, acc_sum: &mut [Vector3<f64>], gyro_sum: &mut [Vector3<f64>]) {
        let n = self.cfg.segments;
        let mut tau = std::mem::take(&mut self.work.tau);
        let mut damping = std::mem::take(&mut self.work.damping);
        let mut mass = std::mem::take(&mut self.work.mass);
        let mut tmp = std::mem::take(&mut self.work.tmp);
        tau.fill(0.0);
        damping.fill(0.0);
        for s in 0..n {
            self.line_forces(s, &mut tau);
            let (a, b, e) = (self.q[3 * s], self.q[3 * s + 1], self.q[3 * s + 2]);
            damping[(3 * s, 3 * s)] = self.cfg.damping_bend;
            damping[(3 * s + 1, 3 * s + 1)] = self.cfg.damping_bend;
            damping[(3 * s + 2, 3 * s + 2)] = self.cfg.damping_axial;
            let bend = (a * a + b * b).sqrt();
            if bend > self.cfg.bend_limit {
                let f = BEND_LIMIT_STIFFNESS * (bend - self.cfg.bend_limit) / bend;
                tau[3 * s] -= f * a;
                tau[3 * s + 1] -= f * b;
            }
            if e > self.cfg.extension_max {
                tau[3 * s + 2] -= EXTENSION_LIMIT_STIFFNESS * (e - self.cfg.extension_max);
            } else if e < self.cfg.extension_min {
                tau[3 * s + 2] -= EXTENSION_LIMIT_STIFFNESS * (e - self.cfg.extension_min);
            }
        }
        let gravity = Vector3::new(0.0, 0.0, -G);
        for b in 0..n {
            tau.gemv_tr(1.0, &self.jv[b], &(gravity * self.body_mass(b)), 1.0);
        }
        if let Some(c) = self.clamp {
            let tip = n - 1;
            let p = self.poses[tip].0;
            let f = Vector3::new(
                -c.stiffness * (p.x - c.target[0]),
                -c.stiffness * (p.y - c.target[1]),
                0.0,
            );
            tau.gemv_tr(1.0, &self.jv[tip], &f, 1.0);
            let jxy = self.jv[tip].rows(0, 2);
            damping.gemm_tr(c.damping, &jxy, &jxy, 1.0);
        }
        // Damping is integrated implicitly, (M + dt C) Δq̇ = dt (τ − C q̇): the light tip plate
        // makes c/m of the bending modes exceed 2/dt, where an explicit step would blow up.
        tau.gemv(-1.0, &damping, &self.qd, 1.0);
        self.fill_mass_matrix(&mut mass, &mut tmp);
        for (m, c) in mass.iter_mut().zip(damping.iter()) {
            *m += dt * c;
        }
        let dof = 3 * n;
        match nalgebra::Cholesky::new(mass) {
            Some(ch) => {
                ch.solve_mut(&mut tau);
                self.work.mass = ch.unpack_dirty();
            }
            None => {
                tau.fill(f64::NAN);
                self.work.mass = DMatrix::zeros(dof, dof);
            }
        }
        self.qd.axpy(dt, &tau, 1.0);
        self.q.axpy(dt, &self.qd, 1.0);
        self.work.tau = tau;
        self.work.damping = damping;
        self.work.tmp = tmp;
        self.time += dt;
        // Pressures: exact first-order step towards the command, then the optional slew limit
        // and volume coupling.
        if self.work.lag_dt.to_bits() != dt.to_bits() {
            self.work.lag_step.clear();
            self.work
                .lag_step
                .extend(self.tau.iter().map(|t| 1.0 - (-dt / t).exp()));
            self.work.lag_dt = dt;
        }
        for k in 0..3 * n {
            let target = self.command[k];
            let mut dp = (target - self.pressure[k]) * self.work.lag_step[k];
            if self.cfg.slew_limit > 0.0 {
                let cap = self.cfg.slew_limit * dt;
                dp = dp.clamp(-cap, cap);
            }
            dp -=
                self.cfg.volume_coupling * self.pressure[k] * self.muscle_rate[k] / self.chord * dt;
            self.pressure[k] = (self.pressure[k] + dp).max(0.0);
        }
        self.kinematics();
        for b in 0..n {
            let rot_t = self.poses[b].1.transpose();
            let mut v = Vector3::zeros();
            let mut w = Vector3::zeros();
            v.gemv(1.0, &self.jv[b], &self.qd, 0.0);
            w.gemv(1.0, &self.jw[b], &self.qd, 0.0);
            let a = (v - self.last_v[b]) / dt;
            self.last_v[b] = v;
            acc_sum[b] += rot_t * (a - gravity);
            gyro_sum[b] += rot_t * w;
        }
    }

    fn static_imu(&mut self) {
        let gravity = Vector3::new(0.0, 0.0, -G);
        for b in 0..self.cfg.segments {
            let rot_t = self.poses[b].1.transpose();
            self.acc_mean[b] = rot_t * (-gravity);
            self.gyro_mean[b] = Vector3::zeros();
            self.last_v[b] = Vector3::zeros();
        }
    }
}
