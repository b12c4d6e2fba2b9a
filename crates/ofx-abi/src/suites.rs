//! The suites a host hands out through `fetchSuite`: one `#[repr(C)]` struct of function
//! pointers each, in header order. Every slot is an `Option` so that a host may leave one
//! empty (null) and a plugin must check before calling.
//!
//! The C-variadic entries (`paramGetValue`, `message`, …) are declared as variadic function
//! pointer types, which stable Rust can call but not define.

use std::ffi::{c_char, c_double, c_int, c_uint, c_void};

use crate::types::*;

/// `OfxPropertySuite` version 1: typed get/set of property values.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct OfxPropertySuiteV1 {
    /// Sets element `index` of a pointer property.
    pub propSetPointer:
        Option<unsafe extern "C" fn(OfxPropertySetHandle, *const c_char, c_int, *mut c_void) -> OfxStatus>,
    /// Sets element `index` of a string property (the host copies the string).
    pub propSetString:
        Option<unsafe extern "C" fn(OfxPropertySetHandle, *const c_char, c_int, *const c_char) -> OfxStatus>,
    /// Sets element `index` of a double property.
    pub propSetDouble:
        Option<unsafe extern "C" fn(OfxPropertySetHandle, *const c_char, c_int, c_double) -> OfxStatus>,
    /// Sets element `index` of an int property.
    pub propSetInt:
        Option<unsafe extern "C" fn(OfxPropertySetHandle, *const c_char, c_int, c_int) -> OfxStatus>,
    /// Sets `count` elements of a pointer property.
    pub propSetPointerN: Option<
        unsafe extern "C" fn(OfxPropertySetHandle, *const c_char, c_int, *const *mut c_void) -> OfxStatus,
    >,
    /// Sets `count` elements of a string property.
    pub propSetStringN: Option<
        unsafe extern "C" fn(OfxPropertySetHandle, *const c_char, c_int, *const *const c_char) -> OfxStatus,
    >,
    /// Sets `count` elements of a double property.
    pub propSetDoubleN: Option<
        unsafe extern "C" fn(OfxPropertySetHandle, *const c_char, c_int, *const c_double) -> OfxStatus,
    >,
    /// Sets `count` elements of an int property.
    pub propSetIntN:
        Option<unsafe extern "C" fn(OfxPropertySetHandle, *const c_char, c_int, *const c_int) -> OfxStatus>,
    /// Gets element `index` of a pointer property.
    pub propGetPointer: Option<
        unsafe extern "C" fn(OfxPropertySetHandle, *const c_char, c_int, *mut *mut c_void) -> OfxStatus,
    >,
    /// Gets element `index` of a string property (the host keeps ownership).
    pub propGetString: Option<
        unsafe extern "C" fn(OfxPropertySetHandle, *const c_char, c_int, *mut *mut c_char) -> OfxStatus,
    >,
    /// Gets element `index` of a double property.
    pub propGetDouble:
        Option<unsafe extern "C" fn(OfxPropertySetHandle, *const c_char, c_int, *mut c_double) -> OfxStatus>,
    /// Gets element `index` of an int property.
    pub propGetInt:
        Option<unsafe extern "C" fn(OfxPropertySetHandle, *const c_char, c_int, *mut c_int) -> OfxStatus>,
    /// Gets `count` elements of a pointer property.
    pub propGetPointerN: Option<
        unsafe extern "C" fn(OfxPropertySetHandle, *const c_char, c_int, *mut *mut c_void) -> OfxStatus,
    >,
    /// Gets `count` elements of a string property.
    pub propGetStringN: Option<
        unsafe extern "C" fn(OfxPropertySetHandle, *const c_char, c_int, *mut *mut c_char) -> OfxStatus,
    >,
    /// Gets `count` elements of a double property.
    pub propGetDoubleN:
        Option<unsafe extern "C" fn(OfxPropertySetHandle, *const c_char, c_int, *mut c_double) -> OfxStatus>,
    /// Gets `count` elements of an int property.
    pub propGetIntN:
        Option<unsafe extern "C" fn(OfxPropertySetHandle, *const c_char, c_int, *mut c_int) -> OfxStatus>,
    /// Resets a property to its default.
    pub propReset: Option<unsafe extern "C" fn(OfxPropertySetHandle, *const c_char) -> OfxStatus>,
    /// Number of elements of a property.
    pub propGetDimension:
        Option<unsafe extern "C" fn(OfxPropertySetHandle, *const c_char, *mut c_int) -> OfxStatus>,
}

/// `OfxImageEffectSuite` version 1: effects, clips and images.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct OfxImageEffectSuiteV1 {
    /// The property set of an effect descriptor or instance.
    pub getPropertySet:
        Option<unsafe extern "C" fn(OfxImageEffectHandle, *mut OfxPropertySetHandle) -> OfxStatus>,
    /// The parameter set of an effect.
    pub getParamSet: Option<unsafe extern "C" fn(OfxImageEffectHandle, *mut OfxParamSetHandle) -> OfxStatus>,
    /// Defines a clip (describe-in-context only); returns its descriptor properties.
    pub clipDefine: Option<
        unsafe extern "C" fn(OfxImageEffectHandle, *const c_char, *mut OfxPropertySetHandle) -> OfxStatus,
    >,
    /// Finds a clip instance by name (the property-set out pointer may be null).
    pub clipGetHandle: Option<
        unsafe extern "C" fn(
            OfxImageEffectHandle,
            *const c_char,
            *mut OfxImageClipHandle,
            *mut OfxPropertySetHandle,
        ) -> OfxStatus,
    >,
    /// The property set of a clip.
    pub clipGetPropertySet:
        Option<unsafe extern "C" fn(OfxImageClipHandle, *mut OfxPropertySetHandle) -> OfxStatus>,
    /// Fetches an image of a clip at a time, optionally for a region (null = whole RoD).
    pub clipGetImage: Option<
        unsafe extern "C" fn(
            OfxImageClipHandle,
            OfxTime,
            *const OfxRectD,
            *mut OfxPropertySetHandle,
        ) -> OfxStatus,
    >,
    /// Releases an image from `clipGetImage`.
    pub clipReleaseImage: Option<unsafe extern "C" fn(OfxPropertySetHandle) -> OfxStatus>,
    /// A clip's region of definition at a time, canonical coordinates.
    pub clipGetRegionOfDefinition:
        Option<unsafe extern "C" fn(OfxImageClipHandle, OfxTime, *mut OfxRectD) -> OfxStatus>,
    /// Non-zero if the host wants the current render to stop.
    pub abort: Option<unsafe extern "C" fn(OfxImageEffectHandle) -> c_int>,
    /// Allocates image memory.
    pub imageMemoryAlloc:
        Option<unsafe extern "C" fn(OfxImageEffectHandle, usize, *mut OfxImageMemoryHandle) -> OfxStatus>,
    /// Frees image memory.
    pub imageMemoryFree: Option<unsafe extern "C" fn(OfxImageMemoryHandle) -> OfxStatus>,
    /// Locks image memory, returning its address.
    pub imageMemoryLock: Option<unsafe extern "C" fn(OfxImageMemoryHandle, *mut *mut c_void) -> OfxStatus>,
    /// Unlocks image memory.
    pub imageMemoryUnlock: Option<unsafe extern "C" fn(OfxImageMemoryHandle) -> OfxStatus>,
}

/// `OfxParameterSuite` version 1: parameter definition and values.
///
/// Values travel through C varargs: ints, booleans and choices as `int`/`int*`, doubles and
/// 2D/3D/RGB(A) components as `double`/`double*` (one per dimension), strings as
/// `char*`/`char**`.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct OfxParameterSuiteV1 {
    /// Defines a parameter of a type (`kOfxParamType…`) and name; returns its properties.
    pub paramDefine: Option<
        unsafe extern "C" fn(
            OfxParamSetHandle,
            *const c_char,
            *const c_char,
            *mut OfxPropertySetHandle,
        ) -> OfxStatus,
    >,
    /// Finds a parameter by name (the property-set out pointer may be null).
    pub paramGetHandle: Option<
        unsafe extern "C" fn(
            OfxParamSetHandle,
            *const c_char,
            *mut OfxParamHandle,
            *mut OfxPropertySetHandle,
        ) -> OfxStatus,
    >,
    /// The property set of a parameter set.
    pub paramSetGetPropertySet:
        Option<unsafe extern "C" fn(OfxParamSetHandle, *mut OfxPropertySetHandle) -> OfxStatus>,
    /// The property set of a parameter.
    pub paramGetPropertySet:
        Option<unsafe extern "C" fn(OfxParamHandle, *mut OfxPropertySetHandle) -> OfxStatus>,
    /// `paramGetValue(param, out pointers…)`, variadic.
    pub paramGetValue: Option<unsafe extern "C" fn(OfxParamHandle, ...) -> OfxStatus>,
    /// `paramGetValueAtTime(param, time, out pointers…)`, variadic.
    pub paramGetValueAtTime: Option<unsafe extern "C" fn(OfxParamHandle, OfxTime, ...) -> OfxStatus>,
    /// `paramGetDerivative(param, time, out pointers…)`, variadic.
    pub paramGetDerivative: Option<unsafe extern "C" fn(OfxParamHandle, OfxTime, ...) -> OfxStatus>,
    /// `paramGetIntegral(param, time1, time2, out pointers…)`, variadic.
    pub paramGetIntegral: Option<unsafe extern "C" fn(OfxParamHandle, OfxTime, OfxTime, ...) -> OfxStatus>,
    /// `paramSetValue(param, values…)`, variadic.
    pub paramSetValue: Option<unsafe extern "C" fn(OfxParamHandle, ...) -> OfxStatus>,
    /// `paramSetValueAtTime(param, time, values…)`, variadic.
    pub paramSetValueAtTime: Option<unsafe extern "C" fn(OfxParamHandle, OfxTime, ...) -> OfxStatus>,
    /// Number of keyframes.
    pub paramGetNumKeys: Option<unsafe extern "C" fn(OfxParamHandle, *mut c_uint) -> OfxStatus>,
    /// Time of the nth keyframe.
    pub paramGetKeyTime: Option<unsafe extern "C" fn(OfxParamHandle, c_uint, *mut OfxTime) -> OfxStatus>,
    /// Index of the keyframe at, before (−1) or after (1) a time.
    pub paramGetKeyIndex:
        Option<unsafe extern "C" fn(OfxParamHandle, OfxTime, c_int, *mut c_int) -> OfxStatus>,
    /// Deletes the keyframe at a time.
    pub paramDeleteKey: Option<unsafe extern "C" fn(OfxParamHandle, OfxTime) -> OfxStatus>,
    /// Deletes all keyframes.
    pub paramDeleteAllKeys: Option<unsafe extern "C" fn(OfxParamHandle) -> OfxStatus>,
    /// Copies one parameter's animation onto another.
    pub paramCopy:
        Option<unsafe extern "C" fn(OfxParamHandle, OfxParamHandle, OfxTime, *const OfxRangeD) -> OfxStatus>,
    /// Opens an undo block.
    pub paramEditBegin: Option<unsafe extern "C" fn(OfxParamSetHandle, *const c_char) -> OfxStatus>,
    /// Closes an undo block.
    pub paramEditEnd: Option<unsafe extern "C" fn(OfxParamSetHandle) -> OfxStatus>,
}

/// `OfxMemorySuite` version 1: general host memory.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct OfxMemorySuiteV1 {
    /// Allocates `n` bytes on behalf of an effect instance (or null).
    pub memoryAlloc: Option<unsafe extern "C" fn(*mut c_void, usize, *mut *mut c_void) -> OfxStatus>,
    /// Frees memory from `memoryAlloc`.
    pub memoryFree: Option<unsafe extern "C" fn(*mut c_void) -> OfxStatus>,
}

/// A function run by `multiThread`: `(threadIndex, threadMax, customArg)`.
pub type OfxThreadFunctionV1 = unsafe extern "C" fn(c_uint, c_uint, *mut c_void);

/// `OfxMultiThreadSuite` version 1: host threads and mutexes.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct OfxMultiThreadSuiteV1 {
    /// Runs a function on `nThreads` threads and waits.
    pub multiThread:
        Option<unsafe extern "C" fn(Option<OfxThreadFunctionV1>, c_uint, *mut c_void) -> OfxStatus>,
    /// Number of CPUs the host offers.
    pub multiThreadNumCPUs: Option<unsafe extern "C" fn(*mut c_uint) -> OfxStatus>,
    /// Index of the calling spawned thread.
    pub multiThreadIndex: Option<unsafe extern "C" fn(*mut c_uint) -> OfxStatus>,
    /// Non-zero on a thread spawned by `multiThread`.
    pub multiThreadIsSpawnedThread: Option<unsafe extern "C" fn() -> c_int>,
    /// Creates a mutex with an initial lock count.
    pub mutexCreate: Option<unsafe extern "C" fn(*mut OfxMutexHandle, c_int) -> OfxStatus>,
    /// Destroys a mutex.
    pub mutexDestroy: Option<unsafe extern "C" fn(OfxMutexHandle) -> OfxStatus>,
    /// Locks a mutex.
    pub mutexLock: Option<unsafe extern "C" fn(OfxMutexHandle) -> OfxStatus>,
    /// Unlocks a mutex.
    pub mutexUnLock: Option<unsafe extern "C" fn(OfxMutexHandle) -> OfxStatus>,
    /// Tries to lock a mutex (`kOfxStatReplyNo` when it is held).
    pub mutexTryLock: Option<unsafe extern "C" fn(OfxMutexHandle) -> OfxStatus>,
}

/// `message(handle, messageType, messageId, format, …)`, printf-style, variadic.
pub type OfxMessageFn =
    unsafe extern "C" fn(*mut c_void, *const c_char, *const c_char, *const c_char, ...) -> OfxStatus;

/// `OfxMessageSuite` version 1.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct OfxMessageSuiteV1 {
    /// Posts a message (`kOfxMessageError`, …) about an effect (or null).
    pub message: Option<OfxMessageFn>,
}

/// `OfxMessageSuite` version 2: adds persistent messages.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct OfxMessageSuiteV2 {
    /// Posts a message.
    pub message: Option<OfxMessageFn>,
    /// Sets a message that stays on the effect until cleared.
    pub setPersistentMessage: Option<OfxMessageFn>,
    /// Clears the persistent message.
    pub clearPersistentMessage: Option<unsafe extern "C" fn(*mut c_void) -> OfxStatus>,
}

/// `OfxProgressSuite` version 1.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct OfxProgressSuiteV1 {
    /// Starts a progress bar with a label.
    pub progressStart: Option<unsafe extern "C" fn(*mut c_void, *const c_char) -> OfxStatus>,
    /// Updates it (0–1); `kOfxStatReplyNo` means the user cancelled.
    pub progressUpdate: Option<unsafe extern "C" fn(*mut c_void, c_double) -> OfxStatus>,
    /// Ends it.
    pub progressEnd: Option<unsafe extern "C" fn(*mut c_void) -> OfxStatus>,
}

/// `OfxProgressSuite` version 2: the start call also takes a message id.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct OfxProgressSuiteV2 {
    /// Starts a progress bar with a message and a message id.
    pub progressStart: Option<unsafe extern "C" fn(*mut c_void, *const c_char, *const c_char) -> OfxStatus>,
    /// Updates it (0–1); `kOfxStatReplyNo` means the user cancelled.
    pub progressUpdate: Option<unsafe extern "C" fn(*mut c_void, c_double) -> OfxStatus>,
    /// Ends it.
    pub progressEnd: Option<unsafe extern "C" fn(*mut c_void) -> OfxStatus>,
}

/// `OfxTimeLineSuite` version 1.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct OfxTimeLineSuiteV1 {
    /// Current time of the host's timeline.
    pub getTime: Option<unsafe extern "C" fn(*mut c_void, *mut c_double) -> OfxStatus>,
    /// Moves the timeline.
    pub gotoTime: Option<unsafe extern "C" fn(*mut c_void, c_double) -> OfxStatus>,
    /// First and last frame of the timeline.
    pub getTimeBounds: Option<unsafe extern "C" fn(*mut c_void, *mut c_double, *mut c_double) -> OfxStatus>,
}

/// Nuke `uk.co.thefoundry.FnOfxImageEffectPlaneSuite` version 1.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct FnOfxImageEffectPlaneSuiteV1 {
    /// Fetches one plane (`kFnOfxImagePlane…`) of a clip at a time and region.
    pub clipGetImagePlane: Option<
        unsafe extern "C" fn(
            OfxImageClipHandle,
            OfxTime,
            *const c_char,
            *const OfxRectD,
            *mut OfxPropertySetHandle,
        ) -> OfxStatus,
    >,
}

/// Nuke `uk.co.thefoundry.FnOfxImageEffectPlaneSuite` version 2: planes per view.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct FnOfxImageEffectPlaneSuiteV2 {
    /// Fetches one plane of one view of a clip at a time and region.
    pub clipGetImagePlane: Option<
        unsafe extern "C" fn(
            OfxImageClipHandle,
            OfxTime,
            c_int,
            *const c_char,
            *const OfxRectD,
            *mut OfxPropertySetHandle,
        ) -> OfxStatus,
    >,
    /// A clip's region of definition for one view.
    pub clipGetRegionOfDefinition:
        Option<unsafe extern "C" fn(OfxImageClipHandle, OfxTime, c_int, *mut OfxRectD) -> OfxStatus>,
    /// The name of view `n` (host-owned string).
    pub getViewName:
        Option<unsafe extern "C" fn(OfxImageEffectHandle, c_int, *mut *const c_char) -> OfxStatus>,
    /// The number of views of the project.
    pub getViewCount: Option<unsafe extern "C" fn(OfxImageEffectHandle, *mut c_int) -> OfxStatus>,
}

/// Sony Vegas `OfxVegasStereoscopicImageEffectSuite` version 1.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct OfxVegasStereoscopicImageEffectSuiteV1 {
    /// Fetches view `iview` (0 = left, 1 = right) of a clip at a time and region.
    pub clipGetStereoscopicImage: Option<
        unsafe extern "C" fn(
            OfxImageClipHandle,
            OfxTime,
            c_int,
            *const OfxRectD,
            *mut OfxPropertySetHandle,
        ) -> OfxStatus,
    >,
}

/// `OfxParametricParameterSuite` version 1: the control points of a parametric parameter's
/// curves (curve `curveIndex` of its `OfxParamPropParametricDimension`), at a time.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct OfxParametricParameterSuiteV1 {
    /// The value of a curve at a parametric position.
    pub parametricParamGetValue:
        Option<unsafe extern "C" fn(OfxParamHandle, c_int, OfxTime, c_double, *mut c_double) -> OfxStatus>,
    /// The number of control points of a curve.
    pub parametricParamGetNControlPoints:
        Option<unsafe extern "C" fn(OfxParamHandle, c_int, c_double, *mut c_int) -> OfxStatus>,
    /// The position and value of a curve's nth control point.
    pub parametricParamGetNthControlPoint: Option<
        unsafe extern "C" fn(
            OfxParamHandle,
            c_int,
            c_double,
            c_int,
            *mut c_double,
            *mut c_double,
        ) -> OfxStatus,
    >,
    /// Moves a curve's nth control point.
    pub parametricParamSetNthControlPoint: Option<
        unsafe extern "C" fn(OfxParamHandle, c_int, c_double, c_int, c_double, c_double, bool) -> OfxStatus,
    >,
    /// Adds a control point to a curve.
    pub parametricParamAddControlPoint:
        Option<unsafe extern "C" fn(OfxParamHandle, c_int, c_double, c_double, c_double, bool) -> OfxStatus>,
    /// Deletes a curve's nth control point.
    pub parametricParamDeleteControlPoint:
        Option<unsafe extern "C" fn(OfxParamHandle, c_int, c_int) -> OfxStatus>,
    /// Deletes every control point of a curve.
    pub parametricParamDeleteAllControlPoints:
        Option<unsafe extern "C" fn(OfxParamHandle, c_int) -> OfxStatus>,
}
