//! `som-path` (review §6; docs/model/som.md §2.10): a SOM learns the workspace of the 2R arm (winner from
//! the hand position, joints carried along, VQTAM-style); nodes inside a disc obstacle are
//! removed, and the greedy and the diffusion planners go from a start to a goal on the far side
//! of the obstacle. The joint commands along a path are the nodes' `w_out`. Metric: path length
//! over the straight-line distance (which would cross the obstacle).

use somalab_analysis::figures;
use somalab_bodies::kinematics::Chain;
use somalab_brains::plan::vite::Vite;
use somalab_brains::plan::{MapGraph, PlanError};
use somalab_brains::som::lattice::Adjacency;
use somalab_brains::som::llm::{Llm, LlmConfig};
use somalab_brains::som::vqtam::{mask, Vqtam};
use somalab_brains::som::{Lattice, Schedule, Topology};
use somalab_core::{Error, Rng, Sink};

use crate::config::{Scenario, Section};
use somalab_core::Metrics;

pub(super) fn run(sc: &Scenario, task: &Section, sink: &mut dyn Sink) -> Result<Metrics, Error> {
    let tp = super::SomPathTask::from_params(&task.params)?;
    let chain = Chain::planar_2r();
    let mut rng = Rng::new(sc.seed());
    let n = 5000;
    let data: Vec<f64> = (0..n)
        .flat_map(|_| {
            let q = [0, 1].map(|j| {
                chain.limits[j][0] + (chain.limits[j][1] - chain.limits[j][0]) * rng.uniform()
            });
            let p = chain.position(&q);
            [p[0], p[1], q[0], q[1]]
        })
        .collect();
    let side = tp.side as usize;
    let lattice = Lattice::new(side, side, Topology::Rectangular, false)?;
    let mut som = super::square_map(side, 4, 0.5)?;
    som.init_random_samples(&data, &mut rng);
    let mut map = Vqtam::new(som, mask(4, &[0, 1]));
    let steps = 60 * lattice.len();
    for t in 0..steps {
        let k = ((rng.uniform() * n as f64) as usize).min(n - 1);
        map.train_step(&data[4 * k..4 * k + 4], t as f64, steps as f64);
    }
    let positions: Vec<f64> = (0..lattice.len())
        .flat_map(|i| [map.som.node(i)[0], map.som.node(i)[1]])
        .collect();
    let mut edges = Vec::new();
    for i in 0..lattice.len() {
        for j in i + 1..lattice.len() {
            if lattice.adjacent(i, j, Adjacency::Eight) {
                edges.push((i, j));
            }
        }
    }
    let mut graph = MapGraph::new(positions, 2, &edges);
    let centre = [tp.obstacle_x, tp.obstacle_y];
    let radius = tp.obstacle_r;
    graph.block(|p| (p[0] - centre[0]).hypot(p[1] - centre[1]) < radius);
    let nearest = |x: f64, y: f64| map.som.winner_masked(&[x, y, 0.0, 0.0], &mask(4, &[0, 1]));
    let start = nearest(tp.start_x, tp.start_y);
    let goal = nearest(tp.goal_x, tp.goal_y);
    let straight = {
        let (a, b) = (graph.position(start), graph.position(goal));
        (a[0] - b[0]).hypot(a[1] - b[1])
    };
    let mut m = Metrics::default();
    let mut drawn = Vec::new();
    for (name, result) in [
        ("greedy", graph.greedy(start, goal, 10 * lattice.len())),
        ("diffusion", graph.diffusion(start, goal)),
    ] {
        match result {
            Ok(p) => {
                m.add(
                    &format!("path.length_ratio.{name}"),
                    graph.path_length(&p) / straight,
                    "1",
                    "path length over the start–goal distance",
                );
                m.add(
                    &format!("path.hops.{name}"),
                    (p.len() - 1) as f64,
                    "1",
                    "nodes visited after the start",
                );
                m.add(
                    &format!("path.found.{name}"),
                    1.0,
                    "1",
                    "1 when the planner reached the goal",
                );
                drawn.push((
                    name.to_string(),
                    p.iter()
                        .map(|&i| (graph.position(i)[0], graph.position(i)[1]))
                        .collect::<Vec<_>>(),
                ));
            }
            Err(e) => {
                m.add_undefined(
                    &format!("path.length_ratio.{name}"),
                    "1",
                    "path length over the start–goal distance",
                    &format!("no path: {e}"),
                );
                m.add(
                    &format!("path.found.{name}"),
                    0.0,
                    "1",
                    "1 when the planner reached the goal",
                );
                if let PlanError::Stuck { visited } = e {
                    drawn.push((
                        format!("{name} (stuck)"),
                        visited
                            .iter()
                            .map(|&i| (graph.position(i)[0], graph.position(i)[1]))
                            .collect(),
                    ));
                }
            }
        }
    }
    // SO-BoS/VITE: a forward local linear map θ → x (trained with the motor part as input)
    // drives the joints along the diffusion path's nodes as waypoints.
    if let Ok(path) = graph.diffusion(start, goal) {
        let side_f = 8;
        let w_in: Vec<f64> = (0..side_f * side_f)
            .flat_map(|_| {
                let k = ((rng.uniform() * n as f64) as usize).min(n - 1);
                [data[4 * k + 2], data[4 * k + 3]]
            })
            .collect();
        let cfg = LlmConfig {
            dim_in: 2,
            dim_out: 2,
            epsilon: (0.5, Schedule::Exponential { end: 0.01 }),
            epsilon_out: (0.5, Schedule::Exponential { end: 0.05 }),
            sigma: (3.0, Schedule::Exponential { end: 0.3 }),
            delta: 1e-4,
        };
        let mut fwd = Llm::new(
            cfg,
            Lattice::new(side_f, side_f, Topology::Rectangular, false)?,
            w_in,
        );
        let steps = 40_000;
        for t in 0..steps {
            let k = ((rng.uniform() * n as f64) as usize).min(n - 1);
            let r = &data[4 * k..4 * k + 4];
            fwd.step(&r[2..4], &r[0..2], t as f64, steps as f64);
        }
        let mut forward = |mu: &[f64]| {
            let (x, s) = fwd.predict_with_winner(mu);
            (x, fwd.jacobian(s).to_vec())
        };
        let waypoints: Vec<Vec<f64>> = path
            .iter()
            .skip(1)
            .map(|&i| graph.position(i).to_vec())
            .collect();
        let mu0 = [map.som.node(start)[2], map.som.node(start)[3]];
        let vite = Vite {
            segment_time: 0.5,
            switch_radius: 0.03,
            ..Vite::default()
        };
        let traj = vite.run(&mut forward, &mu0, &waypoints);
        let hand: Vec<(f64, f64)> = traj
            .iter()
            .map(|q| {
                let p = chain.position(q);
                (p[0], p[1])
            })
            .collect();
        let length: f64 = hand
            .windows(2)
            .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
            .sum();
        let end = hand[hand.len() - 1];
        let goal_p = graph.position(goal);
        let clearance = hand
            .iter()
            .map(|p| (p.0 - centre[0]).hypot(p.1 - centre[1]) - radius)
            .fold(f64::INFINITY, f64::min);
        m.add("path.length_ratio.vite", length / straight, "1", "length of the hand's VITE trajectory along the diffusion waypoints over the start–goal distance");
        m.add(
            "path.vite_final_error",
            (end.0 - goal_p[0]).hypot(end.1 - goal_p[1]),
            "1",
            "distance of the hand from the goal node at the end",
        );
        m.add(
            "path.vite_clearance",
            clearance,
            "1",
            "smallest distance of the hand from the obstacle's edge (negative: inside)",
        );
        drawn.push(("vite".into(), hand.iter().step_by(10).copied().collect()));
    }
    if let Some(h) = graph.shortest_hops(start, goal) {
        m.add(
            "path.shortest_hops",
            h as f64,
            "1",
            "breadth-first shortest path on the open graph",
        );
    }
    // Open nodes as dots; the obstacle outline and every planned path as segments.
    let open_nodes: Vec<(f64, f64)> = (0..graph.len())
        .filter(|&i| !graph.blocked[i])
        .map(|i| (graph.position(i)[0], graph.position(i)[1]))
        .collect();
    let outline: Vec<(f64, f64)> = (0..=64)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 64.0;
            (centre[0] + radius * a.cos(), centre[1] + radius * a.sin())
        })
        .collect();
    let mut segments: Vec<figures::Segment> = outline.windows(2).map(|w| (w[0], w[1])).collect();
    let mut path_nodes = Vec::new();
    for (_, pts) in &drawn {
        segments.extend(pts.windows(2).map(|w| (w[0], w[1])));
        path_nodes.extend(pts.iter().copied());
    }
    let file = "paths";
    let names: Vec<&str> = drawn.iter().map(|d| d.0.as_str()).collect();
    crate::out::figure(
        sink,
        format!("{file}.png"),
        figures::points_and_segments(
            &format!("{} — {} around the obstacle", sc.name, names.join(" and ")),
            "x",
            "y",
            &open_nodes,
            &path_nodes,
            &segments,
        ),
    )?;
    Ok(m)
}
