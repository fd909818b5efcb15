//! The recording: scalar channels sampled every `decimate` ticks, and matrix streams (such as the
//! acting DEP matrix Ĉ) sampled every `matrix_every` ticks. Values live in [`Spool`]s, so a long
//! run keeps only its newest chunks in memory and the rest in a temporary file, bit for bit.

use std::borrow::Cow;

use crate::spool::Spool;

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
    pub data: Spool,
}

impl MatrixStream {
    /// An empty stream of `rows × cols` snapshots, keeping about `budget_bytes` in memory.
    pub fn new(name: impl Into<String>, rows: usize, cols: usize, budget_bytes: usize) -> Self {
        Self {
            name: name.into(),
            rows,
            cols,
            times: Vec::new(),
            data: Spool::new(rows * cols, budget_bytes / 8),
        }
    }

    /// A stream holding `snapshots` (each `rows × cols`, row-major) at `times`, in memory.
    pub fn from_vec(
        name: impl Into<String>,
        rows: usize,
        cols: usize,
        times: Vec<f64>,
        snapshots: Vec<f64>,
    ) -> Self {
        Self {
            name: name.into(),
            rows,
            cols,
            times,
            data: Spool::from_vec(rows * cols, snapshots),
        }
    }

    /// Appends the snapshot `values` taken at time `t`.
    pub fn push(&mut self, t: f64, values: &[f64]) {
        debug_assert_eq!(values.len(), self.rows * self.cols);
        self.times.push(t);
        self.data.extend(values);
    }

    /// Number of snapshots.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// True when no snapshot was taken.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Snapshot `k`, row-major.
    pub fn at(&self, k: usize) -> Cow<'_, [f64]> {
        self.data.unit_at(k)
    }
}

/// Recorded channels, one row per recorded tick; column 0 is time `t` in seconds.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Recording {
    /// Column names (`t` first).
    pub columns: Vec<String>,
    /// Row-major values, one unit per row.
    pub data: Spool,
    /// Matrix streams.
    pub matrices: Vec<MatrixStream>,
    /// Constant matrices recorded once (such as DEP's M).
    pub constants: Vec<MatrixStream>,
}

impl Recording {
    /// An empty recording with the given columns (time is added as column 0).
    pub fn new(channels: impl IntoIterator<Item = String>) -> Self {
        Self::with_budget(channels, usize::MAX)
    }

    /// An empty recording whose rows keep about `budget_bytes` in memory (the rest spills to a
    /// temporary file).
    pub fn with_budget(channels: impl IntoIterator<Item = String>, budget_bytes: usize) -> Self {
        let mut columns = vec!["t".to_string()];
        columns.extend(channels);
        let data = Spool::new(columns.len(), budget_bytes / 8);
        Self {
            columns,
            data,
            ..Self::default()
        }
    }

    /// A recording holding `data` (row-major, one value per column and row), in memory.
    pub fn from_rows(columns: Vec<String>, data: Vec<f64>) -> Self {
        let width = columns.len();
        Self {
            columns,
            data: Spool::from_vec(width, data),
            ..Self::default()
        }
    }

    /// Reserves room for `rows` rows (up to one chunk of the spool).
    pub fn reserve_rows(&mut self, rows: usize) {
        self.data.reserve(rows * self.columns.len());
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        if self.columns.is_empty() {
            0
        } else {
            self.data.units()
        }
    }

    /// Appends one row; `row` must have one value per column.
    pub fn push_row(&mut self, row: &[f64]) {
        debug_assert_eq!(row.len(), self.columns.len());
        self.data.extend(row);
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> Cow<'_, [f64]> {
        self.data.unit_at(i)
    }

    /// Visits rows `from..to` in order.
    pub fn for_rows(&self, from: usize, to: usize, f: impl FnMut(usize, &[f64])) {
        self.data.for_units(from, to, f);
    }

    /// The first row whose time is at least `t` (times grow row by row).
    pub fn row_at_time(&self, t: f64) -> usize {
        self.first_row(|row_t| row_t >= t)
    }

    /// The first row for which `reached(time)` holds, where it holds for every later row too.
    fn first_row(&self, reached: impl Fn(f64) -> bool) -> usize {
        let n = self.columns.len();
        let (mut lo, mut hi) = (0, self.rows());
        while lo < hi {
            let mid = (lo + hi) / 2;
            if reached(self.data.get(mid * n)) {
                hi = mid;
            } else {
                lo = mid + 1;
            }
        }
        lo
    }

    /// Index of a column.
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// A copy of one column.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.column_index(name)?;
        let mut out = Vec::with_capacity(self.rows());
        self.for_rows(0, self.rows(), |_, row| out.push(row[j]));
        Some(out)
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

    /// The values of the named columns in rows `from..to`, one vector per column.
    pub fn columns_in(&self, names: &[String], from: usize, to: usize) -> Vec<Vec<f64>> {
        let idx: Vec<usize> = names.iter().filter_map(|n| self.column_index(n)).collect();
        let mut out: Vec<Vec<f64>> = idx
            .iter()
            .map(|_| Vec::with_capacity(to.saturating_sub(from)))
            .collect();
        self.for_rows(from, to, |_, row| {
            for (o, &j) in out.iter_mut().zip(&idx) {
                o.push(row[j]);
            }
        });
        out
    }

    /// [`Recording::window`], or the recording itself, borrowed, when the span covers it all
    /// (a long run is not copied for a whole-run figure).
    pub fn span(&self, t0: f64, t1: f64) -> Cow<'_, Recording> {
        let whole = self.rows() == 0
            || (self.data.get(0) >= t0
                && self.end_time() <= t1
                && self.matrices.iter().all(|m| {
                    m.times.first().is_none_or(|&t| t >= t0)
                        && m.times.last().is_none_or(|&t| t <= t1)
                }));
        if whole {
            Cow::Borrowed(self)
        } else {
            Cow::Owned(self.window(t0, t1))
        }
    }

    /// The rows whose time lies in `[t0, t1]`, as a new recording (matrices included) with
    /// the same memory budget.
    pub fn window(&self, t0: f64, t1: f64) -> Recording {
        let mut out = Recording {
            columns: self.columns.clone(),
            data: Spool::new(self.columns.len(), self.data.budget()),
            matrices: Vec::new(),
            constants: self.constants.clone(),
        };
        let from = self.row_at_time(t0);
        let to = self.first_row(|t| t > t1).max(from);
        self.for_rows(from, to, |_, row| {
            if row[0] >= t0 && row[0] <= t1 {
                out.data.extend(row);
            }
        });
        for m in &self.matrices {
            let mut w = MatrixStream {
                name: m.name.clone(),
                rows: m.rows,
                cols: m.cols,
                times: Vec::new(),
                data: Spool::new(m.rows * m.cols, m.data.budget()),
            };
            let from = m.times.partition_point(|&t| t < t0);
            let to = m.times.partition_point(|&t| t <= t1).max(from);
            m.data.for_units(from, to, |k, snapshot| {
                if m.times[k] >= t0 && m.times[k] <= t1 {
                    w.push(m.times[k], snapshot);
                }
            });
            out.matrices.push(w);
        }
        out
    }

    /// Last recorded time, or 0.
    pub fn end_time(&self) -> f64 {
        match self.rows() {
            0 => 0.0,
            r => self.data.get((r - 1) * self.columns.len()),
        }
    }

    /// Bytes of recorded values held in memory now (rows and matrix streams).
    pub fn resident_bytes(&self) -> usize {
        self.data.resident_bytes()
            + self
                .matrices
                .iter()
                .chain(&self.constants)
                .map(|m| m.data.resident_bytes())
                .sum::<usize>()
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
