//! Atomic output: every file is written to a temporary file in its destination folder and
//! renamed over the destination only once it is complete, so a failed or killed run never
//! leaves a half-written frame (and an existing file is never truncated by a failed write).
//! The temporary file is named `.NAME.RANDOM.partial` and listed in [`crate::temporary`], so
//! that a stopped process removes it and a later run recognises what a killed one left.

use std::io::{BufWriter, Write};
use std::path::Path;

use crate::error::{IoError, Result};
use crate::temporary::LISTED;

/// How every temporary file's name ends.
pub(crate) const TEMPORARY_SUFFIX: &str = ".partial";

/// Writes `path` atomically: `write` fills a buffered temporary file in the same folder, which
/// is flushed, synced and renamed to `path` on success and deleted on any error.
pub(crate) fn write_atomically<F>(path: &Path, write: F) -> Result<()>
where
    F: FnOnce(&mut BufWriter<&std::fs::File>) -> Result<()>,
{
    let folder = match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    };
    let file_name = path.file_name().ok_or_else(|| IoError::unsupported(path, "not a file path"))?;
    let prefix = format!(".{}.", file_name.to_string_lossy());
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(TEMPORARY_SUFFIX);
    // Temporary files are private (0600) by default; an output frame gets the permissions of
    // any new file (0666 less the umask), so that the rest of the team can read it.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let temporary = LISTED.create(&builder, folder).map_err(|source| IoError::io(path, source))?;
    {
        let mut buffered = BufWriter::new(temporary.as_file());
        write(&mut buffered)?;
        buffered.flush().map_err(|source| IoError::io(path, source))?;
    }
    temporary.as_file().sync_all().map_err(|source| IoError::io(path, source))?;
    temporary.persist(path).map_err(|source| IoError::io(path, source))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_leaves_nothing_and_keeps_the_old_file() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("frame.exr");
        std::fs::write(&path, b"old").unwrap();
        let err = write_atomically(&path, |out| {
            out.write_all(b"half").unwrap();
            Err(IoError::unsupported(&path, "stop"))
        })
        .unwrap_err();
        assert!(err.to_string().contains("stop"));
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        assert_eq!(std::fs::read_dir(folder.path()).unwrap().count(), 1);
    }

    #[cfg(unix)]
    #[test]
    fn outputs_are_readable_by_others_like_any_new_file() {
        use std::os::unix::fs::PermissionsExt as _;
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("frame.png");
        write_atomically(&path, |out| out.write_all(b"x").map_err(|e| IoError::io(&path, e))).unwrap();
        let reference = folder.path().join("reference");
        std::fs::write(&reference, b"x").unwrap();
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode(&path), mode(&reference), "same as a file created with std::fs::write");
    }

    #[test]
    fn a_successful_write_replaces_the_file() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("map.pfm");
        write_atomically(&path, |out| out.write_all(b"new").map_err(|e| IoError::io(&path, e))).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
        assert_eq!(std::fs::read_dir(folder.path()).unwrap().count(), 1);
    }
}
