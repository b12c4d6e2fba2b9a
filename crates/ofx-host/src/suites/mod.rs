//! The host suites: `extern "C"` callbacks plugins call through the tables handed out by
//! `fetchSuite`. Each callback catches panics (none may cross into the plugin), checks every
//! handle with [`crate::handles::resolve`] and every pointer for null, and answers with an OFX
//! status.

pub(crate) mod image_effect;
pub(crate) mod misc;
pub(crate) mod param;
pub(crate) mod parametric;
pub(crate) mod property;
pub(crate) mod stereo;

use std::ffi::{CStr, c_char};
use std::panic::AssertUnwindSafe;

use interaxial_ofx_abi::{OfxStatus, kOfxStatErrFatal};

/// Runs a callback body; a panic becomes `kOfxStatErrFatal`.
pub(crate) fn guarded(body: impl FnOnce() -> OfxStatus) -> OfxStatus {
    std::panic::catch_unwind(AssertUnwindSafe(body)).unwrap_or_else(|_| {
        crate::report::note("host callback panicked; answered kOfxStatErrFatal".into());
        kOfxStatErrFatal
    })
}

/// A C string argument from a plugin as UTF-8, if non-null and valid.
///
/// # Safety
/// `text` must be null or point at a NUL-terminated string valid for the call.
pub(crate) unsafe fn text<'a>(text: *const c_char) -> Option<&'a str> {
    if text.is_null() {
        return None;
    }
    // SAFETY: non-null and NUL-terminated per the caller's contract (the OFX API's).
    unsafe { CStr::from_ptr(text) }.to_str().ok()
}

/// Writes `value` through `out` if it is non-null; false when null.
///
/// # Safety
/// `out` must be null or valid for a write of `T`.
pub(crate) unsafe fn write_out<T>(out: *mut T, value: T) -> bool {
    if out.is_null() {
        return false;
    }
    // SAFETY: non-null and writable per the caller's contract.
    unsafe { out.write(value) };
    true
}
