//! Temporary files in progress, and their removal when the process is asked to stop.
//!
//! Every temporary file [`crate::atomic`] creates is listed while it exists, and so is every
//! path a caller marks with [`remove_on_termination`] (a node graph's staged outputs). A
//! program (not a plugin inside a host) calls [`remove_temporary_files_on_termination`] once:
//! on SIGINT or SIGTERM the listed files are removed, then the process ends as the signal
//! would have ended it. SIGKILL cannot be caught; what it leaves is recognised by its name
//! ([`atomic_write_target`]) and removed by a later run.
//!
//! Creating, renaming and removing listed files all hold one lock, so no temporary file is
//! created or left unlisted between the removal and the end of the process.

use std::collections::BTreeSet;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard, PoisonError};

/// The listed paths, and whether the process is stopping (then no temporary file is created).
#[derive(Debug)]
struct Pending {
    paths: BTreeSet<PathBuf>,
    stopping: bool,
    /// How many paths may be listed before those that no longer exist are dropped.
    prune_at: usize,
}

/// The fewest listed paths at which those that no longer exist are dropped.
const FIRST_PRUNE: usize = 1024;

impl Pending {
    /// Lists `path`; drops the paths that no longer exist whenever the list has doubled, so a
    /// long run whose staged files are renamed away keeps a short list.
    fn list(&mut self, path: &Path) {
        self.paths.insert(path.to_owned());
        if self.paths.len() >= self.prune_at {
            self.paths.retain(|path| path.exists());
            self.prune_at = (2 * self.paths.len()).max(FIRST_PRUNE);
        }
    }
}

/// A list of temporary files (the process has one, [`LISTED`]).
#[derive(Debug)]
pub(crate) struct Registry(Mutex<Pending>);

/// The temporary files of this process.
pub(crate) static LISTED: Registry = Registry::new();

impl Registry {
    const fn new() -> Self {
        Self(Mutex::new(Pending { paths: BTreeSet::new(), stopping: false, prune_at: FIRST_PRUNE }))
    }

    fn lock(&self) -> MutexGuard<'_, Pending> {
        self.0.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Creates a listed temporary file in `folder` with `builder`, unless the process is
    /// stopping.
    pub(crate) fn create(
        &'static self,
        builder: &tempfile::Builder<'_, '_>,
        folder: &Path,
    ) -> std::io::Result<ListedTempFile> {
        let mut pending = self.lock();
        if pending.stopping {
            return Err(std::io::Error::new(std::io::ErrorKind::Interrupted, "the process is stopping"));
        }
        let file = builder.tempfile_in(folder)?;
        pending.list(file.path());
        Ok(ListedTempFile { registry: self, file: Some(file) })
    }

    /// Removes every listed file and stops any new temporary file from being created; returns
    /// the files removed and the lock, held until the guard is dropped.
    fn stop_and_remove_listed(&self) -> (MutexGuard<'_, Pending>, Vec<PathBuf>) {
        let mut pending = self.lock();
        pending.stopping = true;
        let removed =
            pending.paths.iter().filter(|path| std::fs::remove_file(path).is_ok()).cloned().collect();
        (pending, removed)
    }
}

/// Lists `path` for removal if the process is stopped by SIGINT or SIGTERM (see the module
/// docs). A listed path that no longer exists is skipped then (and dropped from the list from
/// time to time), so a staged file renamed into place may stay listed.
pub fn remove_on_termination(path: &Path) {
    LISTED.lock().list(path);
}

/// Takes `path` off the list of [`remove_on_termination`].
pub fn keep_on_termination(path: &Path) {
    LISTED.lock().paths.remove(path);
}

/// A temporary file that is listed while it exists (removed when dropped unless persisted).
#[derive(Debug)]
pub(crate) struct ListedTempFile {
    registry: &'static Registry,
    file: Option<tempfile::NamedTempFile>,
}

impl ListedTempFile {
    pub(crate) fn as_file(&self) -> &File {
        self.file.as_ref().expect("present until persisted").as_file()
    }

    /// Renames the file to `path` and takes it off the list.
    pub(crate) fn persist(mut self, path: &Path) -> std::io::Result<()> {
        let file = self.file.take().expect("present until persisted");
        let mut pending = self.registry.lock();
        pending.paths.remove(file.path());
        // A failed rename drops (removes) the temporary file.
        file.persist(path).map(drop).map_err(|err| err.error)
    }
}

impl Drop for ListedTempFile {
    fn drop(&mut self) {
        if let Some(file) = self.file.take() {
            let mut pending = self.registry.lock();
            pending.paths.remove(file.path());
            drop(file);
        }
    }
}

/// The final file name of a temporary file of [`crate::atomic`] named `temporary`
/// (`.NAME.RANDOM.partial` → `NAME`), if it is one.
pub fn atomic_write_target(temporary: &str) -> Option<&str> {
    let rest = temporary.strip_prefix('.')?.strip_suffix(crate::atomic::TEMPORARY_SUFFIX)?;
    let (target, random) = rest.rsplit_once('.')?;
    (!target.is_empty() && !random.is_empty()).then_some(target)
}

/// Makes SIGINT and SIGTERM remove the listed temporary files before they end the process
/// (with the signal's own exit status). For programs only: a plugin must leave its host's
/// signals alone. Does nothing off Unix.
pub fn remove_temporary_files_on_termination() -> std::io::Result<()> {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGINT, SIGTERM};
        let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM])?;
        std::thread::Builder::new().name("termination".into()).spawn(move || {
            if let Some(signal) = signals.forever().next() {
                let (_stopped, _removed) = LISTED.stop_and_remove_listed();
                // Ends the process as the signal would have; exits in case it cannot.
                let _ = signal_hook::low_level::emulate_default_handler(signal);
                std::process::exit(128 + signal);
            }
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporary_names_lead_back_to_their_target() {
        assert_eq!(atomic_write_target(".right.0003.exr.a1B2c3.partial"), Some("right.0003.exr"));
        assert_eq!(
            atomic_write_target("..right.0003.exr.partial-4242.exr.Zq9x0p.partial"),
            Some(".right.0003.exr.partial-4242.exr")
        );
        for other in ["right.0003.exr", ".right.partial", "..partial", ".x.partial-12.exr"] {
            assert_eq!(atomic_write_target(other), None, "{other}");
        }
    }

    #[test]
    fn paths_that_no_longer_exist_are_dropped_when_the_list_doubles() {
        let folder = tempfile::tempdir().unwrap();
        let registry = Registry::new();
        let mut pending = registry.lock();
        let present = folder.path().join("present");
        std::fs::write(&present, b"x").unwrap();
        pending.list(&present);
        for index in 0..FIRST_PRUNE - 2 {
            pending.list(&folder.path().join(format!("renamed.{index}")));
        }
        assert_eq!(pending.paths.len(), FIRST_PRUNE - 1, "nothing dropped below the first prune");
        pending.list(&folder.path().join("one more"));
        assert_eq!(pending.paths.iter().collect::<Vec<_>>(), [&present]);
        assert_eq!(pending.prune_at, FIRST_PRUNE);
    }

    #[test]
    fn listed_files_are_removed_when_stopping_and_none_is_created_after() {
        let folder = tempfile::tempdir().unwrap();
        let registry: &'static Registry = Box::leak(Box::new(Registry::new()));
        let staged = folder.path().join(".frame.exr.partial-1.exr");
        std::fs::write(&staged, b"complete").unwrap();
        registry.lock().list(&staged);
        let mut builder = tempfile::Builder::new();
        builder.suffix(crate::atomic::TEMPORARY_SUFFIX);
        let in_progress = registry.create(&builder, folder.path()).unwrap();
        let finished = registry.create(&builder, folder.path()).unwrap();
        finished.persist(&folder.path().join("done.exr")).unwrap();
        std::fs::write(folder.path().join("kept.exr"), b"kept").unwrap();
        let failed = registry.create(&builder, folder.path()).unwrap();
        drop(failed);

        let (guard, removed) = registry.stop_and_remove_listed();
        drop(guard);
        assert_eq!(removed.len(), 2, "{removed:?}");
        let mut left: Vec<String> = std::fs::read_dir(folder.path())
            .unwrap()
            .map(|entry| entry.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(left, ["done.exr", "kept.exr"]);
        let err = registry.create(&builder, folder.path()).unwrap_err();
        assert_eq!(err.kind(), std::io::ErrorKind::Interrupted);
        drop(in_progress);
        let listed: Vec<PathBuf> = registry.lock().paths.iter().cloned().collect();
        assert_eq!(listed, [staged], "a dropped temporary file is off the list");
    }
}
