//! The resource model (README.md, "Reliability"): the memory and the work a scenario, a hello,
//! a sweep or a render implies are computed from its sizes before anything is allocated, and
//! refused past documented bounds with an error naming the keys, the need and the bound.
//!
//! The bounds keep every accepted input within a few minutes per simulated minute on a small
//! machine. A user raises them explicitly (`--allow-large` on the command line,
//! [`set_allow_large`] from a library): each bound is then [`LARGE_FACTOR`] times higher.

use std::sync::atomic::{AtomicBool, Ordering};

use crate::Error;

/// The slowest control rate, Hz (`run.control_hz`, a robot's hello).
pub const CONTROL_HZ_MIN: f64 = 1.0;
/// The fastest control rate, Hz (`run.control_hz`, a robot's hello).
pub const CONTROL_HZ_MAX: f64 = 1e4;
/// Bytes that one run's buffers (a brain's histories and matrices, a body's state) may take.
pub const MEMORY_BYTES: f64 = 2.0 * GIB;
/// Bytes one run may write (recorded matrices, snapshots), estimated from their sizes.
pub const OUTPUT_BYTES: f64 = 2.0 * GIB;
/// Multiply-adds of the brain per simulated minute (ticks per minute × its work per tick, and
/// the analyses' eigen-decompositions): about 20 s of one core at DEP's measured tick cost
/// (0.22 ns per matrix entry, docs/performance.md), a few minutes for slower rules.
pub const WORK_PER_SIM_MINUTE: f64 = 1e11;
/// Points one sweep may expand to.
pub const SWEEP_POINTS: f64 = 100_000.0;
/// Frames one video may have.
pub const RENDER_FRAMES: f64 = 100_000.0;
/// Pixels over all frames of one video (width × height × frames): 30 s of 1080p at 30 fps is
/// 1.9e9.
pub const RENDER_PIXELS: f64 = 2e10;
/// Bytes of a scenario or sweep file read as text.
pub const FILE_BYTES: u64 = 16 << 20;
/// How much `--allow-large` raises every bound.
pub const LARGE_FACTOR: f64 = 64.0;

const GIB: f64 = (1u64 << 30) as f64;

static ALLOW_LARGE: AtomicBool = AtomicBool::new(false);

/// Raises (or lowers again) every bound of this process by [`LARGE_FACTOR`].
pub fn set_allow_large(on: bool) {
    ALLOW_LARGE.store(on, Ordering::SeqCst);
}

/// Whether the bounds are raised.
pub fn allow_large() -> bool {
    ALLOW_LARGE.load(Ordering::SeqCst)
}

/// What is measured, for messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Measure {
    /// Bytes of memory.
    Memory,
    /// Bytes written.
    Output,
    /// Multiply-adds per simulated minute.
    Work,
    /// A count (points, frames, pixels).
    Count,
}

fn amount(m: Measure, v: f64) -> String {
    match m {
        Measure::Memory | Measure::Output => {
            if v >= GIB {
                format!("{:.3} GiB", v / GIB)
            } else {
                format!("{:.1} MiB", v / (1u64 << 20) as f64)
            }
        }
        Measure::Work => format!("{v:.3e} multiply-adds per simulated minute"),
        Measure::Count => {
            if v < 1e7 {
                format!("{v:.0}")
            } else {
                format!("{v:.3e}")
            }
        }
    }
}

/// The bound in force for a base bound.
pub fn bound(base: f64) -> f64 {
    if allow_large() {
        base * LARGE_FACTOR
    } else {
        base
    }
}

/// Refuses `need` (of `measure`, for `what`, set by `keys`) past `base` (raised under
/// `--allow-large`); a need that is not finite is refused too.
pub fn check(what: &str, keys: &str, measure: Measure, need: f64, base: f64) -> Result<(), Error> {
    let limit = bound(base);
    if need.is_finite() && need <= limit {
        return Ok(());
    }
    let need_text = if need.is_finite() {
        amount(measure, need)
    } else {
        "more than can be counted".into()
    };
    let fix = if allow_large() {
        format!("lower {keys}: the raised bound ({LARGE_FACTOR}× the default) is the last one")
    } else {
        format!(
            "lower {keys}, or raise every bound {LARGE_FACTOR}× explicitly (`--allow-large`; \
             `somalab.allow_large()` in Python), which lets it take what it needs"
        )
    };
    Err(Error::TooLarge {
        what: what.into(),
        keys: keys.into(),
        need: need_text,
        bound: amount(measure, limit),
        fix,
    })
}

/// Bytes one recorded value takes as CSV text (a round-trip f64 and its comma), for the
/// output estimate.
pub const CSV_BYTES_PER_VALUE: f64 = 24.0;

/// Checks a closed loop's work and output before it runs ([`WORK_PER_SIM_MINUTE`],
/// [`OUTPUT_BYTES`]): `duration` s at `control_hz` ticks per second of `brain`, with `channels`
/// scalar channels recorded as `record` says; `spectra` when an analysis decomposes every
/// recorded Ĉ (about 25 n³ multiply-adds each, n its rows).
pub fn check_loop(
    duration: f64,
    control_hz: f64,
    brain: &dyn crate::Brain,
    channels: usize,
    record: &crate::experiment::RecordSpec,
    spectra: bool,
) -> Result<(), Error> {
    let ticks = (duration * control_hz).round().max(1.0);
    let minutes = (duration / 60.0).max(1.0 / 60.0);
    let snapshots = (ticks / record.matrix_every.max(1) as f64).floor() + 1.0;
    let mut matrix_values = 0.0;
    let mut decompose = 0.0;
    for name in &record.matrices {
        if let Some(i) = brain.inspect(name) {
            let (r, c) = i.shape();
            matrix_values += (r * c) as f64 * snapshots;
            if spectra && name == "C_hat" {
                decompose = snapshots * 25.0 * (r as f64).powi(3);
            }
        }
    }
    let work = ticks * brain.work_per_tick(ticks) + decompose;
    check(
        "the closed loop (the brain's ticks and the spectra of the recorded Ĉ)",
        "run.control_hz, the number of the body's sensors and motors, the brain's window (brain.tau in DEP-RL mode), or record.matrix_every (the eigen analyses decompose every recorded Ĉ)",
        Measure::Work,
        work / minutes,
        WORK_PER_SIM_MINUTE,
    )?;
    let rows = (ticks / record.decimate.max(1) as f64).floor() + 1.0;
    let bytes = CSV_BYTES_PER_VALUE * (rows * (channels as f64 + 1.0) + matrix_values);
    check(
        "the run's recording (record.csv and matrices/)",
        "run.duration, record.decimate, record.matrices and record.matrix_every",
        Measure::Output,
        bytes,
        OUTPUT_BYTES,
    )
}

/// Reads a text file of at most `max` bytes (a scenario, a sweep file: [`FILE_BYTES`]) without
/// reading more: `/dev/zero` or a huge file is refused after `max + 1` bytes, naming the bound.
pub fn read_text(path: &std::path::Path, max: u64) -> Result<String, Error> {
    use std::io::Read;
    let bad = |reason: String| Error::BadFile {
        file: path.display().to_string(),
        reason,
    };
    let f = std::fs::File::open(path).map_err(|e| bad(format!("cannot read it ({e})")))?;
    let mut bytes = Vec::new();
    f.take(max + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| bad(format!("cannot read it ({e})")))?;
    if bytes.len() as u64 > max {
        return Err(bad(format!(
            "longer than {} MiB, the most a text input may hold; is it the file you meant?",
            max >> 20
        )));
    }
    String::from_utf8(bytes).map_err(|_| bad("it is not UTF-8 text".into()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_need_past_the_bound_or_not_finite_is_refused_naming_the_keys() {
        assert!(check("x", "brain.tau", Measure::Memory, 1e6, MEMORY_BYTES).is_ok());
        let e = check(
            "DEP's history",
            "brain.tau",
            Measure::Memory,
            1e12,
            MEMORY_BYTES,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("brain.tau") && e.contains("2.000 GiB"), "{e}");
        assert!(check("x", "k", Measure::Count, f64::NAN, 10.0).is_err());
        assert!(check("x", "k", Measure::Count, f64::INFINITY, 10.0).is_err());
    }

    #[test]
    fn an_endless_file_is_refused_after_its_bound() {
        let e = read_text(std::path::Path::new("/dev/zero"), 1 << 20).unwrap_err();
        assert!(e.to_string().contains("longer than 1 MiB"), "{e}");
    }
}
