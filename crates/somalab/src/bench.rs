//! `somalab bench`: medians over repetitions, each hot path reported as a ratio against a
//! reference measured in the same run (machines are shared and noisy; ratios travel, absolute
//! times do not).

use std::collections::BTreeMap;
use std::hint::black_box;
use std::time::Instant;

use somalab_brains::{Dep, DepConfig};
use somalab_core::{Brain, Value};
use somalab_experiments::kinds;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn time_per_iter(reps: usize, iters: usize, mut f: impl FnMut()) -> f64 {
    let samples = (0..reps)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..iters {
                f();
            }
            t.elapsed().as_secs_f64() / iters as f64
        })
        .collect();
    median(samples)
}

/// The reference: one dense `y = tanh(A x)` of the same shape, the least any controller does.
fn gemv_reference(n_m: usize, n_s: usize, reps: usize, iters: usize) -> f64 {
    let a: Vec<f64> = (0..n_m * n_s).map(|k| (k as f64 * 0.37).sin()).collect();
    let x: Vec<f64> = (0..n_s).map(|k| (k as f64 * 0.11).cos()).collect();
    let mut y = vec![0.0; n_m];
    time_per_iter(reps, iters, || {
        for i in 0..n_m {
            let s: f64 = a[i * n_s..(i + 1) * n_s]
                .iter()
                .zip(&x)
                .map(|(p, q)| p * q)
                .sum();
            y[i] = s.tanh();
        }
        black_box(&y);
    })
}

fn dep_tick(n_raw: usize, n_m: usize, delay: usize, reps: usize, iters: usize) -> f64 {
    let mut cfg = DepConfig::canonical(n_raw, 0.5, 100, 8);
    cfg.n_motors = n_m;
    cfg.delay = delay;
    let mut dep = Dep::new(cfg).expect("valid bench configuration");
    let mut y = vec![0.0; n_m];
    let mut t = 0usize;
    let mut x = vec![0.0; n_raw];
    time_per_iter(reps, iters, || {
        for (j, v) in x.iter_mut().enumerate() {
            *v = ((t + j) as f64 * 0.01).sin();
        }
        dep.step(&x, &mut y);
        t += 1;
        black_box(&y);
    })
}

/// Runs the benchmarks and prints a table.
pub fn run(reps: usize) {
    println!("somalab bench: median of {reps} repetitions; ratio = case / reference, same run\n");
    println!(
        "{:44} {:>14} {:>14} {:>8}",
        "case", "median", "reference", "ratio"
    );
    for (n_raw, n_m, delay, label) in [
        (9, 9, 50, "DEP tick, 18 sensors × 9 motors"),
        (300, 300, 50, "DEP tick, 600 sensors × 300 motors"),
    ] {
        let n_s = if delay > 0 { 2 * n_raw } else { n_raw };
        let iters = if n_s > 100 { 200 } else { 20_000 };
        let case = dep_tick(n_raw, n_m, delay, reps, iters);
        let reference = gemv_reference(n_m, n_s, reps, iters);
        println!(
            "{label:44} {:>11.3} µs {:>11.3} µs {:>8.2}   (reference: tanh(A x), same shape)",
            case * 1e6,
            reference * 1e6,
            case / reference
        );
    }
    let mut body_times = Vec::new();
    for (kind, object) in [
        ("muscle_arm", "pendulum"),
        ("muscle_arm", "none"),
        ("oscillators", ""),
    ] {
        let mut given = BTreeMap::new();
        if !object.is_empty() {
            given.insert("object".to_string(), Value::Text(object.into()));
        }
        let mut body = match kinds::body(kind).and_then(|k| k.build(&given, 1)) {
            Ok(b) => b,
            Err(e) => {
                println!("{kind}: cannot build ({e})");
                continue;
            }
        };
        let n = body.motors().len();
        let mut k = 0usize;
        let per_tick = time_per_iter(reps, 100, || {
            let y: Vec<f64> = (0..n)
                .map(|i| 0.2 * ((k + 3 * i) as f64 * 0.02).sin())
                .collect();
            body.set_motors(&y);
            let _ = body.step(0.01);
            k += 1;
        });
        body_times.push((format!("{kind} {object}").trim().to_string(), per_tick));
    }
    if let Some((_, reference)) = body_times.last().cloned() {
        for (name, t) in &body_times {
            println!(
                "{:44} {:>11.1} µs {:>11.1} µs {:>8.1}   (per 10 ms tick; reference: oscillators; real-time factor {:.1}×)",
                format!("body tick, {name}"),
                t * 1e6,
                reference * 1e6,
                t / reference,
                0.01 / t
            );
        }
    }
}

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
/// the same data and order in this run (MiniSom only when `python3 -c "import minisom"` works).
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
    let have_minisom = std::process::Command::new("python3")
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
                        let out = std::process::Command::new("python3")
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
