//! The recording: scalar channels sampled every `decimate` ticks, and matrix streams (such as the
//! acting DEP matrix Ĉ) sampled every `matrix_every` ticks. Storage is reserved up front so that
//! recording inside the tick loop does not allocate.

/// A stream of matrix snapshots over time.
#[derive(Debug, Clone, PartialEq)]
pub struct MatrixStream {
    /// Inspectable name, e.g. `C_hat`.
    pub name: String,
    /// Rows of each snapshot.
    pub rows: usize,
    /// Columns of each snapshot.
    pub cols: usize,
    /// Time of each snapshot in seconds.
    pub times: Vec<f64>,
    /// Snapshots, each `rows × cols` row-major, one after the other.
    pub data: Vec<f64>,
}

impl MatrixStream {
    /// Number of snapshots.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// True when no snapshot was taken.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Snapshot `k` as a row-major slice.
    pub fn at(&self, k: usize) -> &[f64] {
        let n = self.rows * self.cols;
        &self.data[k * n..(k + 1) * n]
    }
}

/// Recorded channels, one row per recorded tick; column 0 is time `t` in seconds.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Recording {
    /// Column names (`t` first).
    pub columns: Vec<String>,
    /// Row-major values.
    pub data: Vec<f64>,
    /// Matrix streams.
    pub matrices: Vec<MatrixStream>,
    /// Constant matrices recorded once (such as DEP's M).
    pub constants: Vec<MatrixStream>,
}

impl Recording {
    /// An empty recording with the given columns (time is added as column 0).
    pub fn new(channels: impl IntoIterator<Item = String>) -> Self {
        let mut columns = vec!["t".to_string()];
        columns.extend(channels);
        Self {
            columns,
            ..Self::default()
        }
    }

    /// Reserves room for `rows` rows.
    pub fn reserve_rows(&mut self, rows: usize) {
        self.data.reserve_exact(rows * self.columns.len());
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        if self.columns.is_empty() {
            0
        } else {
            self.data.len() / self.columns.len()
        }
    }

    /// Appends one row; `row` must have one value per column.
    pub fn push_row(&mut self, row: &[f64]) {
        debug_assert_eq!(row.len(), self.columns.len());
        self.data.extend_from_slice(row);
    }

    /// Index of a column.
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// A copy of one column.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.column_index(name)?;
        let n = self.columns.len();
        Some(self.data.iter().skip(j).step_by(n).copied().collect())
    }

    /// Columns whose names start with `prefix` followed by digits, in numeric order (`y0, y1 …`).
    pub fn indexed_columns(&self, prefix: &str) -> Vec<String> {
        let mut found: Vec<(usize, String)> = self
            .columns
            .iter()
            .filter_map(|c| {
                let rest = c.strip_prefix(prefix)?;
                let k: usize = rest.parse().ok()?;
                Some((k, c.clone()))
            })
            .collect();
        found.sort();
        found.into_iter().map(|(_, c)| c).collect()
    }

    /// The values of every [`Recording::indexed_columns`] column of `prefix`.
    pub fn indexed_values(&self, prefix: &str) -> Vec<Vec<f64>> {
        self.indexed_columns(prefix)
            .iter()
            .filter_map(|c| self.column(c))
            .collect()
    }

    /// A matrix stream by name.
    pub fn matrix(&self, name: &str) -> Option<&MatrixStream> {
        self.matrices.iter().find(|m| m.name == name)
    }

    /// A constant matrix by name.
    pub fn constant(&self, name: &str) -> Option<&MatrixStream> {
        self.constants.iter().find(|m| m.name == name)
    }

    /// The rows whose time lies in `[t0, t1]`, as a new recording (matrices included).
    pub fn window(&self, t0: f64, t1: f64) -> Recording {
        let n = self.columns.len();
        let mut out = Recording {
            columns: self.columns.clone(),
            data: Vec::new(),
            matrices: Vec::new(),
            constants: self.constants.clone(),
        };
        for row in self.data.chunks(n) {
            if row[0] >= t0 && row[0] <= t1 {
                out.data.extend_from_slice(row);
            }
        }
        for m in &self.matrices {
            let mut w = MatrixStream {
                name: m.name.clone(),
                rows: m.rows,
                cols: m.cols,
                times: Vec::new(),
                data: Vec::new(),
            };
            for k in 0..m.len() {
                if m.times[k] >= t0 && m.times[k] <= t1 {
                    w.times.push(m.times[k]);
                    w.data.extend_from_slice(m.at(k));
                }
            }
            out.matrices.push(w);
        }
        out
    }

    /// Last recorded time, or 0.
    pub fn end_time(&self) -> f64 {
        let n = self.columns.len();
        if self.data.len() >= n && n > 0 {
            self.data[self.data.len() - n]
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_and_columns() {
        let mut r = Recording::new(["y1".into(), "y0".into(), "y10".into()]);
        for k in 0..10 {
            r.push_row(&[k as f64, 1.0, 2.0, 3.0]);
        }
        assert_eq!(r.window(2.0, 4.0).rows(), 3);
        assert_eq!(r.indexed_columns("y"), vec!["y0", "y1", "y10"]);
        assert_eq!(r.end_time(), 9.0);
    }
}
