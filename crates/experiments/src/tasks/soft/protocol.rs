//! The learning protocol of docs/model/reservoir.md §1 on the soft arm: a settling pre-roll, teacher
//! forcing (phase A), the readout fit, and the closed loop (phase B), with the index alignment
//! of §1.5 (the readout maps the sensors sampled before command t to the value commanded at t).

use std::collections::VecDeque;

use somalab_bodies::soft_arm::{SoftArm, SoftArmConfig};
use somalab_brains::reservoir::{CommandMap, Readout, ReadoutFit, Trajectory};
use somalab_core::{Error, Rng};

/// Which sensors the readout sees (docs/model/reservoir.md §5, E11).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Features {
    /// All 48.
    All,
    /// The 12 pressure channels.
    Pressure,
    /// Stretch and IMU (36).
    StretchImu,
    /// Accelerometers and gyros (24).
    Imu,
    /// No body: the three pressures commanded one step before.
    NoBody,
}

/// Feature-set names in scenario files.
pub const FEATURE_NAMES: &[&str] = &["all", "pressure", "stretch_imu", "imu", "no_body"];

impl Features {
    /// From a scenario word.
    pub fn from_name(name: &str) -> Result<Self, Error> {
        Ok(match name {
            "all" => Features::All,
            "pressure" => Features::Pressure,
            "stretch_imu" => Features::StretchImu,
            "imu" => Features::Imu,
            "no_body" => Features::NoBody,
            other => {
                return Err(Error::BadValue {
                    key: "task.features".into(),
                    value: format!("\"{other}\""),
                    expected: format!("one of {}", FEATURE_NAMES.join(", ")),
                })
            }
        })
    }

    /// The word for this set.
    pub fn name(self) -> &'static str {
        FEATURE_NAMES[self as usize]
    }

    /// The features of one step from the 48 sensors and the previous command.
    pub fn select(self, sensors: &[f64], last_command: [f64; 3]) -> Vec<f64> {
        let keep = |j: usize| match self {
            Features::All => true,
            Features::Pressure => (3..6).contains(&(j % 12)),
            Features::StretchImu => !(3..6).contains(&(j % 12)),
            Features::Imu => j % 12 >= 6,
            Features::NoBody => false,
        };
        if self == Features::NoBody {
            return last_command.to_vec();
        }
        sensors
            .iter()
            .enumerate()
            .filter(|(j, _)| keep(*j))
            .map(|(_, v)| *v)
            .collect()
    }
}

/// Everything one run of the protocol needs.
#[derive(Debug, Clone)]
pub struct Setup {
    /// The arm.
    pub arm: SoftArmConfig,
    /// Output → pressures.
    pub map: CommandMap,
    /// Target of phase A.
    pub trajectory: Trajectory,
    /// Steps at command (0, 0) before phase A (not recorded).
    pub preroll: usize,
    /// Steps of phase A (k).
    pub collect: usize,
    /// Washout l.
    pub washout: usize,
    /// Steps of phase B.
    pub eval: usize,
    /// Readout fit.
    pub fit: ReadoutFit,
    /// Sensor subset.
    pub features: Features,
    /// σ_u of the noise added to the teacher's command (the targets stay clean).
    pub teacher_noise: f64,
    /// Extra command delay d, steps.
    pub extra_delay: usize,
    /// Payload during the pre-roll and phase A, kg.
    pub payload_learn: f64,
    /// Payload during phase B, kg.
    pub payload_eval: f64,
}

impl Setup {
    /// Checks the step counts.
    pub fn validate(&self) -> Result<(), Error> {
        if self.washout >= self.collect {
            return Err(Error::BadValue {
                key: "task.washout".into(),
                value: self.washout.to_string(),
                expected: format!(
                    "fewer steps than task.collect = {}: the washout drops the first steps of \
                     the data, so none would be left to fit",
                    self.collect
                ),
            });
        }
        let rows = self.collect - self.washout;
        if rows < 10 {
            return Err(Error::BadValue {
                key: "task.collect".into(),
                value: self.collect.to_string(),
                expected: format!(
                    "at least washout + 10 = {} steps of teacher forcing",
                    self.washout + 10
                ),
            });
        }
        Ok(())
    }
}

/// One control step of a trace.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Target (phase A) or reference (phase B) at this step.
    pub target: [f64; 2],
    /// Readout output (phase A: the offline prediction, filled after the fit).
    pub output: [f64; 2],
    /// Commanded pressures of this step, bar.
    pub command: [f64; 3],
    /// Measured pressures of segment 1, bar.
    pub pressure: [f64; 3],
    /// Tracker reading of the tip (x, y), m (0.5 mm noise; evaluation only).
    pub tip: [f64; 2],
    /// Whether the mapping clipped the command.
    pub clipped: bool,
    /// The readout's features at this step.
    pub features: Vec<f64>,
}

/// The stateful part of a run: the arm, the command queue, the last command.
pub struct Loop {
    /// The body.
    pub arm: SoftArm,
    map: CommandMap,
    queue: VecDeque<[f64; 2]>,
    last_command: [f64; 3],
    features: Features,
    noise: Rng,
    teacher_noise: f64,
    /// Tip position (x, y) at command (0, 0) after the pre-roll, m.
    pub rest_tip: [f64; 2],
}

impl Loop {
    /// A settled arm: built, with the learning payload, held at (0, 0) for the pre-roll.
    pub fn start(setup: &Setup, seed: u64) -> Result<Self, Error> {
        setup.validate()?;
        let mut arm = SoftArm::new(SoftArmConfig {
            seed,
            payload: setup.payload_learn,
            ..setup.arm.clone()
        })?;
        let (rest, _) = setup.map.map([0.0, 0.0]);
        arm.command(rest);
        for _ in 0..setup.preroll {
            arm.advance().map_err(Error::Sim)?;
        }
        let t = arm.tip();
        Ok(Self {
            rest_tip: [t.x, t.y],
            arm,
            map: setup.map,
            queue: std::iter::repeat_n([0.0, 0.0], setup.extra_delay).collect(),
            last_command: rest,
            features: setup.features,
            noise: Rng::derive(seed, 201),
            teacher_noise: setup.teacher_noise,
        })
    }

    /// One step: sample, let `decide` choose the value from the features, command it (after
    /// the extra delay), let `perturb` act, advance Δ.
    pub fn step(
        &mut self,
        target: [f64; 2],
        decide: &mut dyn FnMut(&[f64]) -> [f64; 2],
        teacher: bool,
    ) -> Result<(Sample, [f64; 2]), Error> {
        let sensors = self.arm.sense();
        let features = self.features.select(&sensors, self.last_command);
        let mut value = decide(&features);
        if teacher && self.teacher_noise > 0.0 {
            value[0] += self.teacher_noise * self.noise.normal();
            value[1] += self.teacher_noise * self.noise.normal();
        }
        self.queue.push_back(value);
        let issued = self.queue.pop_front().unwrap_or(value);
        let (command, clipped) = self.map.map(issued);
        self.arm.command(command);
        self.last_command = command;
        let tip = self.arm.tracker();
        let p = self.arm.pressures();
        let sample = Sample {
            target,
            output: value,
            command,
            pressure: [p[0], p[1], p[2]],
            tip,
            clipped,
            features,
        };
        Ok((sample, value))
    }

    /// Advances the body one control period.
    pub fn advance(&mut self) -> Result<(), Error> {
        self.arm.advance().map_err(Error::Sim)
    }
}

/// Phase A: `setup.collect` steps of teacher forcing on the trajectory from t = 0.
pub fn teacher_force(setup: &Setup, lp: &mut Loop) -> Result<Vec<Sample>, Error> {
    let mut out = Vec::with_capacity(setup.collect);
    for t in 0..setup.collect {
        let target = setup.trajectory.at(t as f64);
        let (s, _) = lp.step(target, &mut |_| target, true)?;
        out.push(s);
        lp.advance()?;
    }
    Ok(out)
}

/// Fits the readout on the rows after the washout and writes the offline predictions into
/// the samples' outputs.
pub fn fit(setup: &Setup, train: &mut [Sample]) -> Result<Readout, Error> {
    let rows: Vec<Vec<f64>> = train[setup.washout..]
        .iter()
        .map(|s| s.features.clone())
        .collect();
    let targets: Vec<[f64; 2]> = train[setup.washout..].iter().map(|s| s.target).collect();
    let readout = Readout::fit_pinv(&rows, &targets, &setup.fit)?;
    for s in train.iter_mut() {
        s.output = readout.predict(&s.features);
    }
    Ok(readout)
}

/// Phase B: `steps` of closed loop. `policy(τ, features)` gives the output; `perturb(τ, arm)`
/// acts after the command and before the body advances. The reference is the trajectory at
/// t = collect + τ (or restarted at τ = 0 when `restart`).
pub fn closed_loop(
    setup: &Setup,
    lp: &mut Loop,
    steps: usize,
    restart: bool,
    policy: &mut dyn FnMut(usize, &[f64]) -> [f64; 2],
    perturb: &mut dyn FnMut(usize, &mut SoftArm) -> Result<(), Error>,
) -> Result<Vec<Sample>, Error> {
    lp.arm.set_payload(setup.payload_eval)?;
    let mut out = Vec::with_capacity(steps);
    for tau in 0..steps {
        let t = if restart { tau } else { setup.collect + tau };
        let target = setup.trajectory.at(t as f64);
        let (s, _) = lp.step(target, &mut |f| policy(tau, f), false)?;
        if let Some(k) = s
            .output
            .iter()
            .position(|v| !v.is_finite() || v.abs() > 1e6)
        {
            return Err(Error::Numerical {
                what: "the soft arm's closed loop".into(),
                reason: format!(
                    "diverged at τ = {tau}: output {} = {}; lower the ridge cut (task.rcond) or \
                     add task.ridge",
                    ["x", "y"][k],
                    s.output[k]
                ),
            });
        }
        out.push(s);
        perturb(tau, &mut lp.arm)?;
        lp.advance()?;
    }
    Ok(out)
}

/// The whole protocol with the fitted pinv readout: (phase A, readout, phase B).
pub fn standard(
    setup: &Setup,
    seed: u64,
    perturb: &mut dyn FnMut(usize, &mut SoftArm) -> Result<(), Error>,
) -> Result<(Vec<Sample>, Readout, Vec<Sample>), Error> {
    let mut lp = Loop::start(setup, seed)?;
    let mut train = teacher_force(setup, &mut lp)?;
    let readout = fit(setup, &mut train)?;
    let restart = !setup.trajectory.is_periodic();
    let eval = closed_loop(
        setup,
        &mut lp,
        setup.eval,
        restart,
        &mut |_, f| readout.predict(f),
        perturb,
    )?;
    Ok((train, readout, eval))
}
