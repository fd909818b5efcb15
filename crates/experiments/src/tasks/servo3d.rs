//! `som-servo-llm` (Ritter, Martinetz & Schulten 1989–1993; review §5.3, rows #9–#10;
//! docs/model/som.md §2.6b): the first three joints of a PUMA 560 and a stereo pair of pinhole cameras
//! (800 px focal length, 0.5 px noise, whole-pixel quantisation). A 3-D lattice of local linear
//! maps learns θ(u) from the 4-D retinal vector `(u1, v1, u2, v2)` by the visuomotor rule: one
//! coarse move, one corrective move and the learning step per trial. Evaluation: coarse move,
//! then corrective moves until the image error is below 1.5 px (at most 20); the positioning
//! error is the 3-D distance of the wrist from the target, in % of the workspace's linear
//! dimension (1 m, review §5.3).

use somalab_analysis::figures;
use somalab_bodies::camera::{stereo_rig, Camera};
use somalab_bodies::kinematics::Chain;
use somalab_brains::som::llm::{visuomotor_trial, Llm, LlmConfig};
use somalab_brains::som::{Lattice, Schedule};
use somalab_core::{Error, Rng, Sink};

use crate::config::{Scenario, Section};
use somalab_core::Metrics;

const FOCAL: f64 = 800.0;

struct Rig {
    arm: Chain,
    cams: [Camera; 2],
    rng: Rng,
}

impl Rig {
    /// Normalised retinal coordinates `(u − u0)/f, (v − v0)/f` of both cameras.
    fn retina(&mut self, p: [f64; 3]) -> Vec<f64> {
        let mut out = Vec::with_capacity(4);
        for cam in &self.cams {
            let (u, v) = cam
                .project(p, &mut self.rng)
                .unwrap_or((cam.size.0 / 2.0, cam.size.1 / 2.0));
            out.extend([
                (u - cam.size.0 / 2.0) / FOCAL,
                (v - cam.size.1 / 2.0) / FOCAL,
            ]);
        }
        out
    }

    fn observe(&mut self, q: &[f64]) -> Vec<f64> {
        let p = self.arm.position(q);
        self.retina(p)
    }

    fn random_joints(&self, rng: &mut Rng) -> [f64; 3] {
        let l = &self.arm.limits;
        [0, 1, 2].map(|j| l[j][0] + (l[j][1] - l[j][0]) * rng.uniform())
    }
}

struct Outcome {
    final_pct: f64,
    coarse_pct: f64,
    steps: f64,
    curve: Vec<(f64, f64)>,
}

fn train_and_evaluate(
    rig: &mut Rig,
    rng: &mut Rng,
    task: &Section,
    ranks: bool,
) -> Result<Outcome, Error> {
    let tp = super::SomServoLlmTask::from_params(&task.params)?;
    let (side, layers) = (tp.side as usize, tp.layers as usize);
    let lattice = Lattice::new_3d(side, side, layers)?;
    let n = lattice.len();
    let w_in: Vec<f64> = (0..n)
        .flat_map(|_| {
            let q = rig.random_joints(rng);
            let p = rig.arm.position(&q);
            rig.retina(p)
        })
        .collect();
    let trials = tp.trials as usize;
    let cfg = LlmConfig {
        dim_in: 4,
        dim_out: 3,
        // docs/model/som.md §2.6b's starting values; with rank cooperation σ is the NG width λ.
        epsilon: (1.0, Schedule::Exponential { end: 0.005 }),
        epsilon_out: (0.9, Schedule::Exponential { end: 0.5 }),
        sigma: if ranks {
            (10.0, Schedule::Exponential { end: 0.5 })
        } else {
            (3.0, Schedule::Exponential { end: 0.5 })
        },
        delta: 1e-8,
    };
    let mut llm = Llm::new(cfg, lattice, w_in);
    llm.use_ranks(ranks);
    let w_out: Vec<f64> = (0..n).flat_map(|_| rig.random_joints(rng)).collect();
    let a: Vec<f64> = (0..n * 12).map(|_| 2.0 * (rng.uniform() - 0.5)).collect();
    llm.set_outputs(&w_out, &a);
    let workspace = 1.0;
    let mut curve = Vec::new();
    let mut window = 0.0;
    let every = (trials / 60).max(1);
    // Skip the Jacobian update for moves within two pixels of noise.
    let min_dv = 2.0 * tp.pixel_noise.max(0.5) / FOCAL;
    for t in 0..trials {
        let q_target = rig.random_joints(rng);
        let p_target = rig.arm.position(&q_target);
        let u = rig.retina(p_target);
        let _ = visuomotor_trial(
            &mut llm,
            &u,
            &mut |q| rig.observe(q),
            t as f64,
            trials as f64,
            min_dv,
            0.3,
        );
        // Learning curve: the true 3-D error of the coarse move for this target.
        let (q0, _) = llm.predict_with_winner(&u);
        let p0 = rig.arm.position(&q0);
        window += (0..3)
            .map(|k| (p0[k] - p_target[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        if (t + 1) % every == 0 {
            curve.push(((t + 1) as f64, 100.0 * window / every as f64 / workspace));
            window = 0.0;
        }
    }
    // Evaluation with corrective moves until the image error is below 1.5 px.
    let tol = 1.5 / FOCAL;
    let (mut err, mut steps, mut coarse) = (0.0, 0.0, 0.0);
    let tests = 300;
    for _ in 0..tests {
        let q_target = rig.random_joints(rng);
        let p_target = rig.arm.position(&q_target);
        let u = rig.retina(p_target);
        let (mut q, s) = llm.predict_with_winner(&u);
        let a = llm.jacobian(s).to_vec();
        let p0 = rig.arm.position(&q);
        coarse += (0..3)
            .map(|k| (p0[k] - p_target[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        let mut k = 0;
        while k < 20 {
            let v = rig.observe(&q);
            let du: Vec<f64> = u.iter().zip(&v).map(|(a, b)| a - b).collect();
            if du.iter().map(|d| d * d).sum::<f64>().sqrt() < tol {
                break;
            }
            for j in 0..3 {
                let step: f64 = (0..4).map(|c| a[j * 4 + c] * du[c]).sum();
                q[j] += step.clamp(-0.3, 0.3);
            }
            k += 1;
        }
        let p = rig.arm.position(&q);
        err += (0..3)
            .map(|k| (p[k] - p_target[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        steps += k as f64;
    }
    let t = tests as f64;
    Ok(Outcome {
        final_pct: 100.0 * err / t / workspace,
        coarse_pct: 100.0 * coarse / t / workspace,
        steps: steps / t,
        curve,
    })
}

pub(super) fn run(sc: &Scenario, task: &Section, sink: &mut dyn Sink) -> Result<Metrics, Error> {
    let tp = super::SomServoLlmTask::from_params(&task.params)?;
    let arm = Chain::puma560_wrist();
    let centre = arm.position(&[0.0, -std::f64::consts::FRAC_PI_4, 0.0]);
    let cams = stereo_rig(centre, 1.5, 12f64.to_radians(), FOCAL, tp.pixel_noise);
    let mut rig = Rig {
        arm,
        cams,
        rng: Rng::derive(sc.seed(), 5),
    };
    let mut rng = Rng::new(sc.seed());
    let som = train_and_evaluate(&mut rig, &mut rng, task, false)?;
    let ng = train_and_evaluate(&mut rig, &mut rng, task, true)?;
    let mut m = Metrics::default();
    for (prefix, o) in [("servo", &som), ("servo.ng", &ng)] {
        let how = if prefix == "servo" {
            "3-D lattice"
        } else {
            "neural-gas ranks in place of the lattice"
        };
        m.add(
            &format!("{prefix}.final_error_pct_workspace"),
            o.final_pct,
            "%",
            &format!(
                "mean 3-D wrist error after the corrective moves, % of the 1 m workspace ({how})"
            ),
        );
        m.add(
            &format!("{prefix}.coarse_error_pct_workspace"),
            o.coarse_pct,
            "%",
            &format!("mean 3-D wrist error after the coarse move alone ({how})"),
        );
        m.add(
            &format!("{prefix}.corrective_steps_final"),
            o.steps,
            "1",
            &format!("mean corrective moves to an image error below 1.5 px, at most 20 ({how})"),
        );
    }
    m.add(
        "paper.servo.final_error_pct_workspace",
        0.1,
        "%",
        "review row #10 (Walter & Schulten 1993, real PUMA, SOM and NG alike): 1.3 mm ≈ 0.1 %",
    );
    m.add(
        "paper.servo.trials_to_organise",
        30_000.0,
        "1",
        "review row #9: the lattice self-organises in ≈ 30,000 trials",
    );
    let file = "learning";
    crate::out::figure(
        sink,
        format!("{file}.png"),
        figures::lines(
            &format!("{} — coarse positioning error while learning", sc.name),
            "trials",
            "error [% of workspace]",
            &[
                ("3-D lattice".into(), som.curve),
                ("neural gas".into(), ng.curve),
            ],
        ),
    )?;
    Ok(m)
}
