//! The crate's error type (one `thiserror` enum, with the file/line/column context of the failure).

use std::path::PathBuf;

/// Every failure of the cosim library, with enough context to find the offending input.
#[derive(Debug, thiserror::Error)]
pub enum CosimError {
    /// A file could not be opened, read or written. The OS error is part of the message and not also a
    /// `source()`, so that an error chain (anyhow's `Caused by:`) does not print it twice.
    #[error("{path}: {err}")]
    Io { path: PathBuf, err: std::io::Error },
    /// A CSV file is malformed (missing column, unparsable number, ...).
    #[error("{path}:{line}: {msg}")]
    Csv { path: PathBuf, line: u64, msg: String },
    /// A TOML file is malformed.
    #[error("{path}: {msg}")]
    Toml { path: PathBuf, msg: String },
    /// A drive or a configuration is inconsistent (no IMU, no truth for a benchmark, ...).
    #[error("invalid drive or configuration: {0}")]
    Invalid(String),
    /// An unknown estimator name was requested.
    #[error("unknown estimator `{0}` (known: {1})")]
    UnknownEstimator(String, String),
    /// Plot rendering failed.
    #[error("plot {path}: {msg}")]
    Plot { path: PathBuf, msg: String },
}

impl CosimError {
    /// Wraps an IO error with the path it concerns.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io { path: path.into(), err: source }
    }
}

/// Result alias of the crate.
pub type Result<T> = std::result::Result<T, CosimError>;
