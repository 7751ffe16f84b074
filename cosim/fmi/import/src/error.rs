//! The importer's error type: every variant names the FMU file, and the variable or function concerned.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum FmiError {
    #[error("{path}: FMU file not found")]
    MissingFile { path: PathBuf },
    #[error("{path}: not a valid FMU: {reason}")]
    Corrupt { path: PathBuf, reason: String },
    #[error("{path}: no binary for this platform: archive entry `{entry}` is absent")]
    MissingBinary { path: PathBuf, entry: String },
    #[error("{path}: cannot load `{entry}`: {reason}")]
    Library { path: PathBuf, entry: String, reason: String },
    #[error("{path}: binary lacks the FMI function `{symbol}`")]
    MissingSymbol { path: PathBuf, symbol: String },
    #[error("{path}: no variable named `{name}` in modelDescription.xml")]
    MissingVariable { path: PathBuf, name: String },
    #[error("{path}: variable `{name}` is {found}, expected {expected}")]
    WrongType { path: PathBuf, name: String, found: String, expected: &'static str },
    #[error("{path}: {function} returned {status} at t = {t_s} s{}{}", var_suffix(.variables), msg_suffix(.messages))]
    Status {
        path: PathBuf,
        function: &'static str,
        status: &'static str,
        t_s: f64,
        variables: Vec<String>,
        messages: Vec<String>,
    },
    #[error("{path}: fmi2Instantiate returned NULL{}", msg_suffix(.messages))]
    Instantiate { path: PathBuf, messages: Vec<String> },
    #[error("{path}: {reason}")]
    Io { path: PathBuf, reason: String },
    #[error("config {path}: {reason}")]
    Config { path: PathBuf, reason: String },
}

fn var_suffix(v: &[String]) -> String {
    if v.is_empty() { String::new() } else { format!(" (variables: {})", v.join(", ")) }
}
fn msg_suffix(m: &[String]) -> String {
    if m.is_empty() { String::new() } else { format!("; FMU log: {}", m.join(" | ")) }
}

pub type Result<T> = std::result::Result<T, FmiError>;
