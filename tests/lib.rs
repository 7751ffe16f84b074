//! Helpers shared by the end-to-end tests in `tests/tests/`.

use std::path::PathBuf;

/// The `shared` folder beside the checkout (`../shared`), where the real drives and DBC files live.
/// Its data may not be copied into the repository, so tests read it from there.
pub fn shared_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..").join("..").join("shared")
}
