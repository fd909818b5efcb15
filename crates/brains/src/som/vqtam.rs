//! VQTAM associative memory (review §4.1, eqs. 5–7; docs/model/som.md §2.2): a SOM over `x = [x_in; x_out]`
//! whose winner is chosen in a masked sub-space; recall reads the unknown components from the
//! winner, and any mask may be used at query time (pattern completion).

use super::map::Som;

/// A SOM used as an associative memory.
#[derive(Debug, Clone)]
pub struct Vqtam {
    /// The underlying map (its codebook holds the full vectors).
    pub som: Som,
    /// Training mask `m ∈ [0, 1]^d` (1 = used to choose the winner).
    pub train_mask: Vec<f64>,
}

impl Vqtam {
    /// A memory over `som` trained with `train_mask`.
    pub fn new(som: Som, train_mask: Vec<f64>) -> Self {
        Self { som, train_mask }
    }

    /// One training step: winner from the masked components, every component adapted.
    pub fn train_step(&mut self, x: &[f64], t: f64, t_max: f64) -> usize {
        let mask = std::mem::take(&mut self.train_mask);
        let c = self.som.update_masked(x, &mask, t, t_max);
        self.train_mask = mask;
        c
    }

    /// Recall: the full codebook vector of the winner under `query_mask` (eq. 6–7); the caller
    /// reads the unknown components from it. Masked-out components of `x` are never read.
    pub fn recall(&self, x: &[f64], query_mask: &[f64]) -> &[f64] {
        self.som.node(self.som.winner_masked(x, query_mask))
    }
}

/// Mask with ones at `known` components of a `d`-vector.
pub fn mask(d: usize, known: &[usize]) -> Vec<f64> {
    let mut m = vec![0.0; d];
    for &k in known {
        m[k] = 1.0;
    }
    m
}
