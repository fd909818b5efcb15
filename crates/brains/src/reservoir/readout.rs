//! Linear readouts of a physical reservoir (docs/model/reservoir.md §1.3, §7, §8.3): a sensor vector s,
//! standardised and augmented with a bias, r = [1, z(s)], gives the output y = Wᵀ r ∈ ℝ².
//!
//! * [`Readout::fit_pinv`]: W = S⁺ Y by SVD, singular values below rcond·σ_max cut, optional
//!   ridge λ through the same SVD (σ/(σ² + λ)).
//! * [`Readout::fit_ridge_centred`]: reservoirpy's `Ridge` (the bias by mean-centring).
//! * [`Rls`]: recursive least squares with forgetting (Sussillo & Abbott 2009), for FORCE.
//! * [`Nlms`]: normalised least mean squares, the cheap baseline.

use nalgebra::{DMatrix, DVector};
use somalab_core::Error;

/// Per-column z-score with the training statistics; columns with no spread keep scale 1.
#[derive(Debug, Clone, PartialEq)]
pub struct Scaler {
    /// Column means (zeros when not standardising).
    pub mean: Vec<f64>,
    /// Column standard deviations (ones when not standardising).
    pub scale: Vec<f64>,
}

impl Scaler {
    /// The identity on `n` columns.
    pub fn identity(n: usize) -> Self {
        Self {
            mean: vec![0.0; n],
            scale: vec![1.0; n],
        }
    }

    /// Means and standard deviations of the rows.
    pub fn fit(rows: &[Vec<f64>]) -> Self {
        let n = rows.first().map_or(0, |r| r.len());
        let m = rows.len().max(1) as f64;
        let mut mean = vec![0.0; n];
        for r in rows {
            for (a, v) in mean.iter_mut().zip(r) {
                *a += v / m;
            }
        }
        let mut scale = vec![0.0; n];
        for r in rows {
            for ((a, v), mu) in scale.iter_mut().zip(r).zip(&mean) {
                *a += (v - mu) * (v - mu) / m;
            }
        }
        for s in scale.iter_mut() {
            *s = if *s > 1e-24 { s.sqrt() } else { 1.0 };
        }
        Self { mean, scale }
    }

    /// The augmented row [1, z(s)].
    pub fn row(&self, s: &[f64]) -> DVector<f64> {
        let mut r = DVector::zeros(s.len() + 1);
        r[0] = 1.0;
        for (k, v) in s.iter().enumerate() {
            r[k + 1] = (v - self.mean[k]) / self.scale[k];
        }
        r
    }
}

/// How [`Readout::fit_pinv`] fits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReadoutFit {
    /// Relative cut of small singular values; `None`: max(rows, cols)·ε_f64 (numpy's pinv).
    pub rcond: Option<f64>,
    /// Ridge λ (0: plain pseudoinverse).
    pub ridge: f64,
    /// Standardise the columns before adding the bias.
    pub standardise: bool,
}

impl Default for ReadoutFit {
    fn default() -> Self {
        Self {
            rcond: None,
            ridge: 0.0,
            standardise: true,
        }
    }
}

/// Condition diagnostics of a fit (docs/model/reservoir.md §6.8).
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostics {
    /// Singular values of the design matrix, largest first.
    pub singular_values: Vec<f64>,
    /// Singular values kept (above rcond·σ_max).
    pub rank: usize,
    /// The relative cut used.
    pub rcond: f64,
    /// The ridge used.
    pub ridge: f64,
    /// ‖w_x‖₂ and ‖w_y‖₂.
    pub weight_norms: [f64; 2],
    /// Rows of the design matrix.
    pub rows: usize,
}

/// A fitted linear readout.
#[derive(Debug, Clone, PartialEq)]
pub struct Readout {
    /// Input scaling.
    pub scaler: Scaler,
    /// Weights, (n + 1) × 2: row 0 is the bias.
    pub weights: DMatrix<f64>,
    /// How the fit went (absent for online readouts).
    pub diagnostics: Option<Diagnostics>,
}

fn check_data(features: &[Vec<f64>], targets: &[[f64; 2]]) -> Result<usize, Error> {
    if features.is_empty() || features.len() != targets.len() {
        return Err(Error::Shape {
            what: format!(
                "target rows of a readout fit over {} feature rows (at least one)",
                features.len()
            ),
            expected: features.len().max(1),
            found: targets.len(),
        });
    }
    let n = features[0].len();
    for (t, r) in features.iter().enumerate() {
        if r.len() != n {
            return Err(Error::Shape {
                what: format!("feature row {t} of a readout fit"),
                expected: n,
                found: r.len(),
            });
        }
        if let Some(k) = r.iter().position(|v| !v.is_finite()) {
            return Err(Error::Numerical {
                what: "a readout fit".into(),
                reason: format!(
                    "feature {k} of row {t} is {}: the body's sensors went non-finite",
                    r[k]
                ),
            });
        }
    }
    Ok(n)
}

impl Readout {
    /// The output for the sensor vector `s`.
    pub fn predict(&self, s: &[f64]) -> [f64; 2] {
        let r = self.scaler.row(s);
        let y = self.weights.tr_mul(&r);
        [y[0], y[1]]
    }

    /// Number of inputs (without the bias).
    pub fn n_inputs(&self) -> usize {
        self.weights.nrows() - 1
    }

    /// w = S⁺ Y (docs/model/reservoir.md §1.3). Errors when the data are singular and nothing regularises
    /// them (`rcond = 0` and `ridge = 0`).
    pub fn fit_pinv(
        features: &[Vec<f64>],
        targets: &[[f64; 2]],
        fit: &ReadoutFit,
    ) -> Result<Self, Error> {
        let n = check_data(features, targets)?;
        let scaler = if fit.standardise {
            Scaler::fit(features)
        } else {
            Scaler::identity(n)
        };
        let m = features.len();
        let mut s = DMatrix::zeros(m, n + 1);
        for (t, f) in features.iter().enumerate() {
            s.set_row(t, &scaler.row(f).transpose());
        }
        let y = DMatrix::from_fn(m, 2, |t, k| targets[t][k]);
        let rcond = fit.rcond.unwrap_or(m.max(n + 1) as f64 * f64::EPSILON);
        if !(rcond.is_finite() && rcond >= 0.0 && fit.ridge.is_finite() && fit.ridge >= 0.0) {
            return Err(Error::BadValue {
                key: "task.rcond / task.ridge".into(),
                value: format!("{rcond} / {}", fit.ridge),
                expected: "finite values ≥ 0".into(),
            });
        }
        let svd = s.svd(true, true);
        let (u, vt) = match (svd.u, svd.v_t) {
            (Some(u), Some(vt)) => (u, vt),
            _ => {
                return Err(Error::Numerical {
                    what: "a readout fit".into(),
                    reason: "the SVD of the design matrix failed".into(),
                })
            }
        };
        let sigma = svd.singular_values;
        let smax = sigma.max();
        let cut = rcond * smax;
        let rank = sigma.iter().filter(|&&v| v > cut).count();
        let full = m.min(n + 1);
        // Numerical rank at the default tolerance: with no cut and no ridge, singular values at
        // round-off level would be inverted into huge weights.
        let tolerance = m.max(n + 1) as f64 * f64::EPSILON * smax;
        let numerical_rank = sigma.iter().filter(|&&v| v > tolerance).count();
        if numerical_rank < n + 1 && rcond == 0.0 && fit.ridge == 0.0 {
            return Err(Error::BadValue {
                key: "task.rcond".into(),
                value: "0".into(),
                expected: format!(
                    "a cut > 0 or a ridge > 0: the {m}×{} design matrix has numerical rank \
                     {numerical_rank} (smallest singular value {:.3e}), so an exact inverse does \
                     not exist",
                    n + 1,
                    sigma.min()
                ),
            });
        }
        let mut inv = DVector::zeros(full);
        for k in 0..full {
            let sv = sigma[k];
            if sv > cut && sv > 0.0 {
                inv[k] = sv / (sv * sv + fit.ridge);
            }
        }
        // W = V diag(inv) Uᵀ Y
        let uty = u.tr_mul(&y);
        let mut scaled = uty;
        for k in 0..full {
            for c in 0..2 {
                scaled[(k, c)] *= inv[k];
            }
        }
        let weights = vt.tr_mul(&scaled);
        let mut sv: Vec<f64> = sigma.iter().copied().collect();
        sv.sort_by(|a, b| b.total_cmp(a));
        let diagnostics = Diagnostics {
            singular_values: sv,
            rank,
            rcond,
            ridge: fit.ridge,
            weight_norms: [weights.column(0).norm(), weights.column(1).norm()],
            rows: m,
        };
        Ok(Self {
            scaler,
            weights,
            diagnostics: Some(diagnostics),
        })
    }

    /// reservoirpy's `Ridge`: solve (X̃ᵀX̃ + λI) W = X̃ᵀỸ on mean-centred data, bias
    /// b = ȳ − x̄ᵀW (no standardisation). Errors when the system is singular.
    pub fn fit_ridge_centred(
        features: &[Vec<f64>],
        targets: &[[f64; 2]],
        ridge: f64,
    ) -> Result<Self, Error> {
        let n = check_data(features, targets)?;
        let m = features.len();
        let centre = Scaler::fit(features);
        let x = DMatrix::from_fn(m, n, |t, k| features[t][k] - centre.mean[k]);
        let ybar = [0, 1].map(|c| targets.iter().map(|t| t[c]).sum::<f64>() / m as f64);
        let y = DMatrix::from_fn(m, 2, |t, c| targets[t][c] - ybar[c]);
        let a = x.tr_mul(&x) + DMatrix::identity(n, n) * ridge;
        let singular = || Error::BadValue {
            key: "task.ridge".into(),
            value: ridge.to_string(),
            expected: "a ridge > 0: the centred sensor data are collinear".into(),
        };
        let chol = a.cholesky().ok_or_else(singular)?;
        // A Cholesky factor can exist in floating point for a singular matrix; its diagonal
        // tells: cond(A) ≈ (max lᵢᵢ / min lᵢᵢ)².
        let diag = chol.l_dirty().diagonal();
        let ratio = diag.min() / diag.max();
        if ratio * ratio < n as f64 * f64::EPSILON {
            return Err(singular());
        }
        let w = chol.solve(&x.tr_mul(&y));
        let mut weights = DMatrix::zeros(n + 1, 2);
        for c in 0..2 {
            let mut b = ybar[c];
            for k in 0..n {
                weights[(k + 1, c)] = w[(k, c)];
                b -= centre.mean[k] * w[(k, c)];
            }
            weights[(0, c)] = b;
        }
        Ok(Self {
            scaler: Scaler::identity(n),
            weights,
            diagnostics: None,
        })
    }
}

/// Recursive least squares with forgetting on the augmented input (docs/model/reservoir.md §7.1):
/// k = P r/(λ_f + rᵀPr), e = Wᵀr − ŷ, W ← W − k eᵀ, P ← (P − k rᵀP)/λ_f, P₀ = I/α.
#[derive(Debug, Clone)]
pub struct Rls {
    /// The readout being trained.
    pub readout: Readout,
    p: DMatrix<f64>,
    forgetting: f64,
}

impl Rls {
    /// From zero weights, with the input scaling `scaler`.
    pub fn new(scaler: Scaler, alpha: f64, forgetting: f64) -> Result<Self, Error> {
        let n = scaler.mean.len() + 1;
        Self::warm(
            Readout {
                scaler,
                weights: DMatrix::zeros(n, 2),
                diagnostics: None,
            },
            alpha,
            forgetting,
        )
    }

    /// From a fitted readout (a warm start).
    pub fn warm(readout: Readout, alpha: f64, forgetting: f64) -> Result<Self, Error> {
        if !(alpha.is_finite() && alpha > 0.0) {
            return Err(Error::BadValue {
                key: "task.rls_alpha".into(),
                value: alpha.to_string(),
                expected: "α > 0 (P₀ = I/α)".into(),
            });
        }
        if !(forgetting > 0.0 && forgetting <= 1.0) {
            return Err(Error::BadValue {
                key: "task.forgetting".into(),
                value: forgetting.to_string(),
                expected: "a forgetting factor in (0, 1]".into(),
            });
        }
        let n = readout.weights.nrows();
        Ok(Self {
            readout,
            p: DMatrix::identity(n, n) / alpha,
            forgetting,
        })
    }

    /// One update towards the target `y` for sensors `s`; returns the a-priori error.
    pub fn partial_fit(&mut self, s: &[f64], y: [f64; 2]) -> [f64; 2] {
        let r = self.readout.scaler.row(s);
        let pr = &self.p * &r;
        let k = &pr / (self.forgetting + r.dot(&pr));
        let out = self.readout.weights.tr_mul(&r);
        let e = [out[0] - y[0], out[1] - y[1]];
        for c in 0..2 {
            let mut col = self.readout.weights.column_mut(c);
            col.axpy(-e[c], &k, 1.0);
        }
        self.p -= &k * pr.transpose();
        self.p /= self.forgetting;
        let sym = (&self.p + self.p.transpose()) * 0.5;
        self.p = sym;
        e
    }

    /// trace(P), logged to show wind-up.
    pub fn trace_p(&self) -> f64 {
        self.p.trace()
    }
}

/// Normalised LMS: W ← W − η/(ε + ‖r‖²) r eᵀ.
#[derive(Debug, Clone)]
pub struct Nlms {
    /// The readout being trained.
    pub readout: Readout,
    /// Step η.
    pub rate: f64,
}

impl Nlms {
    /// One update; returns the a-priori error.
    pub fn partial_fit(&mut self, s: &[f64], y: [f64; 2]) -> [f64; 2] {
        let r = self.readout.scaler.row(s);
        let out = self.readout.weights.tr_mul(&r);
        let e = [out[0] - y[0], out[1] - y[1]];
        let step = self.rate / (1e-9 + r.norm_squared());
        for c in 0..2 {
            self.readout
                .weights
                .column_mut(c)
                .axpy(-step * e[c], &r, 1.0);
        }
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use somalab_core::Rng;

    fn linear_data(m: usize, n: usize, seed: u64) -> (Vec<Vec<f64>>, Vec<[f64; 2]>, DMatrix<f64>) {
        let mut rng = Rng::new(seed);
        let w = DMatrix::from_fn(n + 1, 2, |_, _| rng.normal());
        let x: Vec<Vec<f64>> = (0..m)
            .map(|_| (0..n).map(|_| 3.0 * rng.normal() + 1.0).collect())
            .collect();
        let y = x
            .iter()
            .map(|r| {
                let mut o = [w[(0, 0)], w[(0, 1)]];
                for (k, v) in r.iter().enumerate() {
                    o[0] += w[(k + 1, 0)] * v;
                    o[1] += w[(k + 1, 1)] * v;
                }
                o
            })
            .collect();
        (x, y, w)
    }

    #[test]
    fn the_pseudoinverse_recovers_exact_linear_weights() {
        let (x, y, w) = linear_data(200, 12, 1);
        for standardise in [false, true] {
            let fit = ReadoutFit {
                standardise,
                ..Default::default()
            };
            let r = Readout::fit_pinv(&x, &y, &fit).unwrap();
            for (row, target) in x.iter().zip(&y) {
                let p = r.predict(row);
                assert!((p[0] - target[0]).abs() < 1e-10 && (p[1] - target[1]).abs() < 1e-10);
            }
            if !standardise {
                assert!((&r.weights - &w).abs().max() < 1e-10);
            }
            assert_eq!(r.diagnostics.unwrap().rank, 13);
        }
        let ridge = Readout::fit_ridge_centred(&x, &y, 0.0).unwrap();
        assert!((&ridge.weights - &w).abs().max() < 1e-9);
    }

    #[test]
    fn collinear_columns_are_cut_or_rejected() {
        let (mut x, y, _) = linear_data(100, 6, 2);
        for r in x.iter_mut() {
            let c = 2.0 * r[0];
            r.push(c);
        }
        let cut = Readout::fit_pinv(&x, &y, &ReadoutFit::default()).unwrap();
        assert_eq!(cut.diagnostics.as_ref().unwrap().rank, 7);
        assert!(cut
            .predict(&x[3])
            .iter()
            .zip(y[3])
            .all(|(a, b)| (a - b).abs() < 1e-9));
        let e = Readout::fit_pinv(
            &x,
            &y,
            &ReadoutFit {
                rcond: Some(0.0),
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("numerical rank 7"), "{e}");
        assert!(Readout::fit_ridge_centred(&x, &y, 0.0).is_err());
        assert!(Readout::fit_ridge_centred(&x, &y, 1e-6).is_ok());
    }

    #[test]
    fn rls_after_one_pass_equals_the_ridge_that_penalises_the_bias() {
        let (x, y, _) = linear_data(300, 8, 3);
        let noisy: Vec<[f64; 2]> = y
            .iter()
            .enumerate()
            .map(|(t, v)| [v[0] + 0.1 * (t as f64).sin(), v[1] - 0.1 * (t as f64).cos()])
            .collect();
        let alpha = 0.5;
        let mut rls = Rls::new(Scaler::identity(8), alpha, 1.0).unwrap();
        for (r, t) in x.iter().zip(&noisy) {
            rls.partial_fit(r, *t);
        }
        // (SᵀS + αI)⁻¹ Sᵀ y with the bias column in S.
        let s = DMatrix::from_fn(300, 9, |t, k| if k == 0 { 1.0 } else { x[t][k - 1] });
        let yy = DMatrix::from_fn(300, 2, |t, c| noisy[t][c]);
        let w = (s.tr_mul(&s) + DMatrix::identity(9, 9) * alpha)
            .cholesky()
            .unwrap()
            .solve(&s.tr_mul(&yy));
        let rel = (&rls.readout.weights - &w).norm() / w.norm();
        assert!(rel < 1e-8, "relative difference {rel}");
    }

    #[test]
    fn nlms_converges_on_a_consistent_system() {
        let (x, y, w) = linear_data(2000, 4, 4);
        let mut lms = Nlms {
            readout: Readout {
                scaler: Scaler::identity(4),
                weights: DMatrix::zeros(5, 2),
                diagnostics: None,
            },
            rate: 0.5,
        };
        for (r, t) in x.iter().zip(&y) {
            lms.partial_fit(r, *t);
        }
        assert!((&lms.readout.weights - &w).abs().max() < 1e-3);
    }
}
