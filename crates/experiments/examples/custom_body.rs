//! A body written in a few lines, driven by DEP through the library and recorded in memory.
//!
//! A puck of mass 1 kg on a spring table: position q ∈ R², stiffness k = 4π² N/m (1 Hz),
//! damping c = 2 N·s/m, and the motors as spring targets, m q̈ = k (y − q) − c q̇. DEP starts
//! from C = 0 at κ = 0.5, above its critical gain κ_c = 0.315 for this plant with a time
//! distance θ = 0.25 s; the linear theory of the loop (the same plant as the catalog's
//! `dep-oscillators`) puts the self-excited mode at 0.987 Hz.
//! Run: `cargo run -p somalab-experiments --example custom_body`.

use somalab_analysis::frequency::dominant_frequency;
use somalab_brains::dep::{registry, Dep, DepConfig};
use somalab_core::experiment::RecordSpec;
use somalab_core::{Body, Channel, Experiment, Inspect, Inspection, Quiet, Schedule, SimFailure};

struct Puck {
    q: [f64; 2],
    v: [f64; 2],
    y: [f64; 2],
    t: f64,
    channels: [Vec<Channel>; 2],
}

impl Inspect for Puck {
    fn inspectables(&self) -> Vec<&'static str> {
        vec!["q"]
    }
    fn inspect(&self, name: &str) -> Option<Inspection<'_>> {
        (name == "q").then_some(Inspection::Vector(&self.q))
    }
}

impl Body for Puck {
    fn sensors(&self) -> &[Channel] {
        &self.channels[0]
    }
    fn motors(&self) -> &[Channel] {
        &self.channels[1]
    }
    fn read_sensors(&self, out: &mut [f64]) {
        out.copy_from_slice(&self.q);
    }
    fn set_motors(&mut self, y: &[f64]) {
        self.y.copy_from_slice(y);
    }
    fn step(&mut self, dt: f64) -> Result<(), SimFailure> {
        let (k, c, h) = (4.0 * std::f64::consts::PI.powi(2), 2.0, dt / 10.0);
        for _ in 0..10 {
            for i in 0..2 {
                self.v[i] += h * (k * (self.y[i] - self.q[i]) - c * self.v[i]);
                self.q[i] += h * self.v[i];
            }
        }
        self.t += dt;
        Ok(())
    }
    fn time(&self) -> f64 {
        self.t
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let names = |p: &str| {
        (0..2)
            .map(|i| Channel::unit_range(format!("{p}{i}")))
            .collect()
    };
    let puck = Puck {
        q: [0.01, 0.0],
        v: [0.0; 2],
        y: [0.0; 2],
        t: 0.0,
        channels: [names("x"), names("y")],
    };
    let mut given = std::collections::BTreeMap::new();
    given.insert("kappa".into(), somalab_core::Value::Num(0.5));
    given.insert("time_dist".into(), somalab_core::Value::Num(0.25));
    registry().resolve(&given)?; // the same checks a scenario file gets
    let dep = Dep::new(DepConfig::from_table(&given, 2, 0.01)?)?;
    let mut exp = Experiment::new(
        Box::new(puck),
        Box::new(dep),
        100.0,
        1e-4,
        1,
        Schedule::new(Vec::new()),
        RecordSpec::default(),
    )?;
    let outcome = exp.run(60.0, &mut Quiet)?;
    let rec = outcome.recording.window(30.0, 60.0);
    let x = [
        rec.column("x0").unwrap_or_default(),
        rec.column("x1").unwrap_or_default(),
    ];
    let f = dominant_frequency(&x, 0.01, 0.1, 10.0).ok_or("no oscillation found")?;
    let amplitude = x[0].iter().fold(0.0f64, |a, v| a.max(v.abs()));
    println!("the puck swings at {f:.3} Hz (linear theory: 0.987 Hz), amplitude {amplitude:.3}");
    // 30 s of record resolve 1/30 Hz; the loop's nonlinearity moves the peak by a little more.
    if (f - 0.987).abs() > 0.05 || amplitude < 0.05 {
        return Err(format!(
            "expected the self-excited mode at 0.987 Hz, got {f} Hz at amplitude {amplitude}"
        )
        .into());
    }
    Ok(())
}
