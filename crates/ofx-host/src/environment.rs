//! The host environment: its description (`OfxPropName`, what it supports) and `fetchSuite`, one
//! process-wide [`OfxHost`] handed to every plugin.

use std::ffi::{CStr, c_char, c_int, c_void};
use std::sync::OnceLock;

use interaxial_ofx_abi::*;

use crate::effect::{name, strings};
use crate::handles::Owned;
use crate::pixels::{BitDepth, Components};
use crate::props::{Openness, PropValues, PropertySet};
use crate::suites::{guarded, misc, stereo, text};

/// Name this host gives itself in `OfxPropName`.
pub const HOST_NAME: &str = "org.interaxial.host";

struct HostDescription {
    #[cfg_attr(not(test), allow(dead_code, reason = "kept alive: plugins hold its handle"))]
    props: Owned<PropertySet>,
    /// The `OfxHost` struct plugins keep a pointer to; its address is stable for the process.
    ofx_host: usize,
}

fn description() -> &'static HostDescription {
    static HOST: OnceLock<HostDescription> = OnceLock::new();
    HOST.get_or_init(|| {
        let props = Owned::new(host_properties());
        let ofx_host = Box::leak(Box::new(OfxHost { host: props.handle(), fetchSuite: Some(fetch_suite) }));
        HostDescription { props, ofx_host: std::ptr::from_mut(ofx_host) as usize }
    })
}

/// The `OfxHost` to pass to `setHost` / `OfxSetHost`.
pub(crate) fn ofx_host() -> *mut OfxHost {
    description().ofx_host as *mut OfxHost
}

/// The host property set.
#[cfg(test)]
pub(crate) fn host_props() -> &'static PropertySet {
    &description().props
}

fn host_properties() -> PropertySet {
    let props = PropertySet::new("the host description", Openness::Closed);
    let define = |key: &CStr, values: PropValues| props.define(name(key), values, true, false);
    let int = |key: &CStr, value: i32| define(key, PropValues::Int(vec![value]));
    define(kOfxPropType, strings(&[kOfxTypeImageEffectHost]));
    define(kOfxPropName, PropValues::strings(&[HOST_NAME]));
    define(kOfxPropLabel, PropValues::strings(&["Interaxial"]));
    define(kOfxPropAPIVersion, PropValues::Int(vec![1, 4]));
    let version: Vec<i32> = env!("CARGO_PKG_VERSION").split('.').map(|p| p.parse().unwrap_or(0)).collect();
    define(kOfxPropVersion, PropValues::Int(version));
    define(kOfxPropVersionLabel, PropValues::strings(&[env!("CARGO_PKG_VERSION")]));
    int(kOfxImageEffectHostPropIsBackground, 1);
    int(kOfxImageEffectPropSupportsOverlays, 0);
    int(kOfxImageEffectPropSupportsMultiResolution, 0);
    int(kOfxImageEffectPropSupportsTiles, 0);
    int(kOfxImageEffectPropTemporalClipAccess, 0);
    int(kOfxImageEffectPropSupportsMultipleClipDepths, 1);
    int(kOfxImageEffectPropSupportsMultipleClipPARs, 0);
    int(kOfxImageEffectPropSetableFrameRate, 0);
    int(kOfxImageEffectPropSetableFielding, 0);
    int(kOfxImageEffectInstancePropSequentialRender, 0);
    int(kOfxImageEffectPropRenderQualityDraft, 0);
    define(kOfxImageEffectHostPropNativeOrigin, strings(&[kOfxHostNativeOriginBottomLeft]));
    define(kOfxImageEffectPropOpenGLRenderSupported, PropValues::strings(&["false"]));
    let components: Vec<&str> = Components::ALL.iter().map(|c| c.ofx_name()).collect();
    define(kOfxImageEffectPropSupportedComponents, PropValues::strings(&components));
    define(
        kOfxImageEffectPropSupportedContexts,
        strings(&[kOfxImageEffectContextFilter, kOfxImageEffectContextGeneral]),
    );
    let depths: Vec<&str> = BitDepth::ALL.iter().map(|d| d.ofx_name()).collect();
    define(kOfxImageEffectPropSupportedPixelDepths, PropValues::strings(&depths));
    int(kOfxParamHostPropSupportsCustomAnimation, 0);
    int(kOfxParamHostPropSupportsStringAnimation, 0);
    int(kOfxParamHostPropSupportsBooleanAnimation, 0);
    int(kOfxParamHostPropSupportsChoiceAnimation, 0);
    int(kOfxParamHostPropSupportsStrChoiceAnimation, 0);
    int(kOfxParamHostPropSupportsStrChoice, 1);
    int(kOfxParamHostPropSupportsCustomInteract, 0);
    int(kOfxParamHostPropMaxParameters, -1);
    int(kOfxParamHostPropMaxPages, 0);
    define(kOfxParamHostPropPageRowColumnCount, PropValues::Int(vec![0, 0]));
    define(kOfxPropHostOSHandle, PropValues::Pointer(vec![0]));
    int(kFnOfxImageEffectPropMultiPlanar, 0);
    props
}

/// The suite table for `name` at `version`, or null.
fn suite(suite_name: &str, version: c_int) -> *const c_void {
    fn ptr<T>(suite: &'static T) -> *const c_void {
        std::ptr::from_ref(suite).cast()
    }
    let is = |constant: &CStr| suite_name == name(constant);
    match version {
        1 if is(kOfxPropertySuite) => ptr(&crate::suites::property::SUITE),
        1 if is(kOfxImageEffectSuite) => ptr(&crate::suites::image_effect::SUITE),
        1 if is(kOfxParameterSuite) => ptr(crate::suites::param::suite()),
        1 if is(kOfxMemorySuite) => ptr(&misc::MEMORY),
        1 if is(kOfxMultiThreadSuite) => ptr(&misc::MULTI_THREAD),
        1 if is(kOfxMessageSuite) => ptr(misc::message_v1()),
        2 if is(kOfxMessageSuite) => ptr(misc::message_v2()),
        1 if is(kOfxProgressSuite) => ptr(&misc::PROGRESS_V1),
        2 if is(kOfxProgressSuite) => ptr(&misc::PROGRESS_V2),
        1 if is(kOfxTimeLineSuite) => ptr(&misc::TIME_LINE),
        1 if is(kFnOfxImageEffectPlaneSuite) => ptr(&stereo::PLANE_V1),
        2 if is(kFnOfxImageEffectPlaneSuite) => ptr(&stereo::PLANE_V2),
        1 if is(kOfxVegasStereoscopicImageEffectSuite) => ptr(&stereo::VEGAS_STEREO),
        _ => std::ptr::null(),
    }
}

unsafe extern "C" fn fetch_suite(
    _host: OfxPropertySetHandle,
    suite_name: *const c_char,
    version: c_int,
) -> *const c_void {
    let mut found = std::ptr::null();
    guarded(|| {
        // SAFETY: the plugin passes a C string per the API.
        if let Some(suite_name) = unsafe { text(suite_name) } {
            found = suite(suite_name, version);
            if found.is_null() {
                crate::report::note(format!("fetchSuite: no suite {suite_name} version {version}"));
            }
        }
        kOfxStatOK
    });
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_suite_a_support_library_plugin_needs_is_served() {
        for (suite_name, version) in [
            (kOfxPropertySuite, 1),
            (kOfxImageEffectSuite, 1),
            (kOfxParameterSuite, 1),
            (kOfxMemorySuite, 1),
            (kOfxMultiThreadSuite, 1),
            (kOfxMessageSuite, 1),
            (kOfxMessageSuite, 2),
            (kOfxProgressSuite, 1),
            (kOfxProgressSuite, 2),
            (kFnOfxImageEffectPlaneSuite, 1),
            (kFnOfxImageEffectPlaneSuite, 2),
            (kOfxVegasStereoscopicImageEffectSuite, 1),
        ] {
            assert!(!suite(name(suite_name), version).is_null(), "{suite_name:?} v{version}");
        }
        assert!(suite("OfxInteractSuite", 1).is_null());
        assert!(suite(name(kOfxPropertySuite), 2).is_null());
    }

    #[test]
    fn mandatory_host_properties_are_defined() {
        let props = host_props();
        for key in [
            kOfxPropName,
            kOfxPropLabel,
            kOfxImageEffectHostPropIsBackground,
            kOfxImageEffectPropSupportsOverlays,
            kOfxImageEffectPropSupportsMultiResolution,
            kOfxImageEffectPropSupportsTiles,
            kOfxImageEffectPropTemporalClipAccess,
            kOfxImageEffectPropSupportsMultipleClipDepths,
            kOfxImageEffectPropSupportsMultipleClipPARs,
            kOfxImageEffectPropSetableFrameRate,
            kOfxImageEffectPropSetableFielding,
            kOfxParamHostPropSupportsStringAnimation,
            kOfxParamHostPropSupportsCustomInteract,
            kOfxParamHostPropSupportsChoiceAnimation,
            kOfxParamHostPropSupportsBooleanAnimation,
            kOfxParamHostPropSupportsCustomAnimation,
            kOfxParamHostPropMaxParameters,
            kOfxParamHostPropMaxPages,
            kOfxImageEffectPropSupportedComponents,
            kOfxImageEffectPropSupportedContexts,
            kOfxImageEffectPropSupportedPixelDepths,
        ] {
            assert!(props.dimension(name(key)).is_ok_and(|n| n >= 1), "{key:?}");
        }
        assert_eq!(props.ints(name(kOfxParamHostPropPageRowColumnCount)).len(), 2);
        assert_eq!(props.string(name(kOfxPropType)).as_deref(), Some("OfxTypeImageEffectHost"));
        assert_eq!(
            props.dimension("OfxImageEffectPropSupportsMultipleClipDepths"),
            Err(crate::props::PropError::Unknown)
        );
    }
}
