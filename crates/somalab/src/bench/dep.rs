//! `somalab bench dep`: the DEP tick against three references measured in the same run: a bare
//! `tanh(A x)` of the same shape, the same rule in NumPy (`scripts/dep_numpy.py`), and the
//! memory floor of the tick, one read and one write of C.

use std::hint::black_box;

use somalab_brains::{Dep, DepConfig};
use somalab_core::Brain;

use super::{median, python, time_pair, time_per_iter, PythonServer, PYTHON_HINT};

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
/// place, which the compiler vectorises), the traffic the learning update cannot avoid; one
/// pass per call.
fn floor_pass(n: usize) -> impl FnMut() {
    let mut c: Vec<f64> = (0..n).map(|k| (k as f64 * 0.37).sin()).collect();
    move || {
        for v in c.iter_mut() {
            *v = *v * 0.999 + 1e-6;
        }
        black_box(&mut c);
    }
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

/// One tick per call, on inputs computed before (`input` for the first `ticks` ticks, at most
/// 4096, then again from the start): the time is the tick's alone, as in the NumPy reference.
fn dep_ticks(n_raw: usize, delay: usize, ticks: usize) -> impl FnMut() {
    let mut dep = Dep::new(config(n_raw, delay)).expect("valid bench configuration");
    let ticks = ticks.clamp(1, 4096);
    let inputs: Vec<Vec<f64>> = (0..ticks)
        .map(|t| {
            let mut x = vec![0.0; n_raw];
            input(&mut x, t);
            x
        })
        .collect();
    let mut y = vec![0.0; n_raw];
    let mut t = 0usize;
    move || {
        dep.step(&inputs[t % ticks], &mut y);
        t += 1;
        black_box(&y);
    }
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

/// The NumPy tick against somalab's, interleaved: per repetition `iters` of somalab's ticks,
/// then `iters` of NumPy's, each after a quarter as many untimed (and one whole repetition of
/// each discarded, to warm both); the medians
/// of each and of their per-repetition ratio somalab / NumPy. First checks that the two compute
/// the same thing.
fn numpy_pair(
    n_raw: usize,
    delay: usize,
    reps: usize,
    iters: usize,
    mut tick: impl FnMut(),
) -> Result<(f64, f64, f64), String> {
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
    let (mut numpy, v) = PythonServer::start("dep_numpy.py", NUMPY_DEP, &args)?;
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
    let (mut ours, mut theirs, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
    for rep in 0..=reps {
        // Each side runs a quarter of its ticks untimed first: the other side's run has just
        // filled the caches with its own data.
        for _ in 0..iters / 4 {
            tick();
        }
        let t = std::time::Instant::now();
        for _ in 0..iters {
            tick();
        }
        let a = t.elapsed().as_secs_f64() / iters as f64;
        let b = numpy.ask(&iters.to_string())?["s"]
            .as_f64()
            .ok_or("no seconds in its answer")?;
        if rep > 0 {
            ours.push(a);
            theirs.push(b);
            ratios.push(a / b);
        }
    }
    Ok((median(ours), median(theirs), median(ratios)))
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
        let (case, floor, floor_ratio) = time_pair(
            reps,
            iters,
            dep_ticks(n_raw, delay, reps * iters),
            floor_pass(n_raw * n_s),
        );
        let row = |what: &str, reference: f64, ratio: f64| {
            println!(
                "{:44} {:>11.3} µs {:>11.3} µs {:>8.2}   ({what})",
                label,
                case * 1e6,
                reference * 1e6,
                ratio
            );
        };
        let gemv = gemv_reference(n_raw, n_s, reps, iters);
        row("reference: tanh(A x), same shape", gemv, case / gemv);
        let bytes = n_raw * n_s * 8;
        row(
            &format!(
                "reference: the floor, one read and one write of C ({:.2} MB); ratio: median of \
                 interleaved pairs",
                bytes as f64 / 1e6
            ),
            floor,
            floor_ratio,
        );
        if n_s > 100 {
            let tick = dep_ticks(n_raw, delay, (reps + 1) * iters);
            match numpy_pair(n_raw, delay, reps, iters, tick) {
                Ok((ours, t, ratio)) => println!(
                    "{:44} {:>11.3} µs {:>11.3} µs {:>8.2}   (reference: the same rule in NumPy, \
                     scripts/dep_numpy.py, interleaved pairs: somalab {:.1}× faster)",
                    label,
                    ours * 1e6,
                    t * 1e6,
                    ratio,
                    1.0 / ratio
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
/// from cache-resident to beyond the L2 cache; the floor's ratio (the median of interleaved
/// pairs) says how far from memory speed each size runs.
fn scaling(reps: usize) {
    println!("\nDEP tick against its size (sensors = 2 × motors), median of {reps}:");
    println!(
        "  {:>8} {:>7} {:>10} {:>12} {:>12} {:>9}",
        "sensors", "motors", "C (MB)", "tick", "floor", "ratio"
    );
    for n_raw in [9usize, 30, 100, 300, 600] {
        let n_s = 2 * n_raw;
        let iters = (2_000_000 / (n_raw * n_s)).clamp(20, 20_000);
        let (case, floor, ratio) = time_pair(
            reps,
            iters,
            dep_ticks(n_raw, 50, reps * iters),
            floor_pass(n_raw * n_s),
        );
        println!(
            "  {:>8} {:>7} {:>10.3} {:>9.2} µs {:>9.2} µs {:>9.2}",
            n_s,
            n_raw,
            (n_raw * n_s * 8) as f64 / 1e6,
            case * 1e6,
            floor * 1e6,
            ratio
        );
    }
}
