//! Neighbourhood kernels `h(i, c; σ)` (docs/model/som.md §1), in MiniSom's forms: the Gaussian as the
//! product of two per-axis exponentials over lattice coordinates, bubble and triangle over grid
//! indices.

use somalab_core::Error;

use super::lattice::Lattice;

/// A neighbourhood kernel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Neighborhood {
    /// `exp(−Δx²/2σ²)·exp(−Δy²/2σ²)`.
    Gaussian,
    /// 1 where `|Δa| < σ` and `|Δb| < σ` (grid indices), else 0.
    Bubble,
    /// `exp(−d²/2σ²)(1 − d²/σ²)`.
    MexicanHat,
    /// Gaussian, zero beyond `radius·σ` (somoclu's compact support; the speed lever).
    TruncatedGaussian {
        /// Cut-off in units of σ.
        radius: f64,
    },
    /// `max(0, σ − |Δa|)·max(0, σ − |Δb|)` (grid indices).
    Triangle,
}

/// Kernel names accepted on the command line.
pub const NAMES: &[&str] = &[
    "gaussian",
    "bubble",
    "mexican_hat",
    "truncated_gaussian",
    "triangle",
];

impl Neighborhood {
    /// A kernel by name (`truncated_gaussian` cuts at 3σ).
    pub fn from_name(name: &str) -> Result<Self, Error> {
        Ok(match name {
            "gaussian" => Neighborhood::Gaussian,
            "bubble" => Neighborhood::Bubble,
            "mexican_hat" => Neighborhood::MexicanHat,
            "truncated_gaussian" => Neighborhood::TruncatedGaussian { radius: 3.0 },
            "triangle" => Neighborhood::Triangle,
            other => {
                return Err(Error::BadValue {
                    key: "neighborhood".into(),
                    value: format!("\"{other}\""),
                    expected: format!("one of {}", NAMES.join(", ")),
                })
            }
        })
    }

    /// `h(i, c; σ)` for every node `i`, written into `out`; `scratch` is resized as needed.
    /// The Gaussian is separable, so it costs rows + cols exponentials (twice the rows on a
    /// hexagonal lattice, whose rows are shifted in alternate columns) instead of one per node,
    /// with the same per-axis factors, hence the same values, as [`Neighborhood::weights`].
    pub fn weights_fast(
        &self,
        lattice: &Lattice,
        c: usize,
        sigma: f64,
        out: &mut [f64],
        scratch: &mut Vec<f64>,
    ) {
        if *self != Neighborhood::Gaussian || lattice.layers > 1 {
            return self.weights(lattice, c, sigma, out);
        }
        let (rows, cols) = (lattice.rows, lattice.cols);
        scratch.resize(2 * rows + cols, 0.0);
        let d = 2.0 * sigma * sigma;
        // Reference nodes in column 0 and column 1 carry the two possible row shifts.
        let shifts = if cols > 1 { 2 } else { 1 };
        for s in 0..shifts {
            for a in 0..rows {
                let (dx, _) = lattice.delta(a * cols + s, c);
                scratch[s * rows + a] = (-(dx * dx) / d).exp();
            }
        }
        for b in 0..cols {
            let (_, dy) = lattice.delta(b, c);
            scratch[2 * rows + b] = (-(dy * dy) / d).exp();
        }
        for a in 0..rows {
            for b in 0..cols {
                // Columns of equal parity share the row shift of column b mod 2.
                let s = if shifts == 2 { b % 2 } else { 0 };
                out[a * cols + b] = scratch[s * rows + a] * scratch[2 * rows + b];
            }
        }
    }

    /// `h(i, c; σ)` for every node `i`, written into `out`.
    pub fn weights(&self, lattice: &Lattice, c: usize, sigma: f64, out: &mut [f64]) {
        let d = 2.0 * sigma * sigma;
        for (i, h) in out.iter_mut().enumerate() {
            *h = match *self {
                Neighborhood::Gaussian => {
                    let (dx, dy) = lattice.delta(i, c);
                    let g = (-(dx * dx) / d).exp() * (-(dy * dy) / d).exp();
                    if lattice.layers > 1 {
                        let dl = lattice.layer_delta(i, c);
                        g * (-(dl * dl) / d).exp()
                    } else {
                        g
                    }
                }
                Neighborhood::TruncatedGaussian { radius } => {
                    let (dx, dy) = lattice.delta(i, c);
                    let dl = lattice.layer_delta(i, c);
                    if dx * dx + dy * dy + dl * dl > (radius * sigma).powi(2) {
                        0.0
                    } else {
                        (-(dx * dx) / d).exp() * (-(dy * dy) / d).exp() * (-(dl * dl) / d).exp()
                    }
                }
                Neighborhood::MexicanHat => {
                    let (dx, dy) = lattice.delta(i, c);
                    let dl = lattice.layer_delta(i, c);
                    let p = dx * dx + dy * dy + dl * dl;
                    (-p / d).exp() * (1.0 - 2.0 / d * p)
                }
                Neighborhood::Bubble => {
                    let dl = lattice.layer_delta(i, c);
                    let inside = if lattice.toroidal {
                        let (da, db) = lattice.index_delta(i, c);
                        da.abs() < sigma && db.abs() < sigma
                    } else {
                        // MiniSom's comparison, c − σ < a < c + σ, rounded as it rounds (a
                        // neighbour at |Δ| = 1 < σ can fall outside when c ± σ rounds to c ± 1).
                        let ((a, b), (ca, cb)) = (lattice.index(i), lattice.index(c));
                        let within = |p: usize, q: usize| {
                            let (p, q) = (p as f64, q as f64);
                            p > q - sigma && p < q + sigma
                        };
                        within(a, ca) && within(b, cb)
                    };
                    f64::from(u8::from(inside && dl.abs() < sigma))
                }
                Neighborhood::Triangle => {
                    let (da, db) = lattice.index_delta(i, c);
                    (sigma - da.abs()).max(0.0) * (sigma - db.abs()).max(0.0)
                }
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::som::lattice::Topology;

    #[test]
    fn kernels_peak_at_winner_and_are_symmetric() {
        let l = Lattice::new(7, 7, Topology::Rectangular, false).unwrap();
        let mut h = vec![0.0; 49];
        for k in [
            Neighborhood::Gaussian,
            Neighborhood::MexicanHat,
            Neighborhood::Bubble,
        ] {
            k.weights(&l, 24, 1.5, &mut h);
            assert_eq!(h[24], 1.0);
            assert_eq!(h[23], h[25]);
            assert_eq!(h[17], h[31]);
        }
        Neighborhood::Gaussian.weights(&l, 24, 1.5, &mut h);
        assert!(h[24] > h[25] && h[25] > h[26] && h[26] > h[27]);
        Neighborhood::Bubble.weights(&l, 24, 1.5, &mut h);
        assert_eq!(h.iter().sum::<f64>(), 9.0);
        Neighborhood::MexicanHat.weights(&l, 24, 1.0, &mut h);
        assert!(h[26] < 0.0, "the hat dips below zero beyond σ");
    }

    #[test]
    fn the_bubble_s_edge_rounds_as_minisom_s() {
        // σ = 1 + 2⁻⁵²: |Δ| = 1 < σ, but 12 − σ rounds to 11 and 12 + σ to 13, 1 + σ to 2, so
        // MiniSom (NumPy 2.4: (n > c − σ) & (n < c + σ)) leaves those neighbours out.
        let l = Lattice::new(1, 16, Topology::Rectangular, false).unwrap();
        let mut h = vec![0.0; 16];
        let sigma = 1.0 + f64::EPSILON;
        Neighborhood::Bubble.weights(&l, 12, sigma, &mut h);
        assert_eq!((h[11], h[12], h[13]), (0.0, 1.0, 0.0));
        Neighborhood::Bubble.weights(&l, 1, sigma, &mut h);
        assert_eq!((h[0], h[1], h[2]), (1.0, 1.0, 0.0));
    }

    #[test]
    fn three_d_lattice_kernel() {
        let l = Lattice::new_3d(3, 3, 3).unwrap();
        let mut h = vec![0.0; 27];
        let c = 13; // the centre node
        Neighborhood::Gaussian.weights_fast(&l, c, 1.0, &mut h, &mut Vec::new());
        assert_eq!(h[c], 1.0);
        // The six face neighbours are equally weighted, exp(−1/2).
        for n in [4, 22, 10, 16, 12, 14] {
            assert!((h[n] - (-0.5f64).exp()).abs() < 1e-15, "node {n}: {}", h[n]);
        }
        assert!((l.distance(0, 26) - 12f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn separable_gaussian_equals_per_node_form() {
        let mut scratch = Vec::new();
        for (rows, cols, topo, torus) in [
            (6, 5, Topology::Hexagonal, false),
            (4, 7, Topology::Rectangular, false),
            (5, 6, Topology::Hexagonal, true),
            (3, 1, Topology::Rectangular, true),
        ] {
            let l = Lattice::new(rows, cols, topo, torus).unwrap();
            let (mut a, mut b) = (vec![0.0; l.len()], vec![0.0; l.len()]);
            for c in 0..l.len() {
                Neighborhood::Gaussian.weights(&l, c, 1.7, &mut a);
                Neighborhood::Gaussian.weights_fast(&l, c, 1.7, &mut b, &mut scratch);
                assert_eq!(a, b, "{rows}×{cols} {topo:?} torus {torus} c {c}");
            }
        }
    }
}
