//! The stereo extensions: Nuke's `FnOfxImageEffectPlaneSuite` v1/v2 (colour plane per view,
//! the extra planes attached to a clip, view names) and Sony Vegas's stereoscopic suite (image
//! per view). Several widely used stereo plugins check for both before rendering.

use std::ffi::{c_char, c_int};

use interaxial_ofx_abi::*;

use super::image_effect::{effect, fetch_image, fetch_plane, region_of_definition};
use super::{guarded, text, write_out};
use crate::effect::{lock, name};

pub(crate) static PLANE_V1: FnOfxImageEffectPlaneSuiteV1 =
    FnOfxImageEffectPlaneSuiteV1 { clipGetImagePlane: Some(get_plane_v1) };

pub(crate) static PLANE_V2: FnOfxImageEffectPlaneSuiteV2 = FnOfxImageEffectPlaneSuiteV2 {
    clipGetImagePlane: Some(get_plane_v2),
    clipGetRegionOfDefinition: Some(get_region_of_definition_v2),
    getViewName: Some(get_view_name),
    getViewCount: Some(get_view_count),
};

pub(crate) static VEGAS_STEREO: OfxVegasStereoscopicImageEffectSuiteV1 =
    OfxVegasStereoscopicImageEffectSuiteV1 { clipGetStereoscopicImage: Some(get_stereoscopic_image) };

/// The plane a plugin asks for: `None` for the colour plane, else the name of a plane attached
/// to the clip; `Err` for a null or non-UTF-8 name.
///
/// # Safety
/// `plane` must be null or a NUL-terminated string.
unsafe fn plane_of<'a>(plane: *const c_char) -> Result<Option<&'a str>, OfxStatus> {
    // SAFETY: forwarded contract.
    let plane = unsafe { text(plane) }.ok_or(kOfxStatFailed)?;
    Ok((plane != name(kFnOfxImagePlaneColour)).then_some(plane))
}

unsafe extern "C" fn get_plane_v1(
    clip: OfxImageClipHandle,
    time: OfxTime,
    plane: *const c_char,
    _region: *const OfxRectD,
    out: *mut OfxPropertySetHandle,
) -> OfxStatus {
    // SAFETY: the plugin passes a C string per the API.
    match unsafe { plane_of(plane) } {
        Ok(plane) => fetch_plane(clip, time, None, plane, out, "clipGetImagePlane (v1)"),
        Err(status) => status,
    }
}

fn view_index(view: c_int) -> Option<usize> {
    usize::try_from(view).ok()
}

unsafe extern "C" fn get_plane_v2(
    clip: OfxImageClipHandle,
    time: OfxTime,
    view: c_int,
    plane: *const c_char,
    _region: *const OfxRectD,
    out: *mut OfxPropertySetHandle,
) -> OfxStatus {
    // SAFETY: the plugin passes a C string per the API.
    let plane = match unsafe { plane_of(plane) } {
        Ok(plane) => plane,
        Err(status) => return status,
    };
    let Some(view) = view_index(view) else { return kOfxStatErrBadIndex };
    fetch_plane(clip, time, Some(view), plane, out, "clipGetImagePlane (v2)")
}

unsafe extern "C" fn get_region_of_definition_v2(
    clip: OfxImageClipHandle,
    _time: OfxTime,
    _view: c_int,
    out: *mut OfxRectD,
) -> OfxStatus {
    region_of_definition(clip, out, "clipGetRegionOfDefinition (plane suite v2)")
}

unsafe extern "C" fn get_view_name(
    handle: OfxImageEffectHandle,
    view: c_int,
    out: *mut *const c_char,
) -> OfxStatus {
    guarded(|| {
        // SAFETY: used only during this call.
        let effect = match unsafe { effect(handle.cast_const().cast(), "getViewName") } {
            Ok(effect) => effect,
            Err(status) => return status,
        };
        let views = lock(&effect.views);
        let Some(view_name) = view_index(view).and_then(|v| views.names.get(v)) else {
            return kOfxStatErrBadIndex;
        };
        // SAFETY: the plugin's output pointer; the name lives as long as the instance.
        if unsafe { write_out(out, view_name.as_ptr()) } { kOfxStatOK } else { kOfxStatErrValue }
    })
}

unsafe extern "C" fn get_view_count(handle: OfxImageEffectHandle, out: *mut c_int) -> OfxStatus {
    guarded(|| {
        // SAFETY: used only during this call.
        let effect = match unsafe { effect(handle.cast_const().cast(), "getViewCount") } {
            Ok(effect) => effect,
            Err(status) => return status,
        };
        let count = lock(&effect.views).names.len() as c_int;
        // SAFETY: the plugin's output pointer, null-checked.
        if unsafe { write_out(out, count) } { kOfxStatOK } else { kOfxStatErrValue }
    })
}

unsafe extern "C" fn get_stereoscopic_image(
    clip: OfxImageClipHandle,
    time: OfxTime,
    view: c_int,
    _region: *const OfxRectD,
    out: *mut OfxPropertySetHandle,
) -> OfxStatus {
    let Some(view) = view_index(view) else { return kOfxStatErrBadIndex };
    fetch_image(clip, time, Some(view), out, "clipGetStereoscopicImage")
}
