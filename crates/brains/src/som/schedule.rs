//! Learning-rate and width schedules `value(v0, t, t_max)` (docs/model/som.md §0.1), MiniSom's by name.

use somalab_core::Error;

/// A decay schedule applied to a start value `v0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Schedule {
    /// `v0` forever.
    Constant,
    /// `v0 · (v1/v0)^(t/t_max)` (Ritter–Martinetz–Schulten).
    Exponential {
        /// End value.
        end: f64,
    },
    /// `v0 + (v1 − v0)·t/t_max`.
    Linear {
        /// End value.
        end: f64,
    },
    /// MiniSom `asymptotic_decay`: `v0 / (1 + t/(t_max/2))` (ends at v0/3).
    Asymptotic,
    /// MiniSom `linear_decay_to_zero`: `v0 (1 − t/t_max)`.
    LinearToZero,
    /// MiniSom `linear_decay_to_one`: `v0 + t(1 − v0)/t_max`.
    LinearToOne,
    /// MiniSom `inverse_decay_to_zero`: `v0 C/(C + t)`, `C = t_max/100`.
    InverseToZero,
    /// MiniSom `inverse_decay_to_one`: `v0 / (1 + t (v0 − 1)/t_max)`.
    InverseToOne,
}

/// MiniSom's schedule names.
pub const MINISOM_NAMES: &[&str] = &[
    "asymptotic_decay",
    "linear_decay_to_zero",
    "linear_decay_to_one",
    "inverse_decay_to_zero",
    "inverse_decay_to_one",
    "constant",
];

impl Schedule {
    /// A schedule by MiniSom's name (or `constant`).
    pub fn from_name(name: &str) -> Result<Self, Error> {
        Ok(match name {
            "asymptotic_decay" => Schedule::Asymptotic,
            "linear_decay_to_zero" => Schedule::LinearToZero,
            "linear_decay_to_one" => Schedule::LinearToOne,
            "inverse_decay_to_zero" => Schedule::InverseToZero,
            "inverse_decay_to_one" => Schedule::InverseToOne,
            "constant" => Schedule::Constant,
            other => {
                return Err(Error::BadValue {
                    key: "decay".into(),
                    value: format!("\"{other}\""),
                    expected: format!("one of {}", MINISOM_NAMES.join(", ")),
                })
            }
        })
    }

    /// The value at update `t` of `t_max`, written with MiniSom's operation order.
    pub fn value(&self, v0: f64, t: f64, t_max: f64) -> f64 {
        match *self {
            Schedule::Constant => v0,
            Schedule::Exponential { end } => v0 * (end / v0).powf(t / t_max),
            Schedule::Linear { end } => v0 + (end - v0) * t / t_max,
            Schedule::Asymptotic => v0 / (1.0 + t / (t_max / 2.0)),
            Schedule::LinearToZero => v0 * (1.0 - t / t_max),
            Schedule::LinearToOne => v0 + (t * (1.0 - v0) / t_max),
            Schedule::InverseToZero => {
                let c = t_max / 100.0;
                v0 * c / (c + t)
            }
            Schedule::InverseToOne => {
                let c = (v0 - 1.0) / t_max;
                v0 / (1.0 + (t * c))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn end_points() {
        let tm = 1000.0;
        assert!((Schedule::Asymptotic.value(0.6, tm, tm) - 0.2).abs() < 1e-15);
        assert_eq!(Schedule::LinearToZero.value(0.5, tm, tm), 0.0);
        assert_eq!(Schedule::LinearToOne.value(5.0, tm, tm), 1.0);
        assert!((Schedule::InverseToOne.value(5.0, tm, tm) - 1.0).abs() < 1e-15);
        assert!((Schedule::InverseToZero.value(1.0, tm, tm) - 1.0 / 101.0).abs() < 1e-15);
        assert!((Schedule::Exponential { end: 0.01 }.value(0.5, tm, tm) - 0.01).abs() < 1e-15);
        assert_eq!(Schedule::Linear { end: 2.0 }.value(4.0, 500.0, tm), 3.0);
        assert!(Schedule::from_name("linear_decay").is_err());
    }
}
