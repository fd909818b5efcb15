//! Named channels: what a sensor or motor value means.

use serde::Serialize;

/// One named scalar signal with its unit and nominal range.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Channel {
    /// Column name in recordings, e.g. `x3` or `bob_x`.
    pub name: String,
    /// SI unit, or `"1"` for normalised values.
    pub unit: String,
    /// Nominal range `(min, max)`; values outside it are legal but worth a look.
    pub range: (f64, f64),
}

impl Channel {
    /// A channel with the given name, unit and range.
    pub fn new(name: impl Into<String>, unit: impl Into<String>, range: (f64, f64)) -> Self {
        Self {
            name: name.into(),
            unit: unit.into(),
            range,
        }
    }

    /// A dimensionless channel normalised to [−1, 1].
    pub fn unit_range(name: impl Into<String>) -> Self {
        Self::new(name, "1", (-1.0, 1.0))
    }
}
