//! Every OpenFX string the project uses, as `&CStr` constants named exactly like the C macros.
//!
//! Most values are the macro name without its leading `k` (Nuke: `uk.co.thefoundry.` + the name
//! without `kFn`). The ones that differ are grouped last and listed in [`EXCEPTIONS`]; and
//! the tests check both rules, so a typo in either kind fails.
//!
//! [`ALL`] lists every constant with its C name, for tests and for hosts that log names.

use std::ffi::CStr;

macro_rules! ofx_strings {
    ($($(#[$doc:meta])* $name:ident = $value:literal;)*) => {
        $(
            #[doc = concat!("`", stringify!($name), "`.")]
            $(#[$doc])*
            pub const $name: &CStr = $value;
        )*
        /// Every string constant of this module with its C macro name.
        pub const ALL: &[(&str, &CStr)] = &[$((stringify!($name), $name)),*];
    };
}

ofx_strings! {
    // Suite names
    kOfxPropertySuite = c"OfxPropertySuite";
    kOfxImageEffectSuite = c"OfxImageEffectSuite";
    kOfxParameterSuite = c"OfxParameterSuite";
    kOfxMemorySuite = c"OfxMemorySuite";
    kOfxMultiThreadSuite = c"OfxMultiThreadSuite";
    kOfxMessageSuite = c"OfxMessageSuite";
    kOfxProgressSuite = c"OfxProgressSuite";
    kOfxTimeLineSuite = c"OfxTimeLineSuite";
    kOfxParametricParameterSuite = c"OfxParametricParameterSuite";
    kOfxInteractSuite = c"OfxInteractSuite";
    kOfxVegasStereoscopicImageEffectSuite = c"OfxVegasStereoscopicImageEffectSuite";
    // Generic actions
    kOfxActionLoad = c"OfxActionLoad";
    kOfxActionDescribe = c"OfxActionDescribe";
    kOfxActionUnload = c"OfxActionUnload";
    kOfxActionPurgeCaches = c"OfxActionPurgeCaches";
    kOfxActionSyncPrivateData = c"OfxActionSyncPrivateData";
    kOfxActionCreateInstance = c"OfxActionCreateInstance";
    kOfxActionDestroyInstance = c"OfxActionDestroyInstance";
    kOfxActionInstanceChanged = c"OfxActionInstanceChanged";
    kOfxActionBeginInstanceChanged = c"OfxActionBeginInstanceChanged";
    kOfxActionEndInstanceChanged = c"OfxActionEndInstanceChanged";
    kOfxActionBeginInstanceEdit = c"OfxActionBeginInstanceEdit";
    kOfxActionEndInstanceEdit = c"OfxActionEndInstanceEdit";
    // Image-effect actions
    kOfxImageEffectActionDescribeInContext = c"OfxImageEffectActionDescribeInContext";
    kOfxImageEffectActionGetRegionOfDefinition = c"OfxImageEffectActionGetRegionOfDefinition";
    kOfxImageEffectActionGetRegionsOfInterest = c"OfxImageEffectActionGetRegionsOfInterest";
    kOfxImageEffectActionGetTimeDomain = c"OfxImageEffectActionGetTimeDomain";
    kOfxImageEffectActionGetFramesNeeded = c"OfxImageEffectActionGetFramesNeeded";
    kOfxImageEffectActionGetClipPreferences = c"OfxImageEffectActionGetClipPreferences";
    kOfxImageEffectActionIsIdentity = c"OfxImageEffectActionIsIdentity";
    kOfxImageEffectActionRender = c"OfxImageEffectActionRender";
    kOfxImageEffectActionBeginSequenceRender = c"OfxImageEffectActionBeginSequenceRender";
    kOfxImageEffectActionEndSequenceRender = c"OfxImageEffectActionEndSequenceRender";
    kOfxImageEffectActionGetOutputColourspace = c"OfxImageEffectActionGetOutputColourspace";
    // Object types (`kOfxPropType` values)
    kOfxTypeImageEffectHost = c"OfxTypeImageEffectHost";
    kOfxTypeImageEffect = c"OfxTypeImageEffect";
    kOfxTypeImageEffectInstance = c"OfxTypeImageEffectInstance";
    kOfxTypeParameter = c"OfxTypeParameter";
    kOfxTypeParameterInstance = c"OfxTypeParameterInstance";
    kOfxTypeClip = c"OfxTypeClip";
    kOfxTypeImage = c"OfxTypeImage";
    // Generic properties
    kOfxPropAPIVersion = c"OfxPropAPIVersion";
    kOfxPropTime = c"OfxPropTime";
    kOfxPropIsInteractive = c"OfxPropIsInteractive";
    kOfxPluginPropFilePath = c"OfxPluginPropFilePath";
    kOfxPropInstanceData = c"OfxPropInstanceData";
    kOfxPropType = c"OfxPropType";
    kOfxPropName = c"OfxPropName";
    kOfxPropVersion = c"OfxPropVersion";
    kOfxPropVersionLabel = c"OfxPropVersionLabel";
    kOfxPropPluginDescription = c"OfxPropPluginDescription";
    kOfxPropLabel = c"OfxPropLabel";
    kOfxPropIcon = c"OfxPropIcon";
    kOfxPropShortLabel = c"OfxPropShortLabel";
    kOfxPropLongLabel = c"OfxPropLongLabel";
    kOfxPropChangeReason = c"OfxPropChangeReason";
    kOfxPropEffectInstance = c"OfxPropEffectInstance";
    kOfxPropHostOSHandle = c"OfxPropHostOSHandle";
    kOfxPropParamSetNeedsSyncing = c"OfxPropParamSetNeedsSyncing";
    // Change reasons
    kOfxChangeUserEdited = c"OfxChangeUserEdited";
    kOfxChangePluginEdited = c"OfxChangePluginEdited";
    kOfxChangeTime = c"OfxChangeTime";
    // Contexts
    kOfxImageEffectContextGenerator = c"OfxImageEffectContextGenerator";
    kOfxImageEffectContextFilter = c"OfxImageEffectContextFilter";
    kOfxImageEffectContextTransition = c"OfxImageEffectContextTransition";
    kOfxImageEffectContextPaint = c"OfxImageEffectContextPaint";
    kOfxImageEffectContextGeneral = c"OfxImageEffectContextGeneral";
    kOfxImageEffectContextRetimer = c"OfxImageEffectContextRetimer";
    // Components
    kOfxImageComponentNone = c"OfxImageComponentNone";
    kOfxImageComponentRGBA = c"OfxImageComponentRGBA";
    kOfxImageComponentRGB = c"OfxImageComponentRGB";
    kOfxImageComponentAlpha = c"OfxImageComponentAlpha";
    kOfxImageComponentYUVA = c"OfxImageComponentYUVA";
    // Pixel depths
    kOfxBitDepthNone = c"OfxBitDepthNone";
    kOfxBitDepthByte = c"OfxBitDepthByte";
    kOfxBitDepthShort = c"OfxBitDepthShort";
    kOfxBitDepthHalf = c"OfxBitDepthHalf";
    kOfxBitDepthFloat = c"OfxBitDepthFloat";
    // Render thread safety
    kOfxImageEffectPluginRenderThreadSafety = c"OfxImageEffectPluginRenderThreadSafety";
    kOfxImageEffectRenderUnsafe = c"OfxImageEffectRenderUnsafe";
    kOfxImageEffectRenderInstanceSafe = c"OfxImageEffectRenderInstanceSafe";
    kOfxImageEffectRenderFullySafe = c"OfxImageEffectRenderFullySafe";
    // Image-effect host, descriptor and instance properties
    kOfxImageEffectHostPropIsBackground = c"OfxImageEffectHostPropIsBackground";
    kOfxImageEffectHostPropNativeOrigin = c"OfxImageEffectHostPropNativeOrigin";
    kOfxImageEffectPropSupportsOverlays = c"OfxImageEffectPropSupportsOverlays";
    kOfxImageEffectPropSupportsMultiResolution = c"OfxImageEffectPropSupportsMultiResolution";
    kOfxImageEffectPropSupportsTiles = c"OfxImageEffectPropSupportsTiles";
    kOfxImageEffectPropTemporalClipAccess = c"OfxImageEffectPropTemporalClipAccess";
    kOfxImageEffectPropSupportedContexts = c"OfxImageEffectPropSupportedContexts";
    kOfxImageEffectPropSupportedPixelDepths = c"OfxImageEffectPropSupportedPixelDepths";
    kOfxImageEffectPropSupportedComponents = c"OfxImageEffectPropSupportedComponents";
    kOfxImageEffectPropSupportsMultipleClipPARs = c"OfxImageEffectPropSupportsMultipleClipPARs";
    kOfxImageEffectPropSetableFrameRate = c"OfxImageEffectPropSetableFrameRate";
    kOfxImageEffectPropSetableFielding = c"OfxImageEffectPropSetableFielding";
    kOfxImageEffectPropClipPreferencesSlaveParam = c"OfxImageEffectPropClipPreferencesSlaveParam";
    kOfxImageEffectPropPluginHandle = c"OfxImageEffectPropPluginHandle";
    kOfxImageEffectPluginPropSingleInstance = c"OfxImageEffectPluginPropSingleInstance";
    kOfxImageEffectPluginPropHostFrameThreading = c"OfxImageEffectPluginPropHostFrameThreading";
    kOfxImageEffectPluginPropFieldRenderTwiceAlways = c"OfxImageEffectPluginPropFieldRenderTwiceAlways";
    kOfxImageEffectPluginPropGrouping = c"OfxImageEffectPluginPropGrouping";
    kOfxImageEffectPluginPropOverlayInteractV1 = c"OfxImageEffectPluginPropOverlayInteractV1";
    kOfxImageEffectPluginPropOverlayInteractV2 = c"OfxImageEffectPluginPropOverlayInteractV2";
    kOfxImageEffectPropContext = c"OfxImageEffectPropContext";
    kOfxImageEffectPropPixelDepth = c"OfxImageEffectPropPixelDepth";
    kOfxImageEffectPropComponents = c"OfxImageEffectPropComponents";
    kOfxImageEffectPropPreMultiplication = c"OfxImageEffectPropPreMultiplication";
    kOfxImageEffectPropFrameRate = c"OfxImageEffectPropFrameRate";
    kOfxImageEffectPropUnmappedFrameRate = c"OfxImageEffectPropUnmappedFrameRate";
    kOfxImageEffectPropFrameStep = c"OfxImageEffectPropFrameStep";
    kOfxImageEffectPropFrameRange = c"OfxImageEffectPropFrameRange";
    kOfxImageEffectPropUnmappedFrameRange = c"OfxImageEffectPropUnmappedFrameRange";
    kOfxImageEffectFrameVarying = c"OfxImageEffectFrameVarying";
    kOfxImageEffectPropRenderScale = c"OfxImageEffectPropRenderScale";
    kOfxImageEffectPropRenderQualityDraft = c"OfxImageEffectPropRenderQualityDraft";
    kOfxImageEffectPropProjectExtent = c"OfxImageEffectPropProjectExtent";
    kOfxImageEffectPropProjectSize = c"OfxImageEffectPropProjectSize";
    kOfxImageEffectPropProjectOffset = c"OfxImageEffectPropProjectOffset";
    kOfxImageEffectInstancePropEffectDuration = c"OfxImageEffectInstancePropEffectDuration";
    kOfxImageEffectInstancePropSequentialRender = c"OfxImageEffectInstancePropSequentialRender";
    kOfxImageEffectPropSequentialRenderStatus = c"OfxImageEffectPropSequentialRenderStatus";
    kOfxImageEffectPropInteractiveRenderStatus = c"OfxImageEffectPropInteractiveRenderStatus";
    kOfxImageEffectPropRegionOfDefinition = c"OfxImageEffectPropRegionOfDefinition";
    kOfxImageEffectPropRegionOfInterest = c"OfxImageEffectPropRegionOfInterest";
    kOfxImageEffectPropRenderWindow = c"OfxImageEffectPropRenderWindow";
    kOfxImageEffectPropFieldToRender = c"OfxImageEffectPropFieldToRender";
    kOfxImageEffectPropOpenGLRenderSupported = c"OfxImageEffectPropOpenGLRenderSupported";
    // Clip properties
    kOfxImageClipPropOptional = c"OfxImageClipPropOptional";
    kOfxImageClipPropIsMask = c"OfxImageClipPropIsMask";
    kOfxImageClipPropConnected = c"OfxImageClipPropConnected";
    kOfxImageClipPropContinuousSamples = c"OfxImageClipPropContinuousSamples";
    kOfxImageClipPropUnmappedComponents = c"OfxImageClipPropUnmappedComponents";
    kOfxImageClipPropUnmappedPixelDepth = c"OfxImageClipPropUnmappedPixelDepth";
    kOfxImageClipPropFieldExtraction = c"OfxImageClipPropFieldExtraction";
    kOfxImageClipPropFieldOrder = c"OfxImageClipPropFieldOrder";
    // Image properties
    kOfxImagePropPixelAspectRatio = c"OfxImagePropPixelAspectRatio";
    kOfxImagePropData = c"OfxImagePropData";
    kOfxImagePropBounds = c"OfxImagePropBounds";
    kOfxImagePropRegionOfDefinition = c"OfxImagePropRegionOfDefinition";
    kOfxImagePropRowBytes = c"OfxImagePropRowBytes";
    kOfxImagePropField = c"OfxImagePropField";
    kOfxImagePropUniqueIdentifier = c"OfxImagePropUniqueIdentifier";
    kOfxImageOpaque = c"OfxImageOpaque";
    // Parameter types
    kOfxParamTypeInteger = c"OfxParamTypeInteger";
    kOfxParamTypeDouble = c"OfxParamTypeDouble";
    kOfxParamTypeBoolean = c"OfxParamTypeBoolean";
    kOfxParamTypeChoice = c"OfxParamTypeChoice";
    kOfxParamTypeStrChoice = c"OfxParamTypeStrChoice";
    kOfxParamTypeRGBA = c"OfxParamTypeRGBA";
    kOfxParamTypeRGB = c"OfxParamTypeRGB";
    kOfxParamTypeDouble2D = c"OfxParamTypeDouble2D";
    kOfxParamTypeInteger2D = c"OfxParamTypeInteger2D";
    kOfxParamTypeDouble3D = c"OfxParamTypeDouble3D";
    kOfxParamTypeInteger3D = c"OfxParamTypeInteger3D";
    kOfxParamTypeString = c"OfxParamTypeString";
    kOfxParamTypeCustom = c"OfxParamTypeCustom";
    kOfxParamTypeBytes = c"OfxParamTypeBytes";
    kOfxParamTypeGroup = c"OfxParamTypeGroup";
    kOfxParamTypePage = c"OfxParamTypePage";
    kOfxParamTypePushButton = c"OfxParamTypePushButton";
    kOfxParamTypeParametric = c"OfxParamTypeParametric";
    // Parameter host properties
    kOfxParamHostPropSupportsCustomAnimation = c"OfxParamHostPropSupportsCustomAnimation";
    kOfxParamHostPropSupportsStringAnimation = c"OfxParamHostPropSupportsStringAnimation";
    kOfxParamHostPropSupportsBooleanAnimation = c"OfxParamHostPropSupportsBooleanAnimation";
    kOfxParamHostPropSupportsChoiceAnimation = c"OfxParamHostPropSupportsChoiceAnimation";
    kOfxParamHostPropSupportsStrChoiceAnimation = c"OfxParamHostPropSupportsStrChoiceAnimation";
    kOfxParamHostPropSupportsStrChoice = c"OfxParamHostPropSupportsStrChoice";
    kOfxParamHostPropSupportsCustomInteract = c"OfxParamHostPropSupportsCustomInteract";
    kOfxParamHostPropMaxParameters = c"OfxParamHostPropMaxParameters";
    kOfxParamHostPropMaxPages = c"OfxParamHostPropMaxPages";
    kOfxParamHostPropPageRowColumnCount = c"OfxParamHostPropPageRowColumnCount";
    kOfxParamPageSkipRow = c"OfxParamPageSkipRow";
    kOfxParamPageSkipColumn = c"OfxParamPageSkipColumn";
    // Parameter properties
    kOfxParamPropInteractV1 = c"OfxParamPropInteractV1";
    kOfxParamPropInteractSize = c"OfxParamPropInteractSize";
    kOfxParamPropInteractSizeAspect = c"OfxParamPropInteractSizeAspect";
    kOfxParamPropInteractMinimumSize = c"OfxParamPropInteractMinimumSize";
    kOfxParamPropInteractPreferedSize = c"OfxParamPropInteractPreferedSize";
    kOfxParamPropType = c"OfxParamPropType";
    kOfxParamPropAnimates = c"OfxParamPropAnimates";
    kOfxParamPropCanUndo = c"OfxParamPropCanUndo";
    kOfxParamPropIsAnimating = c"OfxParamPropIsAnimating";
    kOfxParamPropPluginMayWrite = c"OfxParamPropPluginMayWrite";
    kOfxParamPropPersistant = c"OfxParamPropPersistant";
    kOfxParamPropEvaluateOnChange = c"OfxParamPropEvaluateOnChange";
    kOfxParamPropSecret = c"OfxParamPropSecret";
    kOfxParamPropScriptName = c"OfxParamPropScriptName";
    kOfxParamPropCacheInvalidation = c"OfxParamPropCacheInvalidation";
    kOfxParamInvalidateValueChange = c"OfxParamInvalidateValueChange";
    kOfxParamInvalidateValueChangeToEnd = c"OfxParamInvalidateValueChangeToEnd";
    kOfxParamInvalidateAll = c"OfxParamInvalidateAll";
    kOfxParamPropHint = c"OfxParamPropHint";
    kOfxParamPropDefault = c"OfxParamPropDefault";
    kOfxParamPropDoubleType = c"OfxParamPropDoubleType";
    kOfxParamDoubleTypePlain = c"OfxParamDoubleTypePlain";
    kOfxParamDoubleTypeScale = c"OfxParamDoubleTypeScale";
    kOfxParamDoubleTypeAngle = c"OfxParamDoubleTypeAngle";
    kOfxParamDoubleTypeTime = c"OfxParamDoubleTypeTime";
    kOfxParamDoubleTypeAbsoluteTime = c"OfxParamDoubleTypeAbsoluteTime";
    kOfxParamDoubleTypeX = c"OfxParamDoubleTypeX";
    kOfxParamDoubleTypeXAbsolute = c"OfxParamDoubleTypeXAbsolute";
    kOfxParamDoubleTypeY = c"OfxParamDoubleTypeY";
    kOfxParamDoubleTypeYAbsolute = c"OfxParamDoubleTypeYAbsolute";
    kOfxParamDoubleTypeXY = c"OfxParamDoubleTypeXY";
    kOfxParamDoubleTypeXYAbsolute = c"OfxParamDoubleTypeXYAbsolute";
    kOfxParamPropDefaultCoordinateSystem = c"OfxParamPropDefaultCoordinateSystem";
    kOfxParamCoordinatesCanonical = c"OfxParamCoordinatesCanonical";
    kOfxParamCoordinatesNormalised = c"OfxParamCoordinatesNormalised";
    kOfxParamPropHasHostOverlayHandle = c"OfxParamPropHasHostOverlayHandle";
    kOfxParamPropShowTimeMarker = c"OfxParamPropShowTimeMarker";
    kOfxParamPropPageChild = c"OfxParamPropPageChild";
    kOfxParamPropParent = c"OfxParamPropParent";
    kOfxParamPropGroupOpen = c"OfxParamPropGroupOpen";
    kOfxParamPropEnabled = c"OfxParamPropEnabled";
    kOfxParamPropDataPtr = c"OfxParamPropDataPtr";
    kOfxParamPropChoiceOption = c"OfxParamPropChoiceOption";
    kOfxParamPropChoiceOrder = c"OfxParamPropChoiceOrder";
    kOfxParamPropMin = c"OfxParamPropMin";
    kOfxParamPropMax = c"OfxParamPropMax";
    kOfxParamPropDisplayMin = c"OfxParamPropDisplayMin";
    kOfxParamPropDisplayMax = c"OfxParamPropDisplayMax";
    kOfxParamPropIncrement = c"OfxParamPropIncrement";
    kOfxParamPropDigits = c"OfxParamPropDigits";
    kOfxParamPropDimensionLabel = c"OfxParamPropDimensionLabel";
    kOfxParamPropParametricDimension = c"OfxParamPropParametricDimension";
    kOfxParamPropParametricRange = c"OfxParamPropParametricRange";
    kOfxParamPropParametricUIColour = c"OfxParamPropParametricUIColour";
    kOfxParamPropParametricInteractBackground = c"OfxParamPropParametricInteractBackground";
    kOfxParamPropIsAutoKeying = c"OfxParamPropIsAutoKeying";
    kOfxParamPropStringMode = c"OfxParamPropStringMode";
    kOfxParamStringIsSingleLine = c"OfxParamStringIsSingleLine";
    kOfxParamStringIsMultiLine = c"OfxParamStringIsMultiLine";
    kOfxParamStringIsFilePath = c"OfxParamStringIsFilePath";
    kOfxParamStringIsDirectoryPath = c"OfxParamStringIsDirectoryPath";
    kOfxParamStringIsLabel = c"OfxParamStringIsLabel";
    kOfxParamStringIsRichTextFormat = c"OfxParamStringIsRichTextFormat";
    kOfxParamPropStringFilePathExists = c"OfxParamPropStringFilePathExists";
    // Message types
    kOfxMessageFatal = c"OfxMessageFatal";
    kOfxMessageError = c"OfxMessageError";
    kOfxMessageWarning = c"OfxMessageWarning";
    kOfxMessageMessage = c"OfxMessageMessage";
    kOfxMessageLog = c"OfxMessageLog";
    kOfxMessageQuestion = c"OfxMessageQuestion";
    // Sony Vegas stereoscopic extension
    kOfxImageEffectPropViewsToRender = c"OfxImageEffectPropViewsToRender";
    kOfxImageEffectPropRenderView = c"OfxImageEffectPropRenderView";
    // Nuke extension (`fnOfxExtensions.h`): views, planes, multi-planar
    kFnOfxImageEffectPropViewAware = c"uk.co.thefoundry.OfxImageEffectPropViewAware";
    kFnOfxImageEffectPropViewInvariance = c"uk.co.thefoundry.OfxImageEffectPropViewInvariance";
    kFnOfxImageEffectPropView = c"uk.co.thefoundry.OfxImageEffectPropView";
    kFnOfxImageEffectActionGetFrameViewsNeeded = c"uk.co.thefoundry.OfxImageEffectActionGetFrameViewsNeeded";
    kFnOfxImageEffectPropMultiPlanar = c"uk.co.thefoundry.OfxImageEffectPropMultiPlanar";
    kFnOfxImageEffectActionGetClipComponents = c"uk.co.thefoundry.OfxImageEffectActionGetClipComponents";
    kFnOfxImageEffectPropPassThroughComponents = c"uk.co.thefoundry.OfxImageEffectPropPassThroughComponents";
    kOfxImageEffectPropRenderPlanes = c"OfxImageEffectPropRenderPlanes";
    // Natron extension (`ofxNatron.h`): a plugin may rebuild a choice's options on an instance
    kNatronOfxParamHostPropSupportsDynamicChoices = c"NatronOfxParamHostPropSupportsDynamicChoices";
    kFnOfxImagePlaneColour = c"uk.co.thefoundry.OfxImagePlaneColour";
    kFnOfxImagePlaneStereoDisparityLeft = c"uk.co.thefoundry.OfxImagePlaneStereoDisparityLeft";
    kFnOfxImagePlaneStereoDisparityRight = c"uk.co.thefoundry.OfxImagePlaneStereoDisparityRight";
    kFnOfxImagePlaneForwardMotionVector = c"uk.co.thefoundry.OfxImagePlaneForwardMotionVector";
    kFnOfxImageComponentStereoDisparity = c"uk.co.thefoundry.OfxImageComponentStereoDisparity";
    kFnOfxImageComponentMotionVectors = c"uk.co.thefoundry.OfxImageComponentMotionVectors";
    kFnOfxParamTypeViewChooser = c"uk.co.thefoundry.OfxParamTypeViewChooser";
    kFnOfxParamTypeViewPair = c"uk.co.thefoundry.OfxParamTypeViewPair";
    // Values that differ from their macro names (or prefixes without a C macro).
    /// The image-effect plugin API name (`OfxPlugin::pluginApi`).
    kOfxImageEffectPluginApi = c"OfxImageEffectPluginAPI";
    /// Host/plugin supports clips of different depths.
    kOfxImageEffectPropSupportsMultipleClipDepths = c"OfxImageEffectPropMultipleClipDepths";
    /// Pixel aspect ratio of the project.
    kOfxImageEffectPropProjectPixelAspectRatio = c"OfxImageEffectPropPixelAspectRatio";
    /// Premultiplied alpha.
    kOfxImagePreMultiplied = c"OfxImageAlphaPremultiplied";
    /// Unpremultiplied alpha.
    kOfxImageUnPreMultiplied = c"OfxImageAlphaUnPremultiplied";
    /// Unfielded image.
    kOfxImageFieldNone = c"OfxFieldNone";
    /// Lower field first.
    kOfxImageFieldLower = c"OfxFieldLower";
    /// Upper field first.
    kOfxImageFieldUpper = c"OfxFieldUpper";
    /// Both fields.
    kOfxImageFieldBoth = c"OfxFieldBoth";
    /// One field, half height.
    kOfxImageFieldSingle = c"OfxFieldSingle";
    /// One field, line-doubled.
    kOfxImageFieldDoubled = c"OfxFieldDoubled";
    /// Field extraction: both fields.
    kOfxImageFieldExtractBoth = c"OfxFieldExtractBoth";
    /// Field extraction: single field.
    kOfxImageFieldExtractSingle = c"OfxFieldExtractSingle";
    /// Field extraction: doubled field.
    kOfxImageFieldExtractDoubled = c"OfxFieldExtractDoubled";
    /// Native origin bottom left (the value keeps the leading `k`).
    kOfxHostNativeOriginBottomLeft = c"kOfxImageEffectHostPropNativeOriginBottomLeft";
    /// Native origin top left (the value keeps the leading `k`).
    kOfxHostNativeOriginTopLeft = c"kOfxImageEffectHostPropNativeOriginTopLeft";
    /// Native origin centre (the value keeps the leading `k`).
    kOfxHostNativeOriginCenter = c"kOfxImageEffectHostPropNativeOriginCenter";
    /// The value keeps the leading `k`.
    kOfxParamPropUseHostOverlayHandle = c"kOfxParamPropUseHostOverlayHandle";
    /// Custom parameter interpolation callback.
    kOfxParamPropCustomInterpCallbackV1 = c"OfxParamPropCustomCallbackV1";
    /// Interact viewport size.
    kOfxInteractPropViewportSize = c"OfxInteractPropViewport";
    /// The value keeps the leading `k`.
    kOfxActionOpenGLContextDetached = c"kOfxActionOpenGLContextDetached";
    /// Key symbol of a key event (the value keeps the leading `k`).
    kOfxPropKeySym = c"kOfxPropKeySym";
    /// UTF-8 string of a key event (the value keeps the leading `k`).
    kOfxPropKeyString = c"kOfxPropKeyString";
    /// Name of the mandatory output clip.
    kOfxImageEffectOutputClipName = c"Output";
    /// Name of the Filter context's input clip.
    kOfxImageEffectSimpleSourceClipName = c"Source";
    /// Transition context: from-clip.
    kOfxImageEffectTransitionSourceFromClipName = c"SourceFrom";
    /// Transition context: to-clip.
    kOfxImageEffectTransitionSourceToClipName = c"SourceTo";
    /// Transition context: progress parameter.
    kOfxImageEffectTransitionParamName = c"Transition";
    /// Retimer context: source-time parameter.
    kOfxImageEffectRetimerParamName = c"SourceTime";
    /// Prefix of the per-clip region-of-interest outArgs (`+ clip name`).
    kOfxImageClipPropRoI = c"OfxImageClipPropRoI_";
    /// Nuke backward motion plane (note \"Back\").
    kFnOfxImagePlaneBackwardMotionVector = c"uk.co.thefoundry.OfxImagePlaneBackMotionVector";
    /// Nuke plane suite name (keeps the `Fn` of the macro name, unlike the other Nuke strings).
    kFnOfxImageEffectPlaneSuite = c"uk.co.thefoundry.FnOfxImageEffectPlaneSuite";
    /// Prefix of the Nuke get-clip-components outArgs (`+ clip name`).
    kFnOfxImageEffectActionGetClipComponentsPropString = c"uk.co.thefoundry.OfxNeededComp_";
    kFnOfxImageEffectPropComponentsPresent = c"uk.co.thefoundry.OfxImageEffectClipPropPlanesPresent";
    kFnOfxImageEffectPropPassThroughClip = c"uk.co.thefoundry.ImageEffectPropPassThroughClip";
    kFnOfxImageEffectPropPassThroughTime = c"uk.co.thefoundry.ImageEffectPropPassThroughTime";
    kFnOfxImageEffectPropPassThroughView = c"uk.co.thefoundry.ImageEffectPropPassThroughView";
    /// Prefix of the Nuke frame-views-needed outArgs (`+ clip name`); triples `[start, end, view]`.
    kFnOfxImageClipPropFrameRangeView = c"OfxImageClipPropFrameRangeView_";
    /// Prefix of the clip-preferences components outArgs (`+ clip name`); no C macro.
    kOfxImageClipPropComponents = c"OfxImageClipPropComponents_";
    /// Prefix of the clip-preferences depth outArgs (`+ clip name`); no C macro.
    kOfxImageClipPropDepth = c"OfxImageClipPropDepth_";
    /// Prefix of the clip-preferences pixel-aspect outArgs (`+ clip name`); no C macro.
    kOfxImageClipPropPAR = c"OfxImageClipPropPAR_";
    /// Prefix of the frames-needed outArgs (`+ clip name`); no C macro.
    kOfxImageClipPropFrameRange = c"OfxImageClipPropFrameRange_";
}

/// The constants whose value is not derived from their name by the usual rule, with the value
/// they must have.
pub const EXCEPTIONS: &[(&str, &str)] = &[
    ("kOfxImageEffectPluginApi", "OfxImageEffectPluginAPI"),
    ("kOfxImageEffectPropSupportsMultipleClipDepths", "OfxImageEffectPropMultipleClipDepths"),
    ("kOfxImageEffectPropProjectPixelAspectRatio", "OfxImageEffectPropPixelAspectRatio"),
    ("kOfxImagePreMultiplied", "OfxImageAlphaPremultiplied"),
    ("kOfxImageUnPreMultiplied", "OfxImageAlphaUnPremultiplied"),
    ("kOfxImageFieldNone", "OfxFieldNone"),
    ("kOfxImageFieldLower", "OfxFieldLower"),
    ("kOfxImageFieldUpper", "OfxFieldUpper"),
    ("kOfxImageFieldBoth", "OfxFieldBoth"),
    ("kOfxImageFieldSingle", "OfxFieldSingle"),
    ("kOfxImageFieldDoubled", "OfxFieldDoubled"),
    ("kOfxImageFieldExtractBoth", "OfxFieldExtractBoth"),
    ("kOfxImageFieldExtractSingle", "OfxFieldExtractSingle"),
    ("kOfxImageFieldExtractDoubled", "OfxFieldExtractDoubled"),
    ("kOfxHostNativeOriginBottomLeft", "kOfxImageEffectHostPropNativeOriginBottomLeft"),
    ("kOfxHostNativeOriginTopLeft", "kOfxImageEffectHostPropNativeOriginTopLeft"),
    ("kOfxHostNativeOriginCenter", "kOfxImageEffectHostPropNativeOriginCenter"),
    ("kOfxParamPropUseHostOverlayHandle", "kOfxParamPropUseHostOverlayHandle"),
    ("kOfxParamPropCustomInterpCallbackV1", "OfxParamPropCustomCallbackV1"),
    ("kOfxInteractPropViewportSize", "OfxInteractPropViewport"),
    ("kOfxActionOpenGLContextDetached", "kOfxActionOpenGLContextDetached"),
    ("kOfxPropKeySym", "kOfxPropKeySym"),
    ("kOfxPropKeyString", "kOfxPropKeyString"),
    ("kOfxImageEffectOutputClipName", "Output"),
    ("kOfxImageEffectSimpleSourceClipName", "Source"),
    ("kOfxImageEffectTransitionSourceFromClipName", "SourceFrom"),
    ("kOfxImageEffectTransitionSourceToClipName", "SourceTo"),
    ("kOfxImageEffectTransitionParamName", "Transition"),
    ("kOfxImageEffectRetimerParamName", "SourceTime"),
    ("kOfxImageClipPropRoI", "OfxImageClipPropRoI_"),
    ("kFnOfxImagePlaneBackwardMotionVector", "uk.co.thefoundry.OfxImagePlaneBackMotionVector"),
    ("kFnOfxImageEffectPlaneSuite", "uk.co.thefoundry.FnOfxImageEffectPlaneSuite"),
    ("kFnOfxImageEffectActionGetClipComponentsPropString", "uk.co.thefoundry.OfxNeededComp_"),
    ("kFnOfxImageEffectPropComponentsPresent", "uk.co.thefoundry.OfxImageEffectClipPropPlanesPresent"),
    ("kFnOfxImageEffectPropPassThroughClip", "uk.co.thefoundry.ImageEffectPropPassThroughClip"),
    ("kFnOfxImageEffectPropPassThroughTime", "uk.co.thefoundry.ImageEffectPropPassThroughTime"),
    ("kFnOfxImageEffectPropPassThroughView", "uk.co.thefoundry.ImageEffectPropPassThroughView"),
    ("kFnOfxImageClipPropFrameRangeView", "OfxImageClipPropFrameRangeView_"),
    ("kOfxImageClipPropComponents", "OfxImageClipPropComponents_"),
    ("kOfxImageClipPropDepth", "OfxImageClipPropDepth_"),
    ("kOfxImageClipPropPAR", "OfxImageClipPropPAR_"),
    ("kOfxImageClipPropFrameRange", "OfxImageClipPropFrameRange_"),
];

#[cfg(test)]
mod tests {
    use super::*;

    /// The value the naming rule gives: `kOfxFoo` → `OfxFoo`, `kFnOfxFoo` → `uk.co.thefoundry.OfxFoo`.
    fn value_by_rule(name: &str) -> String {
        match name.strip_prefix("kFn") {
            Some(rest) => format!("uk.co.thefoundry.{rest}"),
            None => name.strip_prefix('k').expect("every OpenFX constant starts with k").to_owned(),
        }
    }

    #[test]
    fn every_constant_has_its_header_value() {
        for &(name, value) in ALL {
            let value = value.to_str().expect("ASCII");
            match EXCEPTIONS.iter().find(|(exception, _)| *exception == name) {
                Some(&(_, expected)) => assert_eq!(value, expected, "{name}"),
                None => assert_eq!(value, value_by_rule(name), "{name}"),
            }
        }
    }

    #[test]
    fn exceptions_are_all_defined_and_really_differ() {
        for &(name, expected) in EXCEPTIONS {
            let (_, value) = ALL.iter().find(|(n, _)| *n == name).unwrap_or_else(|| panic!("{name} missing"));
            assert_eq!(value.to_str().unwrap(), expected);
        }
        assert_eq!(kOfxImageEffectPropSupportsMultipleClipDepths, c"OfxImageEffectPropMultipleClipDepths");
        assert_eq!(kOfxImagePreMultiplied, c"OfxImageAlphaPremultiplied");
        assert_eq!(kOfxHostNativeOriginBottomLeft, c"kOfxImageEffectHostPropNativeOriginBottomLeft");
    }

    #[test]
    fn names_and_values_are_unique_and_without_whitespace() {
        let mut names: Vec<&str> = ALL.iter().map(|(n, _)| *n).collect();
        names.sort_unstable();
        let before = names.len();
        names.dedup();
        assert_eq!(names.len(), before, "a constant is listed twice");
        let mut values: Vec<&CStr> = ALL.iter().map(|(_, v)| *v).collect();
        values.sort_unstable();
        values.dedup();
        assert_eq!(values.len(), before, "two constants share a value");
        for &(name, value) in ALL {
            let text = value.to_str().unwrap();
            assert!(!text.is_empty() && !text.contains(char::is_whitespace), "{name} = {text:?}");
        }
    }
}
