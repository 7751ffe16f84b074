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
    /// A DBC file that does not parse (syntax), with the position the parser stopped at.
    #[error("{file}:{line}:{column}: DBC syntax error: {reason}")]
    DbcSyntax {
        /// The DBC file.
        file: PathBuf,
        /// 1-based line in the original file.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the parser expected.
        reason: String,
    },
    /// A DBC file that parses but defines something the codec cannot represent.
    #[error("{file}:{line}: message {message} (0x{id:X}){}: {reason}", signal.as_ref().map(|s| format!(" signal {s}")).unwrap_or_default())]
    DbcDefinition {
        /// The DBC file.
        file: PathBuf,
        /// 1-based line of the `BO_` or `SG_` concerned (0 when not known).
        line: usize,
        /// Message name.
        message: String,
        /// Message id as in the DBC (without the extended flag).
        id: u32,
        /// Signal name, when a signal is concerned.
        signal: Option<String>,
        /// What is wrong.
        reason: String,
    },
    /// A frame that matches a message but cannot be decoded.
    #[error("decode {message} (0x{id:X}): {reason}")]
    Decode {
        /// Message name.
        message: String,
        /// Frame id.
        id: u32,
        /// What is wrong.
        reason: String,
    },
    /// A value that cannot be encoded.
    #[error("encode {message}.{signal}: {reason}")]
    Encode {
        /// Message name.
        message: String,
        /// Signal name (empty when the message itself is concerned).
        signal: String,
        /// What is wrong.
        reason: String,
    },
    /// A message name (or id) not in the database.
    #[error("unknown message {0}")]
    UnknownMessage(String),
    /// A signal name not in the message.
    #[error("message {message} has no signal {signal}")]
    UnknownSignal {
        /// Message name.
        message: String,
        /// Signal name asked for.
        signal: String,
    },
}
