//! `somalab bench`: medians over repetitions, each hot path reported as a ratio against a
//! reference measured in the same run (machines are shared and noisy; ratios travel, absolute
//! times do not).

use std::collections::BTreeMap;
use std::hint::black_box;
use std::time::Instant;

use somalab_bodies::build_body;
use somalab_brains::{Dep, DepConfig};
use somalab_core::{Brain, Value};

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
        let mut body = match build_body(kind, &given, 1) {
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
