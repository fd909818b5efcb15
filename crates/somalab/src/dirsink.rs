//! The run directory as a [`Sink`]: figures under `figures/NAME.png`, tables as `NAME.csv`
//! (the `csv` crate's quoting), documents as `NAME.json`, and the closed loop's recording as
//! `record.csv`, `matrices/*.csv`, `events.csv` and `snapshots/*.json`. Everything lands in the
//! pending directory, which is renamed into place only when the run is complete.

use somalab_core::experiment::{LoggedEvent, RunOutcome};
use somalab_core::{Error, Sink, Table};

use crate::rundir::PendingDir;

/// A sink writing into a pending run directory; it remembers what it wrote, for the manifest.
pub struct DirSink<'a> {
    dir: &'a PendingDir,
    /// Figures written, relative to the run directory.
    pub figures: Vec<String>,
    /// Other files written, relative to the run directory.
    pub files: Vec<String>,
    /// Matrix files written, relative to the run directory.
    pub matrices: Vec<String>,
}

impl<'a> DirSink<'a> {
    /// A sink over `dir`.
    pub fn new(dir: &'a PendingDir) -> Self {
        Self {
            dir,
            figures: Vec::new(),
            files: Vec::new(),
            matrices: Vec::new(),
        }
    }
}

fn csv_error(what: &str, e: impl std::fmt::Display) -> Error {
    Error::Io {
        path: what.into(),
        message: format!("cannot write CSV: {e}"),
    }
}

/// A table as CSV text.
pub fn table_csv(table: &Table) -> Result<Vec<u8>, Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&table.columns)
        .map_err(|e| csv_error("table", e))?;
    for row in &table.rows {
        w.write_record(row.iter().map(|c| c.to_string()))
            .map_err(|e| csv_error("table", e))?;
    }
    w.into_inner().map_err(|e| csv_error("table", e))
}

/// `events.csv`: time, event and its detail, quoted as CSV needs so any text round-trips.
pub fn events_csv(events: &[LoggedEvent]) -> Result<Vec<u8>, Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["t", "event", "detail"])
        .map_err(|e| csv_error("events.csv", e))?;
    for e in events {
        w.write_record([e.t.to_string(), e.what.clone(), e.detail.clone()])
            .map_err(|e| csv_error("events.csv", e))?;
    }
    w.into_inner().map_err(|e| csv_error("events.csv", e))
}

/// Reads `events.csv` back.
pub fn read_events_csv(text: &str, file: &str) -> Result<Vec<LoggedEvent>, Error> {
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let mut out = Vec::new();
    for (i, row) in r.records().enumerate() {
        let bad = |reason: String| Error::BadFile {
            file: file.into(),
            reason: format!("row {}: {reason}", i + 2),
        };
        let row = row.map_err(|e| bad(e.to_string()))?;
        if row.len() != 3 {
            return Err(bad(format!(
                "{} fields, expected 3 (t,event,detail)",
                row.len()
            )));
        }
        out.push(LoggedEvent {
            t: row[0]
                .parse()
                .map_err(|_| bad(format!("time `{}` is not a number", &row[0])))?,
            what: row[1].to_string(),
            detail: row[2].to_string(),
        });
    }
    Ok(out)
}

impl Sink for DirSink<'_> {
    fn figure(&mut self, name: &str, png: &[u8]) -> Result<(), Error> {
        let rel = format!("figures/{name}.png");
        self.dir.write(&rel, png)?;
        self.figures.push(rel);
        Ok(())
    }

    fn table(&mut self, name: &str, table: &Table) -> Result<(), Error> {
        let rel = format!("{name}.csv");
        self.dir.write(&rel, &table_csv(table)?)?;
        self.files.push(rel);
        Ok(())
    }

    fn document(&mut self, name: &str, doc: &serde_json::Value) -> Result<(), Error> {
        let rel = format!("{name}.json");
        let text =
            serde_json::to_string_pretty(doc).map_err(|e| Error::Other(format!("{rel}: {e}")))?;
        self.dir.write(&rel, text.as_bytes())?;
        self.files.push(rel);
        Ok(())
    }

    fn recording(&mut self, outcome: &RunOutcome) -> Result<(), Error> {
        let rec = &outcome.recording;
        self.dir
            .write_with("record.csv", |w| crate::csvio::write_record_csv(rec, w))?;
        for m in rec.matrices.iter().chain(&rec.constants) {
            let rel = format!("matrices/{}.csv", m.name);
            self.dir
                .write_with(&rel, |w| crate::csvio::write_matrix_csv(m, w))?;
            self.matrices.push(rel);
        }
        self.dir
            .write("events.csv", &events_csv(&outcome.events)?)?;
        for (name, s) in &outcome.snapshots {
            self.dir
                .write(&format!("snapshots/{name}.json"), s.to_json().as_bytes())?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn events_round_trip_any_detail_text() {
        let events = vec![
            LoggedEvent {
                t: 1.5,
                what: "set".into(),
                detail: "brain.kappa = 0.3, \"quoted\"\nand a new line".into(),
            },
            LoggedEvent {
                t: 2.0,
                what: "store".into(),
                detail: "a,b".into(),
            },
        ];
        let text = String::from_utf8(events_csv(&events).unwrap()).unwrap();
        assert_eq!(read_events_csv(&text, "events.csv").unwrap(), events);
    }
}
