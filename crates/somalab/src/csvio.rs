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
    let mut data = Vec::new();
    let columns = read_numeric_rows(
        text.as_bytes(),
        file,
        non_finite,
        |_| Ok(()),
        |row| data.extend_from_slice(row),
    )?;
    Ok((columns, data))
}

/// [`read_numeric`] row by row from `input`: `header` sees the column names first, then `row`
/// each row's values (a file larger than memory is never held whole); returns the names.
pub fn read_numeric_rows(
    input: impl std::io::Read,
    file: &str,
    non_finite: NonFinite,
    header: impl FnOnce(&[String]) -> Result<(), Error>,
    mut row: impl FnMut(&[f64]),
) -> Result<Vec<String>, Error> {
    let bad = |reason: String| Error::BadFile {
        file: file.to_string(),
        reason,
    };
    let mut r = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(input);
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
    header(&columns)?;
    let mut values = Vec::with_capacity(columns.len());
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
        values.clear();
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
            values.push(x);
        }
        row(&values);
    }
    Ok(columns)
}

/// A recording's scalar channels from `record.csv`.
pub fn read_record(text: &str, file: &str) -> Result<Recording, Error> {
    read_record_from(text.as_bytes(), file, usize::MAX)
}

/// [`read_record`] row by row from `input`, keeping about `budget_bytes` in memory (a long
/// run's record reads back as it was recorded: the rest in a temporary file).
pub fn read_record_from(
    input: impl std::io::Read,
    file: &str,
    budget_bytes: usize,
) -> Result<Recording, Error> {
    let rec = std::cell::RefCell::new(Recording::default());
    read_numeric_rows(
        input,
        file,
        NonFinite::Keep,
        |columns| {
            let mut r = Recording::with_budget(columns.iter().skip(1).cloned(), budget_bytes);
            r.columns = columns.to_vec();
            *rec.borrow_mut() = r;
            Ok(())
        },
        |row| rec.borrow_mut().push_row(row),
    )?;
    Ok(rec.into_inner())
}

/// A matrix stream from `matrices/NAME.csv`.
pub fn read_matrix(name: &str, text: &str, file: &str) -> Result<MatrixStream, Error> {
    read_matrix_from(name, text.as_bytes(), file, usize::MAX)
}

/// [`read_matrix`] snapshot by snapshot from `input`, keeping about `budget_bytes` in memory.
pub fn read_matrix_from(
    name: &str,
    input: impl std::io::Read,
    file: &str,
    budget_bytes: usize,
) -> Result<MatrixStream, Error> {
    let m = std::cell::RefCell::new(MatrixStream::new(name, 0, 0, budget_bytes));
    read_numeric_rows(
        input,
        file,
        NonFinite::Keep,
        |columns| {
            let (rows, cols) = matrix_shape(columns, file)?;
            *m.borrow_mut() = MatrixStream::new(name, rows, cols, budget_bytes);
            Ok(())
        },
        |row| m.borrow_mut().push(row[0], &row[1..]),
    )?;
    Ok(m.into_inner())
}

/// `(rows, cols)` from a matrix file's header `t,r0c0,…,r{R-1}c{C-1}`.
fn matrix_shape(columns: &[String], file: &str) -> Result<(usize, usize), Error> {
    let shape = columns
        .last()
        .and_then(|c| c.strip_prefix('r'))
        .and_then(|rc| rc.split_once('c'))
        .and_then(|(r, c)| Some((r.parse::<usize>().ok()? + 1, c.parse::<usize>().ok()? + 1)));
    match shape {
        Some((r, c)) if r * c + 1 == columns.len() => Ok((r, c)),
        _ => Err(Error::BadFile {
            file: file.into(),
            reason: "matrix columns must be t,r0c0,…,r{R-1}c{C-1}".into(),
        }),
    }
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
