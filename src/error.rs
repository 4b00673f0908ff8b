//! One error type for the whole crate: every variant names the file, the field
//! or element, and (where there is one) the fix, so that bad input never panics
//! and never passes silently.

use std::path::PathBuf;

/// Errors raised by brachium. Messages are meant to be read by the person who
/// wrote the offending file.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file involved.
        path: PathBuf,
        /// The underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// An element of an OpenSim `.osim` file is malformed or unsupported.
    #[error("{file}:{line}: <{element}>: {message}")]
    Osim {
        /// The `.osim` file.
        file: String,
        /// 1-based line of the element.
        line: u32,
        /// The element's tag (and name, where it has one).
        element: String,
        /// What is wrong and what to do about it.
        message: String,
    },
    /// A field of a model, trial, protocol or configuration file is invalid.
    #[error("{file}: `{field}`: {message} (fix: {fix})")]
    Invalid {
        /// The file (or "<cli>" for command-line arguments).
        file: String,
        /// The offending field, dotted path style (`mtcs[BRA].tendon_slack_length`).
        field: String,
        /// What is wrong.
        message: String,
        /// How to fix it.
        fix: String,
    },
    /// A file could not be parsed (TOML, JSON, CSV, URDF, VTP, C3D).
    #[error("{file}: {message}")]
    Parse {
        /// The file.
        file: String,
        /// Parser message (includes line and column where the parser gives them).
        message: String,
    },
    /// A numerical procedure failed in a way the input explains.
    #[error("{context}: {message}")]
    Numerical {
        /// Where it happened (model, MTC, trial).
        context: String,
        /// What happened.
        message: String,
    },
    /// An output would overwrite something the user wrote.
    #[error("{path} already exists and was not written by brachium; refusing to overwrite it (fix: choose another output path or pass --force)")]
    WouldOverwrite {
        /// The path that exists.
        path: PathBuf,
    },
}

/// Crate-wide result type.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// Shorthand for [`Error::Invalid`].
    pub fn invalid(file: impl Into<String>, field: impl Into<String>, message: impl Into<String>, fix: impl Into<String>) -> Self {
        Error::Invalid { file: file.into(), field: field.into(), message: message.into(), fix: fix.into() }
    }

    /// Shorthand for [`Error::Io`].
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), source }
    }

    /// The same error with its source `from` (such as `<levels>`) named `to`
    /// instead: the command line names the flag a library argument came from.
    pub fn relabel(self, from: &str, to: &str) -> Self {
        match self {
            Error::Invalid { file, field, message, fix } if file == from => Error::Invalid { file: to.to_string(), field, message, fix },
            other => other,
        }
    }

    /// Shorthand for [`Error::Parse`].
    pub fn parse(file: impl Into<String>, message: impl std::fmt::Display) -> Self {
        Error::Parse { file: file.into(), message: message.to_string() }
    }
}

/// Read a whole file to a string, naming the file on failure.
pub fn read_to_string(path: &std::path::Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| Error::io(path, e))
}
