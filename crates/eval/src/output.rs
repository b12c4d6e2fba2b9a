//! Writing results: every file goes to a temporary file beside its destination and is renamed
//! over it once complete, so an interrupted run never leaves half a table.

use std::path::Path;

use crate::error::{Error, Result};

/// Writes `bytes` to a temporary file beside `path`, then renames it over `path`.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let name = path.file_name().and_then(|name| name.to_str()).unwrap_or("output");
    let temporary = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
    let result = std::fs::write(&temporary, bytes).and_then(|()| std::fs::rename(&temporary, path));
    result.map_err(|source| {
        let _ = std::fs::remove_file(&temporary);
        Error::File { path: path.to_owned(), source }
    })
}

/// Creates `folder` and its parents; `role` says in an error what the folder is for
/// (`"the report folder "`, or `""`).
pub fn create_folder(folder: &Path, role: &'static str) -> Result<()> {
    std::fs::create_dir_all(folder).map_err(|source| Error::CreateFolder {
        role,
        path: folder.to_owned(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_write_replaces_the_file_and_leaves_no_temporary_file() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("table.csv");
        std::fs::write(&path, b"old").unwrap();
        write_atomically(&path, b"new").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
        assert_eq!(std::fs::read_dir(folder.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_failed_write_names_the_file_and_keeps_the_system_error_as_its_source() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("missing").join("table.csv");
        let err = write_atomically(&path, b"x").unwrap_err();
        assert_eq!(err.to_string(), path.display().to_string());
        let source = std::error::Error::source(&err).expect("the system error");
        assert!(source.downcast_ref::<std::io::Error>().is_some(), "{source}");
        assert!(!folder.path().join("missing").exists());
    }
}
