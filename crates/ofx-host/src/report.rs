//! Diagnostics about plugins' misuse of the API (unknown properties, wrong types, bad handles):
//! collected, deduplicated and capped, for `interaxial ofx list --verbose` and error messages.
//! Nothing a plugin does through the suites is fatal to the host.

use std::collections::HashSet;
use std::sync::{LazyLock, Mutex};

const MAX_NOTES: usize = 500;

#[derive(Default)]
struct Notes {
    seen: HashSet<String>,
    ordered: Vec<String>,
}

static NOTES: LazyLock<Mutex<Notes>> = LazyLock::new(Default::default);

/// Records one diagnostic (ignored when already recorded or when the log is full).
pub(crate) fn note(text: String) {
    let mut notes = NOTES.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    if notes.ordered.len() < MAX_NOTES && notes.seen.insert(text.clone()) {
        notes.ordered.push(text);
    }
}

/// Takes the diagnostics recorded since the last call, oldest first.
pub fn take_diagnostics() -> Vec<String> {
    let mut notes = NOTES.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    notes.seen.clear();
    std::mem::take(&mut notes.ordered)
}
