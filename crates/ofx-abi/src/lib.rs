//! The OpenFX C ABI, written by hand as `#[repr(C)]` Rust: the core structs ([`OfxHost`],
//! [`OfxPlugin`]), the suites a host provides ([`suites`]), and every property, action,
//! status, context, depth and component string the project uses ([`strings`], [`status`]),
//! and the conversion between OpenFX pixel buffers and the core's images ([`pixels`]).
//!
//! Shared by the plugin (`interaxial-ofx`) and the host adapter. It declares and converts; it
//! calls nothing, so it needs no `unsafe`. Names keep their C spelling (`kOfxActionLoad`,
//! `OfxPropertySuiteV1`) so that code reads like the OpenFX documentation.
//!
//! Source of the facts: the OpenFX 1.4–1.5 headers (Academy Software Foundation) and the Nuke
//! (`fnOfxExtensions.h`) and Sony Vegas (`ofxSonyVegas.h`) extensions; sizes were measured
//! with gcc on x86-64 and are asserted by this crate's layout tests.
//!
//! A grey core image as the RGBA bytes an OpenFX image holds, and back:
//!
//! ```
//! use interaxial_core::Image;
//! use interaxial_ofx_abi::pixels::{BitDepth, BufferLayout, Components, PixelFormat};
//! use interaxial_ofx_abi::pixels::{deinterleave, interleave};
//!
//! let grey = Image::from_fn(2, 2, 1, |_, x, y| if y == 1 { 0.5 } else { x as f32 });
//! let format = PixelFormat { depth: BitDepth::Byte, components: Components::Rgba };
//! let bytes = interleave(&grey, format);
//! // Buffer row 0 is the image's bottom row (y = 1): grey replicated, alpha opaque.
//! assert_eq!(bytes[..8], [128, 128, 128, 255, 128, 128, 128, 255]);
//! let rgba = deinterleave(&bytes, BufferLayout::packed(2, 2, format, false))?;
//! assert_eq!((rgba.channels(), rgba.plane(0).get(1, 0), rgba.plane(3).get(0, 1)), (4, 1.0, 1.0));
//! # Ok::<(), interaxial_ofx_abi::pixels::LayoutError>(())
//! ```
#![deny(unsafe_code)]
#![warn(missing_docs)]
#![allow(non_upper_case_globals, non_snake_case, non_camel_case_types)]

pub mod pixels;
pub mod status;
pub mod strings;
pub mod suites;
pub mod types;

pub use crate::status::*;
pub use crate::strings::*;
pub use crate::suites::*;
pub use crate::types::*;

#[cfg(test)]
mod layout_tests {
    //! Sizes and offsets measured with gcc on x86-64 Linux from the C headers.
    use std::mem::{offset_of, size_of};

    use super::*;

    const POINTER: usize = size_of::<*const u8>();

    #[test]
    fn core_structs() {
        assert_eq!(size_of::<OfxHost>(), 16);
        assert_eq!(offset_of!(OfxHost, fetchSuite), 8);
        assert_eq!(size_of::<OfxPlugin>(), 48);
        assert_eq!(offset_of!(OfxPlugin, apiVersion), 8);
        assert_eq!(offset_of!(OfxPlugin, pluginIdentifier), 16);
        assert_eq!(offset_of!(OfxPlugin, pluginVersionMajor), 24);
        assert_eq!(offset_of!(OfxPlugin, pluginVersionMinor), 28);
        assert_eq!(offset_of!(OfxPlugin, setHost), 32);
        assert_eq!(offset_of!(OfxPlugin, mainEntry), 40);
    }

    #[test]
    fn geometry() {
        assert_eq!(size_of::<OfxRectI>(), 16);
        assert_eq!(offset_of!(OfxRectI, y2), 12);
        assert_eq!(size_of::<OfxRectD>(), 32);
        assert_eq!(offset_of!(OfxRectD, y1), 8);
        assert_eq!(offset_of!(OfxRectD, x2), 16);
        assert_eq!(offset_of!(OfxRectD, y2), 24);
        assert_eq!(size_of::<OfxPointI>(), 8);
        assert_eq!(size_of::<OfxPointD>(), 16);
        assert_eq!(size_of::<OfxRangeI>(), 8);
        assert_eq!(size_of::<OfxRangeD>(), 16);
        assert_eq!(size_of::<OfxRGBAColourB>(), 4);
        assert_eq!(size_of::<OfxRGBAColourS>(), 8);
        assert_eq!(size_of::<OfxRGBAColourF>(), 16);
        assert_eq!(size_of::<OfxRGBAColourD>(), 32);
    }

    #[test]
    fn suite_sizes() {
        assert_eq!(size_of::<OfxPropertySuiteV1>(), 144);
        assert_eq!(size_of::<OfxImageEffectSuiteV1>(), 104);
        assert_eq!(size_of::<OfxParameterSuiteV1>(), 144);
        assert_eq!(size_of::<OfxMemorySuiteV1>(), 16);
        assert_eq!(size_of::<OfxMultiThreadSuiteV1>(), 72);
        assert_eq!(size_of::<OfxMessageSuiteV1>(), 8);
        assert_eq!(size_of::<OfxMessageSuiteV2>(), 24);
        assert_eq!(size_of::<OfxProgressSuiteV1>(), 24);
        assert_eq!(size_of::<OfxProgressSuiteV2>(), 24);
        assert_eq!(size_of::<OfxTimeLineSuiteV1>(), 24);
        assert_eq!(size_of::<FnOfxImageEffectPlaneSuiteV1>(), 8);
        assert_eq!(size_of::<FnOfxImageEffectPlaneSuiteV2>(), 32);
        assert_eq!(size_of::<OfxVegasStereoscopicImageEffectSuiteV1>(), 8);
        assert_eq!(size_of::<OfxParametricParameterSuiteV1>(), 56);
    }

    /// Slot order in header order: a swapped field would still give the right size.
    #[test]
    fn suite_slot_order() {
        assert_eq!(offset_of!(OfxPropertySuiteV1, propSetInt), 3 * POINTER);
        assert_eq!(offset_of!(OfxPropertySuiteV1, propSetPointerN), 4 * POINTER);
        assert_eq!(offset_of!(OfxPropertySuiteV1, propGetPointer), 8 * POINTER);
        assert_eq!(offset_of!(OfxPropertySuiteV1, propGetString), 9 * POINTER);
        assert_eq!(offset_of!(OfxPropertySuiteV1, propGetIntN), 15 * POINTER);
        assert_eq!(offset_of!(OfxPropertySuiteV1, propReset), 16 * POINTER);
        assert_eq!(offset_of!(OfxPropertySuiteV1, propGetDimension), 17 * POINTER);

        assert_eq!(offset_of!(OfxImageEffectSuiteV1, clipDefine), 2 * POINTER);
        assert_eq!(offset_of!(OfxImageEffectSuiteV1, clipGetImage), 5 * POINTER);
        assert_eq!(offset_of!(OfxImageEffectSuiteV1, clipReleaseImage), 6 * POINTER);
        assert_eq!(offset_of!(OfxImageEffectSuiteV1, abort), 8 * POINTER);
        assert_eq!(offset_of!(OfxImageEffectSuiteV1, imageMemoryUnlock), 12 * POINTER);

        assert_eq!(offset_of!(OfxParameterSuiteV1, paramGetValue), 4 * POINTER);
        assert_eq!(offset_of!(OfxParameterSuiteV1, paramGetValueAtTime), 5 * POINTER);
        assert_eq!(offset_of!(OfxParameterSuiteV1, paramSetValue), 8 * POINTER);
        assert_eq!(offset_of!(OfxParameterSuiteV1, paramGetNumKeys), 10 * POINTER);
        assert_eq!(offset_of!(OfxParameterSuiteV1, paramEditEnd), 17 * POINTER);

        assert_eq!(offset_of!(OfxMemorySuiteV1, memoryFree), POINTER);
        assert_eq!(offset_of!(OfxMultiThreadSuiteV1, multiThreadIsSpawnedThread), 3 * POINTER);
        assert_eq!(offset_of!(OfxMultiThreadSuiteV1, mutexTryLock), 8 * POINTER);
        assert_eq!(offset_of!(OfxMessageSuiteV2, setPersistentMessage), POINTER);
        assert_eq!(offset_of!(OfxMessageSuiteV2, clearPersistentMessage), 2 * POINTER);
        assert_eq!(offset_of!(OfxProgressSuiteV2, progressEnd), 2 * POINTER);
        assert_eq!(offset_of!(FnOfxImageEffectPlaneSuiteV2, clipGetRegionOfDefinition), POINTER);
        assert_eq!(offset_of!(FnOfxImageEffectPlaneSuiteV2, getViewName), 2 * POINTER);
        assert_eq!(offset_of!(FnOfxImageEffectPlaneSuiteV2, getViewCount), 3 * POINTER);
    }

    #[test]
    fn plugin_api_constants() {
        assert_eq!(kOfxImageEffectPluginApi, c"OfxImageEffectPluginAPI");
        assert_eq!(kOfxImageEffectPluginApiVersion, 1);
    }
}
