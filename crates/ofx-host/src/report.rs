//! Diagnostics about plugins: misuse of the API (unknown properties, wrong types, bad
//! handles), and things the API allows that are still worth knowing (a suite asked for that
//! this host does not offer). Collected, deduplicated and capped, for
//! `interaxial ofx list --verbose` and error messages. Nothing a plugin does through the suites
//! is fatal to the host.

use std::cell::RefCell;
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

thread_local! {
    /// The host features a plugin asked for and this host lacks, while [`lacking_during`] runs.
    static LACKING: RefCell<Option<Vec<String>>> = const { RefCell::new(None) };
}

/// Records that a plugin asked for a host feature this host lacks (said in words), for the
/// reason of a load that fails.
pub(crate) fn lacking(feature: String) {
    LACKING.with(|lacking| {
        if let Some(list) = lacking.borrow_mut().as_mut().filter(|list| !list.contains(&feature)) {
            list.push(feature);
        }
    });
}

/// Runs `f` (a plugin's load and describe actions, on this thread) and returns what the plugin
/// asked for that this host lacks meanwhile, in order.
pub(crate) fn lacking_during<R>(f: impl FnOnce() -> R) -> (R, Vec<String>) {
    let outer = LACKING.with(|lacking| lacking.borrow_mut().replace(Vec::new()));
    let result = f();
    let found = LACKING.with(|lacking| std::mem::replace(&mut *lacking.borrow_mut(), outer));
    (result, found.unwrap_or_default())
}

/// A suite this host lacks, in words: what it is for, then its name and version.
pub(crate) fn missing_suite(suite: &str, version: i32) -> String {
    let what = match suite {
        "OfxInteractSuite" => "on-screen interacts (overlays), deliberately absent: this host has no viewer",
        "OfxDrawSuite" => "overlay drawing, deliberately absent: this host has no viewer",
        "OfxImageEffectOpenGLRenderSuite" => {
            "OpenGL rendering, deliberately absent: this host renders on the CPU"
        }
        "OfxOpenCLProgramSuite" => "OpenCL rendering, deliberately absent: this host renders on the CPU",
        "NukeOfxCameraSuite" | "uk.co.thefoundry.NukeOfxCameraSuite" => "Nuke's 3D cameras",
        _ => "a suite this host does not offer",
    };
    format!("{what} (suite {suite} v{version})")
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
