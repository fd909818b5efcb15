//! A compliant body as a network of nonlinear mass-spring-damper systems (Hauser, Ijspeert,
//! Füchslin, Pfeifer & Maass 2011, "Towards a theoretical foundation for morphological
//! computation with compliant bodies", Biol. Cybern. 105:355, §4; and Hauser et al. 2012, "The
//! role of feedback in morphological computation with compliant bodies", Biol. Cybern. 106:595).
//!
//! `N` point masses lie in a horizontal plane ([`geometry::scatter`]), joined by springs along
//! the edges of their Delaunay triangulation; the nodes of the convex hull are fixed. A spring
//! `e = (a, b)` of rest length `l₀` has tension
//!
//! `T = k₁ Δl + k₃ Δl³ + d₁ l̇ + d₃ l̇³`, with `Δl = l − l₀` and `l̇ = (v_b − v_a) · û`,
//!
//! pulling `a` by `+T û` and `b` by `−T û` (`û` from `a` to `b`); the coefficients are drawn
//! uniformly from their ranges per spring (the random, heterogeneous body). Motor `j` is a force
//! along x on each of its input nodes, `F = gain · wᵢ · u_j` with `wᵢ` uniform in [−1, 1]. The
//! sensors are the spring lengths. Integration is semi-implicit Euler at a step of at most
//! `max_step` (the command held over the control period).

pub mod geometry;

use somalab_core::{
    Body, Channel, Error, Inspect, Inspection, Params, Registry, Rng, SimFailure, Value,
};

use geometry::P2;

somalab_core::typed_params! {
    /// Parameters of the mass-spring network.
    pub struct MassSpringParams in "body" {
        kind: String = choice("mass_spring", &["mass_spring"]), "body kind";
        nodes: i64 = int(20, 4, 400, "1"), "point masses N, hull nodes included";
        size: f64 = num(1.0, 0.01, 100.0, "m"), "side of the square the nodes are scattered in (at least size/(2√N) apart)";
        mass: f64 = num(1.0, 1e-3, 1e3, "kg"), "mass of each node";
        k1_min: f64 = num(20.0, 0.0, 1e6, "N/m"), "linear stiffness k₁, lower end of its range";
        k1_max: f64 = num(80.0, 0.0, 1e6, "N/m"), "linear stiffness k₁, upper end";
        k3_min: f64 = num(100.0, 0.0, 1e9, "N/m³"), "cubic stiffness k₃, lower end";
        k3_max: f64 = num(2000.0, 0.0, 1e9, "N/m³"), "cubic stiffness k₃, upper end";
        d1_min: f64 = num(4.0, 0.0, 1e4, "N·s/m"), "linear damping d₁, lower end";
        d1_max: f64 = num(16.0, 0.0, 1e4, "N·s/m"), "linear damping d₁, upper end";
        d3_min: f64 = num(0.0, 0.0, 1e6, "N·s³/m³"), "cubic damping d₃, lower end";
        d3_max: f64 = num(10.0, 0.0, 1e6, "N·s³/m³"), "cubic damping d₃, upper end";
        inputs: i64 = int(1, 1, 100, "1"), "motor channels (independent input signals)";
        input_fraction: f64 = num(0.5, 0.0, 1.0, "1"), "share of the free nodes, drawn at random, that receive an input force (at least one per input)";
        input_gain: f64 = num(5.0, 0.0, 1e6, "N"), "force on an input node of weight 1 at command 1";
        max_step: f64 = num(1e-3, 1e-6, 0.1, "s"), "largest integration step";
    }
}

/// The parameters' registry (see [`MassSpringParams`]).
pub fn registry() -> Registry {
    MassSpringParams::registry()
}

/// One spring of the network.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spring {
    /// End nodes (a < b).
    pub ends: [usize; 2],
    /// Rest length l₀, m.
    pub rest: f64,
    /// Linear stiffness k₁, N/m.
    pub k1: f64,
    /// Cubic stiffness k₃, N/m³.
    pub k3: f64,
    /// Linear damping d₁, N·s/m.
    pub d1: f64,
    /// Cubic damping d₃, N·s³/m³.
    pub d3: f64,
}

/// An input node: which motor drives it, and with what weight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputNode {
    /// Node index.
    pub node: usize,
    /// Motor channel.
    pub channel: usize,
    /// Weight wᵢ ∈ [−1, 1].
    pub weight: f64,
}

/// The mass-spring network (see the module docs).
pub struct MassSpring {
    rest: Vec<P2>,
    pos: Vec<P2>,
    vel: Vec<P2>,
    force: Vec<P2>,
    fixed: Vec<bool>,
    springs: Vec<Spring>,
    inputs: Vec<InputNode>,
    mass: f64,
    gain: f64,
    max_step: f64,
    command: Vec<f64>,
    push: Option<(usize, P2, f64)>,
    limit: f64,
    section: String,
    t: f64,
    sensors: Vec<Channel>,
    motors: Vec<Channel>,
    probes: Vec<Channel>,
}

fn range(lo: f64, hi: f64, key: &str, rng: &mut Rng) -> Result<f64, Error> {
    if hi < lo {
        return Err(Error::BadValue {
            key: format!("{key}_max"),
            value: hi.to_string(),
            expected: format!("at least {key}_min = {lo}"),
        });
    }
    Ok(lo + (hi - lo) * rng.uniform())
}

impl MassSpring {
    /// Builds the network from resolved parameters and the run seed: layout, triangulation,
    /// hull and coefficients are all drawn from the seed.
    /// The parameters may come from `[body]` or, for the mass-spring tasks, from `[task]`:
    /// errors name the section they came from.
    pub fn new(p: &Params, seed: u64) -> Result<Self, Error> {
        let section = p.section.clone();
        let p = &MassSpringParams::from_params(p)?;
        let n = p.nodes as usize;
        let spacing = 0.5 * p.size / (n as f64).sqrt();
        let pts = geometry::scatter(n, p.size, spacing, &mut Rng::derive(seed, 41)).map_err(
            |e| match e {
                Error::BadValue {
                    value, expected, ..
                } => Error::BadValue {
                    key: format!("{section}.nodes"),
                    value,
                    expected,
                },
                other => other,
            },
        )?;
        let tris = geometry::delaunay(&pts);
        let mut fixed = vec![false; n];
        for i in geometry::convex_hull(&pts) {
            fixed[i] = true;
        }
        let free: Vec<usize> = (0..n).filter(|&i| !fixed[i]).collect();
        let n_inputs = p.inputs as usize;
        if free.len() < n_inputs {
            return Err(Error::BadValue {
                key: format!("{section}.nodes"),
                value: n.to_string(),
                expected: format!(
                    "more nodes: this layout has {} free (non-hull) nodes, fewer than body.inputs = {n_inputs}",
                    free.len()
                ),
            });
        }
        let mut rng = Rng::derive(seed, 42);
        let mut springs = Vec::new();
        for [a, b] in geometry::edges(&tris) {
            springs.push(Spring {
                ends: [a, b],
                rest: (pts[b][0] - pts[a][0]).hypot(pts[b][1] - pts[a][1]),
                k1: range(p.k1_min, p.k1_max, &format!("{section}.k1"), &mut rng)?,
                k3: range(p.k3_min, p.k3_max, &format!("{section}.k3"), &mut rng)?,
                d1: range(p.d1_min, p.d1_max, &format!("{section}.d1"), &mut rng)?,
                d3: range(p.d3_min, p.d3_max, &format!("{section}.d3"), &mut rng)?,
            });
        }
        // Input nodes: a random subset of the free nodes, each input channel at least once.
        let mut order = free.clone();
        let mut pick = Rng::derive(seed, 43);
        for i in (1..order.len()).rev() {
            let j = (pick.uniform() * (i + 1) as f64) as usize;
            order.swap(i, j.min(i));
        }
        let count =
            ((p.input_fraction * free.len() as f64).round() as usize).clamp(n_inputs, free.len());
        let inputs = order[..count]
            .iter()
            .enumerate()
            .map(|(k, &node)| InputNode {
                node,
                channel: k % n_inputs,
                weight: 2.0 * pick.uniform() - 1.0,
            })
            .collect();
        let sensors = springs
            .iter()
            .map(|s| {
                Channel::new(
                    format!("len_{}_{}", s.ends[0], s.ends[1]),
                    "m",
                    (0.5 * s.rest, 1.5 * s.rest),
                )
            })
            .collect();
        let motors = (0..n_inputs)
            .map(|j| Channel::unit_range(format!("u{j}")))
            .collect();
        let mut probes = Vec::with_capacity(2 * n);
        for i in 0..n {
            probes.push(Channel::new(format!("x{i}"), "m", (0.0, p.size)));
            probes.push(Channel::new(format!("y{i}"), "m", (0.0, p.size)));
        }
        Ok(Self {
            rest: pts.clone(),
            vel: vec![[0.0; 2]; n],
            force: vec![[0.0; 2]; n],
            pos: pts,
            fixed,
            springs,
            inputs,
            mass: p.mass,
            gain: p.input_gain,
            max_step: p.max_step,
            command: vec![0.0; n_inputs],
            push: None,
            limit: 10.0 * p.size,
            section,
            t: 0.0,
            sensors,
            motors,
            probes,
        })
    }

    /// The springs, in sensor order.
    pub fn springs(&self) -> &[Spring] {
        &self.springs
    }

    /// The input nodes.
    pub fn input_nodes(&self) -> &[InputNode] {
        &self.inputs
    }

    /// Node positions now, m.
    pub fn positions(&self) -> &[P2] {
        &self.pos
    }

    /// Node positions at rest (the layout), m.
    pub fn rest_positions(&self) -> &[P2] {
        &self.rest
    }

    /// Whether each node is fixed (on the convex hull).
    pub fn fixed(&self) -> &[bool] {
        &self.fixed
    }

    /// Kinetic energy plus the springs' potential energy ∫T dΔl = k₁Δl²/2 + k₃Δl⁴/4, J.
    pub fn energy(&self) -> f64 {
        let kinetic: f64 = self
            .vel
            .iter()
            .map(|v| 0.5 * self.mass * (v[0] * v[0] + v[1] * v[1]))
            .sum();
        let potential: f64 = self
            .springs
            .iter()
            .map(|s| {
                let dl = self.length(s) - s.rest;
                0.5 * s.k1 * dl * dl + 0.25 * s.k3 * dl.powi(4)
            })
            .sum();
        kinetic + potential
    }

    fn length(&self, s: &Spring) -> f64 {
        let (a, b) = (self.pos[s.ends[0]], self.pos[s.ends[1]]);
        (b[0] - a[0]).hypot(b[1] - a[1])
    }

    fn forces(&mut self) {
        for f in self.force.iter_mut() {
            *f = [0.0; 2];
        }
        for s in &self.springs {
            let [a, b] = s.ends;
            let d = [
                self.pos[b][0] - self.pos[a][0],
                self.pos[b][1] - self.pos[a][1],
            ];
            let l = d[0].hypot(d[1]).max(1e-12);
            let u = [d[0] / l, d[1] / l];
            let rate =
                (self.vel[b][0] - self.vel[a][0]) * u[0] + (self.vel[b][1] - self.vel[a][1]) * u[1];
            let dl = l - s.rest;
            let tension = s.k1 * dl + s.k3 * dl * dl * dl + s.d1 * rate + s.d3 * rate * rate * rate;
            for k in 0..2 {
                self.force[a][k] += tension * u[k];
                self.force[b][k] -= tension * u[k];
            }
        }
        for inp in &self.inputs {
            self.force[inp.node][0] += self.gain * inp.weight * self.command[inp.channel];
        }
        if let Some((node, f, until)) = self.push {
            if self.t < until {
                self.force[node][0] += f[0];
                self.force[node][1] += f[1];
            }
        }
    }
}

impl Inspect for MassSpring {
    fn inspectables(&self) -> Vec<&'static str> {
        vec!["energy"]
    }

    fn inspect(&self, name: &str) -> Option<Inspection<'_>> {
        match name {
            "energy" => Some(Inspection::Scalar(self.energy())),
            _ => None,
        }
    }
}

impl Body for MassSpring {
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
        for (o, s) in out.iter_mut().zip(&self.springs) {
            *o = self.length(s);
        }
    }

    fn read_probes(&self, out: &mut [f64]) {
        for (i, p) in self.pos.iter().enumerate() {
            out[2 * i] = p[0];
            out[2 * i + 1] = p[1];
        }
    }

    fn set_motors(&mut self, commands: &[f64]) {
        for (c, v) in self.command.iter_mut().zip(commands) {
            *c = v.clamp(-1.0, 1.0);
        }
    }

    fn step(&mut self, dt: f64) -> Result<(), SimFailure> {
        let substeps = (dt / self.max_step).ceil().max(1.0) as usize;
        let h = dt / substeps as f64;
        let inv_m = 1.0 / self.mass;
        for _ in 0..substeps {
            self.forces();
            for i in 0..self.pos.len() {
                if self.fixed[i] {
                    continue;
                }
                for k in 0..2 {
                    self.vel[i][k] += h * inv_m * self.force[i][k];
                    self.pos[i][k] += h * self.vel[i][k];
                }
            }
            self.t += h;
        }
        for (i, p) in self.pos.iter().enumerate() {
            let r = self.rest[i];
            let off = (p[0] - r[0]).hypot(p[1] - r[1]);
            if !off.is_finite() || off > self.limit {
                return Err(SimFailure {
                    time: self.t,
                    channel: format!("x{i}"),
                    value: p[0],
                    reason: format!(
                        "node {i} moved {off:.3} m from rest, beyond ten times the layout's size; lower {s}.input_gain or {s}.max_step, or stiffen the springs ({s}.k1_min)",
                        s = self.section
                    ),
                });
            }
        }
        Ok(())
    }

    fn time(&self) -> f64 {
        self.t
    }

    fn push(&mut self, part: &str, force: [f64; 3], duration: f64) -> Result<(), Error> {
        let n = self.pos.len();
        let node: Option<usize> = part.strip_prefix("node").and_then(|s| s.parse().ok());
        match node {
            Some(i) if i < n && !self.fixed[i] => {
                self.push = Some((i, [force[0], force[1]], self.t + duration));
                Ok(())
            }
            _ => Err(Error::BadValue {
                key: "event.part".into(),
                value: format!("\"{part}\""),
                expected: format!(
                    "a free node `node0` … `node{}` (hull nodes are fixed: {})",
                    n - 1,
                    (0..n)
                        .filter(|&i| self.fixed[i])
                        .map(|i| i.to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            }),
        }
    }

    fn set_param(&mut self, key: &str, value: &Value) -> Result<(), Error> {
        match (key, value) {
            ("input_gain", Value::Num(v)) if v.is_finite() && *v >= 0.0 => {
                self.gain = *v;
                Ok(())
            }
            ("input_gain", v) => Err(Error::BadValue {
                key: "body.input_gain".into(),
                value: format!("{v:?}"),
                expected: "a force ≥ 0 N".into(),
            }),
            _ => Err(Error::Unsupported {
                what: format!("a run-time change of body.{key}"),
                reason: "only body.input_gain of the mass-spring network can change during a run"
                    .into(),
            }),
        }
    }
}

#[cfg(test)]
mod tests;
