//! Diagnostics about plugins: misuse of the API (unknown properties, wrong types, bad
//! handles), and things the API allows that are still worth knowing (a suite asked for that
//! this host does not offer). Collected, deduplicated and capped, for
//! `interaxial ofx list --verbose` and error messages. Nothing a plugin does through the suites
//! is fatal to the host.

use std::collections::HashSet;
use std::sync::{LazyLock, Mutex};

const MAX_NOTES: usize = 500;

#[derive(Default)]
struct Notes {
    seen: HashSet<String>,
    /// `(is misuse, text)`, oldest first.
    ordered: Vec<(bool, String)>,
}

static NOTES: LazyLock<Mutex<Notes>> = LazyLock::new(Default::default);

fn record(misuse: bool, text: String) {
    let mut notes = NOTES.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    if notes.ordered.len() < MAX_NOTES && notes.seen.insert(text.clone()) {
        notes.ordered.push((misuse, text));
    }
}

/// Records a misuse of the API (ignored when already recorded or when the log is full).
pub(crate) fn note(text: String) {
    record(true, text);
}

/// Records something the API allows but a user may want to know (a missing optional suite).
pub(crate) fn note_allowed(text: String) {
    record(false, text);
}

/// The diagnostics recorded since the last take, by kind.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Diagnostics {
    /// What plugins did that the API does not allow.
    pub misuse: Vec<String>,
    /// What they did that the API allows (asking for a suite the host lacks).
    pub allowed: Vec<String>,
}

/// Takes the diagnostics recorded since the last call, by kind, oldest first.
pub fn take_diagnostics_by_kind() -> Diagnostics {
    let mut notes = NOTES.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    notes.seen.clear();
    let mut taken = Diagnostics::default();
    for (misuse, text) in std::mem::take(&mut notes.ordered) {
        if misuse { &mut taken.misuse } else { &mut taken.allowed }.push(text);
    }
    taken
}

/// Takes every diagnostic recorded since the last call, of either kind, oldest first.
pub fn take_diagnostics() -> Vec<String> {
    let Diagnostics { mut misuse, allowed } = take_diagnostics_by_kind();
    misuse.extend(allowed);
    misuse
}
