//! A minimal in-test OpenFX host: property sets, effects, clips, parameters and images held
//! in Rust objects whose addresses are the handles the plugin sees. It provides the property,
//! image-effect, parameter and message suites, and (when asked) the Nuke plane suite v2 with
//! two views; no memory or multithread suite, which the plugin must tolerate.
//!
//! The C-variadic slots (`paramGetValueAtTime`, `message`) cannot be defined in stable Rust;
//! they are fixed-arity functions cast to the variadic pointer type. That matches the calls
//! the plugin makes (pointer arguments only after the named ones) on the x86-64 and AArch64
//! System V ABIs, where variadic and fixed arguments travel in the same registers; the tests
//! using this host are limited to those targets.
#![allow(unsafe_code, dead_code)]

use std::collections::HashMap;
use std::ffi::{CStr, CString, c_char, c_double, c_int, c_void};
use std::path::PathBuf;
use std::sync::atomic::{AtomicIsize, Ordering};
use std::sync::{Mutex, OnceLock};

use interaxial_ofx_abi::*;

/// One property value.
#[derive(Debug, Clone)]
pub enum Prop {
    Int(Vec<i32>),
    Double(Vec<f64>),
    Str(Vec<CString>),
    Ptr(Vec<usize>),
}

/// A property set; its address is its handle.
#[derive(Debug, Default)]
pub struct PropSet {
    map: Mutex<HashMap<String, Prop>>,
}

impl PropSet {
    pub fn handle(&self) -> OfxPropertySetHandle {
        std::ptr::from_ref(self).cast_mut().cast()
    }

    pub fn set(&self, name: &CStr, prop: Prop) {
        self.map.lock().unwrap().insert(name.to_string_lossy().into_owned(), prop);
    }

    pub fn set_str(&self, name: &CStr, value: &CStr) {
        self.set(name, Prop::Str(vec![value.to_owned()]));
    }

    pub fn set_int(&self, name: &CStr, value: i32) {
        self.set(name, Prop::Int(vec![value]));
    }

    pub fn get(&self, name: &str) -> Option<Prop> {
        self.map.lock().unwrap().get(name).cloned()
    }

    pub fn strings(&self, name: &str) -> Vec<String> {
        match self.get(name) {
            Some(Prop::Str(values)) => values.iter().map(|v| v.to_string_lossy().into_owned()).collect(),
            _ => Vec::new(),
        }
    }

    pub fn string(&self, name: &str) -> Option<String> {
        self.strings(name).into_iter().next()
    }

    pub fn ints(&self, name: &str) -> Vec<i32> {
        match self.get(name) {
            Some(Prop::Int(values)) => values,
            _ => Vec::new(),
        }
    }

    pub fn doubles(&self, name: &str) -> Vec<f64> {
        match self.get(name) {
            Some(Prop::Double(values)) => values,
            Some(Prop::Int(values)) => values.into_iter().map(f64::from).collect(),
            _ => Vec::new(),
        }
    }

    pub fn pointer(&self, name: &str) -> usize {
        match self.get(name) {
            Some(Prop::Ptr(values)) => values.first().copied().unwrap_or(0),
            _ => 0,
        }
    }

    fn with<R>(&self, name: *const c_char, f: impl FnOnce(&mut HashMap<String, Prop>, String) -> R) -> R {
        // SAFETY: the plugin passes NUL-terminated property names.
        let name = unsafe { CStr::from_ptr(name) }.to_string_lossy().into_owned();
        f(&mut self.map.lock().unwrap(), name)
    }
}

/// Resolves a property-set handle (null → None).
fn props<'a>(handle: OfxPropertySetHandle) -> Option<&'a PropSet> {
    // SAFETY: every property handle this host gives out is the address of a live `PropSet`.
    unsafe { handle.cast::<PropSet>().as_ref() }
}

macro_rules! setter {
    ($fn_name:ident, $value_ty:ty, $variant:ident, $convert:expr, $default:expr) => {
        unsafe extern "C" fn $fn_name(
            h: OfxPropertySetHandle,
            name: *const c_char,
            index: c_int,
            value: $value_ty,
        ) -> OfxStatus {
            let Some(set) = props(h) else { return kOfxStatErrBadHandle };
            let Ok(index) = usize::try_from(index) else { return kOfxStatErrBadIndex };
            let converted = $convert(value);
            set.with(name, |map, name| {
                let entry = map.entry(name).or_insert(Prop::$variant(Vec::new()));
                if !matches!(entry, Prop::$variant(_)) {
                    *entry = Prop::$variant(Vec::new());
                }
                if let Prop::$variant(values) = entry {
                    if values.len() <= index {
                        values.resize(index + 1, $default);
                    }
                    values[index] = converted;
                }
            });
            kOfxStatOK
        }
    };
}

setter!(prop_set_int, c_int, Int, |v| v, 0);
setter!(prop_set_double, c_double, Double, |v| v, 0.0);
setter!(prop_set_pointer, *mut c_void, Ptr, |v: *mut c_void| v as usize, 0);
// SAFETY (in the closure): the plugin passes a NUL-terminated string; the host copies it.
setter!(
    prop_set_string,
    *const c_char,
    Str,
    |v: *const c_char| unsafe { CStr::from_ptr(v) }.to_owned(),
    CString::default()
);

unsafe extern "C" fn prop_set_double_n(
    h: OfxPropertySetHandle,
    name: *const c_char,
    count: c_int,
    values: *const c_double,
) -> OfxStatus {
    let Some(set) = props(h) else { return kOfxStatErrBadHandle };
    // SAFETY: the plugin passes `count` doubles.
    let values = unsafe { std::slice::from_raw_parts(values, count.max(0) as usize) }.to_vec();
    set.with(name, |map, name| map.insert(name, Prop::Double(values)));
    kOfxStatOK
}

unsafe extern "C" fn prop_set_int_n(
    h: OfxPropertySetHandle,
    name: *const c_char,
    count: c_int,
    values: *const c_int,
) -> OfxStatus {
    let Some(set) = props(h) else { return kOfxStatErrBadHandle };
    // SAFETY: the plugin passes `count` ints.
    let values = unsafe { std::slice::from_raw_parts(values, count.max(0) as usize) }.to_vec();
    set.with(name, |map, name| map.insert(name, Prop::Int(values)));
    kOfxStatOK
}

fn get_one(
    h: OfxPropertySetHandle,
    name: *const c_char,
    index: c_int,
    write: impl FnOnce(&Prop, usize) -> Option<()>,
) -> OfxStatus {
    let Some(set) = props(h) else { return kOfxStatErrBadHandle };
    set.with(name, |map, name| match map.get(&name) {
        None => kOfxStatErrUnknown,
        Some(prop) => match usize::try_from(index).ok().and_then(|index| write(prop, index)) {
            Some(()) => kOfxStatOK,
            None => kOfxStatErrBadIndex,
        },
    })
}

unsafe extern "C" fn prop_get_int(
    h: OfxPropertySetHandle,
    name: *const c_char,
    index: c_int,
    out: *mut c_int,
) -> OfxStatus {
    get_one(h, name, index, |prop, index| match prop {
        // SAFETY: `out` is the plugin's valid out pointer.
        Prop::Int(values) => values.get(index).map(|v| unsafe { *out = *v }),
        _ => None,
    })
}

unsafe extern "C" fn prop_get_double(
    h: OfxPropertySetHandle,
    name: *const c_char,
    index: c_int,
    out: *mut c_double,
) -> OfxStatus {
    get_one(h, name, index, |prop, index| match prop {
        // SAFETY: `out` is the plugin's valid out pointer.
        Prop::Double(values) => values.get(index).map(|v| unsafe { *out = *v }),
        // SAFETY: as above.
        Prop::Int(values) => values.get(index).map(|v| unsafe { *out = f64::from(*v) }),
        _ => None,
    })
}

unsafe extern "C" fn prop_get_pointer(
    h: OfxPropertySetHandle,
    name: *const c_char,
    index: c_int,
    out: *mut *mut c_void,
) -> OfxStatus {
    get_one(h, name, index, |prop, index| match prop {
        // SAFETY: `out` is the plugin's valid out pointer.
        Prop::Ptr(values) => values.get(index).map(|v| unsafe { *out = *v as *mut c_void }),
        _ => None,
    })
}

unsafe extern "C" fn prop_get_string(
    h: OfxPropertySetHandle,
    name: *const c_char,
    index: c_int,
    out: *mut *mut c_char,
) -> OfxStatus {
    get_one(h, name, index, |prop, index| match prop {
        // SAFETY: `out` is the plugin's valid out pointer; the string lives in the set until
        // the property is overwritten.
        Prop::Str(values) => values.get(index).map(|v| unsafe { *out = v.as_ptr().cast_mut() }),
        _ => None,
    })
}

unsafe extern "C" fn prop_get_double_n(
    h: OfxPropertySetHandle,
    name: *const c_char,
    count: c_int,
    out: *mut c_double,
) -> OfxStatus {
    for index in 0..count {
        // SAFETY: the plugin's out array has `count` elements.
        let status = unsafe { prop_get_double(h, name, index, out.add(index as usize)) };
        if status != kOfxStatOK {
            return status;
        }
    }
    kOfxStatOK
}

unsafe extern "C" fn prop_get_int_n(
    h: OfxPropertySetHandle,
    name: *const c_char,
    count: c_int,
    out: *mut c_int,
) -> OfxStatus {
    for index in 0..count {
        // SAFETY: the plugin's out array has `count` elements.
        let status = unsafe { prop_get_int(h, name, index, out.add(index as usize)) };
        if status != kOfxStatOK {
            return status;
        }
    }
    kOfxStatOK
}

unsafe extern "C" fn prop_get_dimension(
    h: OfxPropertySetHandle,
    name: *const c_char,
    out: *mut c_int,
) -> OfxStatus {
    let Some(set) = props(h) else { return kOfxStatErrBadHandle };
    set.with(name, |map, name| match map.get(&name) {
        None => kOfxStatErrUnknown,
        Some(prop) => {
            let count = match prop {
                Prop::Int(v) => v.len(),
                Prop::Double(v) => v.len(),
                Prop::Str(v) => v.len(),
                Prop::Ptr(v) => v.len(),
            };
            // SAFETY: valid out pointer.
            unsafe { *out = count as c_int };
            kOfxStatOK
        }
    })
}

static PROPERTY_SUITE: OfxPropertySuiteV1 = OfxPropertySuiteV1 {
    propSetPointer: Some(prop_set_pointer),
    propSetString: Some(prop_set_string),
    propSetDouble: Some(prop_set_double),
    propSetInt: Some(prop_set_int),
    propSetPointerN: None,
    propSetStringN: None,
    propSetDoubleN: Some(prop_set_double_n),
    propSetIntN: Some(prop_set_int_n),
    propGetPointer: Some(prop_get_pointer),
    propGetString: Some(prop_get_string),
    propGetDouble: Some(prop_get_double),
    propGetInt: Some(prop_get_int),
    propGetPointerN: None,
    propGetStringN: None,
    propGetDoubleN: Some(prop_get_double_n),
    propGetIntN: Some(prop_get_int_n),
    propReset: None,
    propGetDimension: Some(prop_get_dimension),
};

/// A host image buffer: `bounds`, depth and components, rows bottom-up, with a positive or
/// negative row stride.
#[derive(Debug)]
pub struct Pixels {
    pub bounds: OfxRectI,
    pub depth: CString,
    pub components: CString,
    pub channels: usize,
    pub sample_bytes: usize,
    pub negative_stride: bool,
    pub data: Mutex<Vec<u8>>,
}

impl Pixels {
    pub fn new(bounds: OfxRectI, depth: &CStr, channels: usize, negative_stride: bool) -> Self {
        let sample_bytes = match depth.to_bytes() {
            b"OfxBitDepthByte" => 1,
            b"OfxBitDepthShort" => 2,
            _ => 4,
        };
        let components = match channels {
            1 => kOfxImageComponentAlpha,
            3 => kOfxImageComponentRGB,
            _ => kOfxImageComponentRGBA,
        };
        let (w, h) = ((bounds.x2 - bounds.x1) as usize, (bounds.y2 - bounds.y1) as usize);
        Self {
            bounds,
            depth: depth.to_owned(),
            components: components.to_owned(),
            channels,
            sample_bytes,
            negative_stride,
            data: Mutex::new(vec![0; w * h * channels * sample_bytes]),
        }
    }

    fn stride(&self) -> usize {
        (self.bounds.x2 - self.bounds.x1) as usize * self.channels * self.sample_bytes
    }

    fn height(&self) -> usize {
        (self.bounds.y2 - self.bounds.y1) as usize
    }

    /// Offset in `data` of absolute row `y`: row y1 first, or last with a negative stride.
    fn row_offset(&self, y: i32) -> usize {
        let row = (y - self.bounds.y1) as usize;
        let row = if self.negative_stride { self.height() - 1 - row } else { row };
        row * self.stride()
    }

    /// Sets sample `c` of absolute pixel `(x, y)` (value in [0, 1] for integer depths).
    pub fn set(&self, x: i32, y: i32, c: usize, value: f32) {
        let offset =
            self.row_offset(y) + ((x - self.bounds.x1) as usize * self.channels + c) * self.sample_bytes;
        let mut data = self.data.lock().unwrap();
        match self.sample_bytes {
            1 => data[offset] = (value.clamp(0.0, 1.0) * 255.0).round() as u8,
            2 => data[offset..offset + 2]
                .copy_from_slice(&((value.clamp(0.0, 1.0) * 65535.0).round() as u16).to_ne_bytes()),
            _ => data[offset..offset + 4].copy_from_slice(&value.to_ne_bytes()),
        }
    }

    /// Sample `c` of absolute pixel `(x, y)` as stored (integer depths as their integer value).
    pub fn get(&self, x: i32, y: i32, c: usize) -> f32 {
        let offset =
            self.row_offset(y) + ((x - self.bounds.x1) as usize * self.channels + c) * self.sample_bytes;
        let data = self.data.lock().unwrap();
        match self.sample_bytes {
            1 => f32::from(data[offset]),
            2 => f32::from(u16::from_ne_bytes([data[offset], data[offset + 1]])),
            _ => f32::from_ne_bytes(data[offset..offset + 4].try_into().unwrap()),
        }
    }

    /// Fills an image-properties set pointing at this buffer.
    fn describe(&self, image: &PropSet) {
        let mut data = self.data.lock().unwrap();
        let base = data.as_mut_ptr();
        let stride = self.stride() as isize;
        let (first_row, row_bytes) = if self.negative_stride {
            // SAFETY: the last row starts inside the buffer (height ≥ 1 when used).
            (unsafe { base.add(self.stride() * self.height().saturating_sub(1)) }, -stride)
        } else {
            (base, stride)
        };
        image.set(kOfxImagePropData, Prop::Ptr(vec![first_row as usize]));
        let b = self.bounds;
        image.set(kOfxImagePropBounds, Prop::Int(vec![b.x1, b.y1, b.x2, b.y2]));
        image.set(kOfxImagePropRegionOfDefinition, Prop::Int(vec![b.x1, b.y1, b.x2, b.y2]));
        image.set_int(kOfxImagePropRowBytes, row_bytes as i32);
        image.set_str(kOfxImageEffectPropPixelDepth, &self.depth);
        image.set_str(kOfxImageEffectPropComponents, &self.components);
        image.set(kOfxImageEffectPropRenderScale, Prop::Double(vec![1.0, 1.0]));
        image.set_str(kOfxImagePropField, kOfxImageFieldNone);
    }
}

/// A clip instance or descriptor.
#[derive(Debug)]
pub struct ClipObj {
    pub name: String,
    pub props: PropSet,
    /// Images by view (a mono clip has view 0 only).
    pub views: Mutex<Vec<(i32, std::sync::Arc<Pixels>)>>,
    /// Region of definition, canonical coordinates.
    pub rod: Mutex<OfxRectD>,
}

/// A parameter.
#[derive(Debug)]
pub struct ParamObj {
    pub name: String,
    pub kind: String,
    pub props: PropSet,
    pub value: Mutex<Option<f64>>,
}

/// An effect descriptor or instance. Clips and parameters are boxed: their addresses are
/// the handles the plugin holds, so they must not move when the lists grow.
#[allow(clippy::vec_box)]
#[derive(Debug, Default)]
pub struct EffectObj {
    pub props: PropSet,
    pub param_props: PropSet,
    pub clips: Mutex<Vec<Box<ClipObj>>>,
    pub params: Mutex<Vec<Box<ParamObj>>>,
}

impl EffectObj {
    pub fn handle(&self) -> *const c_void {
        std::ptr::from_ref(self).cast()
    }

    pub fn clip(&self, name: &str) -> Option<*const ClipObj> {
        self.clips
            .lock()
            .unwrap()
            .iter()
            .find(|clip| clip.name == name)
            .map(|clip| std::ptr::from_ref(&**clip))
    }

    pub fn with_clip<R>(&self, name: &str, f: impl FnOnce(&ClipObj) -> R) -> R {
        let clips = self.clips.lock().unwrap();
        f(clips.iter().find(|clip| clip.name == name).unwrap_or_else(|| panic!("no clip {name}")))
    }

    pub fn param(&self, name: &str) -> Option<(String, PropSet)> {
        let params = self.params.lock().unwrap();
        let param = params.iter().find(|param| param.name == name)?;
        let copy = PropSet::default();
        *copy.map.lock().unwrap() = param.props.map.lock().unwrap().clone();
        Some((param.kind.clone(), copy))
    }

    pub fn param_names(&self) -> Vec<String> {
        self.params.lock().unwrap().iter().map(|param| param.name.clone()).collect()
    }

    /// Sets a parameter's value (ints, booleans and choice indices as whole numbers).
    pub fn set_param(&self, name: &str, value: f64) {
        let params = self.params.lock().unwrap();
        let param =
            params.iter().find(|param| param.name == name).unwrap_or_else(|| panic!("no param {name}"));
        *param.value.lock().unwrap() = Some(value);
    }

    /// An instance with the clips and parameters of a described descriptor.
    pub fn instance_of(descriptor: &EffectObj, context: &CStr) -> Box<EffectObj> {
        let instance = Box::new(EffectObj::default());
        *instance.props.map.lock().unwrap() = descriptor.props.map.lock().unwrap().clone();
        instance.props.set_str(kOfxPropType, kOfxTypeImageEffectInstance);
        instance.props.set_str(kOfxImageEffectPropContext, context);
        instance.props.set(kOfxPropInstanceData, Prop::Ptr(vec![0]));
        for clip in descriptor.clips.lock().unwrap().iter() {
            let copy = new_clip(&clip.name);
            *copy.props.map.lock().unwrap() = clip.props.map.lock().unwrap().clone();
            copy.props.set_int(kOfxImageClipPropConnected, 0);
            instance.clips.lock().unwrap().push(copy);
        }
        for param in descriptor.params.lock().unwrap().iter() {
            let copy = Box::new(ParamObj {
                name: param.name.clone(),
                kind: param.kind.clone(),
                props: PropSet::default(),
                value: Mutex::new(None),
            });
            *copy.props.map.lock().unwrap() = param.props.map.lock().unwrap().clone();
            instance.params.lock().unwrap().push(copy);
        }
        instance
    }

    /// Connects a clip with images by view and their region of definition.
    pub fn connect(&self, name: &str, views: Vec<(i32, std::sync::Arc<Pixels>)>) {
        self.with_clip(name, |clip| {
            let b = views[0].1.bounds;
            *clip.rod.lock().unwrap() = OfxRectD {
                x1: f64::from(b.x1),
                y1: f64::from(b.y1),
                x2: f64::from(b.x2),
                y2: f64::from(b.y2),
            };
            *clip.views.lock().unwrap() = views;
            clip.props.set_int(kOfxImageClipPropConnected, 1);
        });
    }
}

fn new_clip(name: &str) -> Box<ClipObj> {
    let clip = Box::new(ClipObj {
        name: name.to_owned(),
        props: PropSet::default(),
        views: Mutex::new(Vec::new()),
        rod: Mutex::new(OfxRectD::default()),
    });
    clip.props.set_str(kOfxPropName, &CString::new(name).unwrap());
    clip.props.set_str(kOfxPropType, kOfxTypeClip);
    clip
}

fn effect<'a>(handle: OfxImageEffectHandle) -> Option<&'a EffectObj> {
    // SAFETY: every effect handle this host gives out is the address of a live `EffectObj`.
    unsafe { handle.cast::<EffectObj>().as_ref() }
}

fn clip<'a>(handle: OfxImageClipHandle) -> Option<&'a ClipObj> {
    // SAFETY: every clip handle is the address of a live boxed `ClipObj`.
    unsafe { handle.cast::<ClipObj>().as_ref() }
}

fn c_str(name: *const c_char) -> String {
    // SAFETY: the plugin passes NUL-terminated names.
    unsafe { CStr::from_ptr(name) }.to_string_lossy().into_owned()
}

unsafe extern "C" fn get_property_set(h: OfxImageEffectHandle, out: *mut OfxPropertySetHandle) -> OfxStatus {
    let Some(effect) = effect(h) else { return kOfxStatErrBadHandle };
    // SAFETY: valid out pointer.
    unsafe { *out = effect.props.handle() };
    kOfxStatOK
}

unsafe extern "C" fn get_param_set(h: OfxImageEffectHandle, out: *mut OfxParamSetHandle) -> OfxStatus {
    let Some(effect) = effect(h) else { return kOfxStatErrBadHandle };
    // SAFETY: valid out pointer; the parameter-set handle is the effect itself.
    unsafe { *out = h.cast() };
    let _ = effect;
    kOfxStatOK
}

unsafe extern "C" fn clip_define(
    h: OfxImageEffectHandle,
    name: *const c_char,
    out: *mut OfxPropertySetHandle,
) -> OfxStatus {
    let Some(effect) = effect(h) else { return kOfxStatErrBadHandle };
    let clip = new_clip(&c_str(name));
    // SAFETY: valid out pointer; the box stays in the effect.
    unsafe { *out = clip.props.handle() };
    effect.clips.lock().unwrap().push(clip);
    kOfxStatOK
}

unsafe extern "C" fn clip_get_handle(
    h: OfxImageEffectHandle,
    name: *const c_char,
    out: *mut OfxImageClipHandle,
    out_props: *mut OfxPropertySetHandle,
) -> OfxStatus {
    let Some(effect) = effect(h) else { return kOfxStatErrBadHandle };
    let Some(found) = effect.clip(&c_str(name)) else { return kOfxStatErrUnknown };
    // SAFETY: valid out pointers (the props one may be null).
    unsafe {
        *out = found.cast_mut().cast();
        if !out_props.is_null() {
            *out_props = (*found).props.handle();
        }
    }
    kOfxStatOK
}

unsafe extern "C" fn clip_get_property_set(
    h: OfxImageClipHandle,
    out: *mut OfxPropertySetHandle,
) -> OfxStatus {
    let Some(clip) = clip(h) else { return kOfxStatErrBadHandle };
    // SAFETY: valid out pointer.
    unsafe { *out = clip.props.handle() };
    kOfxStatOK
}

/// Images handed out and not yet released.
pub static LIVE_IMAGES: AtomicIsize = AtomicIsize::new(0);

fn hand_out(clip: &ClipObj, view: i32, out: *mut OfxPropertySetHandle) -> OfxStatus {
    let views = clip.views.lock().unwrap();
    let Some((_, pixels)) = views.iter().find(|(v, _)| *v == view) else { return kOfxStatFailed };
    let image = Box::new(PropSet::default());
    pixels.describe(&image);
    image.set_str(kOfxPropType, kOfxTypeImage);
    LIVE_IMAGES.fetch_add(1, Ordering::SeqCst);
    // SAFETY: valid out pointer; the box is reclaimed by `clip_release_image`.
    unsafe { *out = Box::into_raw(image).cast() };
    kOfxStatOK
}

unsafe extern "C" fn clip_get_image(
    h: OfxImageClipHandle,
    _time: OfxTime,
    _region: *const OfxRectD,
    out: *mut OfxPropertySetHandle,
) -> OfxStatus {
    let Some(clip) = clip(h) else { return kOfxStatErrBadHandle };
    hand_out(clip, 0, out)
}

unsafe extern "C" fn clip_release_image(h: OfxPropertySetHandle) -> OfxStatus {
    if h.is_null() {
        return kOfxStatErrBadHandle;
    }
    LIVE_IMAGES.fetch_sub(1, Ordering::SeqCst);
    // SAFETY: `h` came from `Box::into_raw` in `hand_out` and is released once.
    drop(unsafe { Box::from_raw(h.cast::<PropSet>()) });
    kOfxStatOK
}

unsafe extern "C" fn clip_get_rod(h: OfxImageClipHandle, _time: OfxTime, out: *mut OfxRectD) -> OfxStatus {
    let Some(clip) = clip(h) else { return kOfxStatErrBadHandle };
    // SAFETY: valid out pointer.
    unsafe { *out = *clip.rod.lock().unwrap() };
    kOfxStatOK
}

unsafe extern "C" fn abort(_h: OfxImageEffectHandle) -> c_int {
    0
}

static EFFECT_SUITE: OfxImageEffectSuiteV1 = OfxImageEffectSuiteV1 {
    getPropertySet: Some(get_property_set),
    getParamSet: Some(get_param_set),
    clipDefine: Some(clip_define),
    clipGetHandle: Some(clip_get_handle),
    clipGetPropertySet: Some(clip_get_property_set),
    clipGetImage: Some(clip_get_image),
    clipReleaseImage: Some(clip_release_image),
    clipGetRegionOfDefinition: Some(clip_get_rod),
    abort: Some(abort),
    imageMemoryAlloc: None,
    imageMemoryFree: None,
    imageMemoryLock: None,
    imageMemoryUnlock: None,
};

unsafe extern "C" fn param_define(
    h: OfxParamSetHandle,
    kind: *const c_char,
    name: *const c_char,
    out: *mut OfxPropertySetHandle,
) -> OfxStatus {
    let Some(effect) = effect(h.cast()) else { return kOfxStatErrBadHandle };
    let param = Box::new(ParamObj {
        name: c_str(name),
        kind: c_str(kind),
        props: PropSet::default(),
        value: Mutex::new(None),
    });
    param.props.set_str(kOfxParamPropType, &CString::new(param.kind.clone()).unwrap());
    // SAFETY: valid out pointer; the box stays in the effect.
    unsafe { *out = param.props.handle() };
    effect.params.lock().unwrap().push(param);
    kOfxStatOK
}

unsafe extern "C" fn param_get_handle(
    h: OfxParamSetHandle,
    name: *const c_char,
    out: *mut OfxParamHandle,
    out_props: *mut OfxPropertySetHandle,
) -> OfxStatus {
    let Some(effect) = effect(h.cast()) else { return kOfxStatErrBadHandle };
    let name = c_str(name);
    let params = effect.params.lock().unwrap();
    let Some(param) = params.iter().find(|param| param.name == name) else { return kOfxStatErrUnknown };
    // SAFETY: valid out pointers (props may be null).
    unsafe {
        *out = std::ptr::from_ref(&**param).cast_mut().cast();
        if !out_props.is_null() {
            *out_props = param.props.handle();
        }
    }
    kOfxStatOK
}

/// `paramGetValueAtTime(param, time, out)` for one-dimensional parameters.
unsafe extern "C" fn param_get_value_at_time_fixed(
    h: OfxParamHandle,
    _time: OfxTime,
    out: *mut c_void,
) -> OfxStatus {
    // SAFETY: parameter handles are addresses of live boxed `ParamObj`s.
    let Some(param) = (unsafe { h.cast::<ParamObj>().as_ref() }) else { return kOfxStatErrBadHandle };
    let value = param
        .value
        .lock()
        .unwrap()
        .unwrap_or_else(|| param.props.doubles("OfxParamPropDefault").first().copied().unwrap_or(0.0));
    // SAFETY: the plugin passes `double*` for double parameters and `int*` otherwise.
    unsafe {
        if param.kind == "OfxParamTypeDouble" {
            *out.cast::<f64>() = value;
        } else {
            *out.cast::<c_int>() = value as c_int;
        }
    }
    kOfxStatOK
}

fn param_suite() -> &'static OfxParameterSuiteV1 {
    static SUITE: OnceLock<OfxParameterSuiteV1> = OnceLock::new();
    SUITE.get_or_init(|| {
        type Fixed = unsafe extern "C" fn(OfxParamHandle, OfxTime, *mut c_void) -> OfxStatus;
        type Variadic = unsafe extern "C" fn(OfxParamHandle, OfxTime, ...) -> OfxStatus;
        // SAFETY: see the module doc: on the System V x86-64/AArch64 ABIs a call through the
        // variadic type with one pointer vararg passes it exactly like this fixed signature.
        let get_value_at_time =
            unsafe { std::mem::transmute::<Fixed, Variadic>(param_get_value_at_time_fixed) };
        OfxParameterSuiteV1 {
            paramDefine: Some(param_define),
            paramGetHandle: Some(param_get_handle),
            paramSetGetPropertySet: None,
            paramGetPropertySet: None,
            paramGetValue: None,
            paramGetValueAtTime: Some(get_value_at_time),
            paramGetDerivative: None,
            paramGetIntegral: None,
            paramSetValue: None,
            paramSetValueAtTime: None,
            paramGetNumKeys: None,
            paramGetKeyTime: None,
            paramGetKeyIndex: None,
            paramDeleteKey: None,
            paramDeleteAllKeys: None,
            paramCopy: None,
            paramEditBegin: None,
            paramEditEnd: None,
        }
    })
}

/// Messages the plugin posted.
pub static MESSAGES: Mutex<Vec<String>> = Mutex::new(Vec::new());

unsafe extern "C" fn message_fixed(
    _h: *mut c_void,
    _kind: *const c_char,
    _id: *const c_char,
    format: *const c_char,
    arg: *const c_char,
) -> OfxStatus {
    let format = c_str(format);
    let text = if format == "%s" { c_str(arg) } else { format };
    MESSAGES.lock().unwrap().push(text);
    kOfxStatOK
}

fn message_suite() -> &'static OfxMessageSuiteV1 {
    static SUITE: OnceLock<OfxMessageSuiteV1> = OnceLock::new();
    SUITE.get_or_init(|| {
        type Fixed = unsafe extern "C" fn(
            *mut c_void,
            *const c_char,
            *const c_char,
            *const c_char,
            *const c_char,
        ) -> OfxStatus;
        // SAFETY: as for `paramGetValueAtTime`: the plugin calls with format "%s" and one
        // `char*` vararg, passed like this fixed signature's fifth argument.
        let message = unsafe { std::mem::transmute::<Fixed, OfxMessageFn>(message_fixed) };
        OfxMessageSuiteV1 { message: Some(message) }
    })
}

unsafe extern "C" fn get_image_plane(
    h: OfxImageClipHandle,
    _time: OfxTime,
    view: c_int,
    plane: *const c_char,
    _region: *const OfxRectD,
    out: *mut OfxPropertySetHandle,
) -> OfxStatus {
    let Some(clip) = clip(h) else { return kOfxStatErrBadHandle };
    if c_str(plane) != "uk.co.thefoundry.OfxImagePlaneColour" {
        return kOfxStatErrUnsupported;
    }
    hand_out(clip, view, out)
}

unsafe extern "C" fn get_view_count(_h: OfxImageEffectHandle, out: *mut c_int) -> OfxStatus {
    // SAFETY: valid out pointer.
    unsafe { *out = 2 };
    kOfxStatOK
}

unsafe extern "C" fn get_stereoscopic_image(
    h: OfxImageClipHandle,
    _time: OfxTime,
    view: c_int,
    _region: *const OfxRectD,
    out: *mut OfxPropertySetHandle,
) -> OfxStatus {
    let Some(clip) = clip(h) else { return kOfxStatErrBadHandle };
    hand_out(clip, view, out)
}

static VEGAS_SUITE: OfxVegasStereoscopicImageEffectSuiteV1 =
    OfxVegasStereoscopicImageEffectSuiteV1 { clipGetStereoscopicImage: Some(get_stereoscopic_image) };

static PLANE_SUITE: FnOfxImageEffectPlaneSuiteV2 = FnOfxImageEffectPlaneSuiteV2 {
    clipGetImagePlane: Some(get_image_plane),
    clipGetRegionOfDefinition: None,
    getViewName: None,
    getViewCount: Some(get_view_count),
};

unsafe extern "C" fn fetch_suite(
    host: OfxPropertySetHandle,
    name: *const c_char,
    version: c_int,
) -> *const c_void {
    let views = props(host).map(|host| host.ints("test.views")).unwrap_or_default();
    let (nuke, vegas) = (views == [ViewSuite::Nuke as i32], views == [ViewSuite::Vegas as i32]);
    match (c_str(name).as_str(), version) {
        ("OfxPropertySuite", 1) => std::ptr::from_ref(&PROPERTY_SUITE).cast(),
        ("OfxImageEffectSuite", 1) => std::ptr::from_ref(&EFFECT_SUITE).cast(),
        ("OfxParameterSuite", 1) => std::ptr::from_ref(param_suite()).cast(),
        ("OfxMessageSuite", 1) => std::ptr::from_ref(message_suite()).cast(),
        ("uk.co.thefoundry.FnOfxImageEffectPlaneSuite", 2) if nuke => std::ptr::from_ref(&PLANE_SUITE).cast(),
        ("OfxVegasStereoscopicImageEffectSuite", 1) if vegas => std::ptr::from_ref(&VEGAS_SUITE).cast(),
        _ => std::ptr::null(),
    }
}

/// Which stereo extension the host offers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ViewSuite {
    /// None: a mono host (Resolve, MLT).
    None = 0,
    /// The Nuke plane suite v2 with two views.
    Nuke = 1,
    /// The Sony Vegas stereoscopic suite.
    Vegas = 2,
}

/// The host: its description and the `OfxHost` struct handed to `setHost`.
#[derive(Debug)]
pub struct Host {
    pub props: Box<PropSet>,
    pub ofx: Box<OfxHost>,
}

impl Host {
    /// A host offering `views` for stereo.
    pub fn new(views: ViewSuite) -> Self {
        let props = Box::new(PropSet::default());
        props.set_str(kOfxPropName, c"org.interaxial.testhost");
        props.set_str(kOfxPropType, kOfxTypeImageEffectHost);
        props.set_int(c"test.views", views as i32);
        let ofx = Box::new(OfxHost { host: props.handle(), fetchSuite: Some(fetch_suite) });
        Self { props, ofx }
    }
}

/// The plugin library, loaded.
#[derive(Debug)]
pub struct Plugin {
    _library: libloading::Library,
    pub plugins: Vec<OfxPlugin>,
}

/// The built `libinteraxial_ofx.so`. Cargo builds it into `deps/`, beside this test
/// executable, whenever it builds the test (the plugin crate is also an `rlib` for that).
pub fn library_path() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let deps = exe.parent().expect("the test executable's folder");
    deps.join(format!("{}interaxial_ofx{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX))
}

impl Plugin {
    pub fn load() -> Self {
        let path = library_path();
        // SAFETY: loading our own plugin library; its initialisers are Rust statics only.
        let library =
            unsafe { libloading::Library::new(&path) }.unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        // SAFETY: the symbols have the OpenFX signatures (checked by the ABI crate's types).
        let plugins = unsafe {
            let count = library.get::<OfxGetNumberOfPluginsFn>(b"OfxGetNumberOfPlugins").unwrap()();
            let get = library.get::<OfxGetPluginFn>(b"OfxGetPlugin").unwrap();
            (0..count).map(|n| *get(n)).collect()
        };
        Self { _library: library, plugins }
    }

    /// The plugin with this identifier.
    pub fn find(&self, identifier: &str) -> OfxPlugin {
        *self
            .plugins
            .iter()
            // SAFETY: identifiers are NUL-terminated strings owned by the loaded library.
            .find(|plugin| unsafe { CStr::from_ptr(plugin.pluginIdentifier) }.to_str() == Ok(identifier))
            .unwrap_or_else(|| panic!("no plugin {identifier}"))
    }

    pub fn identifiers(&self) -> Vec<String> {
        self.plugins
            .iter()
            // SAFETY: as in `find`.
            .map(|plugin| unsafe { CStr::from_ptr(plugin.pluginIdentifier) }.to_string_lossy().into_owned())
            .collect()
    }
}

/// Calls `plugin.mainEntry`.
pub fn call(
    plugin: &OfxPlugin,
    action: &CStr,
    effect: Option<&EffectObj>,
    in_args: Option<&PropSet>,
    out_args: Option<&PropSet>,
) -> OfxStatus {
    let entry = plugin.mainEntry.expect("mainEntry");
    let handle = effect.map_or(std::ptr::null(), EffectObj::handle);
    let in_args = in_args.map_or(std::ptr::null_mut(), PropSet::handle);
    let out_args = out_args.map_or(std::ptr::null_mut(), PropSet::handle);
    // SAFETY: the plugin's entry point, with live handles of this host.
    unsafe { entry(action.as_ptr(), handle, in_args, out_args) }
}

/// Gives the plugin the host.
pub fn set_host(plugin: &OfxPlugin, host: &Host) {
    // SAFETY: the plugin's setHost with a host struct that outlives the test.
    unsafe { plugin.setHost.expect("setHost")(std::ptr::from_ref(&*host.ofx).cast_mut()) };
}

/// Serialises tests: the plugin keeps one host per process.
pub fn lock() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}
