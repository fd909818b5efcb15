//! The behaviour that defines each member of the map family (docs/model/som.md §2.2–§2.8).

use somalab_brains::som::arras::Arras;
use somalab_brains::som::gas::{GasConfig, NeuralGas};
use somalab_brains::som::itm::{inside_thales, Itm};
use somalab_brains::som::llm::{visuomotor_trial, Llm, LlmConfig};
use somalab_brains::som::psom::{lagrange, Psom};
use somalab_brains::som::vqtam::{mask, Vqtam};
use somalab_brains::som::{metrics, Lattice, Neighborhood, Schedule, Som, SomConfig, Topology};
use somalab_core::Rng;

/// 2R arm of docs/model/som.md §5.1: rows (θ1, θ2, x, y).
fn arm2(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = Rng::new(seed);
    let mut d = Vec::with_capacity(4 * n);
    for _ in 0..n {
        let t1 = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * rng.uniform();
        let t2 = 0.1 + 2.9 * rng.uniform();
        d.extend([
            t1,
            t2,
            t1.cos() + 0.8 * (t1 + t2).cos(),
            t1.sin() + 0.8 * (t1 + t2).sin(),
        ]);
    }
    d
}

fn som(side: usize, dim: usize, sigma: f64) -> Som {
    Som::new(SomConfig {
        lattice: Lattice::new(side, side, Topology::Rectangular, false).unwrap(),
        dim,
        learning_rate: 0.5,
        sigma,
        neighborhood: Neighborhood::Gaussian,
        eta_schedule: Schedule::Exponential { end: 0.01 },
        sigma_schedule: Schedule::Exponential { end: 0.5 },
    })
    .unwrap()
}

fn vqtam_ik_nrmse(side: usize) -> f64 {
    let data = arm2(4000, 1);
    let mut rng = Rng::new(2);
    let mut s = som(side, 4, side as f64 / 2.0);
    s.init_random_samples(&data, &mut rng);
    let mut v = Vqtam::new(s, vec![1.0; 4]);
    let steps = 60 * side * side;
    for t in 0..steps {
        let k = ((rng.uniform() * 4000.0) as usize).min(3999);
        v.train_step(&data[4 * k..4 * k + 4], t as f64, steps as f64);
    }
    let test = arm2(500, 3);
    let q = mask(4, &[2, 3]);
    let mut pred = Vec::new();
    let mut truth = Vec::new();
    for x in test.chunks(4) {
        let w = v.recall(x, &q);
        pred.extend([w[0], w[1]]);
        truth.extend([x[0], x[1]]);
    }
    metrics::recall_nrmse(&pred, &truth, 2)
}

#[test]
fn vqtam_recall_improves_with_map_size() {
    let e: Vec<f64> = [5, 10, 20].iter().map(|&s| vqtam_ik_nrmse(s)).collect();
    // Zero-order recall is a lookup: its error falls roughly like 1/√N (docs/model/som.md §7: 0.21, 0.11,
    // 0.082 for 10×10, 20×20, 30×30 with MiniSom).
    assert!(e[0] > e[1] && e[1] > e[2], "{e:?}");
    assert!(e[2] < 0.15, "{e:?}");
}

#[test]
fn vqtam_completes_any_masked_subspace_and_ignores_the_rest() {
    let mut s = som(3, 4, 1.0);
    let w: Vec<f64> = (0..36).map(|k| (k as f64 * 0.37).sin()).collect();
    s.set_weights(&w).unwrap();
    let v = Vqtam::new(s, vec![1.0; 4]);
    let node = 5;
    let known = &w[node * 4..node * 4 + 4];
    // Inverse direction: (x, y) known; forward: (θ1, θ2) known. Garbage (NaN) elsewhere.
    for q in [mask(4, &[2, 3]), mask(4, &[0, 1])] {
        let query: Vec<f64> = (0..4)
            .map(|j| if q[j] == 1.0 { known[j] } else { f64::NAN })
            .collect();
        assert_eq!(
            v.recall(&query, &q),
            known,
            "exact recall through mask {q:?}"
        );
    }
}

#[test]
fn neural_gas_ranks_and_kmeans_limit() {
    let cfg = GasConfig {
        dim: 1,
        epsilon: 0.3,
        epsilon_schedule: Schedule::Constant,
        lambda: 1e-9,
        lambda_schedule: Schedule::Constant,
    };
    let mut ng = NeuralGas::new(cfg, vec![0.0, 1.0, 3.0, 1.0]);
    assert_eq!(ng.ranks(&[0.9]), vec![2, 0, 3, 1], "ties keep index order");
    ng.step(&[0.9], 0.0, 1.0);
    // λ → 0: only the winner moves, by ε(x − w) — online k-means.
    assert_eq!(ng.weights(), &[0.0, 1.0 + 0.3 * (0.9 - 1.0), 3.0, 1.0]);
}

#[test]
fn neural_gas_quantizes_better_than_a_som() {
    let mut rng = Rng::new(4);
    let data: Vec<f64> = (0..4000).map(|_| rng.uniform()).collect();
    let steps = 20_000;
    let order: Vec<usize> = (0..steps)
        .map(|_| ((rng.uniform() * 2000.0) as usize).min(1999))
        .collect();
    let mut s = som(5, 2, 2.5);
    s.init_random_samples(&data, &mut rng);
    let init = s.weights().to_vec();
    s.train(&data, &order).unwrap();
    let cfg = GasConfig {
        dim: 2,
        epsilon: 0.5,
        epsilon_schedule: Schedule::Exponential { end: 0.005 },
        lambda: 10.0,
        lambda_schedule: Schedule::Exponential { end: 0.01 },
    };
    let mut ng = NeuralGas::new(cfg, init);
    for (t, &k) in order.iter().enumerate() {
        ng.step(&data[2 * k..2 * k + 2], t as f64, steps as f64);
    }
    let (q_som, q_ng) = (
        metrics::quantization_error(&s, &data),
        ng.quantization_error(&data),
    );
    assert!(q_ng < q_som, "NG {q_ng} vs SOM {q_som}");
}

#[test]
fn trn_edges_die_after_their_lifetime() {
    let cfg = GasConfig {
        dim: 2,
        epsilon: 0.0,
        epsilon_schedule: Schedule::Constant,
        lambda: 1.0,
        lambda_schedule: Schedule::Constant,
    };
    let mut trn = NeuralGas::new(cfg, vec![0.0, 0.0, 1.0, 0.0, 0.0, 1.0]).with_edges(3.0, 3.0);
    trn.step(&[0.4, 0.0], 0.0, 100.0);
    assert!(trn.has_edge(0, 1));
    // Node 0 keeps winning with node 2 second: edge 0–1 ages by one each time.
    for k in 1..=3 {
        trn.step(&[0.1, 0.4], k as f64, 100.0);
        assert!(trn.has_edge(0, 1), "age {k} ≤ lifetime 3");
    }
    trn.step(&[0.1, 0.4], 4.0, 100.0);
    assert!(!trn.has_edge(0, 1), "age 4 > lifetime 3");
    assert!(trn.has_edge(0, 2));
}

#[test]
fn trn_separates_clusters_and_joins_every_winner_pair() {
    let mut rng = Rng::new(6);
    // Two squares 5 apart.
    let data: Vec<f64> = (0..4000)
        .flat_map(|k| {
            let off = if k % 2 == 0 { 0.0 } else { 5.0 };
            [off + rng.uniform(), rng.uniform()]
        })
        .collect();
    let n = 30;
    let init: Vec<f64> = (0..n)
        .flat_map(|k| [data[4 * k], data[4 * k + 1]])
        .collect();
    let cfg = GasConfig {
        dim: 2,
        epsilon: 0.5,
        epsilon_schedule: Schedule::Exponential { end: 0.005 },
        lambda: 10.0,
        lambda_schedule: Schedule::Exponential { end: 0.01 },
    };
    let mut trn = NeuralGas::new(cfg, init).with_edges(0.1 * n as f64, 2.0 * n as f64);
    let steps = 30_000;
    for t in 0..steps {
        let k = ((rng.uniform() * 4000.0) as usize).min(3999);
        trn.step(&data[2 * k..2 * k + 2], t as f64, steps as f64);
    }
    for (i, j) in trn.edges() {
        let (a, b) = (trn.node(i)[0] < 2.5, trn.node(j)[0] < 2.5);
        assert_eq!(a, b, "edge {i}–{j} bridges the gap");
    }
    // Graph TE: the two nearest nodes of (almost) every sample are joined.
    let mut misses = 0;
    for x in data.chunks(2).take(1000) {
        let r = trn.ranks(x);
        let mu1 = r.iter().position(|&k| k == 0).unwrap();
        let mu2 = r.iter().position(|&k| k == 1).unwrap();
        misses += usize::from(!trn.has_edge(mu1, mu2));
    }
    assert!(misses < 50, "graph TE {misses}/1000");
}

#[test]
fn thales_predicates() {
    assert!(inside_thales(&[0.0, 0.0], &[2.0, 0.0], &[1.0, 0.5]));
    assert!(!inside_thales(&[0.0, 0.0], &[2.0, 0.0], &[1.0, 1.5]));
    assert!(!inside_thales(&[0.0, 0.0], &[2.0, 0.0], &[3.0, 0.0]));
}

fn ring(itm: &Itm) -> (usize, bool) {
    let ids = itm.ids();
    (
        itm.components(),
        ids.iter().all(|&i| itm.neighbours(i).len() == 2),
    )
}

#[test]
fn itm_learns_a_ring_from_ordered_and_shuffled_samples() {
    let pts: Vec<[f64; 2]> = (0..2000)
        .map(|k| {
            let a = std::f64::consts::TAU * (k % 1000) as f64 / 1000.0;
            [a.cos(), a.sin()]
        })
        .collect();
    let mut rng = Rng::new(8);
    let mut shuffled = pts.clone();
    for i in (1..shuffled.len()).rev() {
        let j = ((rng.uniform() * (i + 1) as f64) as usize).min(i);
        shuffled.swap(i, j);
    }
    for (name, stream) in [("ordered", &pts), ("shuffled", &shuffled)] {
        let mut itm = Itm::new(2, 0.3, 0.0);
        for _ in 0..3 {
            for p in stream.iter() {
                itm.step(p);
            }
        }
        let (components, degree_two) = ring(&itm);
        assert_eq!(components, 1, "{name}");
        assert!(
            degree_two,
            "{name}: every node on a ring has two neighbours"
        );
        let mut spacing = Vec::new();
        for i in itm.ids() {
            for &j in itm.neighbours(i) {
                let (a, b) = (itm.node(i).unwrap(), itm.node(j).unwrap());
                spacing.push(((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt());
            }
        }
        spacing.sort_by(f64::total_cmp);
        // No two nodes closer than ½ e_max (the removal rule).
        assert!(spacing[0] >= 0.15, "{name}: {spacing:?}");
        if name == "shuffled" {
            // Shuffled, a sample between two ring nodes lies inside their Thales sphere, so
            // no node is added there: the ring is coarser, but still one ring.
            continue;
        }
        // Along a trajectory the ring grows one e_max at a time; where it closed, points between
        // the two ends fall inside their Thales sphere, so that one gap can stay longer.
        let median = spacing[spacing.len() / 2];
        assert!(
            (0.3..=0.45).contains(&median),
            "{name}: median spacing {median}"
        );
        assert!(spacing[spacing.len() - 1] <= 0.9, "{name}: {spacing:?}");
    }
}

#[test]
fn llm_learns_an_affine_map_exactly() {
    let cfg = LlmConfig {
        dim_in: 2,
        dim_out: 2,
        // The centre must come to rest for the local model to be exact (a moving centre shifts
        // the prediction by A·Δw_in until w_out catches up).
        epsilon: (0.1, Schedule::Exponential { end: 1e-9 }),
        epsilon_out: (0.3, Schedule::Constant),
        sigma: (0.5, Schedule::Constant),
        delta: 1e-6,
    };
    let mut llm = Llm::new(
        cfg,
        Lattice::new(1, 1, Topology::Rectangular, false).unwrap(),
        vec![0.0, 0.0],
    );
    let b = [[1.5, -0.5], [0.25, 2.0]];
    let c = [0.3, -0.7];
    let f = |x: &[f64]| {
        [
            b[0][0] * x[0] + b[0][1] * x[1] + c[0],
            b[1][0] * x[0] + b[1][1] * x[1] + c[1],
        ]
    };
    let mut rng = Rng::new(9);
    for t in 0..20_000 {
        let x = [rng.normal(), rng.normal()];
        llm.step(&x, &f(&x), t as f64, 20_000.0);
    }
    let a = llm.jacobian(0);
    for (got, want) in a.iter().zip([b[0][0], b[0][1], b[1][0], b[1][1]]) {
        assert!((got - want).abs() < 1e-6, "{a:?}");
    }
    let x = [0.7, -1.3];
    let y = llm.predict(&x);
    let e = f(&x);
    assert!((y[0] - e[0]).abs() < 1e-6 && (y[1] - e[1]).abs() < 1e-6);
}

#[test]
fn llm_first_order_beats_zero_order_on_arm_ik() {
    let data = arm2(5000, 11);
    let side = 8;
    let mut rng = Rng::new(12);
    let w_in: Vec<f64> = (0..side * side)
        .flat_map(|_| {
            let k = ((rng.uniform() * 5000.0) as usize).min(4999);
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
    let mut llm = Llm::new(
        cfg,
        Lattice::new(side, side, Topology::Rectangular, false).unwrap(),
        w_in,
    );
    let steps = 40_000;
    for t in 0..steps {
        let k = ((rng.uniform() * 5000.0) as usize).min(4999);
        let r = &data[4 * k..4 * k + 4];
        llm.step(&r[2..4], &r[0..2], t as f64, steps as f64);
    }
    let test = arm2(500, 13);
    let err = |first: bool| {
        test.chunks(4)
            .map(|r| {
                let q = if first {
                    llm.predict(&r[2..4])
                } else {
                    llm.predict_zero_order(&r[2..4])
                };
                let (x, y) = (
                    q[0].cos() + 0.8 * (q[0] + q[1]).cos(),
                    q[0].sin() + 0.8 * (q[0] + q[1]).sin(),
                );
                ((x - r[2]).powi(2) + (y - r[3]).powi(2)).sqrt()
            })
            .sum::<f64>()
            / 500.0
    };
    let (e1, e0) = (err(true), err(false));
    assert!(e1 * 5.0 < e0, "first order {e1}, zero order {e0}");
}

#[test]
fn psom_basis_interpolates() {
    for n in 2..6 {
        for j in 0..n {
            for k in 0..n {
                assert!((lagrange(n, j, k as f64) - f64::from(u8::from(j == k))).abs() < 1e-12);
            }
            let t = 1.37;
            let sum: f64 = (0..n).map(|j| lagrange(n, j, t)).sum();
            assert!((sum - 1.0).abs() < 1e-12);
        }
    }
    // A 3×4 grid carrying w = (s0, s1, 2 s0 − s1 + 1): linear, so reproduced everywhere.
    let support: Vec<f64> = (0..3)
        .flat_map(|a| {
            (0..4).flat_map(move |b| [a as f64, b as f64, 2.0 * a as f64 - b as f64 + 1.0])
        })
        .collect();
    let p = Psom::new(vec![3, 4], 3, support);
    let w = p.eval(&[1.3, 2.6]);
    assert!((w[2] - (2.0 * 1.3 - 2.6 + 1.0)).abs() < 1e-12);
    // Continuous best match through the third component alone finds a point on its level set.
    let m = p.best_match(&[0.0, 0.0, 2.2], &[0.0, 0.0, 1.0]);
    assert!(m.cost < 1e-20, "{m:?}");
}

/// PUMA 560 wrist centre (docs/model/som.md §5.3).
fn puma(q: &[f64]) -> [f64; 3] {
    let (a2, a3, d3, d4) = (0.4318, 0.0203, 0.15005, 0.4318);
    let x = a2 * q[1].cos() + a3 * (q[1] + q[2]).cos() - d4 * (q[1] + q[2]).sin();
    [
        x * q[0].cos() + d3 * q[0].sin(),
        x * q[0].sin() - d3 * q[0].cos(),
        a2 * q[1].sin() + a3 * (q[1] + q[2]).sin() + d4 * (q[1] + q[2]).cos(),
    ]
}

#[test]
fn psom_puma_ik_error_falls_as_the_grid_grows() {
    let deg = std::f64::consts::PI / 180.0;
    let lo = [-45.0 * deg, -90.0 * deg, -45.0 * deg];
    let span = 90.0 * deg;
    let mut rng = Rng::new(0);
    let tests: Vec<[f64; 3]> = (0..200)
        .map(|_| {
            [
                lo[0] + span * rng.uniform(),
                lo[1] + span * rng.uniform(),
                lo[2] + span * rng.uniform(),
            ]
        })
        .collect();
    let mut errors = Vec::new();
    for n in [3usize, 4, 5] {
        let mut support = Vec::new();
        for a in 0..n {
            for b in 0..n {
                for c in 0..n {
                    let q = [a, b, c].map(|i| i as f64 / (n - 1) as f64 * span);
                    let q = [lo[0] + q[0], lo[1] + q[1], lo[2] + q[2]];
                    let p = puma(&q);
                    support.extend([p[0], p[1], p[2], q[0], q[1], q[2]]);
                }
            }
        }
        let psom = Psom::new(vec![n, n, n], 6, support);
        let m = [1.0, 1.0, 1.0, 0.0, 0.0, 0.0];
        let mean = tests
            .iter()
            .map(|q| {
                let p = puma(q);
                let hit = psom.best_match(&[p[0], p[1], p[2], 0.0, 0.0, 0.0], &m);
                let r = puma(&hit.w[3..6]);
                ((r[0] - p[0]).powi(2) + (r[1] - p[1]).powi(2) + (r[2] - p[2]).powi(2)).sqrt()
            })
            .sum::<f64>()
            / 200.0;
        errors.push(mean * 1000.0);
    }
    // docs/model/som.md §2.7 (numpy check of the review's Walter 1996 result): 19.5 / 1.88 / 0.124 mm for
    // 27 / 64 / 125 nodes; our test points differ, so allow ±50 % around those.
    for (e, want) in errors.iter().zip([19.5, 1.88, 0.124]) {
        assert!(*e > 0.5 * want && *e < 1.5 * want, "{errors:?} mm");
    }
}

#[test]
fn arras_rates_follow_the_error() {
    let mut a = Arras::default();
    for _ in 0..5000 {
        a.step(0.02);
    }
    let (eta, sigma) = a.fixed_point(a.error);
    assert!((a.eta - eta).abs() < 1e-6 && (a.sigma - sigma).abs() < 1e-6);
    assert!((a.error - 0.02).abs() < 1e-9);
    // A burst: the filtered error rises with time constant 1/γ = 50 trials and η follows.
    let before = a.eta;
    for _ in 0..50 {
        a.step(1.0);
    }
    let rise = (a.error - 0.02) / (1.0 - 0.02);
    assert!(
        (rise - (1.0 - (1.0f64 - 0.02).powi(50))).abs() < 1e-9,
        "{rise}"
    );
    assert!(a.eta > 3.0 * before, "η {before} → {}", a.eta);
}

#[test]
fn itm_inserts_only_outside_both_spheres() {
    let mut itm = Itm::new(2, 1.0, 0.0);
    itm.step(&[0.0, 0.0]);
    itm.step(&[0.5, 0.0]); // within e_max of the first node: no second node yet
    assert_eq!(itm.ids().len(), 1);
    itm.step(&[2.0, 0.0]); // farther than e_max: the start pair
    assert_eq!(itm.ids().len(), 2);
    itm.step(&[1.0, 0.4]); // inside the Thales sphere over (0,0)–(2,0): nothing inserted
    assert_eq!(itm.ids().len(), 2);
    itm.step(&[2.6, 0.0]); // outside the Thales sphere but within e_max of the winner
    assert_eq!(itm.ids().len(), 2);
    itm.step(&[3.5, 0.0]); // outside both: inserted and joined to the winner
    assert_eq!(itm.ids().len(), 3);
    let newest = *itm.ids().last().unwrap();
    assert_eq!(itm.node(newest).unwrap(), &[3.5, 0.0]);
    assert_eq!(itm.neighbours(newest).len(), 1);
}

#[test]
fn psom_passes_through_its_support_points() {
    let mut rng = Rng::new(21);
    let support: Vec<f64> = (0..3 * 4 * 2).map(|_| rng.normal()).collect();
    let p = Psom::new(vec![3, 4], 2, support.clone());
    for a in 0..3 {
        for b in 0..4 {
            let w = p.eval(&[a as f64, b as f64]);
            let k = (a * 4 + b) * 2;
            assert!((w[0] - support[k]).abs() < 1e-12 && (w[1] - support[k + 1]).abs() < 1e-12);
        }
    }
}

#[test]
fn batch_map_is_a_weighted_mean() {
    // With σ → 0 one batch epoch is one k-means (Lloyd) step: each node becomes the mean of
    // the samples it wins.
    let mut s = Som::new(SomConfig {
        lattice: Lattice::new(1, 2, Topology::Rectangular, false).unwrap(),
        dim: 1,
        learning_rate: 0.5,
        sigma: 1e-3,
        neighborhood: Neighborhood::Gaussian,
        eta_schedule: Schedule::Constant,
        sigma_schedule: Schedule::Constant,
    })
    .unwrap();
    s.set_weights(&[0.0, 10.0]).unwrap();
    s.batch_epoch(&[1.0, 2.0, 9.0, 12.0, 3.0], 0, 1);
    assert_eq!(s.weights(), &[2.0, 10.5]);
}

#[test]
fn pca_init_agrees_with_an_svd() {
    use nalgebra::DMatrix;
    let mut rng = Rng::new(31);
    let (n, d) = (300, 3);
    let data: Vec<f64> = (0..n)
        .flat_map(|_| {
            let (a, b, c) = (3.0 * rng.normal(), 1.5 * rng.normal(), 0.2 * rng.normal());
            [a + 0.3 * b, b - 0.5 * a + c, c + 0.1 * a + 2.0]
        })
        .collect();
    let mut s = som(4, d, 1.0);
    s.init_pca(&data).unwrap();
    let x = DMatrix::from_row_slice(n, d, &data);
    let mean = x.row_mean();
    let centred = DMatrix::from_fn(n, d, |r, c| x[(r, c)] - mean[c]);
    let svd = centred.svd(false, true);
    let vt = svd.v_t.unwrap();
    // Corner nodes: (rows−1, 0) − (0, 0) = 2 pc1 and (0, cols−1) − (0, 0) = 2 pc2.
    let pc1: Vec<f64> = (0..d)
        .map(|j| (s.node(12)[j] - s.node(0)[j]) / 2.0)
        .collect();
    let pc2: Vec<f64> = (0..d)
        .map(|j| (s.node(3)[j] - s.node(0)[j]) / 2.0)
        .collect();
    for (k, pc) in [pc1, pc2].iter().enumerate() {
        let dot: f64 = (0..d).map(|j| pc[j] * vt[(k, j)]).sum();
        assert!(
            (dot.abs() - 1.0).abs() < 1e-9,
            "component {k}: |cos| = {}",
            dot.abs()
        );
    }
}

#[test]
fn visuomotor_rule_learns_to_reach() {
    // A 2R arm seen by a "camera" that reports the hand position (x, y); the map learns θ(u).
    let mut observe = |q: &[f64]| {
        vec![
            q[0].cos() + 0.8 * (q[0] + q[1]).cos(),
            q[0].sin() + 0.8 * (q[0] + q[1]).sin(),
        ]
    };
    let side = 8;
    let mut rng = Rng::new(41);
    let w_in: Vec<f64> = (0..side * side)
        .flat_map(|_| [0.5 + rng.uniform(), rng.uniform() - 0.5])
        .collect();
    let cfg = LlmConfig {
        dim_in: 2,
        dim_out: 2,
        epsilon: (1.0, Schedule::Exponential { end: 0.005 }),
        epsilon_out: (0.9, Schedule::Exponential { end: 0.5 }),
        sigma: (3.0, Schedule::Exponential { end: 0.5 }),
        delta: 1e-6,
    };
    let mut llm = Llm::new(
        cfg,
        Lattice::new(side, side, Topology::Rectangular, false).unwrap(),
        w_in,
    );
    // Random joints in the box and random Jacobians: with A = 0 the fine move would equal the
    // coarse one, Δv = 0, and nothing could be learned.
    let w_out: Vec<f64> = (0..side * side)
        .flat_map(|_| [-0.6 + 1.2 * rng.uniform(), 0.6 + 1.4 * rng.uniform()])
        .collect();
    let a: Vec<f64> = (0..side * side * 4).map(|_| rng.uniform() - 0.5).collect();
    llm.set_outputs(&w_out, &a);
    let trials = 6000;
    let target = |rng: &mut Rng| {
        let q = [-0.6 + 1.2 * rng.uniform(), 0.6 + 1.4 * rng.uniform()];
        [
            q[0].cos() + 0.8 * (q[0] + q[1]).cos(),
            q[0].sin() + 0.8 * (q[0] + q[1]).sin(),
        ]
    };
    let mut early = 0.0;
    let mut late = (0.0, 0.0);
    for t in 0..trials {
        let u = target(&mut rng);
        let (e0, e1) = visuomotor_trial(
            &mut llm,
            &u,
            &mut observe,
            t as f64,
            trials as f64,
            1e-6,
            f64::INFINITY,
        );
        if t < 200 {
            early += e0 / 200.0;
        }
        if t >= trials - 500 {
            late.0 += e0 / 500.0;
            late.1 += e1 / 500.0;
        }
    }
    // From random joints (≈ 10 % of the reach 1.8) to about 1 %: the zero-order floor of an 8×8
    // map with learned local Jacobians.
    assert!(
        late.0 < 0.2 * early && late.0 < 0.02 * 1.8,
        "coarse error {early} → {}",
        late.0
    );
    assert!(
        late.1 < late.0,
        "the corrective move must help: {} → {}",
        late.0,
        late.1
    );
}

#[test]
fn pulse_map_learns_m_j_inverse_at_a_fixed_configuration() {
    use somalab_brains::som::pulses::PulseMap;
    // A linear plant a = B τ with B known: the rank-one rule (eq. 21) drives A → B⁻¹.
    let b = [[2.0, 0.5], [-0.3, 1.5]];
    let lattice = Lattice::new(1, 1, Topology::Rectangular, false).unwrap();
    let mut map = PulseMap::new(lattice, 2, 2, vec![0.0, 0.0], vec![0.1, 0.0, 0.0, 0.1]);
    map.epsilon_a = (0.5, Schedule::Constant);
    let mut rng = Rng::new(51);
    for t in 0..2000 {
        let z = [rng.normal(), rng.normal()];
        let (tau, s) = map.command(&[0.0, 0.0], &z);
        let a = [
            b[0][0] * tau[0] + b[0][1] * tau[1],
            b[1][0] * tau[0] + b[1][1] * tau[1],
        ];
        map.learn(&[0.0, 0.0], s, &tau, &a, t as f64, 2000.0);
    }
    let det = b[0][0] * b[1][1] - b[0][1] * b[1][0];
    let inv = [b[1][1] / det, -b[0][1] / det, -b[1][0] / det, b[0][0] / det];
    let z = [0.3, -0.8];
    let (tau, _) = map.command(&[0.0, 0.0], &z);
    let want = [inv[0] * z[0] + inv[1] * z[1], inv[2] * z[0] + inv[3] * z[1]];
    assert!(
        (tau[0] - want[0]).abs() < 1e-9 && (tau[1] - want[1]).abs() < 1e-9,
        "{tau:?} vs {want:?}"
    );
}
