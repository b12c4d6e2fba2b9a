//! `interaxial ofx bundle`: lays out the OpenFX plugin bundle that hosts load.
//!
//! ```text
//! DIR/Interaxial.ofx.bundle/Contents/Info.plist
//! DIR/Interaxial.ofx.bundle/Contents/Linux-x86-64/Interaxial.ofx   (the interaxial-ofx cdylib)
//! ```
//!
//! The library is `--library`, else the one `cargo build --release -p interaxial-ofx` builds in
//! the source tree this program was built from (when that tree is still there), else a
//! `libinteraxial_ofx.so` beside this executable (as `cargo build --release` leaves it in
//! `target/release`). Its symbols are stripped in the bundle (`strip`, when installed; a tenth of
//! the size), unless `--no-strip`. The bundle appears complete or not at all: it is assembled
//! beside its destination and renamed into place.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};

use anyhow::{Context, bail};
use clap::{Args, Subcommand};

/// The bundle's name; the binary inside must carry the same name (OpenFX packaging rules).
const BUNDLE_NAME: &str = "Interaxial";

/// OpenFX plugin packaging.
#[derive(Debug, Subcommand)]
pub enum OfxCommand {
    /// Build (or take) the plugin library and lay out `Interaxial.ofx.bundle` in a folder.
    Bundle(BundleArgs),
    /// List the OpenFX plugins found (OFX_PLUGIN_PATH, then /usr/OFX/Plugins) as graph nodes.
    List(super::ofx_list::ListArgs),
}

/// Arguments of `interaxial ofx bundle`.
#[derive(Debug, Args)]
pub struct BundleArgs {
    /// Folder to create the bundle in (e.g. a folder on OFX_PLUGIN_PATH, or /usr/OFX/Plugins).
    #[arg(long)]
    out: PathBuf,
    /// An already built plugin library (`libinteraxial_ofx.so`) instead of building one.
    #[arg(long)]
    library: Option<PathBuf>,
    /// Bundle the library as it is, with its symbols (by default they are stripped).
    #[arg(long)]
    no_strip: bool,
}

/// Runs `interaxial ofx …`.
pub fn run(command: OfxCommand) -> anyhow::Result<ExitCode> {
    match command {
        OfxCommand::List(args) => super::ofx_list::list(args),
        OfxCommand::Bundle(args) => {
            let library = match args.library {
                Some(path) => path,
                None => find_library()?,
            };
            let bundle = write_bundle(&library, &args.out, !args.no_strip)?;
            println!("{}", bundle.display());
            eprintln!(
                "installed: hosts find it when {} is on OFX_PLUGIN_PATH, or when the bundle is in /usr/OFX/Plugins",
                args.out.display()
            );
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// The OpenFX architecture folder of this build (`Linux-x86-64`, …).
fn architecture_folder() -> anyhow::Result<&'static str> {
    Ok(match (std::env::consts::OS, std::env::consts::ARCH) {
        ("linux", "x86_64") => "Linux-x86-64",
        ("linux", "x86") => "Linux-x86",
        ("linux", "aarch64") => "Linux-aarch64",
        ("windows", "x86_64") => "Win64",
        ("macos", _) => "MacOS",
        (os, arch) => bail!("no OpenFX bundle folder is defined for {os}/{arch}"),
    })
}

/// The plugin library without `--library`: built from the source tree this program was built
/// from, when it is still there, else the one beside this executable.
fn find_library() -> anyhow::Result<PathBuf> {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml");
    if manifest.is_file() {
        return build_library(&manifest);
    }
    let file_name = library_file_name();
    let beside = std::env::current_exe().ok().and_then(|exe| Some(exe.parent()?.join(&file_name)));
    match beside {
        Some(library) if library.is_file() => Ok(library),
        _ => bail!(
            "no plugin library: the source tree this program was built from ({}) is gone and there \
             is no {file_name} beside it; in a checkout of Interaxial run \
             `cargo build --release -p interaxial-ofx` (it needs a C compiler) and pass \
             `--library target/release/{file_name}`",
            manifest.parent().unwrap_or(&manifest).display()
        ),
    }
}

/// The file name of the plugin library on this platform (`libinteraxial_ofx.so`, …).
fn library_file_name() -> String {
    use std::env::consts::{DLL_PREFIX, DLL_SUFFIX};
    format!("{DLL_PREFIX}interaxial_ofx{DLL_SUFFIX}")
}

/// Builds the release plugin library with cargo and returns its path (from cargo's own
/// artifact report, so any target folder works).
fn build_library(manifest: &Path) -> anyhow::Result<PathBuf> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    eprintln!("building the plugin: cargo build --release -p interaxial-ofx");
    let output = Command::new(&cargo)
        .args(["build", "--release", "-p", "interaxial-ofx", "--message-format=json-render-diagnostics"])
        .arg("--manifest-path")
        .arg(manifest)
        .stderr(Stdio::inherit())
        .output()
        .with_context(|| format!("could not run {}", Path::new(&cargo).display()))?;
    if !output.status.success() {
        bail!("cargo build --release -p interaxial-ofx failed ({})", output.status);
    }
    cdylib_from_cargo_messages(&String::from_utf8_lossy(&output.stdout))
        .context("cargo reported no cdylib for interaxial-ofx")
}

/// The cdylib file of `interaxial-ofx` in cargo's JSON messages.
fn cdylib_from_cargo_messages(messages: &str) -> Option<PathBuf> {
    messages.lines().filter_map(|line| serde_json::from_str::<serde_json::Value>(line).ok()).find_map(
        |message| {
            let target = message.get("target")?;
            let is_plugin = target.get("name")?.as_str()? == "interaxial_ofx"
                && target.get("kind")?.as_array()?.iter().any(|kind| kind == "cdylib");
            if message.get("reason")?.as_str()? != "compiler-artifact" || !is_plugin {
                return None;
            }
            let suffix = std::env::consts::DLL_SUFFIX;
            message
                .get("filenames")?
                .as_array()?
                .iter()
                .filter_map(|name| name.as_str())
                .find(|name| name.ends_with(suffix))
                .map(PathBuf::from)
        },
    )
}

/// Checks that `library` looks like a shared library of this platform.
fn check_library(library: &Path) -> anyhow::Result<()> {
    let bytes =
        fs::read(library).with_context(|| format!("cannot read plugin library {}", library.display()))?;
    let magic: &[u8] = match std::env::consts::OS {
        "linux" => b"\x7fELF",
        "windows" => b"MZ",
        _ => b"",
    };
    if !bytes.starts_with(magic) || bytes.len() < 64 {
        bail!("{} is not a shared library (expected a {} file)", library.display(), std::env::consts::OS);
    }
    Ok(())
}

/// The bundle's `Info.plist`.
fn info_plist() -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<!DOCTYPE plist PUBLIC "-//Apple//DTD PLIST 1.0//EN" "http://www.apple.com/DTDs/PropertyList-1.0.dtd">
<plist version="1.0">
<dict>
    <key>CFBundleDevelopmentRegion</key>
    <string>English</string>
    <key>CFBundleExecutable</key>
    <string>{BUNDLE_NAME}.ofx</string>
    <key>CFBundleIdentifier</key>
    <string>org.interaxial.ofx</string>
    <key>CFBundleInfoDictionaryVersion</key>
    <string>6.0</string>
    <key>CFBundleName</key>
    <string>{BUNDLE_NAME}</string>
    <key>CFBundlePackageType</key>
    <string>BNDL</string>
    <key>CFBundleShortVersionString</key>
    <string>{version}</string>
    <key>CFBundleVersion</key>
    <string>{version}</string>
</dict>
</plist>
"#,
        version = env!("CARGO_PKG_VERSION")
    )
}

/// Copies `library` to `binary`, without its symbols when `strip` is set and a `strip` tool is
/// installed (the dynamic symbols hosts look up stay).
fn copy_library(library: &Path, binary: &Path, strip: bool) -> anyhow::Result<()> {
    let copy = || {
        fs::copy(library, binary)
            .with_context(|| format!("cannot copy {} to {}", library.display(), binary.display()))
    };
    let strip_args: Option<&[&str]> = match std::env::consts::OS {
        "windows" => None,
        "macos" => Some(&["-x"]),
        _ => Some(&["--strip-unneeded"]),
    };
    let Some(strip_args) = strip_args.filter(|_| strip) else { return copy().map(drop) };
    let output = Command::new("strip").args(strip_args).arg("-o").arg(binary).arg(library).output();
    match output {
        Ok(output) if output.status.success() => Ok(()),
        Ok(output) => bail!(
            "strip {}: {} ({}); --no-strip bundles it as it is",
            library.display(),
            String::from_utf8_lossy(&output.stderr).trim(),
            output.status
        ),
        Err(err) if err.kind() == std::io::ErrorKind::NotFound => {
            eprintln!("no `strip` installed: the library is bundled with its symbols");
            copy().map(drop)
        }
        Err(err) => Err(err).context("cannot run strip"),
    }
}

/// Writes `out/Interaxial.ofx.bundle` from `library` (stripped when `strip` is set), replacing
/// an older bundle only once the new one is complete. Returns the bundle's path.
fn write_bundle(library: &Path, out: &Path, strip: bool) -> anyhow::Result<PathBuf> {
    check_library(library)?;
    let arch = architecture_folder()?;
    fs::create_dir_all(out).with_context(|| format!("cannot create output folder {}", out.display()))?;
    let bundle = out.join(format!("{BUNDLE_NAME}.ofx.bundle"));
    let staging = out.join(format!(".{BUNDLE_NAME}.ofx.bundle.partial-{}", std::process::id()));
    let result = (|| -> anyhow::Result<()> {
        let binary_dir = staging.join("Contents").join(arch);
        fs::create_dir_all(&binary_dir).with_context(|| format!("cannot create {}", binary_dir.display()))?;
        let binary = binary_dir.join(format!("{BUNDLE_NAME}.ofx"));
        copy_library(library, &binary, strip)?;
        let plist = staging.join("Contents").join("Info.plist");
        fs::write(&plist, info_plist()).with_context(|| format!("cannot write {}", plist.display()))?;
        replace_dir(&staging, &bundle)
    })();
    if result.is_err() {
        let _ = fs::remove_dir_all(&staging);
    }
    result?;
    Ok(bundle)
}

/// Moves the finished `staging` folder to `target`, replacing an existing `target`.
fn replace_dir(staging: &Path, target: &Path) -> anyhow::Result<()> {
    if target.exists() {
        let old = target.with_extension(format!("bundle.old-{}", std::process::id()));
        fs::rename(target, &old)
            .with_context(|| format!("cannot move the old bundle {} aside", target.display()))?;
        fs::rename(staging, target)
            .with_context(|| format!("cannot move the new bundle to {}", target.display()))?;
        fs::remove_dir_all(&old)
            .with_context(|| format!("cannot remove the old bundle {}", old.display()))?;
    } else {
        fs::rename(staging, target)
            .with_context(|| format!("cannot move the new bundle to {}", target.display()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_cdylib_in_cargo_messages() {
        let messages = concat!(
            r#"{"reason":"compiler-artifact","target":{"name":"interaxial_core","kind":["lib"]},"filenames":["/t/libinteraxial_core.rlib"]}"#,
            "\n",
            r#"{"reason":"compiler-artifact","target":{"name":"interaxial_ofx","kind":["cdylib","rlib"]},"filenames":["/t/release/libinteraxial_ofx.so","/t/release/libinteraxial_ofx.rlib"]}"#,
            "\n",
            r#"{"reason":"build-finished","success":true}"#,
        );
        if std::env::consts::DLL_SUFFIX == ".so" {
            assert_eq!(
                cdylib_from_cargo_messages(messages),
                Some(PathBuf::from("/t/release/libinteraxial_ofx.so"))
            );
        }
        assert_eq!(cdylib_from_cargo_messages(r#"{"reason":"build-finished","success":true}"#), None);
    }
}
