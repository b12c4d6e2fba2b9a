//! `OfxImageEffectSuite` v1: effects, clips, images and image memory.

use std::collections::HashMap;
use std::ffi::{c_char, c_int, c_void};
use std::sync::{LazyLock, Mutex};

use interaxial_ofx_abi::*;

use super::{guarded, text, write_out};
use crate::effect::{Clip, Effect, lock, name, strings};
use crate::handles::{Owned, resolve};
use crate::props::{Openness, PropValues, PropertySet};

pub(crate) static SUITE: OfxImageEffectSuiteV1 = OfxImageEffectSuiteV1 {
    getPropertySet: Some(get_property_set),
    getParamSet: Some(get_param_set),
    clipDefine: Some(clip_define),
    clipGetHandle: Some(clip_get_handle),
    clipGetPropertySet: Some(clip_get_property_set),
    clipGetImage: Some(clip_get_image),
    clipReleaseImage: Some(clip_release_image),
    clipGetRegionOfDefinition: Some(clip_get_region_of_definition),
    abort: Some(abort),
    imageMemoryAlloc: Some(image_memory_alloc),
    imageMemoryFree: Some(image_memory_free),
    imageMemoryLock: Some(image_memory_lock),
    imageMemoryUnlock: Some(image_memory_unlock),
};

/// The effect behind a handle.
///
/// # Safety
/// The reference must not outlive the current plugin call.
pub(crate) unsafe fn effect<'a>(handle: *const c_void, call: &str) -> Result<&'a Effect, OfxStatus> {
    // SAFETY: forwarded contract.
    unsafe { resolve::<Effect>(handle) }.ok_or_else(|| {
        crate::report::note(format!("{call}: not an effect handle ({handle:p})"));
        kOfxStatErrBadHandle
    })
}

/// The clip behind a handle.
///
/// # Safety
/// The reference must not outlive the current plugin call.
pub(crate) unsafe fn clip<'a>(handle: OfxImageClipHandle, call: &str) -> Result<&'a Clip, OfxStatus> {
    // SAFETY: forwarded contract.
    unsafe { resolve::<Clip>(handle.cast_const().cast()) }.ok_or_else(|| {
        crate::report::note(format!("{call}: not a clip handle ({handle:p})"));
        kOfxStatErrBadHandle
    })
}

fn status_of(result: Result<(), OfxStatus>) -> OfxStatus {
    result.err().unwrap_or(kOfxStatOK)
}

fn put<T>(out: *mut T, value: T) -> Result<(), OfxStatus> {
    // SAFETY: `out` is the plugin's output pointer; `write_out` checks it for null.
    if unsafe { write_out(out, value) } { Ok(()) } else { Err(kOfxStatErrValue) }
}

unsafe extern "C" fn get_property_set(
    handle: OfxImageEffectHandle,
    out: *mut OfxPropertySetHandle,
) -> OfxStatus {
    guarded(|| {
        status_of((|| {
            // SAFETY: used only during this call.
            let effect = unsafe { effect(handle.cast_const().cast(), "getPropertySet") }?;
            put(out, effect.props.handle())
        })())
    })
}

unsafe extern "C" fn get_param_set(handle: OfxImageEffectHandle, out: *mut OfxParamSetHandle) -> OfxStatus {
    guarded(|| {
        status_of((|| {
            // SAFETY: used only during this call.
            let effect = unsafe { effect(handle.cast_const().cast(), "getParamSet") }?;
            put(out, effect.params.handle())
        })())
    })
}

unsafe extern "C" fn clip_define(
    handle: OfxImageEffectHandle,
    clip_name: *const c_char,
    out: *mut OfxPropertySetHandle,
) -> OfxStatus {
    guarded(|| {
        status_of((|| {
            // SAFETY: used only during this call.
            let effect = unsafe { effect(handle.cast_const().cast(), "clipDefine") }?;
            // SAFETY: the plugin passes a C string per the API.
            let clip_name = unsafe { text(clip_name) }.ok_or(kOfxStatErrValue)?;
            if effect.is_instance {
                crate::report::note(format!("clipDefine(\"{clip_name}\") on an instance of {}", effect.what));
                return Err(kOfxStatErrBadHandle);
            }
            let mut clips = lock(&effect.clips);
            if let Some(existing) = clips.iter().find(|c| c.name == clip_name) {
                crate::report::note(format!("{}: clip {clip_name} defined twice", effect.what));
                put(out, existing.props.handle())?;
                return Err(kOfxStatErrExists);
            }
            let clip = Owned::new(Clip::descriptor(clip_name, &effect.what));
            let props = clip.props.handle();
            clips.push(clip);
            if out.is_null() { Ok(()) } else { put(out, props) }
        })())
    })
}

unsafe extern "C" fn clip_get_handle(
    handle: OfxImageEffectHandle,
    clip_name: *const c_char,
    out: *mut OfxImageClipHandle,
    props_out: *mut OfxPropertySetHandle,
) -> OfxStatus {
    guarded(|| {
        status_of((|| {
            // SAFETY: used only during this call.
            let effect = unsafe { effect(handle.cast_const().cast(), "clipGetHandle") }?;
            // SAFETY: the plugin passes a C string per the API.
            let clip_name = unsafe { text(clip_name) }.ok_or(kOfxStatErrValue)?;
            let found = effect.with_clip(clip_name, |clip| (clip.handle(), clip.props.handle()));
            let Some((clip, props)) = found else {
                crate::report::note(format!("{}: clipGetHandle(\"{clip_name}\"): no such clip", effect.what));
                return Err(kOfxStatErrUnknown);
            };
            put(out, clip)?;
            if !props_out.is_null() {
                put(props_out, props)?;
            }
            Ok(())
        })())
    })
}

unsafe extern "C" fn clip_get_property_set(
    handle: OfxImageClipHandle,
    out: *mut OfxPropertySetHandle,
) -> OfxStatus {
    guarded(|| {
        status_of((|| {
            // SAFETY: used only during this call.
            let clip = unsafe { clip(handle, "clipGetPropertySet") }?;
            put(out, clip.props.handle())
        })())
    })
}

/// Images handed out and not yet released, by handle; the value names the clip's feed owner.
static IMAGES: LazyLock<Mutex<HashMap<usize, Owned<PropertySet>>>> = LazyLock::new(Default::default);

/// Fetches view `view` (`None`: the view being rendered) of a clip's current frame.
pub(crate) fn fetch_image(
    handle: OfxImageClipHandle,
    time: f64,
    view: Option<usize>,
    out: *mut OfxPropertySetHandle,
    call: &str,
) -> OfxStatus {
    fetch_plane(handle, time, view, None, out, call)
}

/// [`fetch_image`] of the colour plane (`plane` = `None`) or of an extra plane attached to the
/// clip (served for every view); `kOfxStatFailed` when the clip has no such plane.
pub(crate) fn fetch_plane(
    handle: OfxImageClipHandle,
    time: f64,
    view: Option<usize>,
    plane: Option<&str>,
    out: *mut OfxPropertySetHandle,
    call: &str,
) -> OfxStatus {
    guarded(|| {
        status_of((|| {
            // SAFETY: used only during this call.
            let clip = unsafe { clip(handle, call) }?;
            let time = clip.served_time(time);
            let mut current = lock(&clip.feed);
            let mut temporal = lock(&clip.temporal);
            let Some(current) = current.as_mut() else {
                return Err(kOfxStatFailed); // not connected, or not rendering
            };
            let other_frame = !time.is_finite() || (time - current.time).abs() > 0.5;
            let feed = match (other_frame, temporal.as_mut()) {
                (false, _) => current,
                (true, Some(temporal)) if time.is_finite() && current.is_input() => {
                    temporal.feed(&clip.name, time.round() as i64, current).map_err(|why| {
                        crate::report::note_allowed(format!("{call} at time {time}: {why}"));
                        kOfxStatFailed
                    })?
                }
                (true, _) => {
                    crate::report::note(format!(
                        "{call} on clip {} at time {time}: only frame {} is available",
                        clip.name, current.time
                    ));
                    return Err(kOfxStatFailed);
                }
            };
            let view = view.unwrap_or(feed.current_view);
            let (bounds, format, layout) = (feed.bounds(), feed.format, feed.layout());
            let planes = lock(&clip.planes);
            let buffer = match plane {
                None => feed.buffer(view),
                Some(plane) => {
                    let (_, image) = planes.iter().find(|(name, _)| name == plane).ok_or(kOfxStatFailed)?;
                    feed.plane_buffer(plane, image)
                }
            }
            .ok_or(kOfxStatFailed)?;
            // The bottom row's first pixel: where OpenFX image data points.
            let data = buffer[layout.bottom_row_offset..].as_mut_ptr();
            let image = PropertySet::new(format!("image of clip {}", clip.name), Openness::Closed);
            let bounds = PropValues::Int(bounds.to_vec());
            let define = |key: &std::ffi::CStr, values| image.define(name(key), values, true, false);
            define(kOfxPropType, strings(&[kOfxTypeImage]));
            define(kOfxImageEffectPropPixelDepth, PropValues::strings(&[format.depth.ofx_name()]));
            define(kOfxImageEffectPropComponents, PropValues::strings(&[format.components.ofx_name()]));
            define(
                kOfxImageEffectPropPreMultiplication,
                clip.props
                    .get_all(name(kOfxImageEffectPropPreMultiplication))
                    .unwrap_or_else(|| strings(&[kOfxImageUnPreMultiplied])),
            );
            define(kOfxImageEffectPropRenderScale, PropValues::Double(vec![1.0, 1.0]));
            define(kOfxImagePropPixelAspectRatio, PropValues::Double(vec![1.0]));
            define(kOfxImagePropData, PropValues::Pointer(vec![data as usize]));
            define(kOfxImagePropBounds, bounds.clone());
            define(kOfxImagePropRegionOfDefinition, bounds);
            define(kOfxImagePropRowBytes, PropValues::Int(vec![layout.row_bytes as i32]));
            define(kOfxImagePropField, strings(&[kOfxImageFieldNone]));
            let id =
                format!("{}:{}:{view}:{}:{}", clip.name, feed.time, plane.unwrap_or(""), handle as usize);
            define(kOfxImagePropUniqueIdentifier, PropValues::strings(&[id]));
            let image = Owned::new(image);
            let image_handle: OfxPropertySetHandle = image.handle();
            put(out, image_handle)?;
            lock(&IMAGES).insert(image_handle as usize, image);
            Ok(())
        })())
    })
}

unsafe extern "C" fn clip_get_image(
    handle: OfxImageClipHandle,
    time: OfxTime,
    _region: *const OfxRectD,
    out: *mut OfxPropertySetHandle,
) -> OfxStatus {
    fetch_image(handle, time, None, out, "clipGetImage")
}

unsafe extern "C" fn clip_release_image(image: OfxPropertySetHandle) -> OfxStatus {
    guarded(|| match lock(&IMAGES).remove(&(image as usize)) {
        Some(_) => kOfxStatOK,
        None => {
            crate::report::note(format!("clipReleaseImage: not an image handle ({image:p})"));
            kOfxStatErrBadHandle
        }
    })
}

/// How many images are handed out and not released.
#[cfg(feature = "testing")]
pub(crate) fn live_images() -> usize {
    lock(&IMAGES).len()
}

/// Drops every image still held (called after each action: a plugin that forgets to release
/// an image must not keep the frame's buffers alive).
pub(crate) fn release_leaked_images(what: &str) {
    let leaked = std::mem::take(&mut *lock(&IMAGES));
    if !leaked.is_empty() {
        crate::report::note(format!("{what}: {} image(s) not released after render", leaked.len()));
    }
}

/// The region of definition of a clip's current frame, or an empty rectangle.
pub(crate) fn region_of_definition(handle: OfxImageClipHandle, out: *mut OfxRectD, call: &str) -> OfxStatus {
    guarded(|| {
        status_of((|| {
            // SAFETY: used only during this call.
            let clip = unsafe { clip(handle, call) }?;
            let rect = match lock(&clip.feed).as_ref() {
                Some(feed) => {
                    let [x1, y1, x2, y2] = feed.bounds().map(f64::from);
                    OfxRectD { x1, y1, x2, y2 }
                }
                None => OfxRectD::default(),
            };
            put(out, rect)
        })())
    })
}

unsafe extern "C" fn clip_get_region_of_definition(
    handle: OfxImageClipHandle,
    _time: OfxTime,
    out: *mut OfxRectD,
) -> OfxStatus {
    region_of_definition(handle, out, "clipGetRegionOfDefinition")
}

unsafe extern "C" fn abort(_handle: OfxImageEffectHandle) -> c_int {
    0
}

/// A block of image memory (`OfxImageMemoryHandle`).
static IMAGE_MEMORY: LazyLock<Mutex<HashMap<usize, Box<[u64]>>>> = LazyLock::new(Default::default);

unsafe extern "C" fn image_memory_alloc(
    _effect: OfxImageEffectHandle,
    bytes: usize,
    out: *mut OfxImageMemoryHandle,
) -> OfxStatus {
    guarded(|| {
        let words = bytes.div_ceil(8).max(1);
        let mut block = Vec::new();
        if block.try_reserve_exact(words).is_err() {
            return kOfxStatErrMemory;
        }
        block.resize(words, 0u64);
        let block = block.into_boxed_slice();
        let handle = block.as_ptr() as usize;
        lock(&IMAGE_MEMORY).insert(handle, block);
        status_of(put(out, handle as OfxImageMemoryHandle))
    })
}

unsafe extern "C" fn image_memory_free(handle: OfxImageMemoryHandle) -> OfxStatus {
    guarded(|| match lock(&IMAGE_MEMORY).remove(&(handle as usize)) {
        Some(_) => kOfxStatOK,
        None => kOfxStatErrBadHandle,
    })
}

unsafe extern "C" fn image_memory_lock(handle: OfxImageMemoryHandle, out: *mut *mut c_void) -> OfxStatus {
    guarded(|| {
        let mut memory = lock(&IMAGE_MEMORY);
        let Some(block) = memory.get_mut(&(handle as usize)) else { return kOfxStatErrBadHandle };
        status_of(put(out, block.as_mut_ptr().cast::<c_void>()))
    })
}

unsafe extern "C" fn image_memory_unlock(handle: OfxImageMemoryHandle) -> OfxStatus {
    guarded(|| {
        if lock(&IMAGE_MEMORY).contains_key(&(handle as usize)) { kOfxStatOK } else { kOfxStatErrBadHandle }
    })
}
