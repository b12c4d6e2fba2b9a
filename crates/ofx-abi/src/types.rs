//! Core types of `ofxCore.h`: handles, geometry, the host and plugin structs, the exported
//! entry points' signatures.

use std::ffi::{c_char, c_double, c_int, c_uint, c_void};

/// Status code returned by every OpenFX function (see [`crate::status`]).
pub type OfxStatus = c_int;
/// Time in frames.
pub type OfxTime = c_double;

macro_rules! opaque_handle {
    ($($(#[$doc:meta])* $handle:ident => $object:ident;)*) => {$(
        #[doc = concat!("The opaque object behind [`", stringify!($handle), "`]; never dereferenced.")]
        #[repr(C)]
        #[derive(Debug)]
        pub struct $object {
            _opaque: [u8; 0],
        }
        $(#[$doc])*
        pub type $handle = *mut $object;
    )*};
}

opaque_handle! {
    /// A property set: host description, descriptors, instances, images, action arguments.
    OfxPropertySetHandle => OfxPropertySetStruct;
    /// An image effect descriptor or instance.
    OfxImageEffectHandle => OfxImageEffectStruct;
    /// A clip descriptor or instance.
    OfxImageClipHandle => OfxImageClipStruct;
    /// The parameter set of an effect.
    OfxParamSetHandle => OfxParamSetStruct;
    /// One parameter.
    OfxParamHandle => OfxParamStruct;
    /// Image memory allocated by the host.
    OfxImageMemoryHandle => OfxImageMemoryStruct;
    /// A host mutex.
    OfxMutexHandle => OfxMutex;
}

/// Integer rectangle in pixel coordinates, half-open: `[x1, x2) × [y1, y2)`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct OfxRectI {
    /// Left.
    pub x1: c_int,
    /// Bottom.
    pub y1: c_int,
    /// Right (exclusive).
    pub x2: c_int,
    /// Top (exclusive).
    pub y2: c_int,
}

/// Rectangle in canonical coordinates.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OfxRectD {
    /// Left.
    pub x1: c_double,
    /// Bottom.
    pub y1: c_double,
    /// Right.
    pub x2: c_double,
    /// Top.
    pub y2: c_double,
}

/// Integer 2D point.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct OfxPointI {
    /// X.
    pub x: c_int,
    /// Y.
    pub y: c_int,
}

/// Double 2D point.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OfxPointD {
    /// X.
    pub x: c_double,
    /// Y.
    pub y: c_double,
}

/// Integer range `[min, max]`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct OfxRangeI {
    /// Lower bound.
    pub min: c_int,
    /// Upper bound.
    pub max: c_int,
}

/// Double range `[min, max]`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OfxRangeD {
    /// Lower bound.
    pub min: c_double,
    /// Upper bound.
    pub max: c_double,
}

/// 8-bit RGBA pixel (`kOfxBitDepthByte`, `kOfxImageComponentRGBA`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct OfxRGBAColourB {
    /// Red.
    pub r: u8,
    /// Green.
    pub g: u8,
    /// Blue.
    pub b: u8,
    /// Alpha.
    pub a: u8,
}

/// 16-bit RGBA pixel (`kOfxBitDepthShort`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct OfxRGBAColourS {
    /// Red.
    pub r: u16,
    /// Green.
    pub g: u16,
    /// Blue.
    pub b: u16,
    /// Alpha.
    pub a: u16,
}

/// 32-bit float RGBA pixel (`kOfxBitDepthFloat`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OfxRGBAColourF {
    /// Red.
    pub r: f32,
    /// Green.
    pub g: f32,
    /// Blue.
    pub b: f32,
    /// Alpha.
    pub a: f32,
}

/// Double RGBA colour (RGBA parameter values).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OfxRGBAColourD {
    /// Red.
    pub r: c_double,
    /// Green.
    pub g: c_double,
    /// Blue.
    pub b: c_double,
    /// Alpha.
    pub a: c_double,
}

/// `fetchSuite(host, suiteName, suiteVersion)`: a pointer to the suite struct, or null.
pub type OfxFetchSuite = unsafe extern "C" fn(
    host: OfxPropertySetHandle,
    suite_name: *const c_char,
    suite_version: c_int,
) -> *const c_void;

/// What the host hands the plugin in `setHost`: its description and its suite fetcher.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct OfxHost {
    /// The host's property set (`kOfxTypeImageEffectHost`).
    pub host: OfxPropertySetHandle,
    /// Suite fetcher.
    pub fetchSuite: Option<OfxFetchSuite>,
}

/// `setHost(host)`, called by the host before any action.
pub type OfxSetHostFn = unsafe extern "C" fn(host: *mut OfxHost);

/// `mainEntry(action, handle, inArgs, outArgs)`, the plugin's single action dispatcher.
pub type OfxPluginEntryPoint = unsafe extern "C" fn(
    action: *const c_char,
    handle: *const c_void,
    in_args: OfxPropertySetHandle,
    out_args: OfxPropertySetHandle,
) -> OfxStatus;

/// One plugin in a binary, as returned by `OfxGetPlugin(n)`.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct OfxPlugin {
    /// API name, [`crate::kOfxImageEffectPluginApi`] for image effects.
    pub pluginApi: *const c_char,
    /// API version, [`kOfxImageEffectPluginApiVersion`].
    pub apiVersion: c_int,
    /// Reverse-DNS identifier, no whitespace.
    pub pluginIdentifier: *const c_char,
    /// Major version.
    pub pluginVersionMajor: c_uint,
    /// Minor version.
    pub pluginVersionMinor: c_uint,
    /// Receives the host.
    pub setHost: Option<OfxSetHostFn>,
    /// The action dispatcher.
    pub mainEntry: Option<OfxPluginEntryPoint>,
}

/// The image-effect API version this ABI describes.
pub const kOfxImageEffectPluginApiVersion: c_int = 1;

/// Signature of the mandatory export `OfxGetNumberOfPlugins`.
pub type OfxGetNumberOfPluginsFn = unsafe extern "C" fn() -> c_int;
/// Signature of the mandatory export `OfxGetPlugin`.
pub type OfxGetPluginFn = unsafe extern "C" fn(nth: c_int) -> *mut OfxPlugin;
/// Signature of the optional export `OfxSetHost` (OpenFX 1.5); it returns a status.
pub type OfxSetHostExportFn = unsafe extern "C" fn(host: *const OfxHost) -> OfxStatus;

/// Name of the mandatory export giving the number of plugins.
pub const OFX_GET_NUMBER_OF_PLUGINS: &str = "OfxGetNumberOfPlugins";
/// Name of the mandatory export giving plugin `n`.
pub const OFX_GET_PLUGIN: &str = "OfxGetPlugin";
