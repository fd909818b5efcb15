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

/// Every error somalab reports.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// A key no parameter registry knows.
    UnknownKey {
        /// Where the key was found (`brain`, `body`, `run` …).
        section: String,
        /// The key as written.
        key: String,
        /// The closest valid key, if any is close.
        suggestion: Option<String>,
    },
    /// A value of the wrong type or outside its bounds.
    BadValue {
        /// Fully qualified key, e.g. `brain.kappa`.
        key: String,
        /// The value as written.
        value: String,
        /// What would be accepted.
        expected: String,
    },
    /// A malformed or inconsistent file.
    BadFile {
        /// Path or name of the file.
        file: String,
        /// What is wrong, and how to fix it.
        reason: String,
    },
    /// Two sizes that must agree do not (a row against its header, a brain against a body).
    Shape {
        /// What was measured.
        what: String,
        /// The size required.
        expected: usize,
        /// The size found.
        found: usize,
    },
    /// Reading or writing a file failed.
    Io {
        /// The path.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The simulation went NaN or exploded.
    Sim(SimFailure),
    /// Anything else, in words.
    Other(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::UnknownKey {
                section,
                key,
                suggestion,
            } => {
                write!(f, "unknown key `{key}` in [{section}]")?;
                match suggestion {
                    Some(s) => write!(f, "; did you mean `{s}`?"),
                    None => write!(f, "; run `somalab params` to list the valid keys"),
                }
            }
            Error::BadValue {
                key,
                value,
                expected,
            } => write!(f, "bad value for `{key}`: {value}; expected {expected}"),
            Error::BadFile { file, reason } => write!(f, "{file}: {reason}"),
            Error::Shape {
                what,
                expected,
                found,
            } => write!(f, "{what}: expected {expected} values, found {found}"),
            Error::Io { path, message } => write!(f, "{path}: {message}"),
            Error::Sim(s) => write!(f, "{s}"),
            Error::Other(s) => write!(f, "{s}"),
        }
    }
}

impl std::error::Error for Error {}

impl Error {
    /// An I/O error at `path`.
    pub fn io(path: &std::path::Path, e: std::io::Error) -> Self {
        Error::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        }
    }

    /// True for errors caused by user input (exit code 2), false for failed runs (exit code 1).
    pub fn is_input_error(&self) -> bool {
        !matches!(self, Error::Sim(_) | Error::Other(_) | Error::Io { .. })
    }
}
