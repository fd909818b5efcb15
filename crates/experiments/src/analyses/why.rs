//! Why a metric has no value: the reasons an analysis writes beside a `null` in `metrics.json`
//! (issue 18, class 3), each stated in the analysis's own terms and keys, so a short or flat
//! run reads as "too little data for this" rather than as a number gone wrong.

use somalab_core::Recording;

/// The time span a window of the recording covers, in seconds (0 for fewer than two rows).
pub fn span(w: &Recording) -> f64 {
    match (w.column("t").as_deref(), w.rows()) {
        (Some(t), n) if n >= 2 => t[n - 1] - t[0],
        _ => 0.0,
    }
}

/// The analysed window held (almost) nothing: fewer than two rows.
pub fn empty_window(w: &Recording, what: &str) -> Option<String> {
    (w.rows() < 2).then(|| {
        format!(
            "{what} holds {} recorded row(s): too little data; run longer or widen the window",
            w.rows()
        )
    })
}

/// A spectrum without a peak in `f_min`–`f_max`.
pub fn no_peak(w: &Recording, f_min: f64, f_max: f64) -> String {
    let s = span(w);
    if f_min > 0.0 && s < 1.0 / f_min {
        format!(
            "{s:.2} s of data is shorter than one period of the lowest frequency searched \
             (1/f_min = {:.2} s): run longer or raise f_min",
            1.0 / f_min
        )
    } else {
        format!(
            "no spectral peak between {f_min} and {f_max} Hz in {s:.2} s of data: the channels \
             are constant there"
        )
    }
}

/// The force–motor lag search (windows of `window` s, lags within ±`max_lag` s) found nothing.
pub fn no_lag(w: &Recording, window: f64, max_lag: f64) -> String {
    let s = span(w);
    let needs = window + 2.0 * max_lag;
    if s < needs {
        format!(
            "the lag search needs {needs:.2} s of data (window {window} s plus lags of ±{max_lag} s); \
             the analysed window holds {s:.2} s: run longer or shorten analysis.lag.window"
        )
    } else {
        "the force and motor channels are constant in every window: no correlation to search".into()
    }
}

/// Fewer than two Ĉ snapshots a second or more apart.
pub fn no_delta_c(snapshots: usize, s: f64) -> String {
    format!(
        "‖Ĉ(t) − Ĉ(t − 1 s)‖ needs Ĉ snapshots at least 1 s apart; the analysed window holds \
         {snapshots} over {s:.2} s: run longer or lower record.matrix_every"
    )
}

/// No data in the window `from`–`to` (seconds) of a run that ends at `end`.
pub fn no_data_between(from: f64, to: f64, end: f64) -> String {
    if from >= end {
        format!("the window {from:.1}–{to:.1} s starts after the run's end ({end:.2} s)")
    } else {
        format!("the run records fewer than two rows between {from:.1} and {to:.1} s")
    }
}
