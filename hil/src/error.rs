//! The hil library's errors, each with the file, message or interface it is about.

use std::path::PathBuf;

/// What can go wrong in the hil library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A DBC file did not load.
    #[error("DBC {file}: {source}")]
    Dbc {
        /// The file.
        file: PathBuf,
        /// Why.
        source: dbc::Error,
    },
    /// A message the tool needs is not in the DBC.
    #[error("DBC {file}: no message {message}")]
    MissingMessage {
        /// The file.
        file: PathBuf,
        /// The message name.
        message: String,
    },
    /// Encoding a stimulus frame failed.
    #[error("encoding {message}: {source}")]
    Encode {
        /// The message name.
        message: String,
        /// Why.
        source: dbc::Error,
    },
    /// A drive folder's `drive.toml` is missing or wrong.
    #[error("{path}: {msg}")]
    DriveToml {
        /// The file.
        path: PathBuf,
        /// Why.
        msg: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A line of a candump log did not parse.
    #[error(transparent)]
    Candump(#[from] dbc::Error),
}
