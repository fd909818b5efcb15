//! SO-BoS motor planning with a VITE virtual target (Morasso & Sanguineti; review eqs. 19–20;
//! docs/model/som.md §2.10c). A forward map `x_ef(μ)` with Jacobian `B(μ)` (motor → sensory, e.g. a local
//! linear map trained with the motor part as input) is all it needs:
//! * virtual target `ẋ_c = Go(t) (x_T − x_c)`, gated by `Go(t) = g0 t²/(1 + t²)` (bell-shaped
//!   speed);
//! * motor flow down the potential `U = ½‖x_c − x_ef(μ)‖² + ½ρ‖μ − μ_rest‖²`:
//!   `μ̇ = κ Bᵀ (x_c − x_ef(μ)) − κ ρ (μ − μ_rest)` (Jacobian transpose: no inversion, so no
//!   blow-up near singularities).
//!
//! Waypoints (e.g. the nodes of a diffusion path) are reached one after the other.

/// A forward map: `μ ↦ (x_ef(μ), B(μ))`, `B` row-major `dim_x × dim_μ`.
pub type ForwardMap<'a> = dyn FnMut(&[f64]) -> (Vec<f64>, Vec<f64>) + 'a;

/// Parameters of the flow.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vite {
    /// Gain κ of the motor flow, 1/s.
    pub kappa: f64,
    /// Peak of the Go signal g0, 1/s.
    pub g0: f64,
    /// Weight ρ of the rest-posture cost (0 = none).
    pub rho: f64,
    /// Euler step, s (small against 1/κ).
    pub dt: f64,
    /// Time allowed per waypoint, s.
    pub segment_time: f64,
    /// The virtual target moves on to the next waypoint once within this distance of it.
    pub switch_radius: f64,
}

impl Default for Vite {
    fn default() -> Self {
        Self {
            kappa: 40.0,
            g0: 8.0,
            rho: 0.0,
            dt: 0.002,
            segment_time: 1.0,
            switch_radius: 0.02,
        }
    }
}

impl Vite {
    /// Integrates the flow from motor state `mu0` through `waypoints` (sensory targets).
    /// `forward(μ)` returns `(x_ef(μ), B(μ))` with `B` row-major `dim_x × dim_μ`. Returns the
    /// motor trajectory, one state per step.
    pub fn run(
        &self,
        forward: &mut ForwardMap<'_>,
        mu0: &[f64],
        waypoints: &[Vec<f64>],
    ) -> Vec<Vec<f64>> {
        let dm = mu0.len();
        let mut mu = mu0.to_vec();
        let rest = mu0.to_vec();
        let (mut xc, _) = forward(&mu);
        let dx = xc.len();
        let mut out = vec![mu.clone()];
        // One Go signal for the whole movement; the virtual target chases the current waypoint
        // and moves on once it is within `switch_radius` of it (the last one it settles on).
        // Time for every waypoint, plus as long again to settle on the last one.
        let steps = (self.segment_time * (waypoints.len() + 1) as f64 / self.dt)
            .round()
            .max(1.0) as usize;
        let mut w = 0;
        for k in 0..steps {
            let Some(target) = waypoints.get(w) else {
                break;
            };
            let t = k as f64 * self.dt;
            let go = self.g0 * t * t / (1.0 + t * t);
            for j in 0..dx {
                xc[j] += self.dt * go * (target[j] - xc[j]);
            }
            let d: f64 = (0..dx)
                .map(|j| (target[j] - xc[j]).powi(2))
                .sum::<f64>()
                .sqrt();
            if d < self.switch_radius && w + 1 < waypoints.len() {
                w += 1;
            }
            let (x, b) = forward(&mu);
            for i in 0..dm {
                let grad: f64 = (0..dx).map(|j| b[j * dm + i] * (xc[j] - x[j])).sum();
                mu[i] += self.dt * self.kappa * (grad - self.rho * (mu[i] - rest[i]));
            }
            out.push(mu.clone());
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arm3(q: &[f64]) -> (Vec<f64>, Vec<f64>) {
        // Planar 3R, links 0.5, 0.4, 0.3: exact forward map and Jacobian.
        let l = [0.5, 0.4, 0.3];
        let a = [q[0], q[0] + q[1], q[0] + q[1] + q[2]];
        let x = vec![
            (0..3).map(|k| l[k] * a[k].cos()).sum(),
            (0..3).map(|k| l[k] * a[k].sin()).sum(),
        ];
        let mut b = vec![0.0; 6];
        for i in 0..3 {
            b[i] = -(i..3).map(|k| l[k] * a[k].sin()).sum::<f64>();
            b[3 + i] = (i..3).map(|k| l[k] * a[k].cos()).sum::<f64>();
        }
        (x, b)
    }

    #[test]
    fn reaches_targets_on_a_redundant_arm_smoothly() {
        let vite = Vite {
            segment_time: 1.5,
            ..Vite::default()
        };
        // Start near full extension (a singular posture for inversion-based schemes).
        let traj = vite.run(
            &mut arm3,
            &[0.05, 0.05, 0.05],
            &[vec![0.3, 0.6], vec![-0.2, 0.7]],
        );
        let end = arm3(traj.last().unwrap()).0;
        assert!((end[0] + 0.2).hypot(end[1] - 0.7) < 1e-3, "{end:?}");
        let max_step = traj
            .windows(2)
            .map(|w| {
                w[0].iter()
                    .zip(&w[1])
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        // 2 ms steps: joint speeds stay below 10 rad/s.
        assert!(max_step < 0.02, "{max_step}");
        assert!(traj
            .iter()
            .all(|m| m.iter().all(|v| v.is_finite() && v.abs() < 10.0)));
    }
}
