//! The FFI edge: the host's suites, fetched once at load, behind safe wrappers. Every raw
//! pointer the host hands the plugin is dereferenced here and nowhere else.
#![allow(unsafe_code)]

use std::ffi::{CStr, CString, c_char, c_double, c_int, c_void};
use std::ptr;
use std::sync::RwLock;

use interaxial_ofx_abi::pixels::{BitDepth, Components, PixelFormat, Rows, RowsMut};
use interaxial_ofx_abi::*;

use crate::error::{Failure, Result};

/// The suites the plugin uses. Property, image-effect and parameter suites are mandatory; the
/// others are used when the host has them.
#[derive(Debug, Clone, Copy)]
pub struct Suites {
    pub property: &'static OfxPropertySuiteV1,
    pub effect: &'static OfxImageEffectSuiteV1,
    pub param: &'static OfxParameterSuiteV1,
    pub message: Option<&'static OfxMessageSuiteV1>,
    pub planes: Option<&'static FnOfxImageEffectPlaneSuiteV2>,
    pub vegas: Option<&'static OfxVegasStereoscopicImageEffectSuiteV1>,
    /// The CPUs the host's multithread suite offers effects (`multiThreadNumCPUs`), if it has
    /// the suite.
    pub cpus: Option<usize>,
    /// Whether the host hands effects display-encoded video frames (by its name,
    /// [`crate::effects::display_encoded_host`]).
    pub display_encoded: bool,
}

impl Suites {
    /// Whether the host can give an effect both views of one clip (Nuke plane suite v2 with
    /// `getViewCount`, or the Vegas stereoscopic suite).
    pub fn has_views(&self) -> bool {
        self.planes.is_some_and(|suite| suite.getViewCount.is_some())
            || self.vegas.is_some_and(|suite| suite.clipGetStereoscopicImage.is_some())
    }
}

// SAFETY: the suites are tables of function pointers the host keeps alive and callable from
// any thread between load and unload (OpenFX requires thread-safe suites for render-safe
// plugins); nothing else is shared.
unsafe impl Send for Suites {}
// SAFETY: as above; nothing in `Suites` is mutated after load.
unsafe impl Sync for Suites {}

/// The host given by `setHost`, and the suites fetched from it at `OfxActionLoad`.
static HOST: RwLock<Option<HostPointer>> = RwLock::new(None);
static SUITES: RwLock<Option<Suites>> = RwLock::new(None);

#[derive(Debug, Clone, Copy)]
struct HostPointer(*const OfxHost);
// SAFETY: the host struct outlives the plugin's loaded life and is only read.
unsafe impl Send for HostPointer {}
// SAFETY: as above.
unsafe impl Sync for HostPointer {}

/// Remembers the host (`setHost`); a null host is ignored.
pub fn set_host(host: *const OfxHost) {
    if !host.is_null() {
        *HOST.write().unwrap_or_else(|poisoned| poisoned.into_inner()) = Some(HostPointer(host));
    }
}

/// Fetches the suites (`OfxActionLoad`).
pub fn load() -> Result<()> {
    let host = HOST
        .read()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
        .ok_or_else(|| Failure::missing("the host never called setHost"))?;
    // SAFETY: `set_host` only stores non-null pointers; the host keeps the struct alive while
    // the plugin is loaded.
    let host = unsafe { &*host.0 };
    let fetch = host.fetchSuite.ok_or_else(|| Failure::missing("OfxHost::fetchSuite is null"))?;
    let get = |name: &CStr, version: c_int| -> *const c_void {
        // SAFETY: `fetchSuite` is the host's function; the name is a valid C string.
        unsafe { fetch(host.host, name.as_ptr(), version) }
    };
    // SAFETY (all the casts below): a non-null suite pointer returned for this name and
    // version points at the suite struct of that version, which the host keeps alive.
    let property = unsafe { get(kOfxPropertySuite, 1).cast::<OfxPropertySuiteV1>().as_ref() };
    let effect = unsafe { get(kOfxImageEffectSuite, 1).cast::<OfxImageEffectSuiteV1>().as_ref() };
    let param = unsafe { get(kOfxParameterSuite, 1).cast::<OfxParameterSuiteV1>().as_ref() };
    let message = unsafe { get(kOfxMessageSuite, 1).cast::<OfxMessageSuiteV1>().as_ref() };
    let planes =
        unsafe { get(kFnOfxImageEffectPlaneSuite, 2).cast::<FnOfxImageEffectPlaneSuiteV2>().as_ref() };
    let vegas = unsafe {
        get(kOfxVegasStereoscopicImageEffectSuite, 1)
            .cast::<OfxVegasStereoscopicImageEffectSuiteV1>()
            .as_ref()
    };
    let multithread = unsafe { get(kOfxMultiThreadSuite, 1).cast::<OfxMultiThreadSuiteV1>().as_ref() };
    let property = property.ok_or_else(|| Failure::missing("the host has no OfxPropertySuite v1"))?;
    let display_encoded =
        host_name(host, property).is_some_and(|name| crate::effects::display_encoded_host(&name));
    let suites = Suites {
        property,
        effect: effect.ok_or_else(|| Failure::missing("the host has no OfxImageEffectSuite v1"))?,
        param: param.ok_or_else(|| Failure::missing("the host has no OfxParameterSuite v1"))?,
        message,
        planes,
        vegas,
        cpus: multithread.and_then(host_cpus),
        display_encoded,
    };
    *SUITES.write().unwrap_or_else(|poisoned| poisoned.into_inner()) = Some(suites);
    Ok(())
}

/// The host's `OfxPropName`, if its property set has one.
fn host_name(host: &OfxHost, property: &OfxPropertySuiteV1) -> Option<String> {
    let get = property.propGetString?;
    if host.host.is_null() {
        return None;
    }
    let mut value: *mut c_char = ptr::null_mut();
    // SAFETY: the host's own property set and getter; `value` is a valid out pointer.
    let status = unsafe { get(host.host, kOfxPropName.as_ptr(), 0, &mut value) };
    // SAFETY: on success the host returned a NUL-terminated string it owns for this call.
    (status == kOfxStatOK && !value.is_null())
        .then(|| unsafe { CStr::from_ptr(value) }.to_string_lossy().into_owned())
}

/// The CPUs a multithread suite offers, if it says.
fn host_cpus(suite: &OfxMultiThreadSuiteV1) -> Option<usize> {
    let count = suite.multiThreadNumCPUs?;
    let mut cpus: std::ffi::c_uint = 0;
    // SAFETY: the host's function with a valid out pointer.
    let status = unsafe { count(&mut cpus) };
    (status == kOfxStatOK).then_some(cpus as usize)
}

/// Forgets the suites (`OfxActionUnload`).
pub fn unload() {
    *SUITES.write().unwrap_or_else(|poisoned| poisoned.into_inner()) = None;
}

/// The suites, or an error if the host did not load the plugin.
pub fn suites() -> Result<Suites> {
    SUITES
        .read()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
        .ok_or_else(|| Failure::new(kOfxStatFailed, "the plugin was not loaded (OfxActionLoad)"))
}

/// Posts an error message through the message suite, if the host has one.
pub fn post_error(effect: *const c_void, text: &str) {
    post_message(effect, kOfxMessageError, text);
}

/// Posts a warning message (a node's result may be wrong) through the message suite.
pub fn post_warning(effect: *const c_void, text: &str) {
    post_message(effect, kOfxMessageWarning, text);
}

/// Posts a log message (what a node chose, e.g. the disparity range it searched) through
/// the message suite: hosts write it to their log, without interrupting the artist.
pub fn post_log(effect: *const c_void, text: &str) {
    post_message(effect, kOfxMessageLog, text);
}

/// Posts a message of `kind` (`kOfxMessageError`, `kOfxMessageWarning`, …), if the host has
/// the message suite.
fn post_message(effect: *const c_void, kind: &CStr, text: &str) {
    let Ok(suites) = suites() else { return };
    let Some(message) = suites.message.and_then(|suite| suite.message) else { return };
    let text = CString::new(text.replace('\0', " ")).unwrap_or_default();
    // SAFETY: the message function is the host's; the format is "%s" with one C-string
    // argument, so no host-side formatting reads beyond it. A null effect is allowed.
    unsafe {
        message(effect.cast_mut(), kind.as_ptr(), c"interaxial".as_ptr(), c"%s".as_ptr(), text.as_ptr());
    }
}

/// Turns a host status into a result, naming the call.
fn check(status: OfxStatus, what: &str) -> Result<()> {
    if status == kOfxStatOK {
        Ok(())
    } else {
        Err(Failure::new(status, format!("{what} returned {}", status_name(status))))
    }
}

fn required<T>(slot: Option<T>, name: &str) -> Result<T> {
    slot.ok_or_else(|| Failure::missing(&format!("the host suite has no {name}")))
}

/// A property set (descriptor, instance, clip, parameter, image or action arguments).
#[derive(Debug, Clone, Copy)]
pub struct Props {
    handle: OfxPropertySetHandle,
    suite: &'static OfxPropertySuiteV1,
}

impl Props {
    /// Wraps a handle; errors on null.
    pub fn new(handle: OfxPropertySetHandle, what: &str) -> Result<Self> {
        if handle.is_null() {
            return Err(Failure::new(kOfxStatErrBadHandle, format!("{what}: null property set")));
        }
        Ok(Self { handle, suite: suites()?.property })
    }

    pub fn set_string(&self, name: &CStr, index: usize, value: &CStr) -> Result<()> {
        let set = required(self.suite.propSetString, "propSetString")?;
        // SAFETY: valid handle (checked non-null, given by the host) and valid C strings; the
        // host copies the value.
        check(unsafe { set(self.handle, name.as_ptr(), index as c_int, value.as_ptr()) }, &prop_what(name))
    }

    pub fn set_strings(&self, name: &CStr, values: &[&CStr]) -> Result<()> {
        for (index, value) in values.iter().enumerate() {
            self.set_string(name, index, value)?;
        }
        Ok(())
    }

    pub fn set_int(&self, name: &CStr, index: usize, value: i32) -> Result<()> {
        let set = required(self.suite.propSetInt, "propSetInt")?;
        // SAFETY: valid handle and C string.
        check(unsafe { set(self.handle, name.as_ptr(), index as c_int, value) }, &prop_what(name))
    }

    pub fn set_double(&self, name: &CStr, index: usize, value: f64) -> Result<()> {
        let set = required(self.suite.propSetDouble, "propSetDouble")?;
        // SAFETY: valid handle and C string.
        check(unsafe { set(self.handle, name.as_ptr(), index as c_int, value) }, &prop_what(name))
    }

    pub fn set_doubles(&self, name: &CStr, values: &[f64]) -> Result<()> {
        let set = required(self.suite.propSetDoubleN, "propSetDoubleN")?;
        // SAFETY: valid handle and C string; `values` holds `values.len()` doubles.
        check(
            unsafe { set(self.handle, name.as_ptr(), values.len() as c_int, values.as_ptr()) },
            &prop_what(name),
        )
    }

    pub fn set_pointer(&self, name: &CStr, value: *mut c_void) -> Result<()> {
        let set = required(self.suite.propSetPointer, "propSetPointer")?;
        // SAFETY: valid handle and C string; the host stores the pointer value only.
        check(unsafe { set(self.handle, name.as_ptr(), 0, value) }, &prop_what(name))
    }

    pub fn string(&self, name: &CStr, index: usize) -> Result<String> {
        let get = required(self.suite.propGetString, "propGetString")?;
        let mut value: *mut c_char = ptr::null_mut();
        // SAFETY: valid handle and C string; `value` is a valid out pointer.
        check(unsafe { get(self.handle, name.as_ptr(), index as c_int, &mut value) }, &prop_what(name))?;
        if value.is_null() {
            return Ok(String::new());
        }
        // SAFETY: the host returned a NUL-terminated string it owns for at least this call.
        Ok(unsafe { CStr::from_ptr(value) }.to_string_lossy().into_owned())
    }

    pub fn int(&self, name: &CStr, index: usize) -> Result<i32> {
        let get = required(self.suite.propGetInt, "propGetInt")?;
        let mut value: c_int = 0;
        // SAFETY: valid handle, C string and out pointer.
        check(unsafe { get(self.handle, name.as_ptr(), index as c_int, &mut value) }, &prop_what(name))?;
        Ok(value)
    }

    pub fn double(&self, name: &CStr, index: usize) -> Result<f64> {
        let get = required(self.suite.propGetDouble, "propGetDouble")?;
        let mut value: c_double = 0.0;
        // SAFETY: valid handle, C string and out pointer.
        check(unsafe { get(self.handle, name.as_ptr(), index as c_int, &mut value) }, &prop_what(name))?;
        Ok(value)
    }

    pub fn doubles<const N: usize>(&self, name: &CStr) -> Result<[f64; N]> {
        let get = required(self.suite.propGetDoubleN, "propGetDoubleN")?;
        let mut values = [0.0; N];
        // SAFETY: valid handle and C string; `values` has room for N doubles.
        check(unsafe { get(self.handle, name.as_ptr(), N as c_int, values.as_mut_ptr()) }, &prop_what(name))?;
        Ok(values)
    }

    pub fn ints<const N: usize>(&self, name: &CStr) -> Result<[i32; N]> {
        let get = required(self.suite.propGetIntN, "propGetIntN")?;
        let mut values = [0; N];
        // SAFETY: valid handle and C string; `values` has room for N ints.
        check(unsafe { get(self.handle, name.as_ptr(), N as c_int, values.as_mut_ptr()) }, &prop_what(name))?;
        Ok(values)
    }

    pub fn pointer(&self, name: &CStr) -> Result<*mut c_void> {
        let get = required(self.suite.propGetPointer, "propGetPointer")?;
        let mut value: *mut c_void = ptr::null_mut();
        // SAFETY: valid handle, C string and out pointer.
        check(unsafe { get(self.handle, name.as_ptr(), 0, &mut value) }, &prop_what(name))?;
        Ok(value)
    }
}

fn prop_what(name: &CStr) -> String {
    format!("property {}", name.to_string_lossy())
}

/// An image effect (descriptor or instance) handle.
#[derive(Debug, Clone, Copy)]
pub struct Effect {
    pub handle: OfxImageEffectHandle,
    suites: Suites,
}

impl Effect {
    /// Wraps the `handle` argument of an action; errors on null.
    pub fn new(handle: *const c_void) -> Result<Self> {
        if handle.is_null() {
            return Err(Failure::new(kOfxStatErrBadHandle, "the action needs an effect handle, got null"));
        }
        Ok(Self { handle: handle.cast_mut().cast(), suites: suites()? })
    }

    pub fn props(&self) -> Result<Props> {
        let get = required(self.suites.effect.getPropertySet, "getPropertySet")?;
        let mut props = ptr::null_mut();
        // SAFETY: the handle came from the host for this action; `props` is a valid out pointer.
        check(unsafe { get(self.handle, &mut props) }, "getPropertySet")?;
        Props::new(props, "effect")
    }

    pub fn param_set(&self) -> Result<ParamSet> {
        let get = required(self.suites.effect.getParamSet, "getParamSet")?;
        let mut params = ptr::null_mut();
        // SAFETY: as in `props`.
        check(unsafe { get(self.handle, &mut params) }, "getParamSet")?;
        if params.is_null() {
            return Err(Failure::new(kOfxStatErrBadHandle, "getParamSet gave a null parameter set"));
        }
        Ok(ParamSet { handle: params, suites: self.suites })
    }

    /// Defines a clip (describe-in-context) and returns its descriptor properties.
    pub fn define_clip(&self, name: &CStr) -> Result<Props> {
        let define = required(self.suites.effect.clipDefine, "clipDefine")?;
        let mut props = ptr::null_mut();
        // SAFETY: descriptor handle from the host, valid name and out pointer.
        check(
            unsafe { define(self.handle, name.as_ptr(), &mut props) },
            &format!("clipDefine({})", name.to_string_lossy()),
        )?;
        Props::new(props, "clip descriptor")
    }

    /// The clip instance called `name`.
    pub fn clip(&self, name: &CStr) -> Result<Clip> {
        let get = required(self.suites.effect.clipGetHandle, "clipGetHandle")?;
        let mut clip = ptr::null_mut();
        let mut props = ptr::null_mut();
        // SAFETY: instance handle from the host, valid name and out pointers.
        let status = unsafe { get(self.handle, name.as_ptr(), &mut clip, &mut props) };
        check(status, &format!("clipGetHandle({})", name.to_string_lossy()))?;
        if clip.is_null() {
            return Err(Failure::new(
                kOfxStatErrBadHandle,
                format!("clip {} has a null handle", name.to_string_lossy()),
            ));
        }
        let props = if props.is_null() {
            let get_props = required(self.suites.effect.clipGetPropertySet, "clipGetPropertySet")?;
            // SAFETY: clip handle just returned by the host; valid out pointer.
            check(unsafe { get_props(clip, &mut props) }, "clipGetPropertySet")?;
            props
        } else {
            props
        };
        Ok(Clip { handle: clip, props: Props::new(props, "clip")?, suites: self.suites })
    }

    /// The number of views (Nuke plane suite v2; 2 with the Vegas stereoscopic suite), if the
    /// host has one of them.
    pub fn view_count(&self) -> Option<i32> {
        let Some(get) = self.suites.planes.and_then(|suite| suite.getViewCount) else {
            return self.suites.vegas.and_then(|suite| suite.clipGetStereoscopicImage).map(|_| 2);
        };
        let mut count = 0;
        // SAFETY: instance handle from the host, valid out pointer.
        (unsafe { get(self.handle, &mut count) } == kOfxStatOK).then_some(count)
    }

    /// Whether the host asked to stop rendering.
    pub fn aborted(&self) -> bool {
        match self.suites.effect.abort {
            // SAFETY: instance handle from the host.
            Some(abort) => unsafe { abort(self.handle) != 0 },
            None => false,
        }
    }
}

/// A parameter set.
#[derive(Debug, Clone, Copy)]
pub struct ParamSet {
    handle: OfxParamSetHandle,
    suites: Suites,
}

/// A parameter's value as `paramGetValueAtTime` returns it.
#[derive(Debug, Clone, PartialEq)]
pub enum HostValue {
    Double(f64),
    Int(i32),
    String(String),
}

/// Which C type a parameter's value travels as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ValueKind {
    Double,
    Int,
    String,
}

impl ParamSet {
    /// Defines a parameter and returns its descriptor properties.
    pub fn define(&self, param_type: &CStr, name: &CStr) -> Result<Props> {
        let define = required(self.suites.param.paramDefine, "paramDefine")?;
        let mut props = ptr::null_mut();
        // SAFETY: parameter-set handle from the host, valid strings and out pointer.
        let status = unsafe { define(self.handle, param_type.as_ptr(), name.as_ptr(), &mut props) };
        check(status, &format!("paramDefine({})", name.to_string_lossy()))?;
        Props::new(props, "parameter descriptor")
    }

    /// The value of parameter `name` at `time`.
    pub fn value(&self, name: &CStr, kind: ValueKind, time: f64) -> Result<HostValue> {
        let get_handle = required(self.suites.param.paramGetHandle, "paramGetHandle")?;
        let get_value = required(self.suites.param.paramGetValueAtTime, "paramGetValueAtTime")?;
        let mut param = ptr::null_mut();
        // SAFETY: parameter-set handle from the host, valid name; the property-set out
        // pointer may be null by the standard.
        let status = unsafe { get_handle(self.handle, name.as_ptr(), &mut param, ptr::null_mut()) };
        check(status, &format!("paramGetHandle({})", name.to_string_lossy()))?;
        let what = format!("paramGetValueAtTime({})", name.to_string_lossy());
        match kind {
            ValueKind::Double => {
                let mut value: c_double = 0.0;
                // SAFETY: a double parameter takes one `double*` vararg.
                check(unsafe { get_value(param, time, &mut value as *mut c_double) }, &what)?;
                Ok(HostValue::Double(value))
            }
            ValueKind::Int => {
                let mut value: c_int = 0;
                // SAFETY: integer, boolean and choice parameters take one `int*` vararg.
                check(unsafe { get_value(param, time, &mut value as *mut c_int) }, &what)?;
                Ok(HostValue::Int(value))
            }
            ValueKind::String => {
                let mut value: *const c_char = ptr::null();
                // SAFETY: a string parameter takes one `char**` vararg; the host keeps the
                // string it points to valid until the next call on the parameter, and it is
                // copied before then.
                check(unsafe { get_value(param, time, &mut value as *mut *const c_char) }, &what)?;
                let text = match value.is_null() {
                    true => String::new(),
                    // SAFETY: non-null, a NUL-terminated string owned by the host (see above).
                    false => unsafe { CStr::from_ptr(value) }.to_string_lossy().into_owned(),
                };
                Ok(HostValue::String(text))
            }
        }
    }
}

/// A clip instance.
#[derive(Debug, Clone, Copy)]
pub struct Clip {
    handle: OfxImageClipHandle,
    pub props: Props,
    suites: Suites,
}

impl Clip {
    pub fn connected(&self) -> bool {
        self.props.int(kOfxImageClipPropConnected, 0).map(|value| value != 0).unwrap_or(true)
    }

    /// Region of definition at `time`, canonical coordinates.
    pub fn region_of_definition(&self, time: f64) -> Result<OfxRectD> {
        let get = required(self.suites.effect.clipGetRegionOfDefinition, "clipGetRegionOfDefinition")?;
        let mut rect = OfxRectD::default();
        // SAFETY: clip handle from the host, valid out pointer.
        check(unsafe { get(self.handle, time, &mut rect) }, "clipGetRegionOfDefinition")?;
        Ok(rect)
    }

    /// Fetches the image at `time` (of `view` through the Nuke plane suite v2, or the Vegas
    /// stereoscopic suite, when asked and available). `None` when the host has no image there.
    pub fn image(&self, time: f64, view: Option<i32>) -> Result<Option<HostImage>> {
        let mut image = ptr::null_mut();
        let planes = self.suites.planes.and_then(|suite| suite.clipGetImagePlane);
        let vegas = self.suites.vegas.and_then(|suite| suite.clipGetStereoscopicImage);
        let status = match (view, planes, vegas) {
            (Some(view), None, Some(get_view)) => {
                // SAFETY: clip handle from the host; null region = whole RoD.
                unsafe { get_view(self.handle, time, view, ptr::null(), &mut image) }
            }
            (Some(view), Some(_), _) => return self.plane(time, view, kFnOfxImagePlaneColour),
            _ => {
                let get = required(self.suites.effect.clipGetImage, "clipGetImage")?;
                // SAFETY: as above.
                unsafe { get(self.handle, time, ptr::null(), &mut image) }
            }
        };
        self.fetched(status, image)
    }

    /// Plane `plane` of `view` at `time` through the Nuke plane suite v2; `None` when the host
    /// has no plane suite or does not offer that plane.
    pub fn plane(&self, time: f64, view: i32, plane: &CStr) -> Result<Option<HostImage>> {
        let Some(get_plane) = self.suites.planes.and_then(|suite| suite.clipGetImagePlane) else {
            return Ok(None);
        };
        let mut image = ptr::null_mut();
        // SAFETY: clip handle from the host, valid plane name; null region = whole RoD.
        let status = unsafe { get_plane(self.handle, time, view, plane.as_ptr(), ptr::null(), &mut image) };
        self.fetched(status, image)
    }

    /// The image a fetch returned, or `None` when it failed.
    fn fetched(&self, status: OfxStatus, image: OfxPropertySetHandle) -> Result<Option<HostImage>> {
        if status != kOfxStatOK || image.is_null() {
            return Ok(None);
        }
        let props = Props::new(image, "image")?;
        Ok(Some(HostImage::read(props, self.suites.effect.clipReleaseImage)?))
    }
}

/// An image fetched from the host, released when dropped.
#[derive(Debug)]
pub struct HostImage {
    props: Props,
    release: Option<unsafe extern "C" fn(OfxPropertySetHandle) -> OfxStatus>,
    data: *mut u8,
    pub bounds: OfxRectI,
    row_bytes: isize,
    format: PixelFormat,
}

impl HostImage {
    fn read(
        props: Props,
        release: Option<unsafe extern "C" fn(OfxPropertySetHandle) -> OfxStatus>,
    ) -> Result<Self> {
        let mut image = Self {
            props,
            release,
            data: ptr::null_mut(),
            bounds: OfxRectI::default(),
            row_bytes: 0,
            format: PixelFormat { depth: BitDepth::Float, components: Components::Rgba },
        };
        image.data = props.pointer(kOfxImagePropData)?.cast();
        let [x1, y1, x2, y2] = props.ints::<4>(kOfxImagePropBounds)?;
        image.bounds = OfxRectI { x1, y1, x2, y2 };
        image.row_bytes = props.int(kOfxImagePropRowBytes, 0)? as isize;
        let depth = props.string(kOfxImageEffectPropPixelDepth, 0)?;
        // Half floats are not among the depths the effects declare.
        let depth =
            BitDepth::from_ofx_name(&depth).filter(|depth| *depth != BitDepth::Half).ok_or_else(|| {
                Failure::new(kOfxStatErrUnsupported, format!("unsupported pixel depth {depth:?}"))
            })?;
        let components = props.string(kOfxImageEffectPropComponents, 0)?;
        let components = Components::from_ofx_name(&components).ok_or_else(|| {
            Failure::new(kOfxStatErrUnsupported, format!("unsupported components {components:?}"))
        })?;
        image.format = PixelFormat { depth, components };
        let width = (x2 - x1).max(0) as usize;
        if x2 < x1 || y2 < y1 {
            return Err(Failure::new(
                kOfxStatErrValue,
                format!("image bounds {x1},{y1}–{x2},{y2} are inverted"),
            ));
        }
        if image.data.is_null() && width > 0 && y2 > y1 {
            return Err(Failure::new(kOfxStatErrBadHandle, "image has null data"));
        }
        if (image.row_bytes.unsigned_abs()) < width * image.format.pixel_bytes() {
            return Err(Failure::new(
                kOfxStatErrValue,
                format!("row bytes {} too small for {width} pixels", image.row_bytes),
            ));
        }
        Ok(image)
    }

    /// Width and height of the bounds.
    pub fn size(&self) -> (usize, usize) {
        ((self.bounds.x2 - self.bounds.x1) as usize, (self.bounds.y2 - self.bounds.y1) as usize)
    }

    fn row_len(&self) -> usize {
        self.size().0 * self.format.pixel_bytes()
    }
}

/// Rows in buffer coordinates: row 0 is the bottom row of the bounds, `y1`.
impl Rows for HostImage {
    fn format(&self) -> PixelFormat {
        self.format
    }

    fn width(&self) -> usize {
        self.size().0
    }

    fn height(&self) -> usize {
        self.size().1
    }

    fn row(&self, row: usize) -> &[u8] {
        assert!(row < self.size().1, "row {row} outside the image");
        let offset = row as isize * self.row_bytes;
        // SAFETY: the host guarantees `data + row·rowBytes` starts a row of at least
        // width·components·depth bytes for every row inside the bounds (checked in `read`).
        unsafe { std::slice::from_raw_parts(self.data.offset(offset), self.row_len()) }
    }
}

impl RowsMut for HostImage {
    fn rows_mut(&mut self) -> Vec<&mut [u8]> {
        let (len, height) = (self.row_len(), self.size().1);
        (0..height)
            .map(|row| {
                // SAFETY: as in `row`, each slice starts a row inside the host's buffer; rows are
                // at least `len` bytes apart (`|rowBytes|` is checked in `read`), so the slices
                // never overlap; the host hands the plugin exclusive write access to output
                // images during render, and `&mut self` keeps them unique while they live.
                unsafe {
                    std::slice::from_raw_parts_mut(self.data.offset(row as isize * self.row_bytes), len)
                }
            })
            .collect()
    }
}

// SAFETY: shared references only read the image's fields and the host's rows (`Rows::row`);
// the pixels are written only through `&mut` (`rows_mut`). Reading host memory from several
// threads is what OpenFX allows a fully render-safe plugin.
unsafe impl Sync for HostImage {}
// SAFETY: the image's memory stays valid until it is released, from whichever thread: the
// image-effect suite is thread-safe for render-safe plugins. (The plugin hands its render
// pool `&mut` images to write rows; release happens where the render dropped it.)
unsafe impl Send for HostImage {}

impl Drop for HostImage {
    fn drop(&mut self) {
        if let Some(release) = self.release {
            // SAFETY: the image was fetched by clipGetImage/clipGetImagePlane and is released once.
            unsafe { release(self.props.handle) };
        }
    }
}
