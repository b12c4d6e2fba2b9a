//! `interaxial ofx bundle`: the OpenFX bundle layout, replacement of an old bundle, and clear
//! errors that leave nothing half-written. (The plugin itself is tested in `plugin/tests`,
//! through the host adapter.)

use std::fs;
use std::path::Path;
use std::process::Command;

/// A file that starts like an ELF shared library.
fn fake_library(dir: &Path) -> std::path::PathBuf {
    let path = dir.join("libinteraxial_ofx.so");
    let mut bytes = b"\x7fELF\x02\x01\x01".to_vec();
    bytes.resize(256, 7);
    fs::write(&path, bytes).unwrap();
    path
}

fn bundle(out: &Path, library: &Path, options: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_interaxial"))
        .args(["ofx", "bundle", "--out"])
        .arg(out)
        .arg("--library")
        .arg(library)
        .args(options)
        .output()
        .unwrap()
}

fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|entry| entry.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[cfg(all(target_os = "linux", target_arch = "x86_64"))]
#[test]
fn bundle_has_the_openfx_layout_and_replaces_an_old_one() {
    let dir = tempfile::tempdir().unwrap();
    let library = fake_library(dir.path());
    let out = dir.path().join("plugins");
    let result = bundle(&out, &library, &["--no-strip"]);
    assert!(result.status.success(), "{}", String::from_utf8_lossy(&result.stderr));
    let root = out.join("Interaxial.ofx.bundle");
    assert_eq!(String::from_utf8_lossy(&result.stdout).trim(), root.display().to_string());
    let binary = root.join("Contents/Linux-x86-64/Interaxial.ofx");
    assert_eq!(fs::read(&binary).unwrap(), fs::read(&library).unwrap());
    let plist = fs::read_to_string(root.join("Contents/Info.plist")).unwrap();
    assert!(plist.contains("<key>CFBundleExecutable</key>\n    <string>Interaxial.ofx</string>"), "{plist}");
    assert!(plist.contains(env!("CARGO_PKG_VERSION")));
    assert!(String::from_utf8_lossy(&result.stderr).contains("OFX_PLUGIN_PATH"));

    // A second run replaces the bundle and leaves nothing else behind.
    fs::write(
        &library,
        b"\x7fELF-new-build-----------------------------------------------------------------",
    )
    .unwrap();
    let result = bundle(&out, &library, &["--no-strip"]);
    assert!(result.status.success());
    assert_eq!(fs::read(&binary).unwrap(), fs::read(&library).unwrap());
    assert_eq!(entries(&out), ["Interaxial.ofx.bundle"]);
}

#[test]
fn bundle_errors_name_the_library_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("plugins");
    let missing = dir.path().join("no-such-lib.so");
    let result = bundle(&out, &missing, &[]);
    assert_eq!(result.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&result.stderr).contains("no-such-lib.so"));
    assert!(!out.join("Interaxial.ofx.bundle").exists());

    let text = dir.path().join("notes.txt");
    fs::write(&text, "not a library").unwrap();
    let result = bundle(&out, &text, &[]);
    assert_eq!(result.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(stderr.contains("notes.txt") && stderr.contains("not a shared library"), "{stderr}");
    assert!(!out.exists() || entries(&out).is_empty(), "nothing half-written");
}

/// A real shared library (a C test plugin) is bundled without its symbols and still loads.
#[cfg(all(target_os = "linux", target_arch = "x86_64"))]
#[test]
fn bundle_strips_the_library_and_it_still_loads() {
    let dir = tempfile::tempdir().unwrap();
    let built = interaxial_ofx_host::testing::build_plugin("invert", "Invert", &[], dir.path())
        .unwrap_or_else(|err| panic!("{err}"));
    let library = built.join("Contents/Linux-x86-64/Invert.ofx");
    let out = dir.path().join("plugins");
    let result = bundle(&out, &library, &[]);
    assert!(result.status.success(), "{}", String::from_utf8_lossy(&result.stderr));
    let binary = out.join("Interaxial.ofx.bundle/Contents/Linux-x86-64/Interaxial.ofx");
    let (input, stripped) = (fs::metadata(&library).unwrap().len(), fs::metadata(&binary).unwrap().len());
    assert!(stripped < input, "stripped {stripped} bytes, input {input}");
    assert!(out.join("Interaxial.ofx.bundle/Contents/Info.plist").is_file());
    let list = Command::new(env!("CARGO_BIN_EXE_interaxial"))
        .args(["ofx", "list", "--path"])
        .arg(&out)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&list.stdout);
    assert!(text.contains("plugin = \"org.interaxial.test.invert\""), "{text}");

    // What strip cannot read is an error that names the library and the way around it.
    let fake = fake_library(dir.path());
    let result = bundle(&dir.path().join("other"), &fake, &[]);
    assert_eq!(result.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(stderr.contains("libinteraxial_ofx.so") && stderr.contains("--no-strip"), "{stderr}");
}

#[test]
fn bundle_without_out_is_a_usage_error() {
    let result = Command::new(env!("CARGO_BIN_EXE_interaxial")).args(["ofx", "bundle"]).output().unwrap();
    assert_eq!(result.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&result.stderr).contains("--out"));
}
