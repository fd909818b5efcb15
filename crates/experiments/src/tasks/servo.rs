//! Visuomotor servoing with local linear maps (review §5.3–§5.5; docs/model/som.md §2.6b, §2.8): a 2R arm
//! whose hand a camera reports (image = hand position plus pixel noise) learns θ(u) by the
//! Ritter–Martinetz–Schulten rule.
//!
//! * `som-servo-repeat` (Zeller et al. 1995, review row #5): the error after the one-shot
//!   coarse move against the error after repeated corrective moves `θ ← θ + A_s (u − v)`.
//! * `som-adapt` (Ritter et al. 1992, rows #15–#17): after learning, the last link grows by 10 %
//!   of the arm length; learning goes on with a low constant rate, or with rates driven by the
//!   positioning error (Arras et al.), and the error recovers.
//!
//! Errors are given in % of the workspace's linear dimension, the reach l1 + l2.

use somalab_analysis::figures;
use somalab_bodies::kinematics::Chain;
use somalab_brains::som::arras::Arras;
use somalab_brains::som::llm::{visuomotor_trial, Llm, LlmConfig};
use somalab_brains::som::{Lattice, Schedule, Topology};
use somalab_core::{Error, Rng, Sink};

use crate::config::{Scenario, Section};
use somalab_core::Metrics;

/// Targets come from a sub-box of the joint range, so that every target is reachable.
fn target(chain: &Chain, rng: &mut Rng) -> Vec<f64> {
    let q = [-0.6 + 1.2 * rng.uniform(), 0.6 + 1.4 * rng.uniform()];
    let p = chain.position(&q);
    vec![p[0], p[1]]
}

struct Rig {
    chain: Chain,
    noise: f64,
    rng: Rng,
}

impl Rig {
    fn observe(&mut self, q: &[f64]) -> Vec<f64> {
        let p = self.chain.position(q);
        vec![
            p[0] + self.noise * self.rng.normal(),
            p[1] + self.noise * self.rng.normal(),
        ]
    }
}

fn fresh_map(side: usize, rng: &mut Rng) -> Llm {
    let w_in: Vec<f64> = (0..side * side)
        .flat_map(|_| [0.5 + rng.uniform(), rng.uniform() - 0.5])
        .collect();
    let cfg = LlmConfig {
        dim_in: 2,
        dim_out: 2,
        epsilon: (1.0, Schedule::Exponential { end: 0.005 }),
        epsilon_out: (0.9, Schedule::Exponential { end: 0.3 }),
        sigma: (side as f64 / 2.5, Schedule::Exponential { end: 0.5 }),
        delta: 1e-6,
    };
    let lattice = Lattice::new(side, side, Topology::Rectangular, false)
        .expect("side ≥ 1 checked by the registry");
    let mut llm = Llm::new(cfg, lattice, w_in);
    let w_out: Vec<f64> = (0..side * side)
        .flat_map(|_| [-0.6 + 1.2 * rng.uniform(), 0.6 + 1.4 * rng.uniform()])
        .collect();
    let a: Vec<f64> = (0..side * side * 4).map(|_| rng.uniform() - 0.5).collect();
    llm.set_outputs(&w_out, &a);
    llm
}

/// Mean errors (% of reach) after the coarse move and after each of `k` corrective moves.
fn evaluate(llm: &Llm, rig: &mut Rig, tests: &[Vec<f64>], k: usize, reach: f64) -> Vec<f64> {
    let mut sums = vec![0.0; k + 1];
    for u in tests {
        let (mut q, s) = llm.predict_with_winner(u);
        let a = llm.jacobian(s).to_vec();
        for step in 0..=k {
            let v = rig.observe(&q);
            let e = u
                .iter()
                .zip(&v)
                .map(|(x, y)| (x - y) * (x - y))
                .sum::<f64>()
                .sqrt();
            sums[step] += 100.0 * e / reach / tests.len() as f64;
            let du = [u[0] - v[0], u[1] - v[1]];
            q = vec![
                q[0] + a[0] * du[0] + a[1] * du[1],
                q[1] + a[2] * du[0] + a[3] * du[1],
            ];
        }
    }
    sums
}

pub(super) fn run(sc: &Scenario, task: &Section, sink: &mut dyn Sink) -> Result<Metrics, Error> {
    let tp = super::SomServoRepeatTask::from_params(&task.params)?;
    let mut rng = Rng::new(sc.seed());
    let side = tp.side as usize;
    let trials = tp.trials as usize;
    let reach = 1.8;
    let mut rig = Rig {
        chain: Chain::planar_2r(),
        noise: tp.camera_noise,
        rng: Rng::derive(sc.seed(), 3),
    };
    let mut llm = fresh_map(side, &mut rng);
    let tests: Vec<Vec<f64>> = (0..500).map(|_| target(&rig.chain, &mut rng)).collect();
    let mut learning = Vec::new();
    let mut window = 0.0;
    for t in 0..trials {
        let u = target(&rig.chain, &mut rng);
        let min_dv = 3.0 * rig.noise.max(1e-9);
        let (e0, _) = visuomotor_trial(
            &mut llm,
            &u,
            &mut |q| rig.observe(q),
            t as f64,
            trials as f64,
            min_dv,
            f64::INFINITY,
        );
        window += e0;
        if (t + 1) % (trials / 50).max(1) == 0 {
            learning.push((
                (t + 1) as f64,
                100.0 * window / (trials / 50).max(1) as f64 / reach,
            ));
            window = 0.0;
        }
    }
    let mut m = Metrics::default();
    match task.kind.as_str() {
        "som-servo-repeat" => {
            let k = tp.corrections as usize;
            let e = evaluate(&llm, &mut rig, &tests, k, reach);
            m.add(
                "servo.error_pct_one_shot",
                e[0],
                "%",
                "mean error after the coarse move, % of the reach l1 + l2",
            );
            m.add(
                "servo.error_pct_repeated",
                e[k],
                "%",
                &format!("mean error after {k} corrective moves θ ← θ + A_s(u − v)"),
            );
            m.add(
                "paper.servo.error_pct_one_shot",
                12.0,
                "%",
                "review row #5 (Zeller et al. 1995), map size unstated",
            );
            m.add(
                "paper.servo.error_pct_repeated",
                0.3,
                "%",
                "review row #5 (Zeller et al. 1995)",
            );
            let steps: Vec<(f64, f64)> = e
                .iter()
                .enumerate()
                .map(|(i, v)| (i as f64, v.log10()))
                .collect();
            let file = "error_vs_corrections";
            crate::out::figure(
                sink,
                format!("{file}.png"),
                figures::lines(
                    &format!("{} — repeated practice", sc.name),
                    "corrective moves",
                    "log10 error [% of reach]",
                    &[("mean error".into(), steps)],
                ),
            )?;
        }
        _ => {
            let before = evaluate(&llm, &mut rig, &tests, 0, reach)[0];
            let trained = llm.clone();
            let after_trials = tp.after_trials as usize;
            let mut curves = Vec::new();
            for variant in ["constant", "arras"] {
                let mut map = trained.clone();
                let mut arm = Rig {
                    chain: Chain::planar_2r(),
                    noise: rig.noise,
                    rng: Rng::derive(sc.seed(), 4),
                };
                // The last link grows by 10 % of the arm length (review §5.5).
                arm.chain.elongate(1, 1.0 + 0.1 * reach / 0.8);
                let jump = evaluate(&map, &mut arm, &tests, 0, reach)[0];
                let mut arras = Arras {
                    eta_bounds: (0.02, 0.5),
                    sigma_bounds: (0.5, 2.0),
                    eta: 0.02,
                    sigma: 0.5,
                    error: 0.0,
                    ..Arras::default()
                };
                let mut curve = vec![(0.0, jump)];
                let mut window = 0.0;
                for t in 0..after_trials {
                    match variant {
                        "constant" => map.set_rates(0.02, 0.1, 0.5),
                        _ => map.set_rates(arras.eta * 0.2, arras.eta, arras.sigma),
                    }
                    let u = target(&arm.chain, &mut rng);
                    let min_dv = 3.0 * arm.noise.max(1e-9);
                    let (e0, _) = visuomotor_trial(
                        &mut map,
                        &u,
                        &mut |q| arm.observe(q),
                        t as f64,
                        after_trials as f64,
                        min_dv,
                        f64::INFINITY,
                    );
                    // Arras: the error is normalised by the reach, so ε(0) = 1 would be "large".
                    arras.step(e0 / reach);
                    window += e0;
                    let every = (after_trials / 40).max(1);
                    if (t + 1) % every == 0 {
                        curve.push(((t + 1) as f64, 100.0 * window / every as f64 / reach));
                        window = 0.0;
                    }
                }
                let recovered = evaluate(&map, &mut arm, &tests, 0, reach)[0];
                m.add(
                    &format!("adapt.error_before.{variant}"),
                    before,
                    "%",
                    "mean coarse error before the elongation, % of reach",
                );
                m.add(
                    &format!("adapt.error_after_elongation.{variant}"),
                    jump,
                    "%",
                    "right after the last link grew by 10 % of the arm length",
                );
                m.add(
                    &format!("adapt.error_recovered.{variant}"),
                    recovered,
                    "%",
                    &format!("after {after_trials} further trials"),
                );
                curves.push((variant.to_string(), curve));
            }
            let file = "adaptation";
            crate::out::figure(
                sink,
                format!("{file}.png"),
                figures::lines(
                    &format!("{} — recovery after a 10 % elongation", sc.name),
                    "trials after the elongation",
                    "coarse error [% of reach]",
                    &curves,
                ),
            )?;
        }
    }
    let file = "learning";
    crate::out::figure(
        sink,
        format!("{file}.png"),
        figures::lines(
            &format!("{} — coarse error while learning", sc.name),
            "trials",
            "error [% of reach]",
            &[("coarse move".into(), learning)],
        ),
    )?;
    Ok(m)
}
