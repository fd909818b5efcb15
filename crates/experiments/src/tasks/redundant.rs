//! `som-redundant` (Ritter et al. 1992, review §5.4 row #14): a planar 5R arm (five links of
//! 0.2, the review's normalised units) learns to follow a target line with a one-dimensional
//! chain of local linear maps trained by the visuomotor rule. The arm has three joints more than
//! the task needs; the chain's neighbourhood cooperation picks one smooth family of postures
//! (topology-preserving resolution of redundancy). Metrics: positioning error after the trials
//! (coarse move plus corrective moves) and the largest joint change between neighbouring points
//! of the line.

use somalab_analysis::figures;
use somalab_bodies::kinematics::Chain;
use somalab_brains::som::llm::{visuomotor_trial, Llm, LlmConfig};
use somalab_brains::som::{Lattice, Schedule, Topology};
use somalab_core::{Error, Rng, Sink};

use crate::config::{Scenario, Section};
use somalab_core::Metrics;

const DOF: usize = 5;
const LINK: f64 = 0.2;

fn line_point(s: f64) -> [f64; 2] {
    // A line across the workspace, from (0.3, −0.4) to (0.6, 0.5).
    [0.3 + 0.3 * s, -0.4 + 0.9 * s]
}

fn arm(dof: usize) -> Chain {
    let pi = std::f64::consts::PI;
    Chain::planar(&vec![LINK; dof], &vec![[-pi, pi]; dof])
}

pub(super) fn run(sc: &Scenario, task: &Section, sink: &mut dyn Sink) -> Result<Metrics, Error> {
    let tp = super::SomRedundantTask::from_params(&task.params)?;
    let chain = arm(DOF);
    let nodes = tp.nodes as usize;
    let trials = tp.trials as usize;
    let mut rng = Rng::new(sc.seed());
    let w_in: Vec<f64> = (0..nodes)
        .flat_map(|i| line_point(i as f64 / (nodes - 1) as f64))
        .collect();
    let cfg = LlmConfig {
        dim_in: 2,
        dim_out: DOF,
        // docs/model/som.md §2.6b's starting values: ε 1 → 0.005, ε' 0.9 → 0.5, σ 3 → 0.5.
        epsilon: (1.0, Schedule::Exponential { end: 0.005 }),
        epsilon_out: (0.9, Schedule::Exponential { end: 0.5 }),
        sigma: (3.0, Schedule::Exponential { end: 0.5 }),
        // Regularises the Jacobian step when the hand barely moves (null-space motion).
        delta: tp.delta,
    };
    let mut llm = Llm::new(
        cfg,
        Lattice::new(1, nodes, Topology::Rectangular, false)?,
        w_in,
    );
    // Every node starts from one bent posture, with small random Jacobians.
    let rest = [0.3, 0.5, 0.5, 0.5, 0.5];
    let w_out: Vec<f64> = (0..nodes).flat_map(|_| rest).collect();
    let a: Vec<f64> = (0..nodes * DOF * 2)
        .map(|_| 0.5 * (rng.uniform() - 0.5))
        .collect();
    llm.set_outputs(&w_out, &a);
    let mut observe = |q: &[f64]| {
        let p = chain.position(q);
        vec![p[0], p[1]]
    };
    let mut curve = Vec::new();
    let mut window = 0.0;
    let every = (trials / 60).max(1);
    for t in 0..trials {
        let u = line_point(rng.uniform());
        let (e0, _) = visuomotor_trial(
            &mut llm,
            &u,
            &mut observe,
            t as f64,
            trials as f64,
            1e-6,
            0.3,
        );
        window += e0;
        if (t + 1) % every == 0 {
            curve.push(((t + 1) as f64, (window / every as f64).log10()));
            window = 0.0;
        }
    }
    // Evaluation along the line: coarse move plus corrective moves, and joint smoothness.
    let corrections = tp.corrections as usize;
    let samples = 200;
    let (mut err, mut max_step) = (0.0, 0.0f64);
    let mut prev: Option<Vec<f64>> = None;
    let mut postures = Vec::new();
    for k in 0..samples {
        let u = line_point(k as f64 / (samples - 1) as f64);
        let (mut q, s) = llm.predict_with_winner(&u);
        let a = llm.jacobian(s).to_vec();
        if let Some(p) = &prev {
            max_step = max_step.max(
                q.iter()
                    .zip(p)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max),
            );
        }
        prev = Some(q.clone());
        for _ in 0..corrections {
            let v = observe(&q);
            let du = [u[0] - v[0], u[1] - v[1]];
            for j in 0..DOF {
                q[j] += a[2 * j] * du[0] + a[2 * j + 1] * du[1];
            }
        }
        let v = observe(&q);
        err += (v[0] - u[0]).hypot(v[1] - u[1]) / samples as f64;
        if k % 40 == 0 {
            postures.push(q);
        }
    }
    let mut m = Metrics::default();
    m.add(
        "redundant.error_after_6000",
        err,
        "length units",
        &format!("mean error along the line after {trials} trials and {corrections} corrective moves (arm length 1)"),
    );
    m.add(
        "redundant.max_joint_step_rad",
        max_step,
        "rad",
        "largest joint change between neighbouring points (200 along the line)",
    );
    m.add(
        "paper.redundant.error_after_6000",
        0.0004,
        "length units",
        "review row #14 (Ritter et al. 1992), same normalised units",
    );
    let mut arms: Vec<figures::Series> = postures
        .iter()
        .enumerate()
        .map(|(i, q)| {
            let mut pts = vec![(0.0, 0.0)];
            for j in 1..=DOF {
                let p = arm(j).position(&q[..j]);
                pts.push((p[0], p[1]));
            }
            (format!("posture {i}"), pts)
        })
        .collect();
    arms.push(("target line".into(), vec![(0.3, -0.4), (0.6, 0.5)]));
    let file1 = "postures";
    crate::out::figure(
        sink,
        format!("{file1}.png"),
        figures::path2d(
            &format!("{} — arm postures along the line", sc.name),
            "x",
            "y",
            &arms,
        ),
    )?;
    let file2 = "learning";
    crate::out::figure(
        sink,
        format!("{file2}.png"),
        figures::lines(
            &format!("{} — coarse error while learning", sc.name),
            "trials",
            "log10 error [length units]",
            &[("coarse move".into(), curve)],
        ),
    )?;
    Ok(m)
}
