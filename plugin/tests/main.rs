//! Host-side tests of the plugin library, all in one binary: the project's OpenFX host adapter
//! (`interaxial-ofx-host`, with its test driver) loads the built `cdylib` from a bundle and
//! drives it, action by action or frame by frame.

#[cfg(target_os = "linux")]
mod load_sequence;
#[cfg(target_os = "linux")]
mod stages;
#[cfg(target_os = "linux")]
mod through_host;

use std::path::PathBuf;

/// The built `libinteraxial_ofx.so`. Cargo builds it into `deps/`, beside this test
/// executable, whenever it builds the test (the plugin crate is also an `rlib` for that).
pub fn library_path() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let deps = exe.parent().expect("the test executable's folder");
    deps.join(format!("{}interaxial_ofx{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX))
}

/// A bundle holding the built library, in a temporary folder; returns the folder to scan.
#[cfg(target_os = "linux")]
pub fn bundle() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let arch = dir
        .path()
        .join("Interaxial.ofx.bundle")
        .join("Contents")
        .join(interaxial_ofx_host::discovery::ARCH_DIR);
    std::fs::create_dir_all(&arch).unwrap();
    std::fs::copy(library_path(), arch.join("Interaxial.ofx")).unwrap();
    let root = dir.path().to_path_buf();
    (dir, root)
}

/// Serialises tests: the plugin library keeps the host it was last given, for the process.
pub fn lock() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    LOCK.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}
