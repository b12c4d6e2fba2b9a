//! Finding plugin bundles: `OFX_PLUGIN_PATH` (':'-separated, searched recursively), then
//! `/usr/OFX/Plugins`, for `NAME.ofx.bundle/Contents/<arch>/NAME.ofx`; folders whose names start
//! with `@` are skipped. Problems (unreadable folders, bundles without a binary) are collected,
//! never fatal.

use std::collections::HashSet;
use std::ffi::OsStr;
use std::path::{Path, PathBuf};

/// The system-wide plugin folder searched after `OFX_PLUGIN_PATH`.
pub const SYSTEM_PLUGIN_DIR: &str = "/usr/OFX/Plugins";

/// The bundle's architecture folder for this build (`Linux-x86-64` on x86-64 Linux).
pub const ARCH_DIR: &str = if cfg!(target_arch = "x86_64") {
    "Linux-x86-64"
} else if cfg!(target_arch = "aarch64") {
    "Linux-aarch64"
} else {
    "Linux-x86"
};

/// Folders deeper than this below a search root are not visited (guards against deep trees).
const MAX_DEPTH: usize = 16;

/// The folders to search, in order: each entry of `ofx_plugin_path` (the value of
/// `OFX_PLUGIN_PATH`; empty entries ignored) and then [`SYSTEM_PLUGIN_DIR`].
pub fn search_roots(ofx_plugin_path: Option<&OsStr>) -> Vec<PathBuf> {
    let mut roots: Vec<PathBuf> = ofx_plugin_path
        .map(|value| std::env::split_paths(value).filter(|p| !p.as_os_str().is_empty()).collect())
        .unwrap_or_default();
    roots.push(PathBuf::from(SYSTEM_PLUGIN_DIR));
    roots
}

/// [`search_roots`] for this process's `OFX_PLUGIN_PATH`.
pub fn default_search_roots() -> Vec<PathBuf> {
    search_roots(std::env::var_os("OFX_PLUGIN_PATH").as_deref())
}

/// A bundle found on disk.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Bundle {
    /// The `NAME.ofx.bundle` folder.
    pub path: PathBuf,
    /// `NAME.ofx.bundle/Contents/<arch>/NAME.ofx`.
    pub binary: PathBuf,
}

/// Something found while scanning that is not a usable bundle.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScanProblem {
    /// The file or folder concerned.
    pub path: PathBuf,
    /// What is wrong.
    pub reason: String,
}

/// Bundles under `roots` (each root may itself be a bundle), in search order, each binary once.
/// Missing roots are silently ignored (the system folder usually does not exist).
pub fn find_bundles(roots: &[PathBuf]) -> (Vec<Bundle>, Vec<ScanProblem>) {
    let mut scan = Scan::default();
    for root in roots {
        if root.is_dir() {
            scan.visit(root, 0);
        }
    }
    (scan.bundles, scan.problems)
}

#[derive(Default)]
struct Scan {
    bundles: Vec<Bundle>,
    problems: Vec<ScanProblem>,
    visited: HashSet<PathBuf>,
}

impl Scan {
    fn visit(&mut self, dir: &Path, depth: usize) {
        let canonical = dir.canonicalize().unwrap_or_else(|_| dir.to_path_buf());
        if !self.visited.insert(canonical) {
            return; // a symlink loop or a folder listed twice
        }
        if let Some(stem) = bundle_stem(dir) {
            self.add_bundle(dir, stem);
            return;
        }
        if depth >= MAX_DEPTH {
            self.problem(dir, format!("deeper than {MAX_DEPTH} folders below the search root; not searched"));
            return;
        }
        let entries = match std::fs::read_dir(dir) {
            Ok(entries) => entries,
            Err(err) => return self.problem(dir, format!("cannot list folder: {err}")),
        };
        let mut children: Vec<PathBuf> = entries
            .filter_map(|entry| entry.ok().map(|e| e.path()))
            .filter(|path| path.is_dir() && !is_skipped(path))
            .collect();
        children.sort();
        for child in children {
            self.visit(&child, depth + 1);
        }
    }

    fn add_bundle(&mut self, dir: &Path, stem: &str) {
        let binary = dir.join("Contents").join(ARCH_DIR).join(format!("{stem}.ofx"));
        if binary.is_file() {
            self.bundles.push(Bundle { path: dir.to_path_buf(), binary });
        } else {
            self.problem(dir, format!("bundle has no binary {}", binary.display()));
        }
    }

    fn problem(&mut self, path: &Path, reason: String) {
        self.problems.push(ScanProblem { path: path.to_path_buf(), reason });
    }
}

/// `NAME` of a `NAME.ofx.bundle` folder.
fn bundle_stem(dir: &Path) -> Option<&str> {
    dir.file_name()?.to_str()?.strip_suffix(".ofx.bundle").filter(|stem| !stem.is_empty())
}

fn is_skipped(path: &Path) -> bool {
    path.file_name().is_some_and(|name| name.as_encoded_bytes().starts_with(b"@"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn make_bundle(root: &Path, relative: &str, name: &str) -> PathBuf {
        let bundle = root.join(relative).join(format!("{name}.ofx.bundle"));
        let arch = bundle.join("Contents").join(ARCH_DIR);
        std::fs::create_dir_all(&arch).unwrap();
        std::fs::write(arch.join(format!("{name}.ofx")), b"").unwrap();
        bundle
    }

    #[test]
    fn finds_nested_bundles_and_skips_at_folders() {
        let dir = tempfile::tempdir().unwrap();
        let a = make_bundle(dir.path(), "vendor/grade", "Grade");
        make_bundle(dir.path(), "@disabled", "Hidden");
        make_bundle(dir.path(), "vendor", "@Old");
        let broken = dir.path().join("Broken.ofx.bundle/Contents");
        std::fs::create_dir_all(&broken).unwrap();

        let (bundles, problems) = find_bundles(&[dir.path().to_path_buf()]);
        assert_eq!(bundles.len(), 1, "{bundles:?}");
        assert_eq!(bundles[0].path, a);
        assert!(bundles[0].binary.ends_with(format!("Contents/{ARCH_DIR}/Grade.ofx")));
        assert_eq!(problems.len(), 1, "{problems:?}");
        assert!(problems[0].reason.contains("no binary"), "{}", problems[0].reason);
    }

    #[test]
    fn search_order_is_the_variable_then_the_system_folder() {
        let roots = search_roots(Some(OsStr::new("/a::/b")));
        let expected: Vec<PathBuf> = ["/a", "/b", SYSTEM_PLUGIN_DIR].iter().map(PathBuf::from).collect();
        assert_eq!(roots, expected);
        assert_eq!(search_roots(None), vec![PathBuf::from(SYSTEM_PLUGIN_DIR)]);
    }

    #[test]
    fn a_root_listed_twice_yields_its_bundles_once() {
        let dir = tempfile::tempdir().unwrap();
        make_bundle(dir.path(), "", "Once");
        let root = dir.path().to_path_buf();
        let (bundles, _) = find_bundles(&[root.clone(), root]);
        assert_eq!(bundles.len(), 1);
    }
}
