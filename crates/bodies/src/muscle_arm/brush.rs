//! A brush on the tip wiping a table (docs/model/muscle-arm.md §4.4). The brush head hangs 6.5 cm under
//! the tip; the table is a horizontal plane that rises over `rise` seconds to `height` above
//! where the head rests, lifting the arm. The contact is engine-neutral:
//!
//! - normal: the bristles' 2000 N/m spring (10 N·s/m) over their 1 cm travel, then the stalk's
//!   2·10⁴ N/m, never pulling;
//! - tangential: Coulomb friction μN through a bristle spring whose anchor slips on the table
//!   when the spring force exceeds μN (an elasto-plastic friction model: bristles bend before
//!   they slide, so the stick phase needs no velocity threshold).

use crate::backend::V3;

/// Bristle spring, N/m (normal and tangential).
const BRISTLE_K: f64 = 2000.0;
/// Bristle damping, N·s/m.
const BRISTLE_C: f64 = 10.0;
/// Bristle travel before the stalk touches, m.
const TRAVEL: f64 = 0.01;
/// Stalk contact stiffness beyond the travel, N/m.
const STALK_K: f64 = 2e4;

/// The brush and its table.
#[derive(Debug, Clone)]
pub struct Brush {
    /// Brush head (its bristle tips) in the forearm frame.
    pub head_f: V3,
    /// Table height above the head's rest height once raised, m.
    pub height: f64,
    /// Time the table takes to rise, s.
    pub rise: f64,
    /// Friction coefficient μ.
    pub mu: f64,
    /// Head height at rest (world z), m; the first contact evaluation sets it if the body
    /// has not.
    pub rest_z: Option<f64>,
    /// Where the bristles stick on the table, if in contact.
    anchor: Option<[f64; 2]>,
    /// Last normal force and friction (x, y), N.
    pub normal: f64,
    /// Last friction force on the head, world x and y, N.
    pub friction: [f64; 2],
}

impl Brush {
    /// A brush whose head sits at `head_f` in the forearm frame.
    pub fn new(head_f: V3, height: f64, rise: f64, mu: f64) -> Self {
        Self {
            head_f,
            height,
            rise,
            mu,
            rest_z: None,
            anchor: None,
            normal: 0.0,
            friction: [0.0; 2],
        }
    }

    /// The table top's height at time `t`: from 5 cm under the resting head up to its final
    /// height, smoothly (a cosine ramp) over the rise time.
    pub fn table_z(&self, t: f64) -> f64 {
        let rest = self.rest_z.unwrap_or(0.0);
        let start = rest - 0.05;
        let s = if self.rise > 0.0 {
            (t / self.rise).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let ramp = 0.5 - 0.5 * (std::f64::consts::PI * s).cos();
        start + (self.height + 0.05) * ramp
    }

    /// The contact force on the head at world point `p` moving at `v`, at time `t`.
    pub fn force(&mut self, t: f64, p: V3, v: V3) -> V3 {
        self.rest_z.get_or_insert(p[2]);
        let depth = self.table_z(t) - p[2];
        if depth <= 0.0 {
            self.anchor = None;
            self.normal = 0.0;
            self.friction = [0.0; 2];
            return [0.0; 3];
        }
        let spring = BRISTLE_K * depth.min(TRAVEL) + STALK_K * (depth - TRAVEL).max(0.0);
        let n = (spring - BRISTLE_C * v[2]).max(0.0);
        let a = self.anchor.get_or_insert([p[0], p[1]]);
        let mut f = [BRISTLE_K * (a[0] - p[0]), BRISTLE_K * (a[1] - p[1])];
        let mag = f[0].hypot(f[1]);
        let limit = self.mu * n;
        if mag > limit {
            // Slip: the anchor follows so that the bristles pull with exactly μN.
            let s = limit / mag;
            f = [f[0] * s, f[1] * s];
            a[0] = p[0] + f[0] / BRISTLE_K;
            a[1] = p[1] + f[1] / BRISTLE_K;
        }
        self.normal = n;
        self.friction = f;
        [f[0], f[1], n]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn friction_never_exceeds_mu_n_and_sticks_below_it() {
        let mut b = Brush::new([0.0; 3], 0.05, 0.0, 0.5);
        // First call fixes the rest height at 0: the table is at 5 cm, and the head 5 cm deep
        // is 1 cm of bristles plus 4 cm on the stalk.
        let f = b.force(0.0, [0.0, 0.0, 0.0], [0.0; 3]);
        assert!((f[2] - (2000.0 * 0.01 + 2e4 * 0.04)).abs() < 1e-9, "{f:?}");
        // A small sideways move (1 mm) sticks: the bristles pull back with k·x.
        let g = b.force(0.0, [0.001, 0.0, 0.0], [0.0; 3]);
        assert!((g[0] + 2.0).abs() < 1e-9, "{g:?}");
        // A large one slides: exactly μN, against the motion, and the anchor follows.
        let h = b.force(0.0, [0.3, 0.0, 0.0], [0.0; 3]);
        assert!((h[0] + 0.5 * h[2]).abs() < 1e-9, "{h:?}");
        let back = b.force(0.0, [0.3 - 1e-4, 0.0, 0.0], [0.0; 3]);
        assert!(back[0] < 0.0 && back[0] > -0.5 * back[2], "{back:?}");
        // Lifted off the table: no force, and the bristles forget where they stuck.
        assert_eq!(b.force(0.0, [0.0, 0.0, 0.2], [0.0; 3]), [0.0; 3]);
    }
}
