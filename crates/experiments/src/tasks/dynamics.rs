//! `som-dynamics` (Ritter et al. 1992, review §7.1, row #18; docs/model/som.md §2.9): a horizontal 2R arm
//! with point masses, at rest in a random configuration, gets a 10 ms torque pulse `τ = A_s z`
//! for a desired hand acceleration `z`; the map learns `A_i` from the measured response by
//! eqs. 21–22. Metric: the relative response error `‖a − z‖/‖z‖` on held-out configurations,
//! before and after learning.

use somalab_analysis::figures;
use somalab_bodies::planar_dynamics::TwoLink;
use somalab_bodies::pulse_arm::PulseArm3;
use somalab_brains::som::pulses::PulseMap;
use somalab_brains::som::{Lattice, Topology};
use somalab_core::{Error, Rng, Sink};

use crate::config::{Scenario, Section};
use somalab_core::Metrics;

/// The tip angle enters the 3R task vector times the last link's length (0.15 m), so that all
/// three components are accelerations in m/s² and the rank-one step is not dominated by φ̈.
const PHI_SCALE: f64 = 0.15;

/// The plant: the analytic 2R point-mass arm (task x, y) or the rapier 3R arm (task x, y, φ).
enum Plant {
    Analytic(TwoLink),
    Rapier(PulseArm3),
}

impl Plant {
    fn dim(&self) -> usize {
        match self {
            Plant::Analytic(_) => 2,
            Plant::Rapier(_) => 3,
        }
    }

    fn config(&self, rng: &mut Rng) -> Vec<f64> {
        match self {
            Plant::Analytic(_) => vec![-1.0 + 2.0 * rng.uniform(), 0.4 + 2.0 * rng.uniform()],
            Plant::Rapier(_) => vec![
                -1.0 + 2.0 * rng.uniform(),
                0.4 + 1.6 * rng.uniform(),
                -1.5 + 1.0 * rng.uniform(),
            ],
        }
    }

    fn desired(&self, rng: &mut Rng) -> Vec<f64> {
        let a = std::f64::consts::TAU * rng.uniform();
        let r = 0.5 + rng.uniform();
        match self {
            Plant::Analytic(_) => vec![r * a.cos(), r * a.sin()],
            Plant::Rapier(_) => vec![
                r * a.cos(),
                r * a.sin(),
                PHI_SCALE * 4.0 * (rng.uniform() - 0.5),
            ],
        }
    }

    fn response(&self, q: &[f64], tau: &[f64], width: f64) -> Result<Vec<f64>, Error> {
        match self {
            Plant::Analytic(arm) => Ok(arm
                .pulse_response(&[q[0], q[1]], &[tau[0], tau[1]], width)
                .to_vec()),
            Plant::Rapier(arm) => arm
                .pulse_response(&[q[0], q[1], q[2]], &[tau[0], tau[1], tau[2]], width)
                .map(|a| vec![a[0], a[1], PHI_SCALE * a[2]])
                .map_err(|reason| Error::Numerical {
                    what: "the rapier 3R arm's pulse response".into(),
                    reason,
                }),
        }
    }
}

fn response_error(
    map: &PulseMap,
    plant: &Plant,
    tests: &[(Vec<f64>, Vec<f64>)],
    width: f64,
) -> Result<f64, Error> {
    let mut s = 0.0;
    for (q, z) in tests {
        let (tau, _) = map.command(q, z);
        let a = plant.response(q, &tau, width)?;
        let e: f64 = a
            .iter()
            .zip(z)
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f64>()
            .sqrt();
        s += e / z.iter().map(|v| v * v).sum::<f64>().sqrt();
    }
    Ok(s / tests.len() as f64)
}

pub(super) fn run(sc: &Scenario, task: &Section, sink: &mut dyn Sink) -> Result<Metrics, Error> {
    let tp = super::SomDynamicsTask::from_params(&task.params)?;
    let plant = match tp.arm.as_str() {
        "rapier3r" => Plant::Rapier(PulseArm3::default()),
        _ => Plant::Analytic(TwoLink::default()),
    };
    let d = plant.dim();
    let width = tp.pulse_width;
    let side = tp.side as usize;
    let trials = tp.trials as usize;
    let mut rng = Rng::new(sc.seed());
    let lattice = Lattice::new(side, side, Topology::Rectangular, false)?;
    let w: Vec<f64> = (0..lattice.len())
        .flat_map(|_| plant.config(&mut rng))
        .collect();
    // Start from a diagonal guess of the right order (0.05 N·m per unit of task acceleration).
    let a: Vec<f64> = (0..lattice.len())
        .flat_map(|_| (0..d * d).map(|k| if k % (d + 1) == 0 { 0.05 } else { 0.0 }))
        .collect();
    let mut map = PulseMap::new(lattice, d, d, w, a);
    let tests: Vec<(Vec<f64>, Vec<f64>)> = (0..200)
        .map(|_| (plant.config(&mut rng), plant.desired(&mut rng)))
        .collect();
    let before = response_error(&map, &plant, &tests, width)?;
    let mut curve = vec![(0.0, before)];
    for t in 0..trials {
        let q = plant.config(&mut rng);
        let z = plant.desired(&mut rng);
        let (tau, s) = map.command(&q, &z);
        let resp = plant.response(&q, &tau, width)?;
        map.learn(&q, s, &tau, &resp, t as f64, trials as f64);
        if (t + 1) % (trials / 10).max(1) == 0 {
            curve.push(((t + 1) as f64, response_error(&map, &plant, &tests, width)?));
        }
    }
    let after = response_error(&map, &plant, &tests, width)?;
    let mut m = Metrics::default();
    m.add(
        "dynamics.response_error_before",
        before,
        "1",
        "mean ‖a − z‖/‖z‖ on held-out configurations before learning",
    );
    m.add(
        "dynamics.response_error_after",
        after,
        "1",
        &format!("the same after {trials} pulses"),
    );
    let file = "response_error";
    crate::out::figure(
        sink,
        format!("{file}.png"),
        figures::lines(
            &format!("{} — relative response error of torque pulses", sc.name),
            "pulses",
            "‖a − z‖/‖z‖",
            &[("held-out configurations".into(), curve)],
        ),
    )?;
    Ok(m)
}
