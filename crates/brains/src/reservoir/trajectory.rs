//! Target trajectories of [E18] Table 1 as read in docs/model/reservoir.md §2; time is the integer step
//! index t (Δ = 0.1 s) and ω = 2π/75 rad per step.

use std::f64::consts::TAU;

use somalab_core::Error;

/// Names [`Trajectory::from_name`] accepts.
pub const TRAJECTORY_NAMES: &[&str] = &["circle", "axial", "oval", "spiral"];

/// A 2-D target in command units.
#[derive(Debug, Clone, PartialEq)]
pub enum Trajectory {
    /// (−sin ωt, cos ωt): starts at (0, 1), counter-clockwise, radius 1.
    Circle,
    /// (−sin ωt, 0): a line along x.
    Axial,
    /// (−sin ωt, d cos ωt): minor/major axis ratio d.
    Oval {
        /// Axis ratio d.
        ratio: f64,
    },
    /// (e^{−κt} sign·sin ωt + o, e^{−κt} cos ωt + o) with κ = 2π/1500 by default; the literal
    /// reading of the table (sign = +1, clockwise) and an additive offset o = 0.5.
    Spiral {
        /// Decay κ of the log-radius per step.
        decay: f64,
        /// Additive offset o on both coordinates.
        offset: f64,
        /// Sign of the x term (+1 literal, −1 turns like the circle).
        sign: f64,
    },
}

impl Trajectory {
    /// Period in steps (75 for every row of the table).
    pub const PERIOD: f64 = 75.0;

    /// The trajectory called `name` (`circle`, `axial`, `oval`, `spiral`), with the oval's
    /// axis ratio and the spiral's defaults.
    pub fn from_name(name: &str, ratio: f64) -> Result<Self, Error> {
        Ok(match name {
            "circle" => Trajectory::Circle,
            "axial" => Trajectory::Axial,
            "oval" => {
                if !(0.0..=1.0).contains(&ratio) {
                    return Err(Error::BadValue {
                        key: "task.oval_ratio".into(),
                        value: ratio.to_string(),
                        expected: "an axis ratio in [0, 1]".into(),
                    });
                }
                Trajectory::Oval { ratio }
            }
            "spiral" => Trajectory::Spiral {
                decay: TAU / 1500.0,
                offset: 0.5,
                sign: 1.0,
            },
            other => {
                return Err(Error::BadValue {
                    key: "task.trajectory".into(),
                    value: format!("\"{other}\""),
                    expected: format!("one of {}", TRAJECTORY_NAMES.join(", ")),
                })
            }
        })
    }

    /// The target at step `t`.
    pub fn at(&self, t: f64) -> [f64; 2] {
        let w = TAU / Self::PERIOD * t;
        match self {
            Trajectory::Circle => [-w.sin(), w.cos()],
            Trajectory::Axial => [-w.sin(), 0.0],
            Trajectory::Oval { ratio } => [-w.sin(), ratio * w.cos()],
            Trajectory::Spiral {
                decay,
                offset,
                sign,
            } => {
                let r = (-decay * t).exp();
                [r * sign * w.sin() + offset, r * w.cos() + offset]
            }
        }
    }

    /// Whether the curve closes on itself each period (all but the spiral).
    pub fn is_periodic(&self) -> bool {
        !matches!(self, Trajectory::Spiral { .. })
    }

    /// `n` points of one period (or of the steps `from .. from + n·step` for the spiral).
    pub fn dense(&self, from: f64, span: f64, n: usize) -> Vec<[f64; 2]> {
        (0..n)
            .map(|k| self.at(from + span * k as f64 / n as f64))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_circle_starts_on_top_and_turns_counter_clockwise() {
        let c = Trajectory::Circle;
        assert_eq!(c.at(0.0), [0.0, 1.0]);
        let p = c.at(1.0);
        assert!(p[0] < 0.0, "moves towards −x first: {p:?}");
        let q = c.at(75.0);
        assert!((q[0]).abs() < 1e-12 && (q[1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_spiral_halves_its_radius_every_165_steps() {
        let s = Trajectory::from_name("spiral", 0.0).unwrap();
        let r = |t: f64| {
            let p = s.at(t);
            (p[0] - 0.5).hypot(p[1] - 0.5)
        };
        let half = 1500.0 * 2f64.ln() / TAU;
        assert!((half - 165.5).abs() < 0.1);
        assert!((r(half) - 0.5).abs() < 1e-12);
        // r = exp(−θ/20): the angle runs 20 times faster than the log-radius falls.
        assert!((r(75.0) - (-TAU / 20.0).exp()).abs() < 1e-12);
    }

    #[test]
    fn unknown_names_and_bad_ratios_are_rejected() {
        let e = Trajectory::from_name("lemniscate", 0.5).unwrap_err();
        assert!(e.to_string().contains("circle, axial, oval, spiral"), "{e}");
        let e = Trajectory::from_name("oval", 1.5).unwrap_err();
        assert!(e.to_string().contains("oval_ratio"), "{e}");
    }
}
