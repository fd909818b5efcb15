//! Errors shared by every layer. Library code reports, it never panics on user input.

use std::fmt;

/// A simulation that went non-finite or left its physical range.
#[derive(Debug, Clone, PartialEq)]
pub struct SimFailure {
    /// Simulated time of the failure in seconds.
    pub time: f64,
    /// The channel or state variable that failed.
    pub channel: String,
    /// The offending value.
    pub value: f64,
    /// A sentence a user can act on.
    pub reason: String,
}

impl fmt::Display for SimFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "simulation failed at t = {:.3} s: channel `{}` = {} ({})",
            self.time, self.channel, self.value, self.reason
        )
    }
}

/// Every error somalab reports, one enum for every layer so that a front-end (the command
/// line, Python, a viewer, the robot bridge) matches one type. Messages speak of scenario keys
/// (`brain.kappa`), never of a particular front-end's commands.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A key no parameter registry knows.
    #[error("unknown key `{key}` in [{section}]{}", suggestion.as_ref().map(|s| format!("; did you mean `{s}`?")).unwrap_or_default())]
    UnknownKey {
        /// Where the key was found (`brain`, `body`, `run` …).
        section: String,
        /// The key as written.
        key: String,
        /// The closest valid key, if any is close.
        suggestion: Option<String>,
    },
    /// A value of the wrong type or outside its bounds.
    #[error("bad value for `{key}`: {value}; expected {expected}")]
    BadValue {
        /// Fully qualified key, e.g. `brain.kappa`.
        key: String,
        /// The value as written.
        value: String,
        /// What would be accepted.
        expected: String,
    },
    /// A malformed or inconsistent file.
    #[error("{file}: {reason}")]
    BadFile {
        /// Path or name of the file.
        file: String,
        /// What is wrong, and how to fix it.
        reason: String,
    },
    /// Two sizes that must agree do not (a row against its header, a brain against a body).
    #[error("{what}: expected {expected} values, found {found}")]
    Shape {
        /// What was measured.
        what: String,
        /// The size required.
        expected: usize,
        /// The size found.
        found: usize,
    },
    /// What an analysis, figure or brain needs is not there (a channel, an inspectable, an
    /// event, an object on the body).
    #[error("{needed_by} needs {what}; {fix}")]
    Missing {
        /// Who needs it, e.g. `analysis \`eigen\``.
        needed_by: String,
        /// What is missing, e.g. `the recorded C_hat`.
        what: String,
        /// How to provide it, in scenario keys.
        fix: String,
    },
    /// A body or brain cannot do what was asked (a push on a part it lacks, a parameter that
    /// cannot change during a run).
    #[error("{what}: {reason}")]
    Unsupported {
        /// What was asked.
        what: String,
        /// Why not, and what can be done instead.
        reason: String,
    },
    /// A numerical procedure failed or diverged (a fit, a closed loop, a solver).
    #[error("{what}: {reason}")]
    Numerical {
        /// The procedure.
        what: String,
        /// What went wrong, and the key that helps.
        reason: String,
    },
    /// A figure could not be drawn.
    #[error("figure {name}: {message}")]
    Figure {
        /// The figure's name.
        name: String,
        /// What failed.
        message: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// An input whose sizes imply more memory, work or output than the documented bounds
    /// ([`crate::limits`]).
    #[error("{what} needs {need}, past the bound of {bound}; {fix}")]
    TooLarge {
        /// What would be allocated or done.
        what: String,
        /// The keys that set its size.
        keys: String,
        /// The need, with its unit.
        need: String,
        /// The bound in force, with its unit.
        bound: String,
        /// How to proceed.
        fix: String,
    },
    /// The simulation went NaN or exploded.
    #[error("{0}")]
    Sim(SimFailure),
    /// An internal invariant broke: a bug to report, not an input to fix.
    #[error("{0}")]
    Other(String),
}

impl Error {
    /// An I/O error at `path`.
    pub fn io(path: &std::path::Path, e: std::io::Error) -> Self {
        Error::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        }
    }

    /// `Missing` with its three parts.
    pub fn missing(
        needed_by: impl Into<String>,
        what: impl Into<String>,
        fix: impl Into<String>,
    ) -> Self {
        Error::Missing {
            needed_by: needed_by.into(),
            what: what.into(),
            fix: fix.into(),
        }
    }

    /// True for errors caused by user input (exit code 2), false for failed runs (exit code 1).
    pub fn is_input_error(&self) -> bool {
        !matches!(
            self,
            Error::Sim(_)
                | Error::Other(_)
                | Error::Io { .. }
                | Error::Numerical { .. }
                | Error::Figure { .. }
        )
    }
}
