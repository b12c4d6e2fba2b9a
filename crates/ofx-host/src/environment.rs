//! The host environment: its description (`OfxPropName`, what it supports) and `fetchSuite`.
//! One [`OfxHost`] per set of offered suites ([`HostSuites`]), kept for the whole process.

use std::ffi::{CStr, c_char, c_int, c_void};
use std::sync::{LazyLock, Mutex};

use interaxial_ofx_abi::*;

use crate::effect::{lock, name, strings};
use crate::handles::Owned;
use crate::pixels::{BitDepth, Components};
use crate::props::{Openness, PropValues, PropertySet};
use crate::suites::{guarded, misc, stereo, text};

/// Name this host gives itself in `OfxPropName`.
pub const HOST_NAME: &str = "org.interaxial.host";

/// The optional suites a host offers. Hosts differ: a mono host has neither stereo suite, Nuke
/// only its plane suite, Vegas only its stereoscopic suite, and some hosts have no memory or
/// multithread suite. The property, image-effect, parameter, message, progress and timeline
/// suites are always offered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct HostSuites {
    /// Nuke's `FnOfxImageEffectPlaneSuite` v1 and v2.
    pub nuke_planes: bool,
    /// Sony Vegas's `OfxVegasStereoscopicImageEffectSuite`.
    pub vegas_stereo: bool,
    /// `OfxMemorySuite`.
    pub memory: bool,
    /// `OfxMultiThreadSuite`.
    pub multithread: bool,
}

impl HostSuites {
    /// Every suite this host has.
    pub const ALL: HostSuites =
        HostSuites { nuke_planes: true, vegas_stereo: true, memory: true, multithread: true };
}

impl Default for HostSuites {
    fn default() -> Self {
        Self::ALL
    }
}

struct HostDescription {
    suites: HostSuites,
    props: Owned<PropertySet>,
    /// The `OfxHost` struct plugins keep a pointer to; its address is stable for the process.
    ofx_host: usize,
}

/// Every host description made so far, one per set of suites (at most 16); never freed, as
/// plugins keep the pointers.
static HOSTS: LazyLock<Mutex<Vec<&'static HostDescription>>> = LazyLock::new(Default::default);

fn description(suites: HostSuites) -> &'static HostDescription {
    let mut hosts = lock(&HOSTS);
    if let Some(found) = hosts.iter().find(|host| host.suites == suites) {
        return found;
    }
    let props = Owned::new(host_properties());
    let ofx_host = Box::leak(Box::new(OfxHost { host: props.handle(), fetchSuite: Some(fetch_suite) }));
    let ofx_host = std::ptr::from_mut(ofx_host) as usize;
    let made: &'static HostDescription = Box::leak(Box::new(HostDescription { suites, props, ofx_host }));
    hosts.push(made);
    made
}

/// The suites of the host whose description is `host` (every suite for an unknown handle).
fn suites_of(host: OfxPropertySetHandle) -> HostSuites {
    let hosts = lock(&HOSTS);
    let found = hosts.iter().find(|known| known.props.handle::<c_void>() == host.cast());
    found.map_or(HostSuites::ALL, |known| known.suites)
}

/// The `OfxHost` offering `suites`, to pass to `setHost` / `OfxSetHost`.
pub(crate) fn ofx_host(suites: HostSuites) -> *mut OfxHost {
    description(suites).ofx_host as *mut OfxHost
}

/// The host property set.
#[cfg(test)]
pub(crate) fn host_props() -> &'static PropertySet {
    &description(HostSuites::ALL).props
}

/// What the host property set calls itself (in diagnostics).
pub(crate) const HOST_DESCRIPTION: &str = "the host description";

fn host_properties() -> PropertySet {
    let props = PropertySet::new(HOST_DESCRIPTION, Openness::Closed);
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
    int(kOfxImageEffectPropTemporalClipAccess, 1);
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
    int(kFnOfxImageEffectPropMultiPlanar, 1);
    int(kNatronOfxParamHostPropSupportsDynamicChoices, 1);
    props
}

/// The suite table for `name` at `version` among `offered`, or null.
fn suite(suite_name: &str, version: c_int, offered: HostSuites) -> *const c_void {
    fn ptr<T>(suite: &'static T) -> *const c_void {
        std::ptr::from_ref(suite).cast()
    }
    let is = |constant: &CStr| suite_name == name(constant);
    match version {
        1 if is(kOfxPropertySuite) => ptr(&crate::suites::property::SUITE),
        1 if is(kOfxImageEffectSuite) => ptr(&crate::suites::image_effect::SUITE),
        1 if is(kOfxParameterSuite) => ptr(crate::suites::param::suite()),
        1 if is(kOfxParametricParameterSuite) => ptr(&crate::suites::parametric::SUITE),
        1 if is(kOfxMemorySuite) && offered.memory => ptr(&misc::MEMORY),
        1 if is(kOfxMultiThreadSuite) && offered.multithread => ptr(&misc::MULTI_THREAD),
        1 if is(kOfxMessageSuite) => ptr(misc::message_v1()),
        2 if is(kOfxMessageSuite) => ptr(misc::message_v2()),
        1 if is(kOfxProgressSuite) => ptr(&misc::PROGRESS_V1),
        2 if is(kOfxProgressSuite) => ptr(&misc::PROGRESS_V2),
        1 if is(kOfxTimeLineSuite) => ptr(&misc::TIME_LINE),
        1 if is(kFnOfxImageEffectPlaneSuite) && offered.nuke_planes => ptr(&stereo::PLANE_V1),
        2 if is(kFnOfxImageEffectPlaneSuite) && offered.nuke_planes => ptr(&stereo::PLANE_V2),
        1 if is(kOfxVegasStereoscopicImageEffectSuite) && offered.vegas_stereo => ptr(&stereo::VEGAS_STEREO),
        _ => std::ptr::null(),
    }
}

unsafe extern "C" fn fetch_suite(
    host: OfxPropertySetHandle,
    suite_name: *const c_char,
    version: c_int,
) -> *const c_void {
    let mut found = std::ptr::null();
    guarded(|| {
        // SAFETY: the plugin passes a C string per the API.
        if let Some(suite_name) = unsafe { text(suite_name) } {
            found = suite(suite_name, version, suites_of(host));
            if found.is_null() {
                crate::report::note_allowed(format!("fetchSuite: no suite {suite_name} version {version}"));
                crate::report::lacking(crate::report::missing_suite(suite_name, version));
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
            assert!(
                !suite(name(suite_name), version, HostSuites::ALL).is_null(),
                "{suite_name:?} v{version}"
            );
        }
        assert!(suite("OfxInteractSuite", 1, HostSuites::ALL).is_null());
        assert!(suite(name(kOfxPropertySuite), 2, HostSuites::ALL).is_null());
    }

    #[test]
    fn a_host_without_optional_suites_serves_only_the_others() {
        let mono = HostSuites { nuke_planes: false, vegas_stereo: false, memory: false, multithread: false };
        for (suite_name, version) in [
            (kOfxMemorySuite, 1),
            (kOfxMultiThreadSuite, 1),
            (kFnOfxImageEffectPlaneSuite, 2),
            (kOfxVegasStereoscopicImageEffectSuite, 1),
        ] {
            assert!(suite(name(suite_name), version, mono).is_null(), "{suite_name:?} v{version}");
        }
        assert!(!suite(name(kOfxPropertySuite), 1, mono).is_null());
        let host = ofx_host(mono);
        // SAFETY: the host struct is leaked for the process; reading its description handle.
        let props = unsafe { (*host).host };
        assert_eq!(suites_of(props), mono);
        assert_eq!(ofx_host(mono), host, "one description per set of suites");
        assert_ne!(ofx_host(HostSuites::ALL), host);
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
