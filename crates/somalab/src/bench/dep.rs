//! `somalab bench dep`: the DEP tick against three references measured in the same run: a bare
//! `tanh(A x)` of the same shape, the same rule in NumPy (`scripts/dep_numpy.py`), and the
//! memory floor of the tick, one read and one write of C.

use std::hint::black_box;

use somalab_brains::{Dep, DepConfig};
use somalab_core::Brain;

use super::{python, python_json, time_per_iter, PYTHON_HINT};

/// The NumPy version of the rule, embedded so the bench runs from any directory.
const NUMPY_DEP: &str = include_str!("../../../../scripts/dep_numpy.py");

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

/// The floor: one read and one write of every element of an `n`-element C (a scaled copy in
/// place, which the compiler vectorises), the traffic the learning update cannot avoid.
fn floor_reference(n: usize, reps: usize, iters: usize) -> f64 {
    let mut c: Vec<f64> = (0..n).map(|k| (k as f64 * 0.37).sin()).collect();
    time_per_iter(reps, iters, || {
        for v in c.iter_mut() {
            *v = *v * 0.999 + 1e-6;
        }
        black_box(&mut c);
    })
}

fn config(n_raw: usize, delay: usize) -> DepConfig {
    let mut cfg = DepConfig::canonical(n_raw, 0.5, 100, 8);
    cfg.delay = delay;
    cfg
}

fn input(x: &mut [f64], t: usize) {
    for (j, v) in x.iter_mut().enumerate() {
        *v = ((t + j) as f64 * 0.01).sin();
    }
}

fn dep_tick(n_raw: usize, delay: usize, reps: usize, iters: usize) -> f64 {
    let mut dep = Dep::new(config(n_raw, delay)).expect("valid bench configuration");
    let mut y = vec![0.0; n_raw];
    let mut x = vec![0.0; n_raw];
    let mut t = 0usize;
    time_per_iter(reps, iters, || {
        input(&mut x, t);
        dep.step(&x, &mut y);
        t += 1;
        black_box(&y);
    })
}

/// Somalab's outputs after `ticks` ticks from a fresh start, for comparing with NumPy's.
fn dep_outputs(n_raw: usize, delay: usize, ticks: usize) -> Vec<f64> {
    let mut dep = Dep::new(config(n_raw, delay)).expect("valid bench configuration");
    let (mut x, mut y) = (vec![0.0; n_raw], vec![0.0; n_raw]);
    for t in 0..ticks {
        input(&mut x, t);
        dep.step(&x, &mut y);
    }
    y
}

/// The NumPy tick's median seconds, after checking it computes what somalab computes.
fn numpy_reference(n_raw: usize, delay: usize, reps: usize, iters: usize) -> Result<f64, String> {
    let check = 300;
    let args: Vec<String> = [
        "--sensors",
        &n_raw.to_string(),
        "--delay",
        &delay.to_string(),
        "--reps",
        &reps.to_string(),
        "--iters",
        &iters.to_string(),
        "--check",
        &check.to_string(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let v = python_json("dep_numpy.py", NUMPY_DEP, &args)?;
    let ys: Vec<f64> = v["y"]
        .as_array()
        .ok_or("no outputs in its answer")?
        .iter()
        .filter_map(|y| y.as_f64())
        .collect();
    let ours = dep_outputs(n_raw, delay, check);
    // The same rule in another summation order: the outputs agree to rounding (|y| ≤ 1, each
    // sum has 2n terms of size ≤ κ), far below 1e-9.
    let worst = ours.iter().zip(&ys).map(|(a, b)| (a - b).abs()).fold(
        if ys.len() == ours.len() {
            0.0
        } else {
            f64::INFINITY
        },
        f64::max,
    );
    if worst.is_nan() || worst > 1e-9 {
        return Err(format!(
            "its outputs after {check} ticks differ from somalab's by {worst:e}: not the same rule"
        ));
    }
    v["median_s"]
        .as_f64()
        .ok_or_else(|| "no median_s in its answer".to_string())
}

/// Runs the DEP benchmarks and prints a table.
pub fn dep(reps: usize) {
    println!(
        "somalab bench dep: median of {reps} repetitions; ratio = case / reference, same run\n"
    );
    println!(
        "{:44} {:>14} {:>14} {:>8}",
        "case", "median", "reference", "ratio"
    );
    for (n_raw, delay) in [(9usize, 50usize), (300, 50)] {
        let n_s = if delay > 0 { 2 * n_raw } else { n_raw };
        let label = format!("DEP tick, {n_s} sensors × {n_raw} motors");
        let iters = if n_s > 100 { 200 } else { 20_000 };
        let case = dep_tick(n_raw, delay, reps, iters);
        let row = |what: &str, reference: f64| {
            println!(
                "{:44} {:>11.3} µs {:>11.3} µs {:>8.2}   ({what})",
                label,
                case * 1e6,
                reference * 1e6,
                case / reference
            );
        };
        row(
            "reference: tanh(A x), same shape",
            gemv_reference(n_raw, n_s, reps, iters),
        );
        let bytes = n_raw * n_s * 8;
        row(
            &format!(
                "reference: the floor, one read and one write of C ({:.2} MB)",
                bytes as f64 / 1e6
            ),
            floor_reference(n_raw * n_s, reps, iters),
        );
        if n_s > 100 {
            match numpy_reference(n_raw, delay, reps, iters) {
                Ok(t) => row(
                    &format!(
                        "reference: the same rule in NumPy, scripts/dep_numpy.py: somalab {:.1}× faster",
                        t / case
                    ),
                    t,
                ),
                Err(why) => println!(
                    "{label:44} NumPy reference SKIPPED: {why} ({PYTHON_HINT}; now `{}`)",
                    python()
                ),
            }
        }
    }
    scaling(reps);
}

/// The tick against its size: n motors, 2n sensors (a delay copy of each), C of 2n² values,
/// from cache-resident to beyond the L2 cache; the floor's ratio says how far from memory
/// speed each size runs.
fn scaling(reps: usize) {
    println!("\nDEP tick against its size (sensors = 2 × motors), median of {reps}:");
    println!(
        "  {:>8} {:>7} {:>10} {:>12} {:>12} {:>9}",
        "sensors", "motors", "C (MB)", "tick", "floor", "ratio"
    );
    for n_raw in [9usize, 30, 100, 300, 600] {
        let n_s = 2 * n_raw;
        let iters = (2_000_000 / (n_raw * n_s)).clamp(20, 20_000);
        let case = dep_tick(n_raw, 50, reps, iters);
        let floor = floor_reference(n_raw * n_s, reps, iters);
        println!(
            "  {:>8} {:>7} {:>10.3} {:>9.2} µs {:>9.2} µs {:>9.2}",
            n_s,
            n_raw,
            (n_raw * n_s * 8) as f64 / 1e6,
            case * 1e6,
            floor * 1e6,
            case / floor
        );
    }
}
