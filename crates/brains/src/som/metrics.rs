//! Map quality (docs/model/som.md §6): quantization error, topographic error under an explicit adjacency,
//! U-matrix and hit map.

use super::lattice::Adjacency;
use super::map::Som;

/// `QE = mean_k ‖x_k − w_{c(k)}‖` (Euclidean, MiniSom's `quantization_error`).
pub fn quantization_error(som: &Som, data: &[f64]) -> f64 {
    let d = som.config().dim;
    let n = data.len() / d;
    let s: f64 = data
        .chunks_exact(d)
        .map(|x| {
            let w = som.node(som.winner(x));
            w.iter()
                .zip(x)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt()
        })
        .sum();
    s / n as f64
}

/// `MSQE = mean_k ‖x_k − w_{c(k)}‖²`.
pub fn mean_squared_quantization_error(som: &Som, data: &[f64]) -> f64 {
    let d = som.config().dim;
    let n = data.len() / d;
    data.chunks_exact(d)
        .map(|x| {
            let w = som.node(som.winner(x));
            w.iter().zip(x).map(|(a, b)| (a - b) * (a - b)).sum::<f64>()
        })
        .sum::<f64>()
        / n as f64
}

/// Share of samples whose best and second-best nodes are not neighbours under `adj`.
pub fn topographic_error(som: &Som, data: &[f64], adj: Adjacency) -> f64 {
    let d = som.config().dim;
    let n = data.len() / d;
    let lattice = som.config().lattice;
    let errors = data
        .chunks_exact(d)
        .filter(|x| {
            let (a, b) = som.two_winners(x);
            !lattice.adjacent(a, b, adj)
        })
        .count();
    errors as f64 / n as f64
}

/// U-matrix: for each node, the mean codebook distance to its lattice neighbours (distance
/// ≤ 1.42 on rectangular grids, 1 on hexagonal ones).
pub fn u_matrix(som: &Som) -> Vec<f64> {
    let lattice = som.config().lattice;
    let adj = lattice.default_adjacency();
    (0..lattice.len())
        .map(|i| {
            let (mut s, mut k) = (0.0, 0);
            for j in 0..lattice.len() {
                if j != i && lattice.adjacent(i, j, adj) {
                    s += som
                        .node(i)
                        .iter()
                        .zip(som.node(j))
                        .map(|(a, b)| (a - b) * (a - b))
                        .sum::<f64>()
                        .sqrt();
                    k += 1;
                }
            }
            if k > 0 {
                s / k as f64
            } else {
                0.0
            }
        })
        .collect()
}

/// Hit map: how many samples each node wins.
pub fn hits(som: &Som, data: &[f64]) -> Vec<usize> {
    let d = som.config().dim;
    let mut h = vec![0; som.config().lattice.len()];
    for x in data.chunks_exact(d) {
        h[som.winner(x)] += 1;
    }
    h
}

/// Recall NRMSE (docs/model/som.md §6.3): for each output component j,
/// `sqrt(mean_k (ŷ_kj − y_kj)²) / std_k(y_kj)` (population std), averaged over j.
/// `pred` and `truth` are `n × m` row-major.
pub fn recall_nrmse(pred: &[f64], truth: &[f64], m: usize) -> f64 {
    let n = truth.len() / m;
    let mut total = 0.0;
    for j in 0..m {
        let col: Vec<f64> = truth.iter().skip(j).step_by(m).copied().collect();
        let mean = col.iter().sum::<f64>() / n as f64;
        let std = (col.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n as f64).sqrt();
        let mse = (0..n)
            .map(|k| (pred[k * m + j] - truth[k * m + j]).powi(2))
            .sum::<f64>()
            / n as f64;
        total += mse.sqrt() / std;
    }
    total / m as f64
}
