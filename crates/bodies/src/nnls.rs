//! Non-negative least squares, Lawson & Hanson (1974, ch. 23): minimise ‖A x − b‖ subject to
//! x ≥ 0. Used for the start-up tensioning of tendon bodies (docs/model/muscle-arm.md §3.5).

use nalgebra::{DMatrix, DVector};

/// Solves `min ‖A x − b‖, x ≥ 0`; returns x. `max_iter` bounds the outer loop.
pub fn nnls(a: &DMatrix<f64>, b: &DVector<f64>, max_iter: usize) -> DVector<f64> {
    let n = a.ncols();
    let mut x = DVector::zeros(n);
    let mut passive = vec![false; n];
    let tol = 1e-10 * a.norm().max(1.0) * b.norm().max(1.0);
    for _ in 0..max_iter {
        let w = a.transpose() * (b - a * &x);
        let next = (0..n)
            .filter(|&j| !passive[j] && w[j] > tol)
            .max_by(|&i, &j| w[i].total_cmp(&w[j]));
        let Some(j) = next else { break };
        passive[j] = true;
        loop {
            let idx: Vec<usize> = (0..n).filter(|&k| passive[k]).collect();
            let ap = a.select_columns(&idx);
            let z_p = match ap.clone().svd(true, true).solve(b, 1e-12) {
                Ok(z) => z,
                Err(_) => return x,
            };
            if z_p.iter().all(|&z| z > 0.0) {
                for (k, &i) in idx.iter().enumerate() {
                    x[i] = z_p[k];
                }
                for k in 0..n {
                    if !passive[k] {
                        x[k] = 0.0;
                    }
                }
                break;
            }
            let mut alpha = f64::INFINITY;
            for (k, &i) in idx.iter().enumerate() {
                if z_p[k] <= 0.0 {
                    alpha = alpha.min(x[i] / (x[i] - z_p[k]));
                }
            }
            for (k, &i) in idx.iter().enumerate() {
                x[i] += alpha * (z_p[k] - x[i]);
                if x[i] <= 1e-14 {
                    x[i] = 0.0;
                    passive[i] = false;
                }
            }
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unconstrained_solution_when_positive() {
        let a = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
        let b = DVector::from_vec(vec![1.0, 2.0, 3.0]);
        let x = nnls(&a, &b, 100);
        assert!((x[0] - 1.0).abs() < 1e-9 && (x[1] - 2.0).abs() < 1e-9);
    }

    #[test]
    fn clamps_negative_component() {
        // Unconstrained answer (−1, 2) is infeasible; with x0 = 0 the best x1 is 2.
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1.0]);
        let b = DVector::from_vec(vec![-1.0, 2.0]);
        let x = nnls(&a, &b, 100);
        assert_eq!(x[0], 0.0);
        assert!((x[1] - 2.0).abs() < 1e-12);
    }

    #[test]
    fn underdetermined_exact_fit_is_nonnegative() {
        let a = DMatrix::from_row_slice(2, 4, &[1.0, -1.0, 0.5, 0.0, 0.0, 1.0, -1.0, 1.0]);
        let b = DVector::from_vec(vec![0.3, -0.2]);
        let x = nnls(&a, &b, 100);
        assert!(x.iter().all(|&v| v >= 0.0));
        assert!((a * &x - b).norm() < 1e-9);
    }
}
