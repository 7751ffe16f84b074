//! The one error type of the `dbc` crate.

use std::path::PathBuf;

/// Everything that can go wrong reading DBC files, decoding and encoding frames, or reading candump logs.
/// Each variant carries the context a user needs: file and line, message id and signal name.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A line of a candump log that does not parse.
    #[error("{file}:{line}: bad candump line: {reason}")]
    CandumpLine {
        /// The log's name as given to the reader (`-` for stdin).
        file: PathBuf,
        /// 1-based line number.
        line: u64,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// Reading or writing failed at the OS level.
    #[error("{file}: {source}")]
    Io {
        /// The file concerned.
        file: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}
