//! The Rust half of the C-variadic suite entries (`csrc/variadic.c`).
//!
//! Stable Rust cannot define C-variadic functions. The C file defines `paramGetValue`,
//! `paramGetValueAtTime`, `paramGetDerivative`, `paramGetIntegral`, `paramSetValue`,
//! `paramSetValueAtTime`, `message` and `setPersistentMessage`; it reads the `va_list` after
//! asking [`param_shape`] how many values of which kind the parameter takes, and calls the
//! fixed-arity callbacks below.

use std::ffi::{c_char, c_double, c_int, c_void};
use std::sync::OnceLock;

use interaxial_ofx_abi::*;

use crate::effect::{Param, ParamValue, ValueShape, lock};
use crate::handles::resolve;
use crate::suites::{guarded, text};

/// Mirrors `ParamShape` in `csrc/variadic.c`.
#[repr(C)]
struct ParamShape {
    kind: c_int,
    dimension: c_int,
}

/// Kinds, as `enum ValueKind` in the C file.
const KIND_NONE: c_int = 0;
const KIND_INT: c_int = 1;
const KIND_DOUBLE: c_int = 2;
const KIND_STRING: c_int = 3;
/// Read modes, as `enum ReadMode` in the C file.
const READ_AT_TIME: c_int = 1;
const READ_DERIVATIVE: c_int = 2;
const READ_INTEGRAL: c_int = 3;
/// Largest dimension the C side has room for.
const MAX_DIMENSION: usize = 4;

/// Mirrors `Callbacks` in the C file.
#[repr(C)]
struct Callbacks {
    param_shape: unsafe extern "C" fn(*mut c_void, *mut ParamShape) -> OfxStatus,
    param_get: unsafe extern "C" fn(
        *mut c_void,
        c_int,
        c_double,
        c_double,
        *mut c_int,
        *mut c_double,
        *mut *const c_char,
    ) -> OfxStatus,
    param_set: unsafe extern "C" fn(
        *mut c_void,
        c_int,
        c_double,
        *const c_int,
        *const c_double,
        *const c_char,
    ) -> OfxStatus,
    message:
        unsafe extern "C" fn(*mut c_void, *const c_char, *const c_char, *const c_char, c_int) -> OfxStatus,
}

/// Mirrors `Entries` in the C file: the variadic functions, as the suites store them.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub(crate) struct Entries {
    pub param_get_value: unsafe extern "C" fn(OfxParamHandle, ...) -> OfxStatus,
    pub param_get_value_at_time: unsafe extern "C" fn(OfxParamHandle, OfxTime, ...) -> OfxStatus,
    pub param_get_derivative: unsafe extern "C" fn(OfxParamHandle, OfxTime, ...) -> OfxStatus,
    pub param_get_integral: unsafe extern "C" fn(OfxParamHandle, OfxTime, OfxTime, ...) -> OfxStatus,
    pub param_set_value: unsafe extern "C" fn(OfxParamHandle, ...) -> OfxStatus,
    pub param_set_value_at_time: unsafe extern "C" fn(OfxParamHandle, OfxTime, ...) -> OfxStatus,
    pub message: OfxMessageFn,
    pub set_persistent_message: OfxMessageFn,
}

unsafe extern "C" {
    fn interaxial_ofx_variadic_install(callbacks: *const Callbacks, entries: *mut Entries);
}

static CALLBACKS: Callbacks = Callbacks { param_shape, param_get, param_set, message };

/// The variadic entries, installing the callbacks on first use.
pub(crate) fn entries() -> &'static Entries {
    static ENTRIES: OnceLock<Entries> = OnceLock::new();
    ENTRIES.get_or_init(|| {
        let mut entries = std::mem::MaybeUninit::<Entries>::uninit();
        // SAFETY: the C function stores a pointer to the `'static` table and fills every field
        // of `entries` (all eight function pointers) before returning; it runs once.
        unsafe {
            interaxial_ofx_variadic_install(&CALLBACKS, entries.as_mut_ptr());
            entries.assume_init()
        }
    })
}

/// The parameter behind a handle.
///
/// # Safety
/// The reference must not outlive the current plugin call.
unsafe fn param<'a>(handle: *mut c_void) -> Result<&'a Param, OfxStatus> {
    // SAFETY: forwarded contract.
    unsafe { resolve::<Param>(handle.cast_const()) }.ok_or_else(|| {
        crate::report::note(format!("parameter value call: not a parameter handle ({handle:p})"));
        kOfxStatErrBadHandle
    })
}

unsafe extern "C" fn param_shape(handle: *mut c_void, out: *mut ParamShape) -> OfxStatus {
    guarded(|| {
        // SAFETY: used only during this call.
        let param = match unsafe { param(handle) } {
            Ok(param) => param,
            Err(status) => return status,
        };
        let (kind, dimension) = match param.shape {
            ValueShape::Int(n) => (KIND_INT, n),
            ValueShape::Double(n) => (KIND_DOUBLE, n),
            ValueShape::String => (KIND_STRING, 1),
            ValueShape::None => (KIND_NONE, 0),
        };
        if kind == KIND_NONE {
            crate::report::note(format!(
                "value of parameter {} of type {}: it has no value",
                param.name, param.param_type
            ));
            return kOfxStatErrBadHandle;
        }
        let shape = ParamShape { kind, dimension: dimension.min(MAX_DIMENSION) as c_int };
        // SAFETY: the C shim passes a pointer to its local `ParamShape`.
        if unsafe { crate::suites::write_out(out, shape) } { kOfxStatOK } else { kOfxStatErrValue }
    })
}

unsafe extern "C" fn param_get(
    handle: *mut c_void,
    mode: c_int,
    time1: c_double,
    time2: c_double,
    ints: *mut c_int,
    doubles: *mut c_double,
    string: *mut *const c_char,
) -> OfxStatus {
    guarded(|| {
        // SAFETY: used only during this call.
        let param = match unsafe { param(handle) } {
            Ok(param) => param,
            Err(status) => return status,
        };
        // An animated parameter's value, derivative or integral, from its keys.
        let animated = lock(&param.keys).as_ref().map(|keys| match mode {
            READ_DERIVATIVE => keys.derivative(time1),
            READ_INTEGRAL => keys.integral(time1, time2),
            READ_AT_TIME => keys.at(time1),
            _ => keys.at(crate::suites::misc::CURRENT_TIME.get()),
        });
        let value = lock(&param.value).clone();
        // SAFETY: the C shim passes arrays of MAX_DIMENSION ints and doubles and one string slot.
        let ints = unsafe { std::slice::from_raw_parts_mut(ints, MAX_DIMENSION) };
        // SAFETY: as above.
        let doubles = unsafe { std::slice::from_raw_parts_mut(doubles, MAX_DIMENSION) };
        if let Some(values) = animated {
            doubles.iter_mut().zip(&values).for_each(|(out, x)| *out = *x);
            return kOfxStatOK;
        }
        match (&value, mode) {
            // A parameter without keys is constant: its derivative is zero.
            (ParamValue::Double(_), READ_DERIVATIVE) => doubles.fill(0.0),
            (ParamValue::Double(v), READ_INTEGRAL) => {
                for (out, x) in doubles.iter_mut().zip(v) {
                    *out = x * (time2 - time1);
                }
            }
            (_, READ_DERIVATIVE | READ_INTEGRAL) => return kOfxStatErrUnsupported,
            (ParamValue::Int(v), _) => ints.iter_mut().zip(v).for_each(|(out, x)| *out = *x),
            (ParamValue::Double(v), _) => doubles.iter_mut().zip(v).for_each(|(out, x)| *out = *x),
            // SAFETY: the C shim's string slot; the string lives as long as the parameter's value
            // is unchanged (`value` is a copy of it, so the pointer is taken from the original).
            (ParamValue::String(_), _) => match &*lock(&param.value) {
                ParamValue::String(s) => unsafe { string.write(s.as_ptr()) },
                _ => return kOfxStatErrBadHandle,
            },
            (ParamValue::None, _) => return kOfxStatErrBadHandle,
        }
        kOfxStatOK
    })
}

unsafe extern "C" fn param_set(
    handle: *mut c_void,
    _has_time: c_int,
    _time: c_double,
    ints: *const c_int,
    doubles: *const c_double,
    string: *const c_char,
) -> OfxStatus {
    guarded(|| {
        // SAFETY: used only during this call.
        let param = match unsafe { param(handle) } {
            Ok(param) => param,
            Err(status) => return status,
        };
        let new = match param.shape {
            // SAFETY: the C shim passes arrays of MAX_DIMENSION values.
            ValueShape::Int(n) => ParamValue::Int(
                unsafe { std::slice::from_raw_parts(ints, MAX_DIMENSION) }[..n.min(MAX_DIMENSION)].to_vec(),
            ),
            // SAFETY: as above.
            ValueShape::Double(n) => ParamValue::Double(
                unsafe { std::slice::from_raw_parts(doubles, MAX_DIMENSION) }[..n.min(MAX_DIMENSION)]
                    .to_vec(),
            ),
            ValueShape::String => {
                // SAFETY: the plugin passed a C string through the varargs.
                let Some(text) = (unsafe { text(string) }) else { return kOfxStatErrValue };
                ParamValue::String(crate::props::c_string(text))
            }
            ValueShape::None => return kOfxStatErrBadHandle,
        };
        *lock(&param.value) = new;
        kOfxStatOK
    })
}

unsafe extern "C" fn message(
    handle: *mut c_void,
    kind: *const c_char,
    _id: *const c_char,
    text_ptr: *const c_char,
    persistent: c_int,
) -> OfxStatus {
    guarded(|| {
        // SAFETY: the plugin passes C strings per the API; the C shim formatted the text.
        let (kind, message) =
            unsafe { (text(kind).unwrap_or("OfxMessageMessage"), text(text_ptr).unwrap_or("")) };
        crate::suites::misc::post_message(handle, kind, message, persistent != 0)
    })
}
