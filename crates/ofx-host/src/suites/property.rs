//! `OfxPropertySuite` v1 over [`PropertySet`].

use std::ffi::{CStr, c_char, c_double, c_int, c_void};

use interaxial_ofx_abi::*;

use super::{guarded, text, write_out};
use crate::handles::resolve;
use crate::props::{PropError, PropType, PropValue, PropValues, PropertySet, RawValue};

pub(crate) static SUITE: OfxPropertySuiteV1 = OfxPropertySuiteV1 {
    propSetPointer: Some(set_pointer),
    propSetString: Some(set_string),
    propSetDouble: Some(set_double),
    propSetInt: Some(set_int),
    propSetPointerN: Some(set_pointer_n),
    propSetStringN: Some(set_string_n),
    propSetDoubleN: Some(set_double_n),
    propSetIntN: Some(set_int_n),
    propGetPointer: Some(get_pointer),
    propGetString: Some(get_string),
    propGetDouble: Some(get_double),
    propGetInt: Some(get_int),
    propGetPointerN: Some(get_pointer_n),
    propGetStringN: Some(get_string_n),
    propGetDoubleN: Some(get_double_n),
    propGetIntN: Some(get_int_n),
    propReset: Some(reset),
    propGetDimension: Some(get_dimension),
};

/// The set and property name of a call, or the status to answer.
///
/// # Safety
/// `name` must be null or a NUL-terminated string valid for the call.
unsafe fn target<'a>(
    set: OfxPropertySetHandle,
    name: *const c_char,
    call: &str,
) -> Result<(&'a PropertySet, &'a str), OfxStatus> {
    // SAFETY: used only during this callback.
    let Some(props) = (unsafe { resolve::<PropertySet>(set.cast_const().cast()) }) else {
        crate::report::note(format!("{call}: not a property set handle ({set:p})"));
        return Err(kOfxStatErrBadHandle);
    };
    // SAFETY: forwarded contract.
    let Some(name) = (unsafe { text(name) }) else {
        crate::report::note(format!("{call} on {}: null or non-UTF-8 property name", props.what()));
        return Err(kOfxStatErrValue);
    };
    Ok((props, name))
}

/// The status for a property error, noting what went wrong. Reads of unknown names are routine
/// (plugins probe optional properties), so only writes and type errors are noted.
fn status(result: Result<(), PropError>, props: &PropertySet, name: &str, call: &str) -> OfxStatus {
    match result {
        Ok(()) => kOfxStatOK,
        Err(err) => {
            let probing = matches!(err, PropError::Unknown) && call.starts_with("propGet");
            if !probing {
                crate::report::note(format!("{call}(\"{name}\") on {}: {err}", props.what()));
            } else if props.what() == crate::environment::HOST_DESCRIPTION {
                crate::report::lacking(format!("the host property {name}, which this host does not define"));
            }
            match err {
                PropError::Unknown => kOfxStatErrUnknown,
                PropError::BadIndex { .. } => kOfxStatErrBadIndex,
                PropError::WrongType { .. } | PropError::ReadOnly => kOfxStatErrValue,
            }
        }
    }
}

fn set_one(
    set: OfxPropertySetHandle,
    name: *const c_char,
    index: c_int,
    value: PropValue<'_>,
    call: &str,
) -> OfxStatus {
    guarded(|| {
        // SAFETY: `name` comes from the plugin, which passes a C string per the API.
        let (props, name) = match unsafe { target(set, name, call) } {
            Ok(found) => found,
            Err(status) => return status,
        };
        status(props.plugin_set(name, index, value), props, name, call)
    })
}

unsafe extern "C" fn set_pointer(
    set: OfxPropertySetHandle,
    name: *const c_char,
    index: c_int,
    value: *mut c_void,
) -> OfxStatus {
    set_one(set, name, index, PropValue::Pointer(value as usize), "propSetPointer")
}

unsafe extern "C" fn set_string(
    set: OfxPropertySetHandle,
    name: *const c_char,
    index: c_int,
    value: *const c_char,
) -> OfxStatus {
    if value.is_null() {
        return kOfxStatErrValue;
    }
    // SAFETY: non-null; the plugin passes a NUL-terminated string per the API.
    let value = unsafe { CStr::from_ptr(value) };
    set_one(set, name, index, PropValue::String(value), "propSetString")
}

unsafe extern "C" fn set_double(
    set: OfxPropertySetHandle,
    name: *const c_char,
    index: c_int,
    value: c_double,
) -> OfxStatus {
    set_one(set, name, index, PropValue::Double(value), "propSetDouble")
}

unsafe extern "C" fn set_int(
    set: OfxPropertySetHandle,
    name: *const c_char,
    index: c_int,
    value: c_int,
) -> OfxStatus {
    set_one(set, name, index, PropValue::Int(value), "propSetInt")
}

/// `count` values read from `values` by `read(i)`.
fn set_many(
    set: OfxPropertySetHandle,
    name: *const c_char,
    count: c_int,
    call: &str,
    read: impl FnOnce(usize) -> Option<PropValues>,
) -> OfxStatus {
    guarded(|| {
        // SAFETY: `name` comes from the plugin, which passes a C string per the API.
        let (props, name) = match unsafe { target(set, name, call) } {
            Ok(found) => found,
            Err(status) => return status,
        };
        let Ok(count) = usize::try_from(count) else {
            crate::report::note(format!("{call}(\"{name}\") on {}: negative count {count}", props.what()));
            return kOfxStatErrBadIndex;
        };
        let Some(values) = read(count) else { return kOfxStatErrValue };
        status(props.plugin_set_all(name, values), props, name, call)
    })
}

/// A plugin's array of `count` items as a slice (empty when `count` is 0).
///
/// # Safety
/// `values` must be null or valid for `count` reads of `T`.
unsafe fn slice<'a, T>(values: *const T, count: usize) -> Option<&'a [T]> {
    if count == 0 {
        return Some(&[]);
    }
    if values.is_null() {
        return None;
    }
    // SAFETY: non-null and valid for `count` items per the caller's contract.
    Some(unsafe { std::slice::from_raw_parts(values, count) })
}

unsafe extern "C" fn set_pointer_n(
    set: OfxPropertySetHandle,
    name: *const c_char,
    count: c_int,
    values: *const *mut c_void,
) -> OfxStatus {
    set_many(set, name, count, "propSetPointerN", |n| {
        // SAFETY: the API passes an array of `count` pointers.
        let v = unsafe { slice(values, n) }?;
        Some(PropValues::Pointer(v.iter().map(|p| *p as usize).collect()))
    })
}

unsafe extern "C" fn set_string_n(
    set: OfxPropertySetHandle,
    name: *const c_char,
    count: c_int,
    values: *const *const c_char,
) -> OfxStatus {
    set_many(set, name, count, "propSetStringN", |n| {
        // SAFETY: the API passes an array of `count` C strings.
        let v = unsafe { slice(values, n) }?;
        let strings = v.iter().map(|s| {
            // SAFETY: each element is a NUL-terminated string (null is refused).
            (!s.is_null()).then(|| unsafe { CStr::from_ptr(*s) }.to_owned())
        });
        Some(PropValues::String(strings.collect::<Option<Vec<_>>>()?))
    })
}

unsafe extern "C" fn set_double_n(
    set: OfxPropertySetHandle,
    name: *const c_char,
    count: c_int,
    values: *const c_double,
) -> OfxStatus {
    set_many(set, name, count, "propSetDoubleN", |n| {
        // SAFETY: the API passes an array of `count` doubles.
        Some(PropValues::Double(unsafe { slice(values, n) }?.to_vec()))
    })
}

unsafe extern "C" fn set_int_n(
    set: OfxPropertySetHandle,
    name: *const c_char,
    count: c_int,
    values: *const c_int,
) -> OfxStatus {
    set_many(set, name, count, "propSetIntN", |n| {
        // SAFETY: the API passes an array of `count` ints.
        Some(PropValues::Int(unsafe { slice(values, n) }?.to_vec()))
    })
}

/// Reads values `0..count` (or just `index` when `count` is `None`) and hands each to `write`.
fn get_values(
    set: OfxPropertySetHandle,
    name: *const c_char,
    first: c_int,
    count: Option<c_int>,
    asked: PropType,
    call: &str,
    mut write: impl FnMut(usize, RawValue) -> bool,
) -> OfxStatus {
    guarded(|| {
        // SAFETY: `name` comes from the plugin, which passes a C string per the API.
        let (props, name) = match unsafe { target(set, name, call) } {
            Ok(found) => found,
            Err(status) => return status,
        };
        let indices = match count {
            Some(count) if count < 0 => {
                return status(
                    Err(PropError::BadIndex { index: count.into(), dimension: 0 }),
                    props,
                    name,
                    call,
                );
            }
            Some(count) => 0..count,
            None => first..first + 1,
        };
        for (slot, index) in indices.enumerate() {
            match props.plugin_get(name, index, asked) {
                Ok(value) => {
                    if !write(slot, value) {
                        crate::report::note(format!(
                            "{call}(\"{name}\") on {}: null output pointer",
                            props.what()
                        ));
                        return kOfxStatErrValue;
                    }
                }
                Err(err) => return status(Err(err), props, name, call),
            }
        }
        kOfxStatOK
    })
}

unsafe extern "C" fn get_pointer(
    set: OfxPropertySetHandle,
    name: *const c_char,
    index: c_int,
    out: *mut *mut c_void,
) -> OfxStatus {
    get_values(set, name, index, None, PropType::Pointer, "propGetPointer", |_, v| match v {
        // SAFETY: `out` is the plugin's output pointer (null checked by `write_out`).
        RawValue::Pointer(p) => unsafe { write_out(out, p as *mut c_void) },
        _ => false,
    })
}

unsafe extern "C" fn get_string(
    set: OfxPropertySetHandle,
    name: *const c_char,
    index: c_int,
    out: *mut *mut c_char,
) -> OfxStatus {
    get_values(set, name, index, None, PropType::String, "propGetString", |_, v| match v {
        // SAFETY: as above; the string stays owned by the set.
        RawValue::String(p) => unsafe { write_out(out, p.cast_mut()) },
        _ => false,
    })
}

unsafe extern "C" fn get_double(
    set: OfxPropertySetHandle,
    name: *const c_char,
    index: c_int,
    out: *mut c_double,
) -> OfxStatus {
    get_values(set, name, index, None, PropType::Double, "propGetDouble", |_, v| match v {
        // SAFETY: as above.
        RawValue::Double(d) => unsafe { write_out(out, d) },
        _ => false,
    })
}

unsafe extern "C" fn get_int(
    set: OfxPropertySetHandle,
    name: *const c_char,
    index: c_int,
    out: *mut c_int,
) -> OfxStatus {
    get_values(set, name, index, None, PropType::Int, "propGetInt", |_, v| match v {
        // SAFETY: as above.
        RawValue::Int(i) => unsafe { write_out(out, i) },
        _ => false,
    })
}

unsafe extern "C" fn get_pointer_n(
    set: OfxPropertySetHandle,
    name: *const c_char,
    count: c_int,
    out: *mut *mut c_void,
) -> OfxStatus {
    get_values(set, name, 0, Some(count), PropType::Pointer, "propGetPointerN", |slot, v| match v {
        // SAFETY: the API passes an array of `count` slots; `slot < count`.
        RawValue::Pointer(p) => !out.is_null() && unsafe { write_out(out.add(slot), p as *mut c_void) },
        _ => false,
    })
}

unsafe extern "C" fn get_string_n(
    set: OfxPropertySetHandle,
    name: *const c_char,
    count: c_int,
    out: *mut *mut c_char,
) -> OfxStatus {
    get_values(set, name, 0, Some(count), PropType::String, "propGetStringN", |slot, v| match v {
        // SAFETY: as above.
        RawValue::String(p) => !out.is_null() && unsafe { write_out(out.add(slot), p.cast_mut()) },
        _ => false,
    })
}

unsafe extern "C" fn get_double_n(
    set: OfxPropertySetHandle,
    name: *const c_char,
    count: c_int,
    out: *mut c_double,
) -> OfxStatus {
    get_values(set, name, 0, Some(count), PropType::Double, "propGetDoubleN", |slot, v| match v {
        // SAFETY: as above.
        RawValue::Double(d) => !out.is_null() && unsafe { write_out(out.add(slot), d) },
        _ => false,
    })
}

unsafe extern "C" fn get_int_n(
    set: OfxPropertySetHandle,
    name: *const c_char,
    count: c_int,
    out: *mut c_int,
) -> OfxStatus {
    get_values(set, name, 0, Some(count), PropType::Int, "propGetIntN", |slot, v| match v {
        // SAFETY: as above.
        RawValue::Int(i) => !out.is_null() && unsafe { write_out(out.add(slot), i) },
        _ => false,
    })
}

unsafe extern "C" fn reset(set: OfxPropertySetHandle, name: *const c_char) -> OfxStatus {
    guarded(|| {
        // SAFETY: `name` comes from the plugin, which passes a C string per the API.
        let (props, name) = match unsafe { target(set, name, "propReset") } {
            Ok(found) => found,
            Err(status) => return status,
        };
        status(props.reset(name), props, name, "propReset")
    })
}

unsafe extern "C" fn get_dimension(
    set: OfxPropertySetHandle,
    name: *const c_char,
    out: *mut c_int,
) -> OfxStatus {
    guarded(|| {
        // SAFETY: `name` comes from the plugin, which passes a C string per the API.
        let (props, name) = match unsafe { target(set, name, "propGetDimension") } {
            Ok(found) => found,
            Err(status) => return status,
        };
        match props.dimension(name) {
            Ok(n) => {
                let n = c_int::try_from(n).unwrap_or(c_int::MAX);
                // SAFETY: the plugin's output pointer, null-checked.
                if unsafe { write_out(out, n) } { kOfxStatOK } else { kOfxStatErrValue }
            }
            Err(err) => status(Err(err), props, name, "propGetDimension"),
        }
    })
}
