//! DEP tick cost (docs/model/dep.md §2.2) for the MyoArm size (9 raw sensors + 9 delay copies → 9 motors)
//! and a large body (300 + 300 → 300).

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion};
use somalab_brains::{Dep, DepConfig};
use somalab_core::Brain;

fn dep_tick(c: &mut Criterion) {
    let mut group = c.benchmark_group("dep_tick");
    for (n_raw, label) in [(9usize, "18x9"), (300, "600x300")] {
        let mut cfg = DepConfig::canonical(n_raw, 0.5, 100, 8);
        cfg.delay = 50;
        let mut dep = Dep::new(cfg).expect("valid configuration");
        let mut y = vec![0.0; n_raw];
        // Inputs made before timing (4096 ticks, then again from the start): the time is the
        // tick's alone.
        let inputs: Vec<Vec<f64>> = (0..4096)
            .map(|t| (0..n_raw).map(|j| ((t + j) as f64 * 0.01).sin()).collect())
            .collect();
        let mut t = 0usize;
        group.bench_function(BenchmarkId::from_parameter(label), |b| {
            b.iter(|| {
                dep.step(black_box(&inputs[t % inputs.len()]), &mut y);
                t += 1;
                black_box(&y);
            })
        });
    }
    group.finish();
}

// criterion's macro generates an undocumented function.
#[allow(missing_docs)]
mod group {
    use super::*;
    criterion_group!(benches, dep_tick);
}
criterion_main!(group::benches);
