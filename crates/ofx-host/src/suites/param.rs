//! `OfxParameterSuiteV1`: definition and lookup here; the variadic value entries come from the
//! C shim ([`crate::variadic`]). Parameters do not animate in this host: one value per parameter,
//! no keyframes.

use std::ffi::{c_char, c_int, c_uint};
use std::sync::OnceLock;

use interaxial_ofx_abi::*;

use super::{guarded, text, write_out};
use crate::effect::{Param, ParamSet, ParamValue, lock, value_shape};
use crate::handles::{Owned, resolve};

/// The suite, with the C shim's variadic entries.
pub(crate) fn suite() -> &'static OfxParameterSuiteV1 {
    static SUITE: OnceLock<OfxParameterSuiteV1> = OnceLock::new();
    SUITE.get_or_init(|| {
        let entries = crate::variadic::entries();
        OfxParameterSuiteV1 {
            paramDefine: Some(param_define),
            paramGetHandle: Some(param_get_handle),
            paramSetGetPropertySet: Some(param_set_get_property_set),
            paramGetPropertySet: Some(param_get_property_set),
            paramGetValue: Some(entries.param_get_value),
            paramGetValueAtTime: Some(entries.param_get_value_at_time),
            paramGetDerivative: Some(entries.param_get_derivative),
            paramGetIntegral: Some(entries.param_get_integral),
            paramSetValue: Some(entries.param_set_value),
            paramSetValueAtTime: Some(entries.param_set_value_at_time),
            paramGetNumKeys: Some(param_get_num_keys),
            paramGetKeyTime: Some(param_get_key_time),
            paramGetKeyIndex: Some(param_get_key_index),
            paramDeleteKey: Some(param_delete_key),
            paramDeleteAllKeys: Some(param_delete_all_keys),
            paramCopy: Some(param_copy),
            paramEditBegin: Some(param_edit_begin),
            paramEditEnd: Some(param_edit_end),
        }
    })
}

fn status_of(result: Result<(), OfxStatus>) -> OfxStatus {
    result.err().unwrap_or(kOfxStatOK)
}

fn put<T>(out: *mut T, value: T) -> Result<(), OfxStatus> {
    // SAFETY: the plugin's output pointer; `write_out` checks it for null.
    if unsafe { write_out(out, value) } { Ok(()) } else { Err(kOfxStatErrValue) }
}

/// # Safety
/// The reference must not outlive the current plugin call.
unsafe fn param_set<'a>(handle: OfxParamSetHandle, call: &str) -> Result<&'a ParamSet, OfxStatus> {
    // SAFETY: forwarded contract.
    unsafe { resolve::<ParamSet>(handle.cast_const().cast()) }.ok_or_else(|| {
        crate::report::note(format!("{call}: not a parameter set handle ({handle:p})"));
        kOfxStatErrBadHandle
    })
}

/// # Safety
/// The reference must not outlive the current plugin call.
pub(crate) unsafe fn param<'a>(handle: OfxParamHandle, call: &str) -> Result<&'a Param, OfxStatus> {
    // SAFETY: forwarded contract.
    unsafe { resolve::<Param>(handle.cast_const().cast()) }.ok_or_else(|| {
        crate::report::note(format!("{call}: not a parameter handle ({handle:p})"));
        kOfxStatErrBadHandle
    })
}

unsafe extern "C" fn param_define(
    set: OfxParamSetHandle,
    param_type: *const c_char,
    param_name: *const c_char,
    out: *mut OfxPropertySetHandle,
) -> OfxStatus {
    guarded(|| {
        status_of((|| {
            // SAFETY: used only during this call.
            let set = unsafe { param_set(set, "paramDefine") }?;
            // SAFETY: the plugin passes C strings per the API.
            let (param_type, param_name) = unsafe { (text(param_type), text(param_name)) };
            let (Some(param_type), Some(param_name)) = (param_type, param_name) else {
                crate::report::note(format!("paramDefine on {}: null or non-UTF-8 type or name", set.what));
                return Err(kOfxStatErrValue);
            };
            let Some(shape) = value_shape(param_type) else {
                crate::report::note(format!(
                    "{}: parameter {param_name} has unknown type {param_type}",
                    set.what
                ));
                return Err(kOfxStatErrUnknown);
            };
            let mut params = lock(&set.params);
            if params.iter().any(|p| p.name == param_name) {
                crate::report::note(format!("{}: parameter {param_name} defined twice", set.what));
                return Err(kOfxStatErrExists);
            }
            let param = Owned::new(Param::descriptor(param_name, param_type, shape, &set.what));
            let props = param.props.handle();
            params.push(param);
            if out.is_null() { Ok(()) } else { put(out, props) }
        })())
    })
}

unsafe extern "C" fn param_get_handle(
    set: OfxParamSetHandle,
    param_name: *const c_char,
    out: *mut OfxParamHandle,
    props_out: *mut OfxPropertySetHandle,
) -> OfxStatus {
    guarded(|| {
        status_of((|| {
            // SAFETY: used only during this call.
            let set = unsafe { param_set(set, "paramGetHandle") }?;
            // SAFETY: the plugin passes a C string per the API.
            let param_name = unsafe { text(param_name) }.ok_or(kOfxStatErrValue)?;
            let params = lock(&set.params);
            let Some(param) = params.iter().find(|p| p.name == param_name) else {
                crate::report::note(format!(
                    "{}: paramGetHandle(\"{param_name}\"): no such parameter",
                    set.what
                ));
                return Err(kOfxStatErrUnknown);
            };
            put(out, param.handle())?;
            if !props_out.is_null() {
                put(props_out, param.props.handle())?;
            }
            Ok(())
        })())
    })
}

unsafe extern "C" fn param_set_get_property_set(
    set: OfxParamSetHandle,
    out: *mut OfxPropertySetHandle,
) -> OfxStatus {
    guarded(|| {
        status_of((|| {
            // SAFETY: used only during this call.
            let set = unsafe { param_set(set, "paramSetGetPropertySet") }?;
            put(out, set.props.handle())
        })())
    })
}

unsafe extern "C" fn param_get_property_set(
    handle: OfxParamHandle,
    out: *mut OfxPropertySetHandle,
) -> OfxStatus {
    guarded(|| {
        status_of((|| {
            // SAFETY: used only during this call.
            let param = unsafe { param(handle, "paramGetPropertySet") }?;
            put(out, param.props.handle())
        })())
    })
}

unsafe extern "C" fn param_get_num_keys(handle: OfxParamHandle, out: *mut c_uint) -> OfxStatus {
    guarded(|| {
        status_of((|| {
            // SAFETY: used only during this call.
            let param = unsafe { param(handle, "paramGetNumKeys") }?;
            let count = lock(&param.keys).as_ref().map_or(0, |keys| keys.keys().len());
            put(out, count as c_uint)
        })())
    })
}

unsafe extern "C" fn param_get_key_time(handle: OfxParamHandle, nth: c_uint, out: *mut OfxTime) -> OfxStatus {
    // SAFETY: used only during this call.
    guarded(|| match unsafe { param(handle, "paramGetKeyTime") } {
        Ok(param) => {
            let time = lock(&param.keys).as_ref().and_then(|keys| keys.keys().get(nth as usize).map(|k| k.0));
            match time {
                Some(time) => status_of(put(out, time)),
                None => kOfxStatErrBadIndex,
            }
        }
        Err(status) => status,
    })
}

unsafe extern "C" fn param_get_key_index(
    handle: OfxParamHandle,
    _time: OfxTime,
    _direction: c_int,
    _out: *mut c_int,
) -> OfxStatus {
    // SAFETY: used only during this call.
    guarded(|| match unsafe { param(handle, "paramGetKeyIndex") } {
        Ok(_) => kOfxStatFailed, // no keyframe in any direction
        Err(status) => status,
    })
}

unsafe extern "C" fn param_delete_key(handle: OfxParamHandle, _time: OfxTime) -> OfxStatus {
    // SAFETY: used only during this call.
    guarded(|| match unsafe { param(handle, "paramDeleteKey") } {
        Ok(_) => kOfxStatErrBadIndex,
        Err(status) => status,
    })
}

unsafe extern "C" fn param_delete_all_keys(handle: OfxParamHandle) -> OfxStatus {
    // SAFETY: used only during this call.
    guarded(|| status_of(unsafe { param(handle, "paramDeleteAllKeys") }.map(|_| ())))
}

unsafe extern "C" fn param_copy(
    to: OfxParamHandle,
    from: OfxParamHandle,
    _offset: OfxTime,
    _range: *const OfxRangeD,
) -> OfxStatus {
    guarded(|| {
        status_of((|| {
            // SAFETY: used only during this call.
            let (to, from) = unsafe { (param(to, "paramCopy")?, param(from, "paramCopy")?) };
            if to.shape != from.shape {
                return Err(kOfxStatErrValue);
            }
            let value: ParamValue = lock(&from.value).clone();
            *lock(&to.value) = value;
            Ok(())
        })())
    })
}

unsafe extern "C" fn param_edit_begin(set: OfxParamSetHandle, _label: *const c_char) -> OfxStatus {
    // SAFETY: used only during this call.
    guarded(|| status_of(unsafe { param_set(set, "paramEditBegin") }.map(|_| ())))
}

unsafe extern "C" fn param_edit_end(set: OfxParamSetHandle) -> OfxStatus {
    // SAFETY: used only during this call.
    guarded(|| status_of(unsafe { param_set(set, "paramEditEnd") }.map(|_| ())))
}
