//! Winner search and one online update of a 20×20 map with d = 4 (docs/model/som.md §7's reference case),
//! and the update across map sizes.

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion};
use somalab_brains::som::minisom::{self, Distance};
use somalab_brains::som::{Lattice, Neighborhood, Schedule, Som, SomConfig, Topology};
use somalab_core::Rng;

fn map(side: usize, dim: usize) -> (Som, Vec<f64>) {
    let cfg = SomConfig {
        lattice: Lattice::new(side, side, Topology::Rectangular, false).expect("valid lattice"),
        dim,
        learning_rate: 0.5,
        sigma: side as f64 / 3.0,
        neighborhood: Neighborhood::Gaussian,
        eta_schedule: Schedule::LinearToZero,
        sigma_schedule: Schedule::LinearToOne,
    };
    let mut som = Som::new(cfg).expect("valid map");
    let mut rng = Rng::new(1);
    let data: Vec<f64> = (0..1000 * dim).map(|_| rng.normal()).collect();
    som.init_random_samples(&data, &mut rng);
    (som, data)
}

fn som(c: &mut Criterion) {
    let (mut som, data) = map(20, 4);
    let mut k = 0usize;
    c.bench_function("som_winner_20x20_d4", |b| {
        b.iter(|| {
            k = (k + 1) % 1000;
            black_box(som.winner(&data[k * 4..k * 4 + 4]))
        })
    });
    c.bench_function("som_update_20x20_d4", |b| {
        b.iter(|| {
            k = (k + 1) % 1000;
            black_box(som.update(&data[k * 4..k * 4 + 4], 100.0, 1000.0))
        })
    });
    // MiniSom's winner (distances summed as NumPy sums them) and its whole update, as
    // Python's somalab.som.MiniSom trains.
    let mut act = vec![0.0; 400];
    c.bench_function("minisom_winner_20x20_d4", |b| {
        b.iter(|| {
            k = (k + 1) % 1000;
            black_box(minisom::winner(
                &som,
                &data[k * 4..k * 4 + 4],
                Distance::Euclidean,
                &mut act,
            ))
        })
    });
    let order: Vec<usize> = (0..1000).collect();
    let times: Vec<f64> = (0..1000).map(|t| t as f64).collect();
    c.bench_function("minisom_train_1000_updates_20x20_d4", |b| {
        b.iter(|| {
            minisom::train(
                &mut som,
                &data,
                &order,
                &times,
                1000.0,
                &[],
                Distance::Euclidean,
            );
        })
    });
    let mut group = c.benchmark_group("som_update_by_size_d4");
    for side in [10usize, 20, 30, 40, 60] {
        let (mut som, data) = map(side, 4);
        group.bench_with_input(
            BenchmarkId::from_parameter(format!("{side}x{side}")),
            &side,
            |b, _| {
                b.iter(|| {
                    k = (k + 1) % 1000;
                    black_box(som.update(&data[k * 4..k * 4 + 4], 100.0, 1000.0))
                })
            },
        );
    }
    group.finish();
}

// criterion's macro generates an undocumented function.
#[allow(missing_docs)]
mod group {
    use super::*;
    criterion_group!(benches, som);
}
criterion_main!(group::benches);
