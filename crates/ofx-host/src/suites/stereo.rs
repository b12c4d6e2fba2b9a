//! The stereo extensions: Nuke's `FnOfxImageEffectPlaneSuite` v1/v2 (colour plane per view,
//! view names) and Sony Vegas's stereoscopic suite (image per view). Several widely used stereo
//! plugins check for both before rendering.

use std::ffi::{c_char, c_int};

use interaxial_ofx_abi::*;

use super::image_effect::{effect, fetch_image, region_of_definition};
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

/// Only the colour plane exists in this host.
///
/// # Safety
/// `plane` must be null or a NUL-terminated string.
unsafe fn is_colour_plane(plane: *const c_char) -> bool {
    // SAFETY: forwarded contract.
    let plane = unsafe { text(plane) };
    plane.is_some_and(|p| p == name(kFnOfxImagePlaneColour))
}

unsafe extern "C" fn get_plane_v1(
    clip: OfxImageClipHandle,
    time: OfxTime,
    plane: *const c_char,
    _region: *const OfxRectD,
    out: *mut OfxPropertySetHandle,
) -> OfxStatus {
    // SAFETY: the plugin passes a C string per the API.
    if !unsafe { is_colour_plane(plane) } {
        return kOfxStatFailed;
    }
    fetch_image(clip, time, None, out, "clipGetImagePlane (v1)")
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
    if !unsafe { is_colour_plane(plane) } {
        return kOfxStatFailed;
    }
    let Some(view) = view_index(view) else { return kOfxStatErrBadIndex };
    fetch_image(clip, time, Some(view), out, "clipGetImagePlane (v2)")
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
