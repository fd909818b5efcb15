//! `som-ik-vqtam` (review §4.1, §5.1; docs/model/som.md §2.2): zero-order SOM/VQTAM inverse kinematics of
//! the planar 2R arm. Maps of growing size are trained on `(θ1, θ2, x, y)` with the winner from
//! `(x, y)`; recall reads `(θ1, θ2)` of the winner, and the error is ‖FK(θ̂) − (x, y)‖ on held-out
//! targets, as a share of the reach l1 + l2 = 1.8. A lookup table's error falls like 1/√N.

use somalab_analysis::figures;
use somalab_bodies::kinematics::Chain;
use somalab_brains::som::vqtam::{mask, Vqtam};
use somalab_brains::som::{metrics, Lattice, Topology};
use somalab_core::{Error, Rng, Sink};

use crate::config::{Scenario, Section};
use somalab_core::Metrics;

fn sample(chain: &Chain, rng: &mut Rng) -> [f64; 4] {
    let q = [0, 1]
        .map(|j| chain.limits[j][0] + (chain.limits[j][1] - chain.limits[j][0]) * rng.uniform());
    let p = chain.position(&q);
    [q[0], q[1], p[0], p[1]]
}

pub(super) fn run(sc: &Scenario, task: &Section, sink: &mut dyn Sink) -> Result<Metrics, Error> {
    let tp = super::SomIkVqtamTask::from_params(&task.params)?;
    let chain = Chain::planar_2r();
    let reach = 1.8;
    let mut rng = Rng::new(sc.seed());
    let n = tp.samples as usize;
    let data: Vec<f64> = (0..n).flat_map(|_| sample(&chain, &mut rng)).collect();
    let tests: Vec<[f64; 4]> = (0..tp.tests).map(|_| sample(&chain, &mut rng)).collect();
    let sides: Vec<usize> = task
        .numbers
        .get("sides")
        .map(|s| s.iter().map(|&v| v as usize).collect())
        .unwrap_or_else(|| vec![5, 10, 20]);
    let mut m = Metrics::default();
    let mut curve = Vec::new();
    let train_mask = mask(4, &[2, 3]);
    for &side in &sides {
        let lattice = Lattice::new(side, side, Topology::Rectangular, false)?;
        let mut som = super::square_map(side, 4, tp.sigma_end)?;
        som.init_random_samples(&data, &mut rng);
        let mut v = Vqtam::new(som, train_mask.clone());
        let steps = tp.updates_per_node as usize * lattice.len();
        for t in 0..steps {
            let k = ((rng.uniform() * n as f64) as usize).min(n - 1);
            v.train_step(&data[4 * k..4 * k + 4], t as f64, steps as f64);
        }
        let mut pred = Vec::new();
        let mut truth = Vec::new();
        let mut err = 0.0;
        for x in &tests {
            let w = v.recall(x, &train_mask);
            let p = chain.position(&[w[0], w[1]]);
            err += ((p[0] - x[2]).powi(2) + (p[1] - x[3]).powi(2)).sqrt();
            pred.extend([w[0], w[1]]);
            truth.extend([x[0], x[1]]);
        }
        let mean = err / tests.len() as f64;
        let key = format!("{side}x{side}");
        m.add(
            &format!("vqtam.error_pct_reach.{key}"),
            100.0 * mean / reach,
            "%",
            "mean ‖FK(θ̂) − x*‖ as a share of the reach 1.8",
        );
        m.add(
            &format!("vqtam.recall_nrmse.{key}"),
            metrics::recall_nrmse(&pred, &truth, 2),
            "1",
            "joint-angle recall NRMSE (docs/model/som.md §6.3)",
        );
        curve.push(((side * side) as f64, 100.0 * mean / reach));
        if side == *sides.last().unwrap_or(&side) {
            let nodes: Vec<(f64, f64)> = (0..lattice.len())
                .map(|i| (v.som.node(i)[2], v.som.node(i)[3]))
                .collect();
            let points: Vec<(f64, f64)> = data.chunks(4).take(2000).map(|r| (r[2], r[3])).collect();
            let mut segments = Vec::new();
            for i in 0..lattice.len() {
                for j in i + 1..lattice.len() {
                    if lattice.adjacent(i, j, somalab_brains::som::lattice::Adjacency::Four) {
                        segments.push((nodes[i], nodes[j]));
                    }
                }
            }
            let file = "lattice_workspace";
            crate::out::figure(
                sink,
                format!("{file}.png"),
                figures::points_and_segments(
                    &format!("{} — {key} map over the 2R workspace", sc.name),
                    "x",
                    "y",
                    &points,
                    &nodes,
                    &segments,
                ),
            )?;
        }
    }
    // docs/model/som.md §7 measured MiniSom-trained maps of the same arm at 6.3 / 3.0 / 2.0 % of reach for
    // 10×10 / 20×20 / 30×30 with good schedules (the review itself gives no single number).
    for (key, pct) in [("10x10", 6.3), ("20x20", 3.0), ("30x30", 2.0)] {
        m.add(
            &format!("reference.minisom.error_pct_reach.{key}"),
            pct,
            "%",
            "docs/model/som.md §7, MiniSom on the same arm",
        );
    }
    let file = "error_vs_nodes";
    crate::out::figure(
        sink,
        format!("{file}.png"),
        figures::lines(
            &format!("{} — zero-order IK error against map size", sc.name),
            "nodes",
            "mean error [% of reach]",
            &[("VQTAM".into(), curve)],
        ),
    )?;
    Ok(m)
}
