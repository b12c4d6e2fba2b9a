//! Helpers shared by the end-to-end tests.

use std::path::PathBuf;

/// The shared real-data folder (`../shared/data` beside the workspace), or
/// `INTERAXIAL_SHARED_DATA` when set. Panics with a clear message when it is missing:
/// the real-data tests are part of the suite, not optional.
#[allow(dead_code)]
pub fn shared_data() -> PathBuf {
    let dir = std::env::var_os("INTERAXIAL_SHARED_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data"));
    assert!(dir.is_dir(), "shared test data not found at {} (set INTERAXIAL_SHARED_DATA)", dir.display());
    dir
}
