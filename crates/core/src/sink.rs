//! Sinks: where an experiment reports what it made (figures, tables, documents, the closed
//! loop's recording) without touching a file itself. A run directory is one sink; the in-memory
//! [`MemorySink`] serves tests and embedding front-ends.

use std::collections::BTreeMap;

use crate::error::Error;
use crate::experiment::RunOutcome;

/// One cell of a [`Table`].
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// A number (written with Rust's shortest round-trip form).
    Num(f64),
    /// Text (quoted as CSV needs).
    Text(String),
}

impl From<f64> for Cell {
    fn from(v: f64) -> Self {
        Cell::Num(v)
    }
}

impl From<&str> for Cell {
    fn from(v: &str) -> Self {
        Cell::Text(v.to_string())
    }
}

impl From<String> for Cell {
    fn from(v: String) -> Self {
        Cell::Text(v)
    }
}

impl std::fmt::Display for Cell {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Cell::Num(v) => write!(f, "{v}"),
            Cell::Text(s) => f.write_str(s),
        }
    }
}

/// Rows under named columns (a trace, a trial log).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    /// Column names.
    pub columns: Vec<String>,
    /// Rows, each as long as `columns`.
    pub rows: Vec<Vec<Cell>>,
}

impl Table {
    /// An empty table with these columns.
    pub fn new(columns: impl IntoIterator<Item = impl Into<String>>) -> Self {
        Self {
            columns: columns.into_iter().map(Into::into).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row; its length must match the columns.
    pub fn push(&mut self, row: Vec<Cell>) -> Result<(), Error> {
        if row.len() != self.columns.len() {
            return Err(Error::Shape {
                what: "table row".into(),
                expected: self.columns.len(),
                found: row.len(),
            });
        }
        self.rows.push(row);
        Ok(())
    }

    /// A numeric column by name (`None` when absent; text cells read as NaN).
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.columns.iter().position(|c| c == name)?;
        Some(
            self.rows
                .iter()
                .map(|r| match &r[j] {
                    Cell::Num(v) => *v,
                    Cell::Text(_) => f64::NAN,
                })
                .collect(),
        )
    }
}

/// Receives an experiment's products. Names are relative and extension-free (`bob_path`,
/// `trace`); the sink decides where and how they are kept.
pub trait Sink {
    /// A finished figure as PNG bytes.
    fn figure(&mut self, name: &str, png: &[u8]) -> Result<(), Error>;
    /// A table of rows.
    fn table(&mut self, name: &str, table: &Table) -> Result<(), Error>;
    /// A structured document (fitted weights and the like).
    fn document(&mut self, name: &str, doc: &serde_json::Value) -> Result<(), Error>;
    /// The closed loop's recording, events and stored snapshots, once the loop has ended.
    fn recording(&mut self, _outcome: &RunOutcome) -> Result<(), Error> {
        Ok(())
    }
}

/// A sink that keeps everything in memory.
#[derive(Debug, Default, Clone)]
pub struct MemorySink {
    /// Figures by name, as PNG bytes.
    pub figures: BTreeMap<String, Vec<u8>>,
    /// Tables by name.
    pub tables: BTreeMap<String, Table>,
    /// Documents by name.
    pub documents: BTreeMap<String, serde_json::Value>,
    /// The closed loop's outcome, when there was one.
    pub outcome: Option<RunOutcome>,
}

impl Sink for MemorySink {
    fn figure(&mut self, name: &str, png: &[u8]) -> Result<(), Error> {
        self.figures.insert(name.to_string(), png.to_vec());
        Ok(())
    }
    fn table(&mut self, name: &str, table: &Table) -> Result<(), Error> {
        self.tables.insert(name.to_string(), table.clone());
        Ok(())
    }
    fn document(&mut self, name: &str, doc: &serde_json::Value) -> Result<(), Error> {
        self.documents.insert(name.to_string(), doc.clone());
        Ok(())
    }
    fn recording(&mut self, outcome: &RunOutcome) -> Result<(), Error> {
        self.outcome = Some(outcome.clone());
        Ok(())
    }
}

/// A sink that drops everything (benchmarks, metric-only runs).
#[derive(Debug, Default, Clone, Copy)]
pub struct NullSink;

impl Sink for NullSink {
    fn figure(&mut self, _: &str, _: &[u8]) -> Result<(), Error> {
        Ok(())
    }
    fn table(&mut self, _: &str, _: &Table) -> Result<(), Error> {
        Ok(())
    }
    fn document(&mut self, _: &str, _: &serde_json::Value) -> Result<(), Error> {
        Ok(())
    }
}
