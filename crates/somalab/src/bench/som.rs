//! `somalab bench som`: the online map against MiniSom, both timed in this run.

use std::hint::black_box;
use std::time::Instant;

use super::{median, python};

/// A 2R planar arm data set (docs/model/som.md §5.1): θ1 ∈ [−π/2, π/2], θ2 ∈ [0.1, 3.0], l1 = 1, l2 = 0.8;
/// columns (θ1, θ2, x, y), z-scored.
pub fn arm2_data(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = somalab_core::Rng::new(seed);
    let mut data = Vec::with_capacity(4 * n);
    for _ in 0..n {
        let t1 = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * rng.uniform();
        let t2 = 0.1 + 2.9 * rng.uniform();
        data.extend([
            t1,
            t2,
            t1.cos() + 0.8 * (t1 + t2).cos(),
            t1.sin() + 0.8 * (t1 + t2).sin(),
        ]);
    }
    for j in 0..4 {
        let col: Vec<f64> = data.iter().skip(j).step_by(4).copied().collect();
        let m = col.iter().sum::<f64>() / n as f64;
        let s = (col.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / n as f64).sqrt();
        for k in 0..n {
            data[4 * k + j] = (data[4 * k + j] - m) / s;
        }
    }
    data
}

const MINISOM_TIMER: &str = r#"
import sys, time
import numpy as np
from minisom import MiniSom
data = np.loadtxt(sys.argv[1], delimiter=",", skiprows=1)
order = np.loadtxt(sys.argv[2], dtype=int)
side, iters = int(sys.argv[3]), len(order)
som = MiniSom(side, side, data.shape[1], sigma=side / 3.0, learning_rate=0.5,
              decay_function="linear_decay_to_zero", sigma_decay_function="linear_decay_to_one",
              random_seed=1)
som.random_weights_init(data)
t0 = time.perf_counter()
for t, k in enumerate(order):
    som.update(data[k], som.winner(data[k]), t, iters)
print(iters / (time.perf_counter() - t0))
"#;

/// `somalab bench som`: updates per second of the online map against MiniSom, both timed on
/// the same data and order in this run (MiniSom only when the Python of [`python`] imports it).
pub fn som(reps: usize) {
    use somalab_brains::som::{Lattice, Neighborhood, Schedule, Som, SomConfig, Topology};
    let n = 5000;
    let data = arm2_data(n, 12345);
    let dir = std::env::temp_dir().join(format!("somalab-bench-som-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let mut csv = String::from("theta1,theta2,x,y\n");
    for r in data.chunks(4) {
        csv.push_str(&format!("{},{},{},{}\n", r[0], r[1], r[2], r[3]));
    }
    let data_path = dir.join("arm2.csv");
    let _ = std::fs::write(&data_path, csv);
    let have_minisom = std::process::Command::new(python())
        .args(["-c", "import minisom, numpy"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    println!("somalab bench som: online updates/s, median of {reps}; 2R-arm data, d = 4, 50k updates, linear schedules\n");
    println!(
        "{:10} {:>16} {:>16} {:>8}",
        "map", "somalab", "MiniSom", "ratio"
    );
    for side in [10usize, 20, 30] {
        let iters = 50_000;
        let mut rng = somalab_core::Rng::new(7);
        let order: Vec<usize> = (0..iters)
            .map(|_| ((rng.uniform() * n as f64) as usize).min(n - 1))
            .collect();
        let order_path = dir.join("order.txt");
        let _ = std::fs::write(
            &order_path,
            order
                .iter()
                .map(|k| k.to_string())
                .collect::<Vec<_>>()
                .join("\n"),
        );
        let ours: Vec<f64> = (0..reps)
            .map(|_| {
                let cfg = SomConfig {
                    lattice: Lattice::new(side, side, Topology::Rectangular, false)
                        .expect("valid lattice"),
                    dim: 4,
                    learning_rate: 0.5,
                    sigma: side as f64 / 3.0,
                    neighborhood: Neighborhood::Gaussian,
                    eta_schedule: Schedule::LinearToZero,
                    sigma_schedule: Schedule::LinearToOne,
                };
                let mut som = Som::new(cfg).expect("valid map");
                som.init_random_samples(&data, &mut somalab_core::Rng::new(1));
                let t = Instant::now();
                som.train(&data, &order).expect("indices drawn below n");
                black_box(som.weights());
                iters as f64 / t.elapsed().as_secs_f64()
            })
            .collect();
        let ours = median(ours);
        let theirs = have_minisom.then(|| {
            median(
                (0..reps)
                    .filter_map(|_| {
                        let out = std::process::Command::new(python())
                            .args(["-c", MINISOM_TIMER])
                            .arg(&data_path)
                            .arg(&order_path)
                            .arg(side.to_string())
                            .output()
                            .ok()?;
                        String::from_utf8_lossy(&out.stdout)
                            .trim()
                            .parse::<f64>()
                            .ok()
                    })
                    .collect(),
            )
        });
        match theirs {
            Some(m) => println!(
                "{:10} {:>14.0}/s {:>14.0}/s {:>8.1}",
                format!("{side}×{side}"),
                ours,
                m,
                ours / m
            ),
            None => println!(
                "{:10} {:>14.0}/s {:>16} {:>8}",
                format!("{side}×{side}"),
                ours,
                "(no minisom)",
                "—"
            ),
        }
    }
    if !have_minisom {
        println!("\nMiniSom not found: `pip install minisom numpy` to time it in the same run.");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
