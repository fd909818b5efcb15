//! Ballistic torque pulses (Ritter et al. 1992, review §7.1 eqs. 21–22; docs/model/som.md §2.9): nodes hold
//! a joint configuration `w_i` and a matrix `A_i` from a desired hand response `z` to the torque
//! pulse `τ = A_s z`. After measuring the response `a`:
//! `A* = A_s + (τ − A_s a) aᵀ / ‖a‖²`, then `w_i += ε h (θ − w_i)` and `A_i += ε' h (A* − A_i)`.
//! At rest and without gravity `a = J M⁻¹ τ`, so `A_i → M(θ_i) J(θ_i)⁻¹`.

use super::lattice::Lattice;
use super::neighborhood::Neighborhood;
use super::schedule::Schedule;

/// A map of torque-pulse matrices over joint configurations.
#[derive(Debug, Clone)]
pub struct PulseMap {
    lattice: Lattice,
    dq: usize,
    dz: usize,
    w: Vec<f64>,
    a: Vec<f64>,
    h: Vec<f64>,
    scratch: Vec<f64>,
    /// Rate of the configurations ε₀ and its schedule.
    pub epsilon: (f64, Schedule),
    /// Rate of the matrices ε'₀ and its schedule.
    pub epsilon_a: (f64, Schedule),
    /// Width σ₀ and its schedule.
    pub sigma: (f64, Schedule),
}

impl PulseMap {
    /// A map with configurations `w` (`N × dq`) and matrices `a` (`N × dq × dz`, torque rows).
    pub fn new(lattice: Lattice, dq: usize, dz: usize, w: Vec<f64>, a: Vec<f64>) -> Self {
        let n = lattice.len();
        Self {
            lattice,
            dq,
            dz,
            w,
            a,
            h: vec![0.0; n],
            scratch: Vec::new(),
            epsilon: (0.5, Schedule::Exponential { end: 0.01 }),
            epsilon_a: (0.5, Schedule::Exponential { end: 0.1 }),
            sigma: (2.0, Schedule::Exponential { end: 0.5 }),
        }
    }

    /// The node whose configuration is nearest `theta`.
    pub fn winner(&self, theta: &[f64]) -> usize {
        let mut best = (f64::INFINITY, 0);
        for (i, w) in self.w.chunks_exact(self.dq).enumerate() {
            let d: f64 = w.iter().zip(theta).map(|(a, b)| (a - b) * (a - b)).sum();
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1
    }

    /// The torque pulse `τ = A_s z` for configuration `theta`, and the winner `s`.
    pub fn command(&self, theta: &[f64], z: &[f64]) -> (Vec<f64>, usize) {
        let s = self.winner(theta);
        let k = self.dq * self.dz;
        let a = &self.a[s * k..(s + 1) * k];
        (
            (0..self.dq)
                .map(|r| (0..self.dz).map(|c| a[r * self.dz + c] * z[c]).sum())
                .collect(),
            s,
        )
    }

    /// Eq. 21–22 after a pulse `tau` in `theta` (winner `s`) produced the response `resp`.
    pub fn learn(
        &mut self,
        theta: &[f64],
        s: usize,
        tau: &[f64],
        resp: &[f64],
        t: f64,
        t_max: f64,
    ) {
        let (dq, dz) = (self.dq, self.dz);
        let k = dq * dz;
        let a_s = self.a[s * k..(s + 1) * k].to_vec();
        let r2: f64 = resp.iter().map(|v| v * v).sum();
        if r2 <= 1e-300 {
            return;
        }
        let mut a_star = a_s.clone();
        for r in 0..dq {
            let ar: f64 = (0..dz).map(|c| a_s[r * dz + c] * resp[c]).sum();
            for c in 0..dz {
                a_star[r * dz + c] += (tau[r] - ar) * resp[c] / r2;
            }
        }
        let eps = self.epsilon.1.value(self.epsilon.0, t, t_max);
        let eps_a = self.epsilon_a.1.value(self.epsilon_a.0, t, t_max);
        let sigma = self.sigma.1.value(self.sigma.0, t, t_max);
        Neighborhood::Gaussian.weights_fast(
            &self.lattice,
            s,
            sigma,
            &mut self.h,
            &mut self.scratch,
        );
        for i in 0..self.lattice.len() {
            let h = self.h[i];
            if h < 1e-12 {
                continue;
            }
            for j in 0..dq {
                self.w[i * dq + j] += eps * h * (theta[j] - self.w[i * dq + j]);
            }
            for q in 0..k {
                self.a[i * k + q] += eps_a * h * (a_star[q] - self.a[i * k + q]);
            }
        }
    }
}
