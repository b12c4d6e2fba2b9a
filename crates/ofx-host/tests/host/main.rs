//! The host against the C test plugins of `tests/plugins`, built into bundles in a temporary
//! folder per test. All in one binary.

mod curves;
mod keyframes;
mod loading;
mod node_errors;
mod params;
mod planes;
mod regions;
mod render;
mod time;
mod views;

use std::path::PathBuf;
use std::sync::Arc;

use interaxial_ofx_host::testing::build_plugin;
use interaxial_ofx_host::{Plugin, Scan, scan};

/// Builds the named test plugins (`(source, bundle name, defines)`) in a fresh folder and scans it.
pub fn scan_built(plugins: &[(&str, &str, &[&str])]) -> (tempfile::TempDir, Scan) {
    let dir = tempfile::tempdir().expect("temporary folder");
    for (source, bundle, defines) in plugins {
        build_plugin(source, bundle, defines, dir.path()).unwrap_or_else(|err| panic!("{err}"));
    }
    let roots: Vec<PathBuf> = vec![dir.path().to_path_buf()];
    let scan = scan(&roots);
    (dir, scan)
}

/// Builds one test plugin and returns it loaded.
pub fn load_one(source: &str, identifier: &str) -> (tempfile::TempDir, Arc<Plugin>) {
    let (dir, scan) = scan_built(&[(source, source, &[])]);
    assert!(scan.problems.is_empty(), "{:?}", scan.problems);
    let plugin = scan.find(identifier).unwrap_or_else(|err| panic!("{err}")).clone();
    (dir, plugin)
}
