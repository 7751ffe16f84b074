//! `dbc`: decode candump logs through DBC files, encode frames, dump a DBC's layout.
//!
//! The command users reach for instead of `cantools decode` / `cantools encode` / `cantools dump`.

mod decode;
mod dump;
mod encode;
mod json;
mod lines;

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(name = "dbc", version, about = "Decode and encode CAN frames with DBC files (candump -L logs)")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Debug, Subcommand)]
enum Cmd {
    /// Decode a candump -L log to one JSON object per frame (or CSV files per message).
    Decode(decode::Args),
    /// Encode one message from signal=value pairs and print it as a candump -L line.
    Encode(encode::Args),
    /// Print a DBC's messages, signals and bit layout.
    Dump {
        /// The DBC file.
        file: PathBuf,
        /// Only these messages (repeatable).
        #[arg(long = "filter")]
        filter: Vec<String>,
    },
}

/// Loads and merges the DBC files (a later file wins on an id clash).
pub fn load_dbcs(files: &[PathBuf]) -> Result<dbc::Database> {
    let mut db = dbc::Database::default();
    for f in files {
        let one = dbc::load_file(f).with_context(|| format!("loading {}", f.display()))?;
        db.merge(one);
    }
    Ok(db)
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    let r = match cli.cmd {
        Cmd::Decode(a) => decode::run(&a),
        Cmd::Encode(a) => encode::run(&a),
        Cmd::Dump { file, filter } => dump::run(&file, &filter),
    };
    // `dbc decode log | head` closes the pipe early: that is not an error.
    match r {
        Err(e) if e.downcast_ref::<std::io::Error>().is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe) => Ok(()),
        r => r,
    }
}
