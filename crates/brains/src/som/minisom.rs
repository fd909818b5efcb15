//! MiniSom 2.3.6's numerics on a [`Som`] (docs/model/som.md §6.1): its four activation
//! distances computed as NumPy computes them (pairwise summation along the last axis), its
//! winner (the first minimum of the activation), its online training with optional fixed
//! winners, and its batch training (Kohonen 2013, MiniSom's `train_batch_offline`). These are
//! the named paths of Python's `somalab.som.MiniSom`, so that its weights equal MiniSom's.

use somalab_core::Error;

use super::map::Som;

/// MiniSom's activation distances between a sample `x` and a node's weights `w`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Distance {
    /// `‖x − w‖₂`.
    Euclidean,
    /// `1 − (w·x) / (‖w‖ ‖x‖ + 10⁻⁸)`.
    Cosine,
    /// `‖x − w‖₁`.
    Manhattan,
    /// `max_k (x_k − w_k)`: MiniSom's form, the largest signed difference (not its absolute
    /// value), kept so that the winners are MiniSom's.
    Chebyshev,
}

/// MiniSom's distance names.
pub const DISTANCE_NAMES: &[&str] = &["euclidean", "cosine", "manhattan", "chebyshev"];

impl Distance {
    /// A distance by MiniSom's name.
    pub fn from_name(name: &str) -> Result<Self, Error> {
        Ok(match name {
            "euclidean" => Distance::Euclidean,
            "cosine" => Distance::Cosine,
            "manhattan" => Distance::Manhattan,
            "chebyshev" => Distance::Chebyshev,
            other => {
                return Err(Error::BadValue {
                    key: "activation_distance".into(),
                    value: format!("\"{other}\""),
                    expected: format!("one of {}", DISTANCE_NAMES.join(", ")),
                })
            }
        })
    }
}

/// NumPy's sum of a contiguous float64 run (`add.reduce`): pairwise summation with eight
/// accumulators in blocks of up to 128 values, halved above that (numpy's `pairwise_sum`).
pub fn numpy_sum(a: &[f64]) -> f64 {
    pairwise(0, a.len(), &|i| a[i])
}

/// [`numpy_sum`] of the terms `term(lo) … term(lo + n − 1)`, computed as they are summed.
#[inline(always)]
fn pairwise(lo: usize, n: usize, term: &impl Fn(usize) -> f64) -> f64 {
    if n < 8 {
        let mut res = -0.0;
        for i in lo..lo + n {
            res += term(i);
        }
        res
    } else if n <= 128 {
        let mut r = [0.0; 8];
        for (j, rj) in r.iter_mut().enumerate() {
            *rj = term(lo + j);
        }
        let whole = n - n % 8;
        let mut i = 8;
        while i < whole {
            for (j, rj) in r.iter_mut().enumerate() {
                *rj += term(lo + i + j);
            }
            i += 8;
        }
        let mut res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for k in whole..n {
            res += term(lo + k);
        }
        res
    } else {
        let half = n / 2;
        let half = half - half % 8;
        pairwise_split(lo, half, term) + pairwise_split(lo + half, n - half, term)
    }
}

/// The recursion of [`pairwise`], kept out of line.
fn pairwise_split(lo: usize, n: usize, term: &impl Fn(usize) -> f64) -> f64 {
    pairwise(lo, n, term)
}

/// The activation of every node for sample `x`, as MiniSom's `activate`.
pub fn activation(som: &Som, x: &[f64], distance: Distance, out: &mut [f64]) {
    let d = som.config().dim;
    let x_norm = pairwise(0, d, &|k| x[k] * x[k]).sqrt();
    for (o, w) in out.iter_mut().zip(som.weights().chunks_exact(d)) {
        *o = match distance {
            Distance::Euclidean => pairwise(0, d, &|k| (x[k] - w[k]) * (x[k] - w[k])).sqrt(),
            Distance::Manhattan => pairwise(0, d, &|k| (x[k] - w[k]).abs()),
            Distance::Chebyshev => {
                x.iter()
                    .zip(w)
                    .map(|(xv, wv)| xv - wv)
                    .fold(
                        f64::NEG_INFINITY,
                        |m, v| if v > m || v.is_nan() { v } else { m },
                    )
            }
            Distance::Cosine => {
                let num = pairwise(0, d, &|k| w[k] * x[k]);
                let w_norm = pairwise(0, d, &|k| w[k] * w[k]).sqrt();
                1.0 - num / (w_norm * x_norm + 1e-8)
            }
        };
    }
}

/// MiniSom's winner for `x`: the first minimum of the activation under `distance`. For the
/// Euclidean distance the squared sums are compared first and the square root is taken only
/// of those within rounding of the least, which gives the same first minimum of `√s` at a
/// fraction of the cost.
pub fn winner(som: &Som, x: &[f64], distance: Distance, act: &mut [f64]) -> usize {
    if distance != Distance::Euclidean {
        activation(som, x, distance, act);
        return argmin(act);
    }
    let d = som.config().dim;
    let (mut least, mut s_min) = (0, f64::INFINITY);
    for (i, (o, w)) in act
        .iter_mut()
        .zip(som.weights().chunks_exact(d))
        .enumerate()
    {
        let s = pairwise(0, d, &|k| (x[k] - w[k]) * (x[k] - w[k]));
        *o = s;
        if s.is_nan() {
            return i; // NumPy's argmin stops at the first NaN
        }
        if s < s_min {
            (least, s_min) = (i, s);
        }
    }
    if !s_min.is_finite() {
        return least; // every distance infinite: the first node
    }
    // √ is monotone, so only a sum whose root equals √s_min can come first; such a sum lies
    // within a few ulps of s_min.
    let root = s_min.sqrt();
    let bound = s_min * (1.0 + 8.0 * f64::EPSILON) + f64::MIN_POSITIVE;
    act[..least]
        .iter()
        .position(|&s| s <= bound && s.sqrt() == root)
        .unwrap_or(least)
}

/// NumPy's `argmin`: the first smallest value, or the first NaN.
pub fn argmin(v: &[f64]) -> usize {
    let mut best = 0;
    for (i, &x) in v.iter().enumerate() {
        if x.is_nan() {
            return i;
        }
        if x < v[best] {
            best = i;
        }
    }
    best
}

/// MiniSom's `train` after its iteration indexes are drawn: update `k` uses row `order[k]` of
/// `data` (`n × d`) at decay time `times[k]` of `t_max`, its winner the node `fixed[row]`
/// where one is given, else the first minimum of `distance`.
pub fn train(
    som: &mut Som,
    data: &[f64],
    order: &[usize],
    times: &[f64],
    t_max: f64,
    fixed: &[Option<usize>],
    distance: Distance,
) {
    let d = som.config().dim;
    let mut act = vec![0.0; som.config().lattice.len()];
    for (&row, &t) in order.iter().zip(times) {
        let x = &data[row * d..(row + 1) * d];
        let c = match fixed.get(row).copied().flatten() {
            Some(c) => c,
            None => winner(som, x, distance, &mut act),
        };
        som.update_at(x, c, t, t_max);
    }
}

/// MiniSom's `train_batch_offline` (Kohonen 2013): `iterations` passes, each of which takes
/// every row's winner under `distance` from the current codebook, forms
/// `n_i = Σ_k h(i, c_k) x_k / Σ_k h(i, c_k)` and moves `w_i ← (1 − η) w_i + η n_i` for every
/// node with weight `Σ_k h(i, c_k) > 0`, with η and σ of pass `t` of `iterations`.
pub fn train_batch_offline(som: &mut Som, data: &[f64], iterations: usize, distance: Distance) {
    let cfg = *som.config();
    let (d, n_nodes) = (cfg.dim, cfg.lattice.len());
    let mut act = vec![0.0; n_nodes];
    let mut h = vec![0.0; n_nodes];
    let mut kernel_scratch = Vec::new();
    let mut num = vec![0.0; n_nodes * d];
    let mut den = vec![0.0; n_nodes];
    for it in 0..iterations {
        let (t, t_max) = (it as f64, iterations as f64);
        let eta = cfg.eta_schedule.value(cfg.learning_rate, t, t_max);
        let sigma = cfg.sigma_schedule.value(cfg.sigma, t, t_max);
        num.fill(0.0);
        den.fill(0.0);
        for x in data.chunks_exact(d) {
            let c = winner(som, x, distance, &mut act);
            cfg.neighborhood
                .weights_fast(&cfg.lattice, c, sigma, &mut h, &mut kernel_scratch);
            for ((n, g), dn) in num.chunks_exact_mut(d).zip(&h).zip(den.iter_mut()) {
                for (nk, xk) in n.iter_mut().zip(x) {
                    *nk += g * xk;
                }
                *dn += g;
            }
        }
        let mut w = som.weights().to_vec();
        for ((wi, ni), &dn) in w.chunks_exact_mut(d).zip(num.chunks_exact(d)).zip(&den) {
            if dn > 0.0 {
                for (wk, nk) in wi.iter_mut().zip(ni) {
                    *wk = (1.0 - eta) * *wk + eta * (nk / dn);
                }
            }
        }
        // Same length by construction.
        let _ = som.set_weights(&w);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::som::{Lattice, Neighborhood, Schedule, SomConfig, Topology};

    #[test]
    fn numpy_sum_is_exact_on_integers_and_pairs_in_blocks_of_eight() {
        for n in [0usize, 1, 7, 8, 9, 16, 127, 128, 129, 1000] {
            let a: Vec<f64> = (0..n).map(|i| i as f64).collect();
            assert_eq!(
                numpy_sum(&a),
                (n * n.saturating_sub(1) / 2) as f64,
                "n = {n}"
            );
        }
        // NumPy 2.4 gives 1e16 + 8 and 1e16 + 20 for these (np.add.reduce), where a
        // sequential sum loses every 1 against 1e16.
        let mut a = vec![1.0; 9];
        a[0] = 1e16;
        assert_eq!(numpy_sum(&a) - 1e16, 8.0);
        assert_eq!(a.iter().fold(0.0, |s, v| s + v), 1e16);
        let mut b = vec![1.0; 18];
        b[0] = 1e16;
        b[17] = 3.0;
        assert_eq!(numpy_sum(&b) - 1e16, 20.0);
    }

    fn som(rows: usize, cols: usize, dim: usize) -> Som {
        let mut s = Som::new(SomConfig {
            lattice: Lattice::new(rows, cols, Topology::Rectangular, false).unwrap(),
            dim,
            learning_rate: 0.5,
            sigma: 1.0,
            neighborhood: Neighborhood::Gaussian,
            eta_schedule: Schedule::Asymptotic,
            sigma_schedule: Schedule::Asymptotic,
        })
        .unwrap();
        let w: Vec<f64> = (0..rows * cols * dim)
            .map(|i| (i as f64 * 0.37).sin())
            .collect();
        s.set_weights(&w).unwrap();
        s
    }

    #[test]
    fn distances_are_minisom_s_forms() {
        let s = som(2, 2, 2);
        let x = [0.3, -0.8];
        let mut out = vec![0.0; 4];
        for (dist, f) in [
            (
                Distance::Euclidean,
                &(|w: &[f64]| ((x[0] - w[0]).powi(2) + (x[1] - w[1]).powi(2)).sqrt())
                    as &dyn Fn(&[f64]) -> f64,
            ),
            (Distance::Manhattan, &|w: &[f64]| {
                (x[0] - w[0]).abs() + (x[1] - w[1]).abs()
            }),
            (Distance::Chebyshev, &|w: &[f64]| {
                (x[0] - w[0]).max(x[1] - w[1])
            }),
            (Distance::Cosine, &|w: &[f64]| {
                let nw = (w[0] * w[0] + w[1] * w[1]).sqrt();
                let nx = (x[0] * x[0] + x[1] * x[1]).sqrt();
                1.0 - (w[0] * x[0] + w[1] * x[1]) / (nw * nx + 1e-8)
            }),
        ] {
            activation(&s, &x, dist, &mut out);
            for (i, w) in s.weights().chunks_exact(2).enumerate() {
                assert_eq!(out[i], f(w), "{dist:?} node {i}");
            }
        }
    }

    #[test]
    fn the_winner_is_the_first_minimum_of_the_rooted_distance() {
        let mut s = som(1, 3, 1);
        // Squared distances 4 + 2⁻⁵⁰ and 4 differ, their roots do not: node 0 wins in NumPy.
        let x = [0.0];
        let a = (4.0f64 + 2f64.powi(-50)).sqrt();
        s.set_weights(&[a, 2.0, 3.0]).unwrap();
        assert_eq!(
            (a * a).sqrt(),
            2.0,
            "the case needs roots that round together"
        );
        let mut act = vec![0.0; 3];
        activation(&s, &x, Distance::Euclidean, &mut act);
        let want = argmin(&act);
        assert_eq!(winner(&s, &x, Distance::Euclidean, &mut act), want);
        for seed in 0..200u64 {
            let w: Vec<f64> = (0..12)
                .map(|i| ((seed * 31 + i) as f64 * 0.7).sin().round())
                .collect();
            let mut s = som(3, 2, 2);
            s.set_weights(&w).unwrap();
            let x = [(seed as f64).cos(), 0.5];
            let mut full = vec![0.0; 6];
            activation(&s, &x, Distance::Euclidean, &mut full);
            let mut buf = vec![0.0; 6];
            assert_eq!(winner(&s, &x, Distance::Euclidean, &mut buf), argmin(&full));
        }
    }

    #[test]
    fn argmin_takes_the_first_minimum_and_a_nan_first() {
        assert_eq!(argmin(&[3.0, 1.0, 1.0, 2.0]), 1);
        assert_eq!(argmin(&[3.0, f64::NAN, 0.0]), 1);
    }

    #[test]
    fn a_fixed_winner_overrides_the_best_match() {
        let mut free = som(3, 3, 2);
        let mut pinned = free.clone();
        let data = [0.9, 0.9];
        train(
            &mut free,
            &data,
            &[0],
            &[0.0],
            1.0,
            &[],
            Distance::Euclidean,
        );
        train(
            &mut pinned,
            &data,
            &[0],
            &[0.0],
            1.0,
            &[Some(8)],
            Distance::Euclidean,
        );
        assert_ne!(free.weights(), pinned.weights());
        // The pinned node moved halfway (η = 0.5, h = 1) towards the sample.
        let before = som(3, 3, 2);
        for k in 0..2 {
            let w0 = before.node(8)[k];
            assert_eq!(pinned.node(8)[k], w0 + 0.5 * (data[k] - w0));
        }
    }

    #[test]
    fn batch_training_moves_every_weighted_node_towards_the_weighted_mean() {
        // One sample, one pass, η = 0.5 at t = 0: every node with h > 0 moves halfway to it.
        let mut s = som(3, 3, 2);
        let before = s.clone();
        train_batch_offline(&mut s, &[0.2, -0.4], 1, Distance::Euclidean);
        for i in 0..9 {
            for k in 0..2 {
                let w0 = before.node(i)[k];
                let x = [0.2, -0.4][k];
                let want = (1.0 - 0.5) * w0 + 0.5 * (x / 1.0 * 1.0);
                assert!((s.node(i)[k] - want).abs() < 1e-15, "node {i}");
            }
        }
    }
}
