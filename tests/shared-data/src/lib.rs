//! The one place tests find `../shared` (the real drives, the real DBC files and the notes, kept beside
//! the checkout and never committed) and decide what a missing file means.
//!
//! A developer without `../shared` gets a loud `SKIPPED:` line and the test returns early. In CI, where
//! `../shared` is present, `.ci/run` sets `NAVECU_REQUIRE_SHARED=1`, and a file a test would have
//! skipped for is a failure instead: a renamed or moved file must never turn a real-drive test into a
//! silent pass.

use std::path::PathBuf;

/// The environment variable that turns a skip into a failure.
pub const REQUIRE_VAR: &str = "NAVECU_REQUIRE_SHARED";

/// The `shared` folder beside the workspace root (it may not exist).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared")
}

/// Whether a missing file fails the test (`NAVECU_REQUIRE_SHARED=1`) instead of skipping it.
pub fn required() -> bool {
    std::env::var(REQUIRE_VAR).is_ok_and(|v| v == "1")
}

/// `../shared/<rel>` when it exists. Otherwise: a panic naming `what` and the path when
/// [`required`], else a loud `SKIPPED:` line and `None` (the caller returns).
pub fn path(what: &str, rel: &str) -> Option<PathBuf> {
    let p = root().join(rel);
    if p.exists() {
        return Some(p);
    }
    let shown = p.canonicalize().unwrap_or_else(|_| p.clone());
    assert!(
        !required(),
        "{what}: {} not found, and {REQUIRE_VAR}=1 says ../shared must be complete (a renamed or moved file?)",
        shown.display()
    );
    eprintln!("SKIPPED: {what}: {} not found (../shared is absent or incomplete)", shown.display());
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn root_is_beside_the_workspace() {
        let ws = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
        assert!(ws.join("Cargo.toml").exists() && ws.join("tests/shared-data").exists());
        assert_eq!(root().file_name().and_then(|n| n.to_str()), Some("shared"));
    }

    #[test]
    fn a_missing_file_skips_or_fails_by_the_variable() {
        // the variable is only read here, so the test sets nothing and checks the rule it is under
        let r = std::panic::catch_unwind(|| path("this test", "no/such/file-navecu"));
        if required() {
            assert!(r.is_err(), "a missing file must fail under {REQUIRE_VAR}=1");
        } else {
            assert_eq!(r.ok().flatten(), None);
        }
    }
}
