//! `som-ik-psom` (review §5.2, after Walter 1996; docs/model/som.md §2.7): PSOM inverse kinematics of the
//! PUMA 560's first three joints. Support vectors `[p(q); q]` sit on an n×n×n grid over the joint
//! box; a target wrist position selects `s*` by Levenberg–Marquardt in the position subspace and
//! the joints are read from the rest. Error = ‖FK(q̂) − p*‖ over random test positions.

use somalab_analysis::figures;
use somalab_bodies::kinematics::Chain;
use somalab_brains::som::psom::Psom;
use somalab_core::{Error, Rng, Sink};

use crate::config::{Scenario, Section};
use somalab_core::Metrics;

/// The review's table (Walter 1996): grid → (mean deviation in mm, NRMS).
const PAPER: [(usize, f64, f64); 3] = [(3, 17.0, 0.041), (4, 2.4, 0.0061), (5, 0.11, 0.00027)];

pub(super) fn run(sc: &Scenario, task: &Section, sink: &mut dyn Sink) -> Result<Metrics, Error> {
    let tp = super::SomIkPsomTask::from_params(&task.params)?;
    let mut chain = Chain::puma560_wrist();
    let half = tp.box_deg.to_radians() / 2.0;
    let centre = [0.0, -std::f64::consts::FRAC_PI_4, 0.0];
    for (j, l) in chain.limits.iter_mut().enumerate() {
        *l = [centre[j] - half, centre[j] + half];
    }
    let grids: Vec<usize> = task
        .numbers
        .get("grids")
        .map(|g| g.iter().map(|&v| v as usize).collect())
        .unwrap_or_else(|| vec![3, 4, 5]);
    if let Some(&bad) = grids.iter().find(|&&n| n < 2) {
        return Err(Error::BadValue {
            key: "task.grids".into(),
            value: bad.to_string(),
            expected: "grid sizes of at least 2 nodes per axis".into(),
        });
    }
    let n_tests = tp.tests as usize;
    let mut rng = Rng::new(sc.seed());
    let lim = chain.limits.clone();
    let tests: Vec<[f64; 3]> = (0..n_tests)
        .map(|_| [0, 1, 2].map(|j| lim[j][0] + (lim[j][1] - lim[j][0]) * rng.uniform()))
        .collect();
    let mut m = Metrics::default();
    let mut curve = Vec::new();
    let mut paper_curve = Vec::new();
    for &n in &grids {
        let mut support = Vec::with_capacity(n * n * n * 6);
        for a in 0..n {
            for b in 0..n {
                for c in 0..n {
                    let q = [a, b, c];
                    let q = [0, 1, 2].map(|j| {
                        lim[j][0] + (lim[j][1] - lim[j][0]) * q[j] as f64 / (n - 1) as f64
                    });
                    let p = chain.position(&q);
                    support.extend([p[0], p[1], p[2], q[0], q[1], q[2]]);
                }
            }
        }
        let psom = Psom::new(vec![n, n, n], 6, support);
        let mask = [1.0, 1.0, 1.0, 0.0, 0.0, 0.0];
        let mut errors = Vec::with_capacity(n_tests);
        let mut sq = 0.0;
        let mut reached = Vec::with_capacity(n_tests);
        for q in &tests {
            let target = chain.position(q);
            let hit = psom.best_match(&[target[0], target[1], target[2], 0.0, 0.0, 0.0], &mask);
            let p = chain.position(&hit.w[3..6]);
            let e2: f64 = (0..3).map(|k| (p[k] - target[k]).powi(2)).sum();
            sq += e2;
            errors.push(e2.sqrt());
            reached.push(target);
        }
        // NRMS over Cartesian positions: √(Σ‖p̂ − p*‖² / Σ‖p* − p̄‖²) (docs/model/som.md §6.3, Walter's style).
        let mean_p: Vec<f64> = (0..3)
            .map(|k| reached.iter().map(|p| p[k]).sum::<f64>() / n_tests as f64)
            .collect();
        let spread: f64 = reached
            .iter()
            .map(|p| (0..3).map(|k| (p[k] - mean_p[k]).powi(2)).sum::<f64>())
            .sum();
        let nrms = (sq / spread).sqrt();
        let mean_mm = 1000.0 * errors.iter().sum::<f64>() / n_tests as f64;
        let max_mm = 1000.0 * errors.iter().cloned().fold(0.0, f64::max);
        let key = format!("{n}x{n}x{n}");
        m.add(
            &format!("psom.mean_error_mm.{key}"),
            mean_mm,
            "mm",
            "mean ‖FK(q̂) − p*‖ over the test positions",
        );
        m.add(
            &format!("psom.max_error_mm.{key}"),
            max_mm,
            "mm",
            "largest ‖FK(q̂) − p*‖",
        );
        m.add(
            &format!("psom.nrms.{key}"),
            nrms,
            "1",
            "√(Σ‖p̂ − p*‖² / Σ‖p* − p̄‖²) over Cartesian positions",
        );
        curve.push(((n * n * n) as f64, mean_mm.log10()));
        if let Some(&(_, mm, nr)) = PAPER.iter().find(|p| p.0 == n) {
            m.add(
                &format!("paper.psom.mean_error_mm.{key}"),
                mm,
                "mm",
                "review §5.2 (Walter 1996), 200 random positions",
            );
            m.add(
                &format!("paper.psom.nrms.{key}"),
                nr,
                "1",
                "review §5.2 (Walter 1996)",
            );
            paper_curve.push(((n * n * n) as f64, mm.log10()));
        }
    }
    let file = "psom_error_vs_nodes";
    crate::out::figure(
        sink,
        format!("{file}.png"),
        figures::lines(
            &format!("{} — PUMA wrist IK by PSOM", sc.name),
            "support nodes",
            "log10 mean error [mm]",
            &[
                ("somalab".into(), curve),
                ("review (Walter 1996)".into(), paper_curve),
            ],
        ),
    )?;
    Ok(m)
}
