//! The parameterized SOM (Ritter 1993, Walter; review §4.1 eq. 12; docs/model/som.md §2.7): a continuous
//! manifold `w(s) = Σ_a H(a, s) w_a` through support vectors on a rectangular grid, with
//! `H(a, s) = Π_ν l_{a_ν}(s_ν)` a product of 1-D Lagrange polynomials on nodes 0 … n_ν − 1.
//! The continuous best match `s* = argmin_s ‖P(w(s) − x)‖²` is found by Levenberg–Marquardt
//! from the best discrete node; the output is the complement `(I − P) w(s*)`.

/// Lagrange basis `l_j(t)` on nodes `0 … n−1`.
pub fn lagrange(n: usize, j: usize, t: f64) -> f64 {
    (0..n)
        .filter(|&k| k != j)
        .map(|k| (t - k as f64) / (j as f64 - k as f64))
        .product()
}

/// Derivative `l_j'(t)` by the product rule (no division by `t − t_k`, so it is exact on nodes).
pub fn lagrange_derivative(n: usize, j: usize, t: f64) -> f64 {
    let mut s = 0.0;
    for k in (0..n).filter(|&k| k != j) {
        let mut p = 1.0 / (j as f64 - k as f64);
        for m in (0..n).filter(|&m| m != j && m != k) {
            p *= (t - m as f64) / (j as f64 - m as f64);
        }
        s += p;
    }
    s
}

/// A PSOM over a grid of `shape[0] × shape[1] × …` support vectors of dimension `dim`.
#[derive(Debug, Clone)]
pub struct Psom {
    shape: Vec<usize>,
    dim: usize,
    support: Vec<f64>,
}

/// The result of a continuous best match.
#[derive(Debug, Clone, PartialEq)]
pub struct Match {
    /// Grid coordinates s*.
    pub s: Vec<f64>,
    /// `w(s*)`, every component.
    pub w: Vec<f64>,
    /// Final masked cost `‖P(w(s*) − x)‖²`.
    pub cost: f64,
    /// Levenberg–Marquardt iterations.
    pub iterations: usize,
    /// True when s* lies outside the grid box (extrapolation).
    pub extrapolated: bool,
}

impl Psom {
    /// A PSOM from support vectors in row-major grid order (last axis fastest).
    pub fn new(shape: Vec<usize>, dim: usize, support: Vec<f64>) -> Self {
        debug_assert_eq!(support.len(), shape.iter().product::<usize>() * dim);
        Self {
            shape,
            dim,
            support,
        }
    }

    fn grid_index(&self, mut flat: usize) -> Vec<usize> {
        let mut idx = vec![0; self.shape.len()];
        for (k, &n) in self.shape.iter().enumerate().rev() {
            idx[k] = flat % n;
            flat /= n;
        }
        idx
    }

    /// `H(a, s)` for every node `a`, and (if `grad`) `∂H/∂s_ν` into `dh[ν]`.
    fn basis(&self, s: &[f64], h: &mut [f64], dh: Option<&mut [Vec<f64>]>) {
        let m = self.shape.len();
        let l: Vec<Vec<f64>> = (0..m)
            .map(|v| {
                (0..self.shape[v])
                    .map(|j| lagrange(self.shape[v], j, s[v]))
                    .collect()
            })
            .collect();
        let dl: Vec<Vec<f64>> = (0..m)
            .map(|v| {
                (0..self.shape[v])
                    .map(|j| lagrange_derivative(self.shape[v], j, s[v]))
                    .collect()
            })
            .collect();
        let mut dh = dh;
        for a in 0..h.len() {
            let idx = self.grid_index(a);
            h[a] = (0..m).map(|v| l[v][idx[v]]).product();
            if let Some(dh) = dh.as_deref_mut() {
                for nu in 0..m {
                    dh[nu][a] = (0..m)
                        .map(|v| if v == nu { dl[v][idx[v]] } else { l[v][idx[v]] })
                        .product();
                }
            }
        }
    }

    /// `w(s)`.
    pub fn eval(&self, s: &[f64]) -> Vec<f64> {
        let n = self.support.len() / self.dim;
        let mut h = vec![0.0; n];
        self.basis(s, &mut h, None);
        let mut w = vec![0.0; self.dim];
        for a in 0..n {
            for j in 0..self.dim {
                w[j] += h[a] * self.support[a * self.dim + j];
            }
        }
        w
    }

    /// Continuous best match of `x` under `mask` (Levenberg–Marquardt, docs/model/som.md §2.7).
    pub fn best_match(&self, x: &[f64], mask: &[f64]) -> Match {
        let n = self.support.len() / self.dim;
        let m = self.shape.len();
        let cost_of =
            |w: &[f64]| -> f64 { (0..self.dim).map(|j| mask[j] * (w[j] - x[j]).powi(2)).sum() };
        // Start at the best discrete node in the masked sub-space.
        let start = (0..n)
            .min_by(|&a, &b| {
                cost_of(&self.support[a * self.dim..(a + 1) * self.dim])
                    .total_cmp(&cost_of(&self.support[b * self.dim..(b + 1) * self.dim]))
            })
            .unwrap_or(0);
        let mut s: Vec<f64> = self.grid_index(start).iter().map(|&i| i as f64).collect();
        let mut h = vec![0.0; n];
        let mut dh = vec![vec![0.0; n]; m];
        let mut mu = 1e-3;
        let mut w = self.eval(&s);
        let mut cost = cost_of(&w);
        let mut iterations = 0;
        for it in 0..100 {
            iterations = it + 1;
            self.basis(&s, &mut h, Some(&mut dh));
            // J (dim × m) = ∂w/∂s, residual r = P(w − x).
            let mut jt_j = vec![0.0; m * m];
            let mut jt_r = vec![0.0; m];
            for j in 0..self.dim {
                if mask[j] == 0.0 {
                    continue;
                }
                let grad: Vec<f64> = (0..m)
                    .map(|nu| {
                        (0..n)
                            .map(|a| dh[nu][a] * self.support[a * self.dim + j])
                            .sum()
                    })
                    .collect();
                let r = w[j] - x[j];
                for p in 0..m {
                    jt_r[p] += mask[j] * grad[p] * r;
                    for q in 0..m {
                        jt_j[p * m + q] += mask[j] * grad[p] * grad[q];
                    }
                }
            }
            let mut improved = false;
            for _ in 0..30 {
                let mut a = jt_j.clone();
                for p in 0..m {
                    a[p * m + p] += mu * jt_j[p * m + p].max(1e-12);
                }
                let Some(delta) = solve(&a, &jt_r.iter().map(|v| -v).collect::<Vec<_>>(), m) else {
                    mu *= 10.0;
                    continue;
                };
                let trial: Vec<f64> = s.iter().zip(&delta).map(|(a, b)| a + b).collect();
                let wt = self.eval(&trial);
                let ct = cost_of(&wt);
                if ct < cost {
                    let step: f64 = delta.iter().map(|d| d * d).sum::<f64>().sqrt();
                    s = trial;
                    w = wt;
                    cost = ct;
                    mu *= 0.3;
                    improved = step >= 1e-12;
                    break;
                }
                mu *= 10.0;
            }
            if !improved || cost < 1e-30 {
                break;
            }
        }
        let extrapolated = s
            .iter()
            .zip(&self.shape)
            .any(|(v, &n)| *v < -1e-9 || *v > (n - 1) as f64 + 1e-9);
        Match {
            s,
            w,
            cost,
            iterations,
            extrapolated,
        }
    }
}

/// Solves the small dense system `A x = b` (m × m, row-major) by LU with partial pivoting;
/// `None` when `A` is singular.
fn solve(a: &[f64], b: &[f64], m: usize) -> Option<Vec<f64>> {
    let lu = nalgebra::DMatrix::from_row_slice(m, m, a).lu();
    lu.solve(&nalgebra::DVector::from_column_slice(b))
        .filter(|x| x.iter().all(|v| v.is_finite()))
        .map(|x| x.as_slice().to_vec())
}
