//! `som-dynamics` (Ritter et al. 1992, review §7.1, row #18; som.md §2.9): a horizontal 2R arm
//! with point masses, at rest in a random configuration, gets a 10 ms torque pulse `τ = A_s z`
//! for a desired hand acceleration `z`; the map learns `A_i` from the measured response by
//! eqs. 21–22. Metric: the relative response error `‖a − z‖/‖z‖` on held-out configurations,
//! before and after learning.

use std::path::Path;

use somalab_analysis::figures;
use somalab_bodies::planar_dynamics::TwoLink;
use somalab_brains::som::pulses::PulseMap;
use somalab_brains::som::{Lattice, Topology};
use somalab_core::{Error, Rng};

use crate::analyses::Metrics;
use crate::scenario::{Scenario, Section};

fn config(rng: &mut Rng) -> [f64; 2] {
    [-1.0 + 2.0 * rng.uniform(), 0.4 + 2.0 * rng.uniform()]
}

fn desired(rng: &mut Rng) -> [f64; 2] {
    let a = std::f64::consts::TAU * rng.uniform();
    let r = 0.5 + rng.uniform();
    [r * a.cos(), r * a.sin()]
}

fn response_error(
    map: &PulseMap,
    arm: &TwoLink,
    tests: &[([f64; 2], [f64; 2])],
    width: f64,
) -> f64 {
    tests
        .iter()
        .map(|(q, z)| {
            let (tau, _) = map.command(q, z);
            let a = arm.pulse_response(q, &[tau[0], tau[1]], width);
            (a[0] - z[0]).hypot(a[1] - z[1]) / z[0].hypot(z[1])
        })
        .sum::<f64>()
        / tests.len() as f64
}

pub(super) fn run(
    sc: &Scenario,
    task: &Section,
    figs: &Path,
) -> Result<(Metrics, Vec<String>), Error> {
    let arm = TwoLink::default();
    let width = task.params.num("pulse_width");
    let side = task.params.int("side") as usize;
    let trials = task.params.int("trials") as usize;
    let mut rng = Rng::new(sc.seed());
    let lattice = Lattice::new(side, side, Topology::Rectangular, false)?;
    let w: Vec<f64> = (0..lattice.len()).flat_map(|_| config(&mut rng)).collect();
    // Start from a diagonal guess of the right order (0.05 N·m per m/s² per joint).
    let a: Vec<f64> = (0..lattice.len())
        .flat_map(|_| [0.05, 0.0, 0.0, 0.05])
        .collect();
    let mut map = PulseMap::new(lattice, 2, 2, w, a);
    let tests: Vec<([f64; 2], [f64; 2])> = (0..300)
        .map(|_| (config(&mut rng), desired(&mut rng)))
        .collect();
    let before = response_error(&map, &arm, &tests, width);
    let mut curve = vec![(0.0, before)];
    for t in 0..trials {
        let q = config(&mut rng);
        let z = desired(&mut rng);
        let (tau, s) = map.command(&q, &z);
        let resp = arm.pulse_response(&q, &[tau[0], tau[1]], width);
        map.learn(&q, s, &tau, &resp, t as f64, trials as f64);
        if (t + 1) % (trials / 20).max(1) == 0 {
            curve.push(((t + 1) as f64, response_error(&map, &arm, &tests, width)));
        }
    }
    let after = response_error(&map, &arm, &tests, width);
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
    figures::lines(
        &figs.join(format!("{file}.png")),
        &format!("{} — relative response error of torque pulses", sc.name),
        "pulses",
        "‖a − z‖/‖z‖",
        &[("held-out configurations".into(), curve)],
    )
    .map_err(Error::Other)?;
    Ok((m, vec![format!("figures/{file}.png")]))
}
