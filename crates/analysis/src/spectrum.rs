//! Eigen-spectra of the controller's linear response `R = Ĉ Mᵀ` (docs/model/dep.md §8.1–§8.3). Its nonzero
//! eigenvalues are those of the paper's `L = Mᵀ Ĉ`; local Lyapunov exponents are `ln|λ|`.

use nalgebra::DMatrix;
use somalab_core::record::MatrixStream;

/// The most QR sweeps the Schur decomposition may take for an `n × n` matrix: LAPACK's
/// `dhseqr` allows 30 per eigenvalue; three times that leaves room for slow deflation, and a
/// matrix past it (or not finite) has no spectrum rather than an endless loop.
pub fn schur_iterations(n: usize) -> usize {
    90 * n.max(1)
}

/// Eigenvalues `(re, im)` of a square row-major matrix of size n, sorted by modulus (largest
/// first), conjugate pairs kept together (positive imaginary part first); `None` when the
/// matrix or its eigenvalues are not finite, or its Schur decomposition does not converge
/// within [`schur_iterations`].
pub fn eigenvalues(data: &[f64], n: usize) -> Option<Vec<(f64, f64)>> {
    if data.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let m = DMatrix::from_row_slice(n, n, data);
    let schur = nalgebra::linalg::Schur::try_new(m, f64::EPSILON, schur_iterations(n))?;
    let mut ev: Vec<(f64, f64)> = schur
        .complex_eigenvalues()
        .iter()
        .map(|z| (z.re, z.im))
        .collect();
    // Entries near the largest float can give eigenvalues past it: no spectrum then either.
    if ev.iter().any(|e| !(e.0.is_finite() && e.1.is_finite())) {
        return None;
    }
    ev.sort_by(|a, b| {
        let (ma, mb) = (a.0.hypot(a.1), b.0.hypot(b.1));
        // Moduli within rounding count as equal so that pairs stay adjacent.
        if (ma - mb).abs() > 1e-12 * ma.max(mb) {
            mb.total_cmp(&ma)
        } else {
            b.1.total_cmp(&a.1)
        }
    });
    Some(ev)
}

/// `R = Ĉ Mᵀ` for row-major `Ĉ` and `M` of shape `n_m × n_s`; returns `n_m × n_m` row-major.
pub fn response(c_hat: &[f64], m: &[f64], n_m: usize, n_s: usize) -> Vec<f64> {
    let mut r = vec![0.0; n_m * n_m];
    for i in 0..n_m {
        for k in 0..n_m {
            r[i * n_m + k] = (0..n_s).map(|j| c_hat[i * n_s + j] * m[k * n_s + j]).sum();
        }
    }
    r
}

/// The eigenvalues of R at each snapshot time that had them: `(t, eigenvalues)`.
pub type Spectra = Vec<(f64, Vec<(f64, f64)>)>;

/// Eigenvalues of R for the snapshots of a `C_hat` stream: `(t, eigenvalues)` of each whose
/// decomposition converged, and how many did not ([`eigenvalues`]).
pub fn spectrum_over_time(c_hat: &MatrixStream, m: &MatrixStream) -> (Spectra, usize) {
    let m = m.at(0);
    let mut out = Vec::with_capacity(c_hat.len());
    let mut failed = 0;
    c_hat.data.for_units(0, c_hat.len(), |k, snapshot| {
        let r = response(snapshot, &m, c_hat.rows, c_hat.cols);
        match eigenvalues(&r, c_hat.rows) {
            Some(ev) => out.push((c_hat.times[k], ev)),
            None => failed += 1,
        }
    });
    (out, failed)
}

/// Groups a time series into consecutive windows of `width` seconds and averages the
/// per-snapshot vectors produced by `f`: `(window centre, mean vector)`.
pub fn window_means(
    spectra: &[(f64, Vec<(f64, f64)>)],
    width: f64,
    f: impl Fn(&[(f64, f64)]) -> Vec<f64>,
) -> Vec<(f64, Vec<f64>)> {
    let mut out: Vec<(f64, Vec<f64>)> = Vec::new();
    let Some(t0) = spectra.first().map(|s| s.0) else {
        return out;
    };
    let mut current: Option<(usize, Vec<f64>, usize)> = None;
    for (t, ev) in spectra {
        let w = ((t - t0) / width).floor() as usize;
        let v = f(ev);
        match &mut current {
            Some((cw, sum, count)) if *cw == w => {
                for (s, x) in sum.iter_mut().zip(&v) {
                    *s += x;
                }
                *count += 1;
            }
            _ => {
                if let Some((cw, sum, count)) = current.take() {
                    out.push((
                        t0 + (cw as f64 + 0.5) * width,
                        sum.iter().map(|s| s / count as f64).collect(),
                    ));
                }
                current = Some((w, v, 1));
            }
        }
    }
    if let Some((cw, sum, count)) = current {
        out.push((
            t0 + (cw as f64 + 0.5) * width,
            sum.iter().map(|s| s / count as f64).collect(),
        ));
    }
    out
}

/// `|Im λ_k|` sorted descending (paper Fig. 6B's ingredients).
pub fn abs_imag_sorted(ev: &[(f64, f64)]) -> Vec<f64> {
    let mut v: Vec<f64> = ev.iter().map(|e| e.1.abs()).collect();
    v.sort_by(|a, b| b.total_cmp(a));
    v
}

/// Cumulative sums `S_m = Σ_{k ≤ m} |Im λ_k|` of a sorted vector.
pub fn cumulative(v: &[f64]) -> Vec<f64> {
    v.iter()
        .scan(0.0, |s, x| {
            *s += x;
            Some(*s)
        })
        .collect()
}

/// Imaginary parts below this share of `Σ|λ|` count as rounding, not as rotation.
pub const REAL_TOLERANCE: f64 = 1e-3;

/// Share of `Σ|Im λ|` held by the largest complex pair, `S_2 / S_n`. It is 0 when the spectrum
/// is real to within [`REAL_TOLERANCE`] of `Σ|λ|` (a standing mode has no rotating pair).
pub fn dominant_pair_share(ev: &[(f64, f64)]) -> f64 {
    let v = abs_imag_sorted(ev);
    let total: f64 = v.iter().sum();
    let modulus: f64 = ev.iter().map(|e| e.0.hypot(e.1)).sum();
    if total <= REAL_TOLERANCE * modulus || total <= 1e-300 {
        0.0
    } else {
        v.iter().take(2).sum::<f64>() / total
    }
}

/// True when the eigenvalue of largest modulus has a non-negligible imaginary part.
pub fn leading_is_complex(ev: &[(f64, f64)]) -> bool {
    ev.first()
        .is_some_and(|e| e.1.abs() > REAL_TOLERANCE * e.0.hypot(e.1))
}

/// Local Lyapunov exponents `ln|λ_k|` per tick, sorted descending.
pub fn lyapunov(ev: &[(f64, f64)]) -> Vec<f64> {
    let mut v: Vec<f64> = ev.iter().map(|e| e.0.hypot(e.1).max(1e-300).ln()).collect();
    v.sort_by(|a, b| b.total_cmp(a));
    v
}

/// `‖Ĉ(t) − Ĉ(t − T)‖_F` sampled every `period` seconds: `(t, norm)` (paper Fig. 8B).
pub fn delta_c(c_hat: &MatrixStream, period: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let Some(&t0) = c_hat.times.first() else {
        return out;
    };
    let mut last = 0usize;
    let mut next = t0 + period;
    for k in 0..c_hat.len() {
        if c_hat.times[k] + 1e-9 >= next {
            let d: f64 = c_hat
                .at(k)
                .iter()
                .zip(c_hat.at(last).iter())
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt();
            out.push((c_hat.times[k], d));
            last = k;
            next += period;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    /// R of a dep-rest run with body.servo_tau = 1 and brain.c0 = −10 (issue 31, class 4):
    /// −0.05 I within 1e-12, on which nalgebra's Schur iteration stalls for good (it did not
    /// converge in 1e5 sweeps). The capped decomposition gives up, at once.
    #[test]
    fn class_4_a_matrix_schur_stalls_on_has_no_spectrum_instead_of_a_hang() {
        #[rustfmt::skip]
        let r = [
        -0.049999999999994896, -2.823034749807773e-13, -1.0766840669808217e-13, 5.773952895200759e-13, 1.856832486324722e-12, 1.0701794167511232e-12, 7.111084445745847e-13, -7.496826420847197e-13, 1.828680476397856e-12,
        -2.2341615037347252e-14, -0.0499999999999949, 2.1720732734047236e-13, -4.1895384295089723e-13, -1.493537883161832e-12, -6.719398195858748e-13, -3.0168489743877946e-13, 2.9026868037123857e-13, -8.086196892531628e-13,
        3.048184250862454e-13, -8.788027094231982e-13, -0.0499999999999949, 1.0216350260359565e-12, 3.4816375690909504e-12, 1.7532647822408017e-12, 9.707371407740658e-13, -9.861242152222056e-13, 2.540355894441046e-12,
        -1.0029740489117183e-13, 1.367135332136898e-12, 6.070039794520363e-13, -0.0499999999999949, -4.300292513787384e-12, -1.961290782064674e-12, -9.066976365552072e-13, 8.798047948164089e-13, -2.421502144458657e-12,
        -6.111094491213362e-13, -1.486981407145807e-13, -9.988886291963196e-14, -4.946954752820534e-13, -0.049999999999994896, -1.0613620882493425e-12, -9.052860375390862e-13, 9.92771432564624e-13, -2.282701798224252e-12,
        -3.5188625399869613e-13, 2.871860381005867e-13, 1.0949756585851596e-13, -5.879923916322471e-13, -1.8907570057460374e-12, -0.0499999999999949, -7.243859710529589e-13, 7.637097546311737e-13, -1.8627901959393127e-12,
        6.608007579960233e-13, -1.3581754174746858e-13, -2.486615963960601e-14, 7.76098410093909e-13, 2.36982115917429e-12, 1.5285845302497281e-12, -0.049999999999994896, -1.2262972886572028e-12, 2.9046033975199614e-12,
        1.3168554467517155e-13, 2.0275402986112442e-13, 9.800201497936491e-14, -3.220950295565763e-14, -2.0030678441600468e-13, 9.470914266757606e-15, 1.0207181236772956e-13, -0.0499999999999949, 2.4078555504334946e-13,
        2.5622928890619755e-13, 2.5226710815085306e-13, 1.2696454300605786e-13, 5.2990293876377854e-14, 2.6529802843369145e-14, 2.011072329451215e-13, 2.7610368015648415e-13, -3.1841508334635765e-13, -0.0499999999999949,
        ];
        let started = std::time::Instant::now();
        assert!(eigenvalues(&r, 9).is_none());
        assert!(
            started.elapsed().as_secs() < 10,
            "gave up in {:?}",
            started.elapsed()
        );
        let mut nan = r;
        nan[3] = f64::NAN;
        assert!(eigenvalues(&nan, 9).is_none());
        // A nearby matrix that converges keeps its spectrum: −0.05 nine times.
        let mut diag = [0.0; 81];
        for i in 0..9 {
            diag[i * 10] = -0.05;
        }
        let ev = eigenvalues(&diag, 9).unwrap();
        assert!(
            ev.iter().all(|e| (e.0 + 0.05).abs() < 1e-15 && e.1 == 0.0),
            "{ev:?}"
        );
    }

    use super::*;

    #[test]
    fn rotation_eigenvalues_and_share() {
        let (k, phi) = (0.5f64, 0.8f64);
        let r = [k * phi.cos(), -k * phi.sin(), k * phi.sin(), k * phi.cos()];
        let ev = eigenvalues(&r, 2).unwrap();
        assert!((ev[0].0 - k * phi.cos()).abs() < 1e-12 && (ev[0].1 - k * phi.sin()).abs() < 1e-12);
        assert!((ev[1].1 + k * phi.sin()).abs() < 1e-12);
        assert!((dominant_pair_share(&ev) - 1.0).abs() < 1e-12);
        let l = lyapunov(&ev);
        assert!((l[0] - k.ln()).abs() < 1e-12);
    }

    #[test]
    fn response_with_delay_model() {
        // Ĉ = [a, b] and M = [1, −1] give R = a − b.
        let r = response(&[0.3, -0.2], &[1.0, -1.0], 1, 2);
        assert!((r[0] - 0.5).abs() < 1e-15);
    }

    #[test]
    fn share_of_two_pairs() {
        let ev = vec![(0.0, 3.0), (0.0, -3.0), (0.0, 1.0), (0.0, -1.0), (0.5, 0.0)];
        assert!((dominant_pair_share(&ev) - 0.75).abs() < 1e-12);
        assert!(leading_is_complex(&ev));
        let real = vec![(0.8, 1e-7), (0.8, -1e-7), (0.05, 0.0)];
        assert_eq!(dominant_pair_share(&real), 0.0);
        assert!(!leading_is_complex(&real));
        assert_eq!(
            cumulative(&abs_imag_sorted(&ev)),
            vec![3.0, 6.0, 7.0, 8.0, 8.0]
        );
    }

    #[test]
    fn delta_c_of_linear_drift() {
        let mut m = MatrixStream::new("C_hat", 1, 1, usize::MAX);
        for k in 0..=50 {
            m.push(k as f64 * 0.1, &[k as f64 * 0.1 * 2.0]); // grows 2 per second
        }
        let d = delta_c(&m, 1.0);
        assert_eq!(d.len(), 5);
        for (_, v) in d {
            assert!((v - 2.0).abs() < 1e-9);
        }
    }

    #[test]
    fn window_means_average() {
        let s: Vec<(f64, Vec<(f64, f64)>)> = (0..20)
            .map(|k| (k as f64 * 0.1, vec![(k as f64, 0.0)]))
            .collect();
        let w = window_means(&s, 1.0, |ev| vec![ev[0].0]);
        assert_eq!(w.len(), 2);
        assert!((w[0].1[0] - 4.5).abs() < 1e-12);
    }
}
