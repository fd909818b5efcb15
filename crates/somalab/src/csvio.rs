//! Numeric CSV files through the `csv` crate: the recording (`record.csv`), matrix streams
//! (`matrices/NAME.csv`), and the sensor logs and data sets users give `brain run` and `som`.
//! Numbers are written as Rust's shortest round-trip text, so a rerun compares bit for bit and
//! `report` reads back exactly what was recorded.

use somalab_core::record::MatrixStream;
use somalab_core::{Error, Recording};

fn write_error(what: &str, e: impl std::fmt::Display) -> Error {
    Error::Io {
        path: what.into(),
        message: format!("cannot write CSV: {e}"),
    }
}

fn writer() -> csv::Writer<Vec<u8>> {
    writer_into(Vec::new())
}

fn writer_into<W: std::io::Write>(out: W) -> csv::Writer<W> {
    csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(out)
}

/// A numeric table: a header of column names, then `data` row after row (`what` names it in
/// errors).
pub fn numeric_csv(what: &str, columns: &[String], data: &[f64]) -> Result<Vec<u8>, Error> {
    let mut w = writer();
    w.write_record(columns).map_err(|e| write_error(what, e))?;
    for row in data.chunks(columns.len().max(1)) {
        w.write_record(row.iter().map(|x| x.to_string()))
            .map_err(|e| write_error(what, e))?;
    }
    w.into_inner().map_err(|e| write_error(what, e))
}

/// The recording's scalar channels: a header of column names, one row per recorded tick.
pub fn record_csv(rec: &Recording) -> Result<Vec<u8>, Error> {
    let mut out = Vec::new();
    write_record_csv(rec, &mut out)?;
    Ok(out)
}

/// [`record_csv`] written row by row into `out` (a recording may be larger than memory).
pub fn write_record_csv(rec: &Recording, out: impl std::io::Write) -> Result<(), Error> {
    let what = "record.csv";
    let mut w = writer_into(out);
    w.write_record(&rec.columns)
        .map_err(|e| write_error(what, e))?;
    let mut result = Ok(());
    rec.for_rows(0, rec.rows(), |_, row| {
        if result.is_ok() {
            result = w.write_record(row.iter().map(|x| x.to_string()));
        }
    });
    result.map_err(|e| write_error(what, e))?;
    w.flush().map_err(|e| write_error(what, e))
}

/// A matrix stream: `t,r0c0,r0c1,…`, one snapshot per row.
pub fn matrix_csv(m: &MatrixStream) -> Result<Vec<u8>, Error> {
    let mut out = Vec::new();
    write_matrix_csv(m, &mut out)?;
    Ok(out)
}

/// [`matrix_csv`] written snapshot by snapshot into `out`.
pub fn write_matrix_csv(m: &MatrixStream, out: impl std::io::Write) -> Result<(), Error> {
    let what = format!("matrices/{}.csv", m.name);
    let mut w = writer_into(out);
    let header = std::iter::once("t".to_string())
        .chain((0..m.rows).flat_map(|r| (0..m.cols).map(move |c| format!("r{r}c{c}"))));
    w.write_record(header).map_err(|e| write_error(&what, e))?;
    let mut result = Ok(());
    m.data.for_units(0, m.len(), |k, snapshot| {
        if result.is_ok() {
            let row = std::iter::once(m.times[k]).chain(snapshot.iter().copied());
            result = w.write_record(row.map(|x| x.to_string()));
        }
    });
    result.map_err(|e| write_error(&what, e))?;
    w.flush().map_err(|e| write_error(&what, e))
}

/// Whether a numeric CSV may hold non-finite values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NonFinite {
    /// Refused with the line and column (data a user hands in).
    Refuse,
    /// Kept (a recording: a probe of an absent object reads NaN).
    Keep,
}

/// A numeric CSV with a header line: its column names and its values, row after row. Every
/// row must have the header's width and every field must be a number.
pub fn read_numeric(
    text: &str,
    file: &str,
    non_finite: NonFinite,
) -> Result<(Vec<String>, Vec<f64>), Error> {
    let bad = |reason: String| Error::BadFile {
        file: file.to_string(),
        reason,
    };
    let mut r = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(text.as_bytes());
    let columns: Vec<String> = r
        .headers()
        .map_err(|e| bad(format!("cannot read the header line: {e}")))?
        .iter()
        .map(str::to_string)
        .collect();
    if columns.is_empty() || columns.iter().all(String::is_empty) {
        return Err(bad(
            "empty file; expected a header line of column names".into()
        ));
    }
    let mut data = Vec::new();
    for record in r.records() {
        let record = record.map_err(|e| bad(format!("cannot read a row: {e}")))?;
        let line = record.position().map_or(0, |p| p.line());
        if record.iter().all(str::is_empty) {
            continue;
        }
        if record.len() != columns.len() {
            return Err(bad(format!(
                "line {line}: {} values, the header has {} columns",
                record.len(),
                columns.len()
            )));
        }
        for (j, f) in record.iter().enumerate() {
            let x: f64 = f.parse().map_err(|_| {
                bad(format!(
                    "line {line}, column `{}`: `{f}` is not a number",
                    columns[j]
                ))
            })?;
            if !x.is_finite() && non_finite == NonFinite::Refuse {
                return Err(bad(format!(
                    "line {line}, column `{}`: value {f} is not finite; remove or repair that row",
                    columns[j]
                )));
            }
            data.push(x);
        }
    }
    Ok((columns, data))
}

/// A recording's scalar channels from `record.csv`.
pub fn read_record(text: &str, file: &str) -> Result<Recording, Error> {
    let (columns, data) = read_numeric(text, file, NonFinite::Keep)?;
    Ok(Recording::from_rows(columns, data))
}

/// A matrix stream from `matrices/NAME.csv`.
pub fn read_matrix(name: &str, text: &str, file: &str) -> Result<MatrixStream, Error> {
    let (columns, data) = read_numeric(text, file, NonFinite::Keep)?;
    let shape = columns
        .last()
        .and_then(|c| c.strip_prefix('r'))
        .and_then(|rc| rc.split_once('c'))
        .and_then(|(r, c)| Some((r.parse::<usize>().ok()? + 1, c.parse::<usize>().ok()? + 1)));
    let width = columns.len();
    let (rows, cols) = match shape {
        Some((r, c)) if r * c + 1 == width => (r, c),
        _ => {
            return Err(Error::BadFile {
                file: file.into(),
                reason: "matrix columns must be t,r0c0,…,r{R-1}c{C-1}".into(),
            })
        }
    };
    let mut m = MatrixStream::new(name, rows, cols, usize::MAX);
    for row in data.chunks(width) {
        m.push(row[0], &row[1..]);
    }
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_recording_round_trips_bit_for_bit_and_writes_what_it_always_wrote() {
        let mut r = Recording::new(["x0".to_string(), "object_x".to_string()]);
        r.push_row(&[0.0, 0.1, f64::NAN]);
        r.push_row(&[0.01, 2.5e-3, -1.0 / 3.0]);
        let text = record_csv(&r).unwrap();
        assert_eq!(
            String::from_utf8(text.clone()).unwrap(),
            "t,x0,object_x\n0,0.1,NaN\n0.01,0.0025,-0.3333333333333333\n"
        );
        let back = read_record(std::str::from_utf8(&text).unwrap(), "record.csv").unwrap();
        assert_eq!(back.columns, r.columns);
        for (a, b) in back.data.to_vec().iter().zip(&r.data.to_vec()) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
    }

    #[test]
    fn a_matrix_stream_round_trips() {
        let m = MatrixStream::from_vec(
            "C_hat",
            2,
            3,
            vec![0.0, 0.5],
            (0..12).map(|k| k as f64 / 7.0).collect(),
        );
        let text = matrix_csv(&m).unwrap();
        let back = read_matrix("C_hat", std::str::from_utf8(&text).unwrap(), "m.csv").unwrap();
        assert_eq!(back, m);
    }

    #[test]
    fn bad_user_data_names_file_line_and_column() {
        let e = read_numeric("a,b\n1,2\n3,NaN\n", "in.csv", NonFinite::Refuse)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("in.csv") && e.contains("line 3") && e.contains("`b`"),
            "{e}"
        );
        let e = read_numeric("a,b\n1,2,3\n", "in.csv", NonFinite::Refuse)
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2") && e.contains("3 values"), "{e}");
        let e = read_numeric("a,b\n1,x\n", "in.csv", NonFinite::Refuse)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`x` is not a number"), "{e}");
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(
            std::env::var("SOMALAB_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(500)
        ))]

        /// The fuzz harness over CSV inputs (README, "Reliability"): any text is read or
        /// refused with a file error, never a panic, and refused data holds no non-finite value.
        #[test]
        fn any_csv_text_is_read_or_refused_cleanly(
            text in proptest::string::string_regex("([a-z0-9,. \"\\n+-]|nan|inf|1e999){0,120}").unwrap()
        ) {
            let text = format!("x0,x1\n{text}");
            match read_numeric(&text, "f.csv", NonFinite::Refuse) {
                Ok((cols, data)) => {
                    proptest::prop_assert_eq!(data.len() % cols.len().max(1), 0);
                    proptest::prop_assert!(data.iter().all(|v| v.is_finite()));
                }
                Err(e) => proptest::prop_assert!(e.is_input_error(), "{:?}", e),
            }
            let _ = read_numeric(&text, "f.csv", NonFinite::Keep);
            if let Err(e) = read_record(&format!("t,{text}"), "record.csv") {
                proptest::prop_assert!(e.is_input_error(), "{:?}", e);
            }
            if let Err(e) = read_matrix("C", &text, "C.csv") {
                proptest::prop_assert!(e.is_input_error(), "{:?}", e);
            }
        }
    }
}
