//! Analyses of a brain's recorded inspectables: `stream` (the mean of a scalar stream early
//! and late in the run) and `tracking` (how closely the commands follow a recorded target).

use somalab_core::{Error, Metrics, Recording};

use crate::config::Section;

fn stream<'a>(
    rec: &'a Recording,
    name: &str,
    kind: &str,
) -> Result<&'a somalab_core::record::MatrixStream, Error> {
    rec.matrix(name).ok_or_else(|| Error::BadValue {
        key: format!("analysis.{kind}.stream"),
        value: format!("\"{name}\""),
        expected: format!(
            "an inspectable the run records over time (add it to [record] matrices); recorded: {}",
            rec.matrices
                .iter()
                .map(|m| m.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    })
}

fn finite_mean(v: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v.filter(|x| x.is_finite()) {
        s += x;
        n += 1;
    }
    if n == 0 {
        f64::NAN
    } else {
        s / n as f64
    }
}

/// `NAME.early` and `NAME.late`: the mean of the scalar stream `stream` over the first and the
/// last `last` seconds (non-finite samples, e.g. before a first trial ends, left out).
pub fn means(rec: &Recording, sec: &Section, last: f64, m: &mut Metrics) -> Result<(), Error> {
    let key = sec.word("stream", "");
    let s = stream(rec, &key, "stream")?;
    if s.rows * s.cols != 1 {
        return Err(Error::BadValue {
            key: "analysis.stream.stream".into(),
            value: format!("\"{key}\""),
            expected: format!("a scalar inspectable; `{key}` is {}×{}", s.rows, s.cols),
        });
    }
    let name = sec.word("name", &key);
    let (t0, t1) = (
        s.times.first().copied().unwrap_or(0.0),
        s.times.last().copied().unwrap_or(0.0),
    );
    let pick = |from: f64, to: f64| {
        finite_mean(
            s.times
                .iter()
                .enumerate()
                .filter(|(_, t)| **t >= from && **t <= to)
                .map(|(k, _)| s.data.get(k)),
        )
    };
    m.add(
        &format!("{name}.early"),
        pick(t0, t0 + last),
        "",
        &format!("mean of the brain's `{key}` over the first {last} s of the recording"),
    );
    m.add(
        &format!("{name}.late"),
        pick(t1 - last, t1),
        "",
        &format!("mean of the brain's `{key}` over the last {last} s"),
    );
    let why = format!(
        "the brain's `{key}` has no finite sample in the window ({} recorded over {:.2} s; a \
         stream such as a trial's error has none before the first trial ends): run longer",
        s.len(),
        t1 - t0
    );
    m.explain(&format!("{name}.early"), &why);
    m.explain(&format!("{name}.late"), &why);
    Ok(())
}

/// `NAME.nrmse`: `√(Σ (y_i − y*_i)²) / √(Σ y*_i²)` over the window, with `y` the channels of
/// prefix `channels` (default `y`) and `y*` the vector stream `stream` (default `target`) at the
/// same times.
pub fn tracking(w: &Recording, sec: &Section, last: f64, m: &mut Metrics) -> Result<(), Error> {
    let key = sec.word("stream", "target");
    let s = stream(w, &key, "tracking")?;
    let prefix = sec.word("channels", "y");
    let cols: Vec<usize> = w
        .indexed_columns(&prefix)
        .iter()
        .filter_map(|c| w.column_index(c))
        .collect();
    if cols.len() != s.rows * s.cols || cols.is_empty() {
        return Err(Error::BadValue {
            key: "analysis.tracking.channels".into(),
            value: format!("\"{prefix}\""),
            expected: format!(
                "a channel prefix with as many channels as `{key}` has values ({}); found {}",
                s.rows * s.cols,
                cols.len()
            ),
        });
    }
    let (mut err, mut norm) = (0.0, 0.0);
    let mut k = 0;
    w.for_rows(0, w.rows(), |_, row| {
        while k < s.len() && s.times[k] < row[0] - 1e-9 {
            k += 1;
        }
        if k < s.len() && (s.times[k] - row[0]).abs() < 1e-9 {
            let snapshot = s.at(k);
            for (j, &c) in cols.iter().enumerate() {
                let target = snapshot[j];
                err += (row[c] - target).powi(2);
                norm += target * target;
            }
        }
    });
    let name = sec.word("name", "tracking");
    m.add(
        &format!("{name}.nrmse"),
        if norm > 0.0 { (err / norm).sqrt() } else { f64::NAN },
        "1",
        &format!("√Σ(y − y*)² / √Σy*² of the `{prefix}` channels against the brain's `{key}` over the last {last} s"),
    );
    m.explain(
        &format!("{name}.nrmse"),
        &format!("the brain's `{key}` is zero (or not recorded) at every row of the window: no scale to compare with"),
    );
    Ok(())
}
