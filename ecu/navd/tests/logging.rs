//! `navd run --log-journald`: native journald logging when the journal socket is there, else a note and
//! stderr (a host without systemd, a container, CI).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::process::Command;

#[test]
fn log_journald_falls_back_to_stderr_without_a_journal() {
    let journal = std::path::Path::new("/run/systemd/journal/socket");
    let out = Command::new(env!("CARGO_BIN_EXE_navd"))
        .args(["run", "--log-journald", "--config", "/nonexistent/navd.toml"])
        .output()
        .unwrap();
    assert!(!out.status.success(), "a missing config is a start-up error");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("/nonexistent/navd.toml"), "{err}");
    if journal.exists() {
        eprintln!("SKIPPED: the fallback check (this host has a journal at {}); the error went to stderr: {err}", journal.display());
    } else {
        assert!(err.contains("journald is not reachable"), "{err}");
    }
    // --log-json and --log-journald exclude each other.
    let both = Command::new(env!("CARGO_BIN_EXE_navd")).args(["run", "--log-json", "--log-journald", "--config", "x"]).output().unwrap();
    assert!(!both.status.success() && String::from_utf8_lossy(&both.stderr).contains("cannot be used with"));
}
