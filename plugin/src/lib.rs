//! Interaxial as an OpenFX image-effect plugin library.
//!
//! Exports exactly the two mandatory entry points, `OfxGetNumberOfPlugins` and `OfxGetPlugin`.
//! The effects ([`effects`]) are generated from the node registry: one per image-processing
//! node, plus the all-in-one Novel View and its packed-stereo variant. Every entry point
//! catches panics and turns them into `kOfxStatFailed` with a message through the host's
//! message suite; actions the plugin does not handle return `kOfxStatReplyDefault`.
//!
//! `unsafe` lives in [`host_suites`] (the host's suites and images) and in the two exports here.
//!
//! A host's first two calls, made from Rust:
//!
//! ```
//! // The Novel View, its packed-stereo variant and one effect per stage node.
//! let effects = interaxial_ofx::OfxGetNumberOfPlugins();
//! assert!(effects >= 7, "{effects} effects");
//! assert!(!interaxial_ofx::OfxGetPlugin(0).is_null());
//! assert!(interaxial_ofx::OfxGetPlugin(effects).is_null(), "one past the last effect");
//! ```
#![deny(unsafe_code)]

mod actions;
mod compute;
mod effects;
mod error;
mod host_suites;
mod pixels;

use std::ffi::{CStr, c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::OnceLock;

use interaxial_ofx_abi::*;

/// Plugin version reported to hosts (major, minor), from the crate version.
pub(crate) const VERSION: (u32, u32) = (0, 1);

/// The host can hold at most this many effects of this library (one entry function each).
const MAX_EFFECTS: usize = 12;

/// One `mainEntry` per effect: OpenFX gives the action no plugin index.
extern "C" fn main_entry<const INDEX: usize>(
    action: *const c_char,
    handle: *const c_void,
    in_args: OfxPropertySetHandle,
    out_args: OfxPropertySetHandle,
) -> OfxStatus {
    guarded(handle, || {
        if action.is_null() {
            return Err(error::Failure::new(kOfxStatErrValue, "null action"));
        }
        #[allow(unsafe_code)]
        // SAFETY: the host passes a NUL-terminated action name that lives for the call.
        let action = unsafe { CStr::from_ptr(action) };
        actions::dispatch(INDEX, action, handle, in_args, out_args)
    })
}

const ENTRIES: [OfxPluginEntryPoint; MAX_EFFECTS] = [
    main_entry::<0>,
    main_entry::<1>,
    main_entry::<2>,
    main_entry::<3>,
    main_entry::<4>,
    main_entry::<5>,
    main_entry::<6>,
    main_entry::<7>,
    main_entry::<8>,
    main_entry::<9>,
    main_entry::<10>,
    main_entry::<11>,
];

/// Runs an action body; a failure or a panic becomes a status (and a message to the host).
fn guarded(handle: *const c_void, body: impl FnOnce() -> error::Result<OfxStatus>) -> OfxStatus {
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(status)) => status,
        Ok(Err(failure)) => {
            if !failure.message.is_empty() {
                let _ = catch_unwind(AssertUnwindSafe(|| host_suites::post_error(handle, &failure.message)));
            }
            failure.status
        }
        Err(panic) => {
            let text = panic
                .downcast_ref::<&str>()
                .map(|text| text.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_owned());
            let _ = catch_unwind(AssertUnwindSafe(|| {
                host_suites::post_error(handle, &format!("Interaxial internal error: {text}"))
            }));
            kOfxStatFailed
        }
    }
}

extern "C" fn set_host(host: *mut OfxHost) {
    let _ = catch_unwind(|| host_suites::set_host(host));
}

/// The `OfxPlugin` structs, built on first use from the effect table.
struct PluginTable(Vec<OfxPlugin>);

// SAFETY: the table holds pointers to `'static` C strings and function pointers; it is never
// written after construction.
#[allow(unsafe_code)]
unsafe impl Sync for PluginTable {}
// SAFETY: as above.
#[allow(unsafe_code)]
unsafe impl Send for PluginTable {}

fn plugins() -> &'static [OfxPlugin] {
    static TABLE: OnceLock<PluginTable> = OnceLock::new();
    &TABLE
        .get_or_init(|| {
            let plugins = effects::effects()
                .iter()
                .zip(ENTRIES)
                .map(|(effect, entry)| OfxPlugin {
                    pluginApi: kOfxImageEffectPluginApi.as_ptr(),
                    apiVersion: kOfxImageEffectPluginApiVersion,
                    pluginIdentifier: effect.identifier.as_ptr(),
                    pluginVersionMajor: VERSION.0,
                    pluginVersionMinor: VERSION.1,
                    setHost: Some(set_host),
                    mainEntry: Some(entry),
                })
                .collect();
            PluginTable(plugins)
        })
        .0
}

/// The number of effects in this library.
#[allow(unsafe_code)]
#[unsafe(no_mangle)]
pub extern "C" fn OfxGetNumberOfPlugins() -> c_int {
    catch_unwind(|| plugins().len() as c_int).unwrap_or(0)
}

/// Effect `nth` (0-based), or null when out of range.
#[allow(unsafe_code)]
#[unsafe(no_mangle)]
pub extern "C" fn OfxGetPlugin(nth: c_int) -> *mut OfxPlugin {
    catch_unwind(|| {
        usize::try_from(nth)
            .ok()
            .and_then(|index| plugins().get(index))
            .map_or(std::ptr::null_mut(), |plugin| std::ptr::from_ref(plugin).cast_mut())
    })
    .unwrap_or(std::ptr::null_mut())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_effect_gets_its_own_entry_point() {
        assert!(effects::effects().len() <= MAX_EFFECTS, "raise MAX_EFFECTS");
        assert_eq!(OfxGetNumberOfPlugins() as usize, effects::effects().len());
        assert!(OfxGetPlugin(-1).is_null());
        assert!(OfxGetPlugin(OfxGetNumberOfPlugins()).is_null());
        let entries: Vec<usize> = plugins().iter().map(|plugin| plugin.mainEntry.unwrap() as usize).collect();
        let mut unique = entries.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), entries.len());
    }

    #[test]
    fn a_panicking_action_becomes_failed() {
        let status = guarded(std::ptr::null(), || panic!("boom"));
        assert_eq!(status, kOfxStatFailed);
        let status = guarded(std::ptr::null(), || Err(error::Failure::new(kOfxStatErrValue, "bad")));
        assert_eq!(status, kOfxStatErrValue);
    }
}
