//! Builds the C test plugins of `tests/plugins` into OpenFX bundles (for tests).
//!
//! The plugins are the project's own test fixtures: an invert filter, a plugin using every
//! parameter type, a view-aware plugin, one with an unresolved symbol, one whose describe fails,
//! and one that misuses the API. The C compiler is the one the `cc` crate finds.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::discovery::ARCH_DIR;

/// The folder holding the test plugins' C sources.
pub fn plugin_sources() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests").join("plugins")
}

/// Compiles `tests/plugins/<source>.c` (with `-D` `defines`) into
/// `<out_dir>/<bundle>.ofx.bundle/Contents/<arch>/<bundle>.ofx` and returns the bundle folder.
/// The library is linked without `-z defs`, so unresolved symbols stay for the loader to find.
pub fn build_plugin(source: &str, bundle: &str, defines: &[&str], out_dir: &Path) -> Result<PathBuf, String> {
    let target = env!("INTERAXIAL_OFX_HOST_TARGET");
    let compiler = cc::Build::new()
        .target(target)
        .host(target)
        .opt_level(1)
        .cargo_metadata(false)
        .cargo_warnings(false)
        .try_get_compiler()
        .map_err(|err| format!("no C compiler: {err}"))?;
    let bundle_dir = out_dir.join(format!("{bundle}.ofx.bundle"));
    let arch_dir = bundle_dir.join("Contents").join(ARCH_DIR);
    std::fs::create_dir_all(&arch_dir).map_err(|err| format!("{}: {err}", arch_dir.display()))?;
    let binary = arch_dir.join(format!("{bundle}.ofx"));
    let source_path = plugin_sources().join(format!("{source}.c"));
    let mut command: Command = compiler.to_command();
    command.args(["-shared", "-fPIC", "-fvisibility=hidden", "-Wall", "-Wextra", "-Werror"]);
    command.args(defines.iter().map(|d| format!("-D{d}")));
    command.arg("-o").arg(&binary).arg(&source_path);
    let output = command.output().map_err(|err| format!("cannot run the C compiler: {err}"))?;
    if !output.status.success() {
        return Err(format!(
            "{} failed to build:\n{}",
            source_path.display(),
            String::from_utf8_lossy(&output.stderr)
        ));
    }
    Ok(bundle_dir)
}
