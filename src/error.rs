//! Any error `decant` reports, and its exit code. Each layer keeps its own errors (bad input is
//! [`InputError`], tables' [`TableError`], recordings' [`LogError`]); they convert into [`Error`]
//! here, above them all.

use crate::input::InputError;
use crate::logging::LogError;
use crate::tables::TableError;

/// Any error `decant` reports.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input (exit code 2).
    #[error("{0}")]
    Input(#[from] InputError),
    /// A table that could not be built (exit code 1; bad steps on the command line are
    /// refused as [`Error::Input`] before).
    #[error("{0}")]
    Table(#[from] TableError),
    /// A recording that could not be written or read (exit code 1).
    #[error("{0}")]
    Log(LogError),
    /// Anything else (exit code 1).
    #[error("{0}")]
    Other(String),
}

impl Error {
    /// The process exit code for this error: 2 for bad input, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Input(_) => 2,
            Error::Table(_) | Error::Log(_) | Error::Other(_) => 1,
        }
    }
}

impl From<LogError> for Error {
    /// A recording's bad input stays bad input (exit code 2).
    fn from(e: LogError) -> Self {
        match e {
            LogError::Input(e) => Error::Input(e),
            e => Error::Log(e),
        }
    }
}
