//! Inspectables: named scalars, vectors and matrices that a brain or body exposes for recording
//! and analysis (LpzRobots' "inspectables"), borrowed from internal storage so that reading them
//! allocates nothing.

/// A borrowed view of one inspectable value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Inspection<'a> {
    /// One number.
    Scalar(f64),
    /// A vector.
    Vector(&'a [f64]),
    /// A row-major matrix.
    Matrix {
        /// Number of rows.
        rows: usize,
        /// Number of columns.
        cols: usize,
        /// `rows × cols` values, row after row.
        data: &'a [f64],
    },
}

impl Inspection<'_> {
    /// The number of scalars it holds.
    pub fn len(&self) -> usize {
        match self {
            Inspection::Scalar(_) => 1,
            Inspection::Vector(v) => v.len(),
            Inspection::Matrix { data, .. } => data.len(),
        }
    }

    /// True when it holds no value.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `(rows, cols)`: a scalar is 1×1, a vector n×1.
    pub fn shape(&self) -> (usize, usize) {
        match self {
            Inspection::Scalar(_) => (1, 1),
            Inspection::Vector(v) => (v.len(), 1),
            Inspection::Matrix { rows, cols, .. } => (*rows, *cols),
        }
    }

    /// Copies the values into `out` (which must have `len()` elements).
    pub fn copy_to(&self, out: &mut [f64]) {
        match self {
            Inspection::Scalar(x) => out[0] = *x,
            Inspection::Vector(v) => out.copy_from_slice(v),
            Inspection::Matrix { data, .. } => out.copy_from_slice(data),
        }
    }
}

/// Something with inspectable internals.
pub trait Inspect {
    /// Names of everything [`Inspect::inspect`] answers, e.g. `["C", "C_hat", "h", "M"]`.
    fn inspectables(&self) -> Vec<&'static str>;
    /// The current value of one inspectable, or `None` for an unknown name.
    fn inspect(&self, name: &str) -> Option<Inspection<'_>>;
}
