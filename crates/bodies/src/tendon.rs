//! The series-elastic tendon unit, engine-neutral (docs/model/muscle-arm.md §3): a position-servoed motor
//! sets the rest length ℓ of cable plus unloaded spring; the spring is compressed by
//! `s = L − ℓ` where L is the musculotendon path length, and pulls with `F = k s + c ṡ` while
//! taut, never pushing. Past its travel the spring goes solid (a stiff term `10 k`).

use serde::Serialize;

/// Constants of one tendon unit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TendonParams {
    /// Spring rate k, N/m.
    pub stiffness: f64,
    /// Spring damping c, N·s/m.
    pub damping: f64,
    /// Spring travel normaliser S, m (f = 1 at compression (1+ρ)S … see [`TendonParams::rho`]).
    pub travel: f64,
    /// Motor stroke Δℓ, m: target `ℓ* = ℓ_ref + Δℓ·y`.
    pub stroke: f64,
    /// Pretension share ρ: `f = s/S − ρ`.
    pub rho: f64,
    /// Servo time constant T_m, s.
    pub servo_tau: f64,
    /// Servo speed limit, m/s.
    pub servo_vmax: f64,
    /// Stall force, N: above it the motor cannot wind further.
    pub stall: f64,
}

impl Default for TendonParams {
    fn default() -> Self {
        Self {
            stiffness: 6000.0,
            damping: 300.0,
            travel: 0.03,
            stroke: 0.03,
            rho: 0.1,
            servo_tau: 0.02,
            servo_vmax: 0.3,
            stall: 300.0,
        }
    }
}

/// The state of one tendon unit.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Tendon {
    /// Rest length ℓ of cable plus unloaded spring, m.
    pub ell: f64,
    /// Motor speed ℓ̇, m/s.
    pub ell_dot: f64,
    /// Rest length at y = 0 (set by the start-up tensioning), m.
    pub ell_ref: f64,
    /// Last computed tension, N.
    pub tension: f64,
    /// Last spring compression s, m.
    pub compression: f64,
    /// True when the compression went past the spring's travel.
    pub solid: bool,
}

impl Tendon {
    /// A tendon at rest length `ell_ref`.
    pub fn new(ell_ref: f64) -> Self {
        Self {
            ell: ell_ref,
            ell_ref,
            ..Self::default()
        }
    }

    /// Advances the motor servo by `dt` towards the command `y` ∈ [−1, 1].
    pub fn servo(&mut self, p: &TendonParams, y: f64, dt: f64) {
        let target = self.ell_ref + p.stroke * y.clamp(-1.0, 1.0);
        let mut v = ((target - self.ell) / p.servo_tau).clamp(-p.servo_vmax, p.servo_vmax);
        if self.tension > p.stall && v < 0.0 {
            v = 0.0;
        }
        self.ell_dot = v;
        self.ell += v * dt;
    }

    /// Tension for path length `len` and its rate `len_dot`; stores it and returns it.
    pub fn force(&mut self, p: &TendonParams, len: f64, len_dot: f64) -> f64 {
        let s = len - self.ell;
        let s_dot = len_dot - self.ell_dot;
        self.compression = s;
        let solid_at = (1.0 + p.rho) * p.travel;
        self.solid = s > solid_at;
        self.tension = if s > 0.0 {
            let mut f = p.stiffness * s + p.damping * s_dot;
            if self.solid {
                f += 10.0 * p.stiffness * (s - solid_at);
            }
            f.max(0.0)
        } else {
            0.0
        };
        self.tension
    }

    /// Encoder `l = (ℓ − ℓ_ref)/Δℓ`, clamped to [−1, 1].
    pub fn encoder(&self, p: &TendonParams) -> f64 {
        ((self.ell - self.ell_ref) / p.stroke).clamp(-1.0, 1.0)
    }

    /// Normalised compression `f = s/S − ρ` (−ρ slack, 0 at pretension, 1 at full travel).
    pub fn spring(&self, p: &TendonParams) -> f64 {
        self.compression.max(0.0) / p.travel - p.rho
    }

    /// The paper's sensor `x = l + β f` (Eq. 9).
    pub fn sensor(&self, p: &TendonParams, beta: f64) -> f64 {
        self.encoder(p) + beta * self.spring(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spring_is_one_sided_and_linear() {
        let p = TendonParams::default();
        let mut t = Tendon::new(0.2);
        assert_eq!(t.force(&p, 0.19, 0.0), 0.0);
        assert!((t.force(&p, 0.203, 0.0) - 18.0).abs() < 1e-9); // k ρ S = 6000·0.003
        assert_eq!(t.force(&p, 0.2001, -1.0), 0.0); // damping may not push
        assert!((t.spring(&p) - (0.0001 / 0.03 - 0.1)).abs() < 1e-12);
    }

    #[test]
    fn solid_past_travel() {
        let p = TendonParams::default();
        let mut t = Tendon::new(0.2);
        let f = t.force(&p, 0.2 + 0.034, 0.0);
        assert!(t.solid);
        assert!((f - (6000.0 * 0.034 + 60000.0 * (0.034 - 0.033))).abs() < 1e-9);
    }

    #[test]
    fn servo_is_first_order_with_speed_limit() {
        let p = TendonParams::default();
        let mut t = Tendon::new(0.2);
        t.servo(&p, 1.0, 0.001);
        // 0.03 m error / 0.02 s = 1.5 m/s, limited to 0.3 m/s.
        assert!((t.ell_dot - 0.3).abs() < 1e-12);
        for _ in 0..2000 {
            t.servo(&p, 1.0, 0.001);
        }
        assert!((t.encoder(&p) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn stall_stops_winding() {
        let p = TendonParams::default();
        let mut t = Tendon::new(0.2);
        t.force(&p, 0.26, 0.0); // far past stall
        t.servo(&p, -1.0, 0.001);
        assert_eq!(t.ell_dot, 0.0);
    }
}
