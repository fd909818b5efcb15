//! Damped servo-oscillators, the reference plant of docs/model/dep.md §9.2 (R1) and §9.5 (R3):
//! `q̈_i = ω_i² (y_i − q_i) − γ q̇_i − (K q)_i + kick_i`, sensor `x_i = q_i`, integrated by
//! semi-implicit Euler with a fixed number of substeps per control tick (the command is held).
//! With `coupling = k`, `K = k (2I − P − Pᵀ)` joins the channels in a ring (P the cyclic shift).
//!
//! Linear theory for two channels with a learned rotation `Ĉ = κ R(Ω θ Δt)` and one tick of
//! actuation latency δ = Δt predicts self-excitation above
//! `κ_c = √((γΩ/ω²)² + (1 − Ω²/ω²)²)` at the Ω solving `tan(Ω(θΔt − δ)) = γΩ/(ω² − Ω²)`
//! ([`critical_gain`]).

use somalab_core::{
    Body, Channel, Error, Inspect, Inspection, Params, Registry, Rng, Role, Scene, Shape,
    SimFailure,
};

somalab_core::typed_params! {
    /// Parameters of the oscillator bank.
    pub struct OscillatorParams in "body" {
        kind: String = choice("oscillators", &["oscillators"]), "body kind";
        n: i64 = int(2, 1, 1000, "1"), "number of oscillators";
        frequency: f64 = num(1.0, 1e-3, 100.0, "Hz"), "natural frequency ω/2π of each servo";
        detune: f64 = num(0.0, 0.0, 0.5, "1"), "ω_i = ω(1 ± detune), signs drawn once from the seed";
        gamma: f64 = num(2.0, 0.0, 1000.0, "1/s"), "velocity damping γ";
        coupling: f64 = num(0.0, 0.0, 1e4, "1/s²"), "ring spring constant k of K = k(2I − P − Pᵀ)";
        substeps: i64 = int(10, 1, 1000, "1"), "integration substeps per control tick";
        kick: f64 = num(20.0, 0.0, 1e4, "1/s²"), "start kick: acceleration per channel, uniform in ±kick";
        kick_duration: f64 = num(0.1, 0.0, 100.0, "s"), "how long the start kick lasts";
        limit: f64 = num(1e3, 1.0, 1e9, "1"), "|q| beyond this is an explosion";
    }
}

/// The parameters' registry (see [`OscillatorParams`]).
pub fn registry() -> Registry {
    OscillatorParams::registry()
}

/// How far a ball is drawn from its rail's centre per unit of q, m.
pub const METRES_PER_UNIT: f64 = 0.1;

/// Where oscillator `i` at `q` is drawn: on rail `i`, 0.2 m apart, within ±1.5 units.
fn ball_at(i: usize, q: f64) -> [f64; 3] {
    [0.2 * i as f64, 0.0, METRES_PER_UNIT * q.clamp(-1.5, 1.5)]
}

/// A bank of damped servo-oscillators.
pub struct Oscillators {
    omega2: Vec<f64>,
    gamma: f64,
    coupling: f64,
    substeps: usize,
    limit: f64,
    q: Vec<f64>,
    qd: Vec<f64>,
    acc: Vec<f64>,
    y: Vec<f64>,
    kick: Vec<f64>,
    kick_until: f64,
    push_acc: Vec<f64>,
    push_until: f64,
    t: f64,
    sensors: Vec<Channel>,
    motors: Vec<Channel>,
    probes: Vec<Channel>,
}

impl Oscillators {
    /// Builds the bank from resolved parameters and the run seed.
    pub fn new(p: &Params, seed: u64) -> Result<Self, Error> {
        let p = &OscillatorParams::from_params(p)?;
        let n = p.n as usize;
        let omega = 2.0 * std::f64::consts::PI * p.frequency;
        let mut rng = Rng::derive(seed, 2);
        let detune = p.detune;
        let omega2 = (0..n)
            .map(|_| {
                let s = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
                (omega * (1.0 + s * detune)).powi(2)
            })
            .collect();
        let kick = (0..n)
            .map(|_| p.kick * (2.0 * rng.uniform() - 1.0))
            .collect();
        Ok(Self {
            omega2,
            gamma: p.gamma,
            coupling: p.coupling,
            substeps: p.substeps as usize,
            limit: p.limit,
            q: vec![0.0; n],
            qd: vec![0.0; n],
            acc: vec![0.0; n],
            y: vec![0.0; n],
            kick,
            kick_until: p.kick_duration,
            push_acc: vec![0.0; n],
            push_until: 0.0,
            t: 0.0,
            sensors: (0..n)
                .map(|i| Channel::new(format!("x{i}"), "1", (-1.0, 1.0)))
                .collect(),
            motors: (0..n)
                .map(|i| Channel::unit_range(format!("y{i}")))
                .collect(),
            probes: (0..n)
                .map(|i| Channel::new(format!("qdot{i}"), "1/s", (-10.0, 10.0)))
                .chain((0..n).map(|i| Channel::new(format!("q{i}"), "1", (-1.0, 1.0))))
                .collect(),
        })
    }

    fn acceleration(&self, i: usize) -> f64 {
        let n = self.q.len();
        let mut a = self.omega2[i] * (self.y[i] - self.q[i]) - self.gamma * self.qd[i];
        if self.coupling > 0.0 && n > 1 {
            let l = self.q[(i + n - 1) % n];
            let r = self.q[(i + 1) % n];
            a -= self.coupling * (2.0 * self.q[i] - l - r);
        }
        if self.t < self.kick_until {
            a += self.kick[i];
        }
        if self.t < self.push_until {
            a += self.push_acc[i];
        }
        a
    }
}

impl Inspect for Oscillators {
    fn inspectables(&self) -> Vec<&'static str> {
        vec!["q", "qdot"]
    }

    fn inspect(&self, name: &str) -> Option<Inspection<'_>> {
        match name {
            "q" => Some(Inspection::Vector(&self.q)),
            "qdot" => Some(Inspection::Vector(&self.qd)),
            _ => None,
        }
    }
}

impl Body for Oscillators {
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
        out.copy_from_slice(&self.q);
    }

    fn read_probes(&self, out: &mut [f64]) {
        let n = self.q.len();
        out[..n].copy_from_slice(&self.qd);
        out[n..].copy_from_slice(&self.q);
    }

    /// Each oscillator as a ball on its own vertical rail, [`METRES_PER_UNIT`] per unit of q.
    fn scene(&self, probes: &[f64], out: &mut Scene) {
        out.clear();
        let n = self.q.len();
        if probes.len() != 2 * n {
            return;
        }
        for (i, q) in probes[n..].iter().enumerate() {
            let x = 0.2 * i as f64;
            out.push(Shape::Rod {
                a: [x, 0.0, -0.15],
                b: [x, 0.0, 0.15],
                radius: 0.004,
                role: Role::Base,
            });
            out.push(Shape::Ball {
                center: ball_at(i, *q),
                radius: 0.025,
                role: Role::Object,
            });
        }
    }

    fn set_motors(&mut self, commands: &[f64]) {
        self.y.copy_from_slice(commands);
    }

    fn step(&mut self, dt: f64) -> Result<(), SimFailure> {
        let h = dt / self.substeps as f64;
        let n = self.q.len();
        for _ in 0..self.substeps {
            // All accelerations from the same state, then velocities, then positions.
            for i in 0..n {
                self.acc[i] = self.acceleration(i);
            }
            for i in 0..n {
                self.qd[i] += h * self.acc[i];
                self.q[i] += h * self.qd[i];
            }
            self.t += h;
        }
        if let Some(i) = self
            .q
            .iter()
            .position(|q| !q.is_finite() || q.abs() > self.limit)
        {
            return Err(SimFailure {
                time: self.t,
                channel: format!("x{i}"),
                value: self.q[i],
                reason: format!("the oscillator left |q| ≤ {}", self.limit),
            });
        }
        Ok(())
    }

    fn time(&self) -> f64 {
        self.t
    }

    /// Every ball, `q0` … `qN`, where [`Body::scene`] draws it.
    fn parts(&self) -> Vec<(String, [f64; 3])> {
        (0..self.q.len())
            .map(|i| (format!("q{i}"), ball_at(i, self.q[i])))
            .collect()
    }

    /// `all`: each oscillator accelerated by one component of `force`, read as 1/s²
    /// (`force[min(i, 2)]`). `qI`: the ball as drawn, 1 kg on its vertical rail at
    /// [`METRES_PER_UNIT`], pushed by the force's vertical component (N):
    /// `q̈_I += F_z / (1 kg · METRES_PER_UNIT)`, so a hand's spring in metres acts on q as drawn.
    fn push(&mut self, part: &str, force: [f64; 3], duration: f64) -> Result<(), Error> {
        let n = self.q.len();
        let bad = || Error::BadValue {
            key: "event.part".into(),
            value: format!("\"{part}\""),
            expected: format!("`all` or `q0` … `q{}`", n - 1),
        };
        self.push_acc.iter_mut().for_each(|a| *a = 0.0);
        if part == "all" {
            for (i, a) in self.push_acc.iter_mut().enumerate() {
                *a = force[i.min(2)];
            }
        } else {
            let i: usize = part
                .strip_prefix('q')
                .and_then(|s| s.parse().ok())
                .ok_or_else(bad)?;
            if i >= n {
                return Err(bad());
            }
            self.push_acc[i] = force[2] / METRES_PER_UNIT;
        }
        self.push_until = self.t + duration;
        Ok(())
    }
}

/// Linear-theory threshold of two servo-oscillators under a learned rotation with one tick of
/// latency: returns `(Ω, κ_c)` for natural angular frequency `omega`, damping `gamma`, time
/// distance `theta_dt` and latency `delay` (seconds). Solved by bisection on
/// `tan(Ω(θΔt − δ)) = γΩ/(ω² − Ω²)` for Ω in (0, ω).
pub fn critical_gain(omega: f64, gamma: f64, theta_dt: f64, delay: f64) -> (f64, f64) {
    let lag = theta_dt - delay;
    let g = |w: f64| (w * lag).tan() - gamma * w / (omega * omega - w * w);
    let (mut lo, mut hi) = (1e-9, omega * (1.0 - 1e-12));
    if lag > 0.0 {
        hi = hi.min(std::f64::consts::FRAC_PI_2 / lag * (1.0 - 1e-12));
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(lo) * g(mid) <= 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let w = 0.5 * (lo + hi);
    let r = w / omega;
    let kc = ((gamma * w / (omega * omega)).powi(2) + (1.0 - r * r).powi(2)).sqrt();
    (w, kc)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    /// The centres of the balls the bank draws at its present state.
    fn drawn_balls(b: &Oscillators) -> Vec<[f64; 3]> {
        let mut p = vec![0.0; b.probes().len()];
        b.read_probes(&mut p);
        let mut scene = Scene::default();
        b.scene(&p, &mut scene);
        scene
            .shapes
            .iter()
            .filter_map(|s| match s {
                Shape::Ball { center, .. } => Some(*center),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn each_ball_is_drawn_at_a_tenth_of_a_metre_per_unit_of_its_position() {
        let mut b = bank(0.0, 2.0);
        b.set_motors(&[0.5, -0.2]);
        for _ in 0..300 {
            b.step(0.01).unwrap();
        }
        let balls = drawn_balls(&b);
        assert_eq!(balls.len(), 2);
        for (i, c) in balls.iter().enumerate() {
            assert_eq!(c[2], 0.1 * b.q[i]);
        }
    }

    #[test]
    fn a_ball_is_grabbed_where_it_is_drawn_and_pushed_along_its_rail() {
        let mut b = bank(0.0, 0.0);
        b.set_motors(&[0.0, 0.0]);
        // 1 N up on the second ball for one 10 ms tick: 1 kg at 0.1 m per unit gains
        // Δq̇ = F Δt / (1 kg · 0.1 m) = 0.1 /s. The servo spring works against it by at most
        // ω² |q| Δt = (2π)² · 5e-4 · 0.01 ≈ 2e-4 /s.
        b.push("q1", [0.0, 0.0, 1.0], 0.01).unwrap();
        b.step(0.01).unwrap();
        assert!((b.qd[1] - 0.1).abs() < 3e-4, "{}", b.qd[1]);
        assert_eq!(b.qd[0], 0.0);
        let balls = drawn_balls(&b);
        let parts = b.parts();
        assert_eq!(parts.len(), 2);
        for (i, (name, at)) in parts.iter().enumerate() {
            assert_eq!(name, &format!("q{i}"));
            assert_eq!(*at, balls[i]);
        }
        assert!(b.push("q2", [0.0; 3], 0.1).is_err());
    }

    fn bank(kick: f64, gamma: f64) -> Oscillators {
        let mut g = BTreeMap::new();
        g.insert("kick".to_string(), somalab_core::Value::Num(kick));
        g.insert("gamma".to_string(), somalab_core::Value::Num(gamma));
        Oscillators::new(&registry().resolve(&g).unwrap(), 1).unwrap()
    }

    #[test]
    fn threshold_matches_spec() {
        // docs/model/dep.md §9.2: Ω = 6.20 rad/s, κ_c = 0.315 for ω = 2π, γ = 2, θ = 25 ticks, δ = 1 tick.
        let (w, kc) = critical_gain(2.0 * std::f64::consts::PI, 2.0, 0.25, 0.01);
        assert!((w - 6.20).abs() < 0.01, "{w}");
        assert!((kc - 0.315).abs() < 0.001, "{kc}");
    }

    #[test]
    fn servo_settles_at_command_and_rings_at_damped_frequency() {
        let mut b = bank(0.0, 2.0);
        b.set_motors(&[0.5, -0.2]);
        let mut x = [0.0; 2];
        for _ in 0..2000 {
            b.step(0.01).unwrap();
        }
        b.read_sensors(&mut x);
        assert!((x[0] - 0.5).abs() < 1e-6 && (x[1] + 0.2).abs() < 1e-6);
        // Free ringing: the zero crossings are spaced by half the damped period π/ω_d.
        let mut b = bank(0.0, 2.0);
        b.q[0] = 1.0;
        let mut crossings = Vec::new();
        let mut prev = 1.0;
        for k in 0..400 {
            b.step(0.01).unwrap();
            b.read_sensors(&mut x);
            if prev > 0.0 && x[0] <= 0.0 || prev < 0.0 && x[0] >= 0.0 {
                crossings.push(k as f64 * 0.01);
            }
            prev = x[0];
        }
        let omega = 2.0 * std::f64::consts::PI;
        let wd = (omega * omega - 1.0).sqrt();
        let half = (crossings[3] - crossings[1]) / 2.0;
        // Crossings are located to one tick (0.01 s); half the damped period is 0.505 s.
        assert!((half - std::f64::consts::PI / wd).abs() < 0.011, "{half}");
    }

    #[test]
    fn explosion_is_reported_with_channel() {
        let mut b = bank(0.0, 0.0);
        b.limit = 1.0;
        b.set_motors(&[5.0, 0.0]);
        let mut err = None;
        for _ in 0..100 {
            if let Err(e) = b.step(0.01) {
                err = Some(e);
                break;
            }
        }
        let e = err.expect("must fail");
        assert_eq!(e.channel, "x0");
    }
}
