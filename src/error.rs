//! The library's one error type. The binary maps [`Error::Input`] to exit
//! code 2 (the user can fix it) and everything else to exit code 1.

use std::path::PathBuf;

/// Every error the library returns.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad user input: a config or scenario file, a built-in name, a
    /// `--set key=value` override. `origin` names the file or the flag and,
    /// where there is one, the key or line; `message` says what was expected.
    #[error("{origin}: {message}")]
    Input { origin: String, message: String },

    /// A matrix game the LP layer refuses (NaN/inf entries, empty matrix) or
    /// could not solve. `solver` is the backend's recorded name.
    #[error("matrix-game LP ({solver}): {message}")]
    Lp {
        solver: &'static str,
        message: String,
    },

    /// A neural-network or model operation failed (shape mismatch, a saved
    /// model that does not match, an unreadable model file).
    #[error("{what}: {message}")]
    Model { what: String, message: String },

    /// A results table that cannot be read back (not Parquet, another
    /// schema) or built.
    #[error("results table {}: {message}", path.display())]
    Table { path: PathBuf, message: String },

    /// A figure that could not be drawn (font, backend).
    #[error("figure {name}: {message}")]
    Figure { name: String, message: String },

    /// An internal fault: a learner asked about a state outside its game, a
    /// worker pool that could not start, runs of a sweep that failed.
    #[error("{what}: {message}")]
    Internal { what: String, message: String },

    /// A solve stopped by its caller ([`crate::referee::cancel`]).
    #[error("cancelled")]
    Cancelled,

    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

impl Error {
    /// An input error about `origin` (a file, a flag, a key).
    pub fn input(origin: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Input {
            origin: origin.into(),
            message: message.into(),
        }
    }

    /// True for errors the user caused and can fix by changing the input.
    pub fn is_input(&self) -> bool {
        matches!(self, Error::Input { .. })
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
