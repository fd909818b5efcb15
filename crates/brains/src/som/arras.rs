//! Error-driven annealing (Arras et al. 1992, review eqs. 14–16; docs/model/som.md §2.8): a running
//! positioning error `ε` drives the learning rate and the width between low and high bounds,
//! `η* = (η_h − η_l) tanh(λ ε) + η_l`, approached with rate β, so learning switches itself off
//! when the robot positions well and on again after an error burst.

/// Parameters and state of the annealer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arras {
    /// Error filter rate γ.
    pub gamma: f64,
    /// Rate β of η and σ.
    pub beta: f64,
    /// Gain λ > 1 of the tanh.
    pub lambda: f64,
    /// Bounds `(η_l, η_h)`.
    pub eta_bounds: (f64, f64),
    /// Bounds `(σ_l, σ_h)`.
    pub sigma_bounds: (f64, f64),
    /// Filtered error ε (starts at 1).
    pub error: f64,
    /// Current η.
    pub eta: f64,
    /// Current σ.
    pub sigma: f64,
}

impl Default for Arras {
    /// docs/model/som.md's starting values: γ = β = 0.02, λ = 5, η ∈ [0.005, 0.5], σ ∈ [0.5, 3].
    fn default() -> Self {
        Self {
            gamma: 0.02,
            beta: 0.02,
            lambda: 5.0,
            eta_bounds: (0.005, 0.5),
            sigma_bounds: (0.5, 3.0),
            error: 1.0,
            eta: 0.5,
            sigma: 3.0,
        }
    }
}

impl Arras {
    /// One trial with observed (normalised) positioning error `e = ‖V − V_c‖`.
    pub fn step(&mut self, e: f64) {
        let g = (self.lambda * self.error).tanh();
        let (el, eh) = self.eta_bounds;
        let (sl, sh) = self.sigma_bounds;
        self.eta += self.beta * ((eh - el) * g + el - self.eta);
        self.sigma += self.beta * ((sh - sl) * g + sl - self.sigma);
        self.error += self.gamma * (e - self.error);
    }

    /// The fixed point `(η*, σ*)` for a constant filtered error `e`.
    pub fn fixed_point(&self, e: f64) -> (f64, f64) {
        let g = (self.lambda * e).tanh();
        (
            (self.eta_bounds.1 - self.eta_bounds.0) * g + self.eta_bounds.0,
            (self.sigma_bounds.1 - self.sigma_bounds.0) * g + self.sigma_bounds.0,
        )
    }
}
