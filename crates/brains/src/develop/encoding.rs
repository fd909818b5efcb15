//! The arm's geometry and the four proprioceptive encodings of docs/model/developmental.md §1.4 (paper
//! formulas). Joint coordinates q = (q₁, q₂) with θ₁ = π − q₁ and θ₂ = q₂; both in [0, π/2].

use std::f64::consts::{FRAC_PI_2, PI};

use somalab_core::Error;

/// Link lengths and the shoulder-to-centre-line distance, in table units (1 unit = 1 cm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmGeometry {
    /// Upper-arm length l₁.
    pub l1: f64,
    /// Forearm length l₂.
    pub l2: f64,
    /// Distance from the shoulder to the body centre-line (Base).
    pub base: f64,
    /// Upper joint limit of both joints, rad (the lower one is 0).
    pub limit: f64,
}

impl Default for ArmGeometry {
    fn default() -> Self {
        Self {
            l1: 20.0,
            l2: 20.0,
            base: 20.0,
            limit: FRAC_PI_2,
        }
    }
}

impl ArmGeometry {
    /// The paper's forward kinematics: X = l₁ cos θ₁ + l₂ cos(θ₁ − θ₂), Y = l₁ sin θ₁ +
    /// l₂ sin(θ₁ − θ₂); X along the backplane towards the body centre, Y forward.
    pub fn hand(&self, q: [f64; 2]) -> [f64; 2] {
        let (t1, t2) = (PI - q[0], q[1]);
        [
            self.l1 * t1.cos() + self.l2 * (t1 - t2).cos(),
            self.l1 * t1.sin() + self.l2 * (t1 - t2).sin(),
        ]
    }

    /// The elbow position.
    pub fn elbow(&self, q: [f64; 2]) -> [f64; 2] {
        let t1 = PI - q[0];
        [self.l1 * t1.cos(), self.l1 * t1.sin()]
    }
}

/// Which proprioceptive signal pair (S₁, S₂) the maps see.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Encoding {
    /// S = (q₁, q₂).
    Joint,
    /// Polar about the shoulder: hand distance and the angle of the shoulder–hand axis.
    Shoulder,
    /// Polar about the body centre: distance and atan2(Y, Base − X) (π/2 on the centre-line).
    Body,
    /// S = (X, Y).
    Cartesian,
}

/// Encoding names in scenario files.
pub const ENCODING_NAMES: &[&str] = &["joint", "shoulder", "body", "cartesian"];

impl Encoding {
    /// All four, in the paper's order.
    pub const ALL: [Encoding; 4] = [
        Encoding::Joint,
        Encoding::Shoulder,
        Encoding::Body,
        Encoding::Cartesian,
    ];

    /// From a scenario word.
    pub fn from_name(name: &str) -> Result<Self, Error> {
        ENCODING_NAMES
            .iter()
            .position(|n| *n == name)
            .map(|i| Self::ALL[i])
            .ok_or_else(|| Error::BadValue {
                key: "task.encoding".into(),
                value: format!("\"{name}\""),
                expected: format!("one of {}", ENCODING_NAMES.join(", ")),
            })
    }

    /// The scenario word.
    pub fn name(self) -> &'static str {
        ENCODING_NAMES[self as usize]
    }

    /// (S₁, S₂) at joint configuration `q` (docs/model/developmental.md §1.4).
    pub fn signals(self, g: &ArmGeometry, q: [f64; 2]) -> [f64; 2] {
        let (t1, t2) = (PI - q[0], q[1]);
        match self {
            Encoding::Joint => q,
            Encoding::Shoulder => [
                (g.l1 * g.l1 + g.l2 * g.l2 + 2.0 * g.l1 * g.l2 * t2.cos()).sqrt(),
                t1 - (g.l2 * t2.sin()).atan2(g.l1 + g.l2 * t2.cos()),
            ],
            Encoding::Body => {
                let [x, y] = g.hand(q);
                [(g.base - x).hypot(y), y.atan2(g.base - x)]
            }
            Encoding::Cartesian => g.hand(q),
        }
    }
}

/// The fixed affine calibration of one encoding onto a map sheet [0, L]²: each signal's range
/// over the joint box, found once by dense sampling (the paper's "smooth monotonic f").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration {
    /// The encoding.
    pub encoding: Encoding,
    /// Minimum of S₁, S₂ over the joint box.
    pub lo: [f64; 2],
    /// Maximum of S₁, S₂.
    pub hi: [f64; 2],
    /// Sheet side L.
    pub sheet: f64,
}

impl Calibration {
    /// Samples a 201 × 201 grid of the joint box.
    pub fn new(encoding: Encoding, g: &ArmGeometry, sheet: f64) -> Self {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        let n = 200;
        for i in 0..=n {
            for j in 0..=n {
                let q = [g.limit * i as f64 / n as f64, g.limit * j as f64 / n as f64];
                let s = encoding.signals(g, q);
                for k in 0..2 {
                    lo[k] = lo[k].min(s[k]);
                    hi[k] = hi[k].max(s[k]);
                }
            }
        }
        Self {
            encoding,
            lo,
            hi,
            sheet,
        }
    }

    /// Sheet coordinates of joint configuration `q`.
    pub fn point(&self, g: &ArmGeometry, q: [f64; 2]) -> [f64; 2] {
        let s = self.encoding.signals(g, q);
        [0, 1].map(|k| (s[k] - self.lo[k]) / (self.hi[k] - self.lo[k]).max(1e-12) * self.sheet)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 2], b: [f64; 2]) -> bool {
        (a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9
    }

    #[test]
    fn the_corners_of_the_joint_box_land_where_developmental_md_says() {
        let g = ArmGeometry::default();
        let d = FRAC_PI_2;
        assert!(
            close(g.hand([0.0, 0.0]), [-40.0, 0.0]),
            "rest: stretched laterally"
        );
        assert!(
            close(g.hand([d, d]), [20.0, 20.0]),
            "full on: on the centre-line"
        );
        assert!(close(g.hand([d, 0.0]), [0.0, 40.0]), "straight forward");
        assert!(close(g.hand([0.0, d]), [-20.0, 20.0]));
    }

    #[test]
    fn encoding_ranges_over_the_joint_box() {
        let g = ArmGeometry::default();
        let want: [(Encoding, [f64; 2], [f64; 2]); 4] = [
            (Encoding::Joint, [0.0, 0.0], [FRAC_PI_2, FRAC_PI_2]),
            (Encoding::Shoulder, [800f64.sqrt(), PI / 4.0], [40.0, PI]),
            (Encoding::Body, [20.0, 0.0], [60.0, FRAC_PI_2]),
            (Encoding::Cartesian, [-40.0, 0.0], [20.0, 40.0]),
        ];
        for (e, lo, hi) in want {
            let c = Calibration::new(e, &g, 320.0);
            for k in 0..2 {
                assert!((c.lo[k] - lo[k]).abs() < 1e-6, "{e:?} lo {k}: {}", c.lo[k]);
                assert!((c.hi[k] - hi[k]).abs() < 1e-6, "{e:?} hi {k}: {}", c.hi[k]);
            }
        }
    }

    #[test]
    fn shoulder_and_body_formulas_at_a_known_pose() {
        let g = ArmGeometry::default();
        // q = (90°, 90°): hand (20, 20); shoulder distance √800, axis at 45°; body distance 20,
        // straight ahead of the body (π/2).
        let q = [FRAC_PI_2, FRAC_PI_2];
        let s = Encoding::Shoulder.signals(&g, q);
        assert!((s[0] - 800f64.sqrt()).abs() < 1e-12 && (s[1] - PI / 4.0).abs() < 1e-12);
        let b = Encoding::Body.signals(&g, q);
        assert!((b[0] - 20.0).abs() < 1e-12 && (b[1] - FRAC_PI_2).abs() < 1e-12);
        assert_eq!(Encoding::from_name("body").unwrap(), Encoding::Body);
        assert!(Encoding::from_name("polar").is_err());
    }
}
