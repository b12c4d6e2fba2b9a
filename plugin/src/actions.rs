//! The OpenFX actions: describe, describe-in-context, instances, clip preferences, regions,
//! identity, frame views and render. Each takes the safe wrappers of [`crate::host_suites`].

use std::collections::HashSet;
use std::ffi::{CStr, CString, c_void};
use std::sync::atomic::{AtomicUsize, Ordering};

use interaxial_core::nuke::Eye;
use interaxial_core::retarget::Hero;
use interaxial_core::{Image, Plane};
use interaxial_graph::check::parse_param_text;
use interaxial_graph::declaration::{DefaultValue, ParamDeclaration, ParamType, PortType};
use interaxial_graph::value::{ParamValue, Value};
use interaxial_ofx_abi::*;
use std::sync::{Arc, Mutex};

use crate::compute::{self, FrameStore, Inputs, Kept, Remarks, Settings};
use crate::effects::{self, ClipSpec, EffectSpec, Kind, label_of};
use crate::error::{Failure, Result};
use crate::host_suites::{self, Clip, Effect, HostImage, HostValue, Props, ValueKind};
use crate::pixels::{self, intersect, rect_size};

/// How many effects of this library are loaded; the suites are dropped when the last unloads.
static LOADED: AtomicUsize = AtomicUsize::new(0);

/// Per-instance data, stored in the instance's `OfxPropInstanceData`.
#[derive(Debug)]
struct Instance {
    context: Context,
    /// The Novel View's planes, reused by the instance's next render.
    frames: FrameStore,
    /// The warnings and notes posted to the host so far: each is posted once per instance.
    warned: Mutex<HashSet<String>>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Context {
    Filter,
    General,
}

/// Runs `action` for effect `index`.
pub fn dispatch(
    index: usize,
    action: &CStr,
    handle: *const c_void,
    in_args: OfxPropertySetHandle,
    out_args: OfxPropertySetHandle,
) -> Result<OfxStatus> {
    let spec = effects::effects()
        .get(index)
        .ok_or_else(|| Failure::new(kOfxStatErrBadIndex, format!("no effect {index}")))?;
    let action = action.to_bytes();
    let is = |name: &CStr| action == name.to_bytes();
    if is(kOfxActionLoad) {
        host_suites::load()?;
        LOADED.fetch_add(1, Ordering::SeqCst);
        return Ok(kOfxStatOK);
    }
    if is(kOfxActionUnload) {
        if LOADED.fetch_sub(1, Ordering::SeqCst) == 1 {
            host_suites::unload();
        }
        return Ok(kOfxStatOK);
    }
    if is(kOfxActionDescribe) {
        describe(spec, Effect::new(handle)?)?;
    } else if is(kOfxImageEffectActionDescribeInContext) {
        let context = Props::new(in_args, "inArgs")?.string(kOfxImageEffectPropContext, 0)?;
        describe_in_context(spec, Effect::new(handle)?, &context)?;
    } else if is(kOfxActionCreateInstance) {
        create_instance(spec, Effect::new(handle)?)?;
    } else if is(kOfxActionDestroyInstance) {
        destroy_instance(Effect::new(handle)?)?;
    } else {
        return instance_action(spec, action, handle, in_args, out_args);
    }
    Ok(kOfxStatOK)
}

/// Actions on a live instance.
fn instance_action(
    spec: &EffectSpec,
    action: &[u8],
    handle: *const c_void,
    in_args: OfxPropertySetHandle,
    out_args: OfxPropertySetHandle,
) -> Result<OfxStatus> {
    let is = |name: &CStr| action == name.to_bytes();
    let handled = [
        kOfxImageEffectActionRender,
        kOfxImageEffectActionIsIdentity,
        kOfxImageEffectActionGetRegionOfDefinition,
        kOfxImageEffectActionGetRegionsOfInterest,
        kOfxImageEffectActionGetClipPreferences,
        kFnOfxImageEffectActionGetFrameViewsNeeded,
    ];
    if !handled.iter().any(|name| is(name)) {
        return Ok(kOfxStatReplyDefault);
    }
    let effect = Effect::new(handle)?;
    let instance = instance(&effect)?;
    let call =
        Call { spec, effect, context: instance.context, frames: &instance.frames, warned: &instance.warned };
    if is(kOfxImageEffectActionRender) {
        call.render(Props::new(in_args, "inArgs")?)?;
    } else if is(kOfxImageEffectActionIsIdentity) {
        return call.is_identity(Props::new(in_args, "inArgs")?, Props::new(out_args, "outArgs")?);
    } else if is(kOfxImageEffectActionGetRegionOfDefinition) {
        return call.region_of_definition(Props::new(in_args, "inArgs")?, Props::new(out_args, "outArgs")?);
    } else if is(kOfxImageEffectActionGetRegionsOfInterest) {
        call.regions_of_interest(Props::new(in_args, "inArgs")?, Props::new(out_args, "outArgs")?)?;
    } else if is(kOfxImageEffectActionGetClipPreferences) {
        call.clip_preferences(Props::new(out_args, "outArgs")?)?;
    } else {
        call.frame_views_needed(Props::new(in_args, "inArgs")?, Props::new(out_args, "outArgs")?)?;
    }
    Ok(kOfxStatOK)
}

fn describe(spec: &EffectSpec, effect: Effect) -> Result<()> {
    let props = effect.props()?;
    props.set_string(kOfxPropLabel, 0, &spec.label)?;
    props.set_string(kOfxImageEffectPluginPropGrouping, 0, c"Interaxial")?;
    let _ = props.set_string(kOfxPropPluginDescription, 0, &spec.description);
    // The version hosts show (MLT lists it with the effect; without it, its own module's).
    let _ = props.set_string(kOfxPropVersionLabel, 0, &cstring(env!("CARGO_PKG_VERSION")));
    let _ = props.set_int(kOfxPropVersion, 0, crate::VERSION.0 as i32);
    let _ = props.set_int(kOfxPropVersion, 1, crate::VERSION.1 as i32);
    let mut contexts = Vec::new();
    if spec.general {
        contexts.push(kOfxImageEffectContextGeneral);
    }
    if spec.offers_filter(host_suites::suites()?.has_views()) {
        contexts.push(kOfxImageEffectContextFilter);
    }
    props.set_strings(kOfxImageEffectPropSupportedContexts, &contexts)?;
    props.set_strings(
        kOfxImageEffectPropSupportedPixelDepths,
        &[kOfxBitDepthByte, kOfxBitDepthShort, kOfxBitDepthFloat],
    )?;
    props.set_int(kOfxImageEffectPropSupportsMultiResolution, 0, 1)?;
    // Tiles only help effects that read the rows they write; a whole-frame effect would
    // recompute the frame for every tile, so it asks the host for whole frames.
    let tiles = i32::from(effect_vertical_reach(spec).is_some());
    props.set_int(kOfxImageEffectPropSupportsTiles, 0, tiles)?;
    props.set_int(kOfxImageEffectPropTemporalClipAccess, 0, 0)?;
    props.set_int(kOfxImageEffectPluginPropSingleInstance, 0, 0)?;
    props.set_int(kOfxImageEffectPluginPropHostFrameThreading, 0, 0)?;
    props.set_string(kOfxImageEffectPluginRenderThreadSafety, 0, kOfxImageEffectRenderFullySafe)?;
    // Inputs of any depth are converted, so mixed depths are fine.
    let _ = props.set_int(kOfxImageEffectPropSupportsMultipleClipDepths, 0, 1);
    // The Nuke view extension: unknown to hosts without it, which may refuse the property.
    let _ = props.set_int(kFnOfxImageEffectPropViewAware, 0, 1);
    let _ = props.set_int(kFnOfxImageEffectPropViewInvariance, 0, 0);
    Ok(())
}

fn describe_in_context(spec: &EffectSpec, effect: Effect, context: &str) -> Result<()> {
    let general = context.as_bytes() == kOfxImageEffectContextGeneral.to_bytes();
    let filter = context.as_bytes() == kOfxImageEffectContextFilter.to_bytes();
    if !(general && spec.general || filter && spec.offers_filter(host_suites::suites()?.has_views())) {
        // Hosts describe every effect in each context they have: a refusal is no error.
        return Err(Failure::quiet(kOfxStatErrUnsupported));
    }
    let tiles = i32::from(effect_vertical_reach(spec).is_some());
    if general {
        for clip in &spec.clips {
            define_input_clip(&effect, &clip.name, clip.optional, tiles, &clip.doc)?;
        }
    } else {
        define_input_clip(&effect, kOfxImageEffectSimpleSourceClipName, false, tiles, "the stereo frame")?;
    }
    let output = effect.define_clip(kOfxImageEffectOutputClipName)?;
    output.set_strings(
        kOfxImageEffectPropSupportedComponents,
        &[kOfxImageComponentRGBA, kOfxImageComponentRGB, kOfxImageComponentAlpha],
    )?;
    let _ = output.set_int(kOfxImageEffectPropSupportsTiles, 0, tiles);
    let params = effect.param_set()?;
    for param in &spec.params {
        define_param(&params, param)?;
    }
    Ok(())
}

fn define_input_clip(effect: &Effect, name: &CStr, optional: bool, tiles: i32, doc: &str) -> Result<()> {
    let clip = effect.define_clip(name)?;
    clip.set_strings(
        kOfxImageEffectPropSupportedComponents,
        &[kOfxImageComponentRGBA, kOfxImageComponentRGB, kOfxImageComponentAlpha],
    )?;
    clip.set_int(kOfxImageClipPropOptional, 0, i32::from(optional))?;
    let _ = clip.set_int(kOfxImageEffectPropSupportsTiles, 0, tiles);
    let _ = clip.set_int(kOfxImageClipPropIsMask, 0, 0);
    let _ = clip.set_string(kOfxPropLabel, 0, name);
    // The port's doc line, where a host shows a clip's long label (tooltips).
    let _ = clip.set_string(kOfxPropLongLabel, 0, &cstring(doc));
    let _ = clip.set_string(kOfxImageClipPropFieldExtraction, 0, kOfxImageFieldExtractDoubled);
    Ok(())
}

fn cstring(text: &str) -> CString {
    CString::new(text.replace('\0', " ")).unwrap_or_default()
}

/// A number as the shortest decimal of its `f32` when it is one (the core's parameters are
/// `f32`: `0.05f32` is declared as 0.05000000074505806 and shown as 0.05).
fn tidy(value: f64) -> f64 {
    let single = value as f32;
    if f64::from(single) == value { single.to_string().parse().unwrap_or(value) } else { value }
}

/// Defines one parameter from its declaration: type, label, hint, default, range.
fn define_param(params: &host_suites::ParamSet, param: &ParamDeclaration) -> Result<()> {
    let name = cstring(&param.name);
    let param_type = match param.param_type {
        ParamType::Float => kOfxParamTypeDouble,
        ParamType::Int => kOfxParamTypeInteger,
        ParamType::Bool => kOfxParamTypeBoolean,
        ParamType::Choice(_) => kOfxParamTypeChoice,
        // A number or `auto`, or text (the maps' `curve`): a one-line text field, as in TOML.
        ParamType::IntOrAuto | ParamType::Text => kOfxParamTypeString,
        // Files are the host's business: no effect has path parameters.
        ParamType::Path => return Ok(()),
    };
    let props = params.define(param_type, &name)?;
    // Cosmetic properties a host may not know are set on a best-effort basis.
    let _ = props.set_string(kOfxPropLabel, 0, &cstring(&label_of(&param.name)));
    let _ = props.set_string(kOfxParamPropHint, 0, &cstring(&param.doc));
    let _ = props.set_string(kOfxParamPropScriptName, 0, &name);
    let _ = props.set_int(kOfxParamPropAnimates, 0, 1);
    match (&param.param_type, &param.default) {
        (ParamType::Float, DefaultValue::Number(default)) => {
            props.set_double(kOfxParamPropDefault, 0, tidy(*default))?;
            if let Some(range) = param.range {
                for (name, value) in [
                    (kOfxParamPropMin, range.min),
                    (kOfxParamPropMax, range.max),
                    (kOfxParamPropDisplayMin, range.min),
                    (kOfxParamPropDisplayMax, range.max),
                ] {
                    let _ = props.set_double(name, 0, tidy(value));
                }
            }
            let _ = props.set_string(kOfxParamPropDoubleType, 0, kOfxParamDoubleTypePlain);
        }
        (ParamType::Int, DefaultValue::Number(default)) => {
            props.set_int(kOfxParamPropDefault, 0, *default as i32)?;
            if let Some(range) = param.range {
                let clamp = |value: f64| value.clamp(i32::MIN as f64, i32::MAX as f64) as i32;
                for (name, value) in [
                    (kOfxParamPropMin, range.min),
                    (kOfxParamPropMax, range.max),
                    (kOfxParamPropDisplayMin, range.min),
                    (kOfxParamPropDisplayMax, range.max),
                ] {
                    let _ = props.set_int(name, 0, clamp(value));
                }
            }
        }
        (ParamType::Bool, DefaultValue::Bool(default)) => {
            props.set_int(kOfxParamPropDefault, 0, i32::from(*default))?
        }
        (ParamType::IntOrAuto | ParamType::Text, DefaultValue::Text(default)) => {
            props.set_string(kOfxParamPropDefault, 0, &cstring(default))?;
            let _ = props.set_string(kOfxParamPropStringMode, 0, kOfxParamStringIsSingleLine);
        }
        (ParamType::Choice(choices), default) => {
            // The options are the declared words, as pipeline files spell them: a host script
            // sets a choice by the same word as TOML.
            for (index, choice) in choices.iter().enumerate() {
                props.set_string(kOfxParamPropChoiceOption, index, &cstring(choice))?;
            }
            let default_index = match default {
                DefaultValue::Text(word) => choices.iter().position(|choice| choice == word).unwrap_or(0),
                _ => 0,
            };
            props.set_int(kOfxParamPropDefault, 0, default_index as i32)?;
        }
        _ => {}
    }
    Ok(())
}

fn create_instance(spec: &EffectSpec, effect: Effect) -> Result<()> {
    let props = effect.props()?;
    let context = props.string(kOfxImageEffectPropContext, 0)?;
    let filter = spec.offers_filter(host_suites::suites()?.has_views());
    let context = if context.as_bytes() == kOfxImageEffectContextFilter.to_bytes() && filter {
        Context::Filter
    } else if context.as_bytes() == kOfxImageEffectContextGeneral.to_bytes() && spec.general {
        Context::General
    } else {
        return Err(Failure::new(kOfxStatErrUnsupported, format!("context {context} was not described")));
    };
    let instance = Box::into_raw(Box::new(Instance {
        context,
        frames: FrameStore::default(),
        warned: Mutex::default(),
    }));
    if let Err(failure) = props.set_pointer(kOfxPropInstanceData, instance.cast()) {
        // SAFETY-free path: the box was never handed out, take it back.
        drop(take_box(instance));
        return Err(failure);
    }
    Ok(())
}

fn destroy_instance(effect: Effect) -> Result<()> {
    let props = effect.props()?;
    let data = props.pointer(kOfxPropInstanceData)?;
    if data.is_null() {
        return Err(Failure::new(kOfxStatErrBadHandle, "destroy of an effect that has no instance data"));
    }
    props.set_pointer(kOfxPropInstanceData, std::ptr::null_mut())?;
    drop(take_box(data.cast()));
    Ok(())
}

#[allow(unsafe_code)]
fn take_box(instance: *mut Instance) -> Box<Instance> {
    // SAFETY: `instance` came from `Box::into_raw` in `create_instance` and is taken back
    // exactly once (the property is cleared first in `destroy_instance`).
    unsafe { Box::from_raw(instance) }
}

#[allow(unsafe_code)]
fn instance(effect: &Effect) -> Result<&'static Instance> {
    let no_instance = || {
        Failure::new(
            kOfxStatErrBadHandle,
            "the effect has no instance (OfxActionCreateInstance was not called)",
        )
    };
    let data = effect.props()?.pointer(kOfxPropInstanceData).map_err(|_| no_instance())?;
    if data.is_null() {
        return Err(Failure::new(
            kOfxStatErrBadHandle,
            "the effect has no instance (OfxActionCreateInstance was not called)",
        ));
    }
    // SAFETY: a non-null instance-data pointer on our effect was set by `create_instance`
    // and stays valid until `destroy_instance`, which the host calls after all other actions.
    Ok(unsafe { &*data.cast::<Instance>() })
}

/// Rows above and below the render window an effect reads, or `None` for the whole frame.
fn effect_vertical_reach(spec: &EffectSpec) -> Option<usize> {
    match spec.kind {
        Kind::Stage(node) => compute::vertical_reach(&node.type_name),
        Kind::NovelView | Kind::PackedStereo => None,
    }
}

/// One action on one instance.
struct Call<'a> {
    spec: &'a EffectSpec,
    effect: Effect,
    context: Context,
    frames: &'a FrameStore,
    warned: &'a Mutex<HashSet<String>>,
}

impl Call<'_> {
    /// The input clip names of this instance's context.
    fn input_clips(&self) -> Vec<CString> {
        match self.context {
            Context::Filter => vec![kOfxImageEffectSimpleSourceClipName.to_owned()],
            Context::General => self.spec.clips.iter().map(|clip| clip.name.clone()).collect(),
        }
    }

    /// The clip that defines the output's extent: Source, or the first input.
    fn main_clip(&self) -> CString {
        self.input_clips().swap_remove(0)
    }

    fn settings(&self, time: f64) -> Result<Settings> {
        let params = self.effect.param_set()?;
        let mut settings = Settings::defaults(&self.spec.params);
        for param in &self.spec.params {
            let name = cstring(&param.name);
            let value = match &param.param_type {
                ParamType::Float => params.value(&name, ValueKind::Double, time)?,
                ParamType::Int | ParamType::Bool | ParamType::Choice(_) => {
                    params.value(&name, ValueKind::Int, time)?
                }
                ParamType::IntOrAuto | ParamType::Text => params.value(&name, ValueKind::String, time)?,
                ParamType::Path => continue,
            };
            let setting = match (&param.param_type, value) {
                (ParamType::Float, HostValue::Double(value)) => ParamValue::Number(value),
                (ParamType::Int, HostValue::Int(value)) => ParamValue::Number(f64::from(value)),
                (ParamType::Bool, HostValue::Int(value)) => ParamValue::Bool(value != 0),
                (ParamType::IntOrAuto, HostValue::String(text)) => parse_param_text(param, &text)
                    .map_err(|message| Failure::new(kOfxStatErrValue, message))?,
                (ParamType::Text, HostValue::String(text)) => ParamValue::Text(text),
                (ParamType::Choice(choices), HostValue::Int(index)) => {
                    let word = usize::try_from(index).ok().and_then(|index| choices.get(index)).ok_or_else(
                        || {
                            Failure::new(
                                kOfxStatErrValue,
                                format!("parameter `{}`: choice {index} does not exist", param.name),
                            )
                        },
                    )?;
                    ParamValue::Text((*word).to_owned())
                }
                _ => {
                    return Err(Failure::failed(format!(
                        "parameter `{}` returned a value of the wrong type",
                        param.name
                    )));
                }
            };
            settings.set(param, setting)?;
        }
        Ok(settings)
    }

    /// The new view's pair at `time`: the hero, the baseline `alpha` and the position of the
    /// output eye (0 = left camera, 1 = right camera; `None` when that eye is the hero's, which
    /// the render refuses).
    fn placement(&self, time: f64) -> Option<(Hero, f64, Option<f64>)> {
        if !matches!(self.spec.kind, Kind::NovelView | Kind::PackedStereo) {
            return None;
        }
        let settings = self.settings(time).ok()?;
        let hero = settings.word("hero").map_or(Ok(Hero::DEFAULT), Hero::from_name).ok()?;
        let alpha = settings.number("alpha").ok()?;
        let [left, right] = hero.positions(alpha as f32).ok()?;
        let position = if settings.word("eye").is_ok_and(|eye| eye == "left") { left } else { right };
        Some((hero, alpha, position.map(f64::from)))
    }

    /// Whether both views come from one clip (`Source`, or `Left` with `Right` unconnected),
    /// as views 0 and 1 of a view-aware host; then output view 0 is the original left view.
    fn pair_from_one_clip(&self) -> bool {
        match self.context {
            Context::Filter => true,
            Context::General => !self.effect.clip(c"Right").is_ok_and(|clip| clip.connected()),
        }
    }

    /// Whether the host's pixels are display-encoded (sRGB), by the `colour_space` parameter
    /// (`auto`: by the host, [`effects::display_encoded_host`]).
    fn display_encoded(&self, settings: &Settings) -> Result<bool> {
        Ok(match settings.word(effects::COLOUR_SPACE)? {
            "srgb" => true,
            "linear" => false,
            _ => host_suites::suites()?.display_encoded,
        })
    }

    /// The view being rendered (Nuke extension, or the Vegas render view).
    fn view(in_args: &Props) -> Option<i32> {
        in_args
            .int(kFnOfxImageEffectPropView, 0)
            .or_else(|_| in_args.int(kOfxImageEffectPropRenderView, 0))
            .ok()
    }

    fn is_identity(&self, in_args: Props, out_args: Props) -> Result<OfxStatus> {
        let time = in_args.double(kOfxPropTime, 0)?;
        let view = Self::view(&in_args);
        let Some((hero, alpha, position)) = self.placement(time) else { return Ok(kOfxStatReplyDefault) };
        let clip = if self.spec.kind == Kind::PackedStereo {
            // The packed frame is the output only when the new pair is the original one.
            (alpha == 1.0).then(|| self.main_clip())
        } else if self.pair_from_one_clip() {
            // With hero left, view 0 stays the original; at alpha 1 each view is the input's
            // own view. (At alpha 0, view 1 must show view 0, which an identity cannot say.)
            (alpha == 1.0 || (hero == Hero::Left && view == Some(0))).then(|| self.main_clip())
        } else if position == Some(0.0) {
            // The output eye at a camera is that camera's view, whichever eye is the hero (hero
            // left at alpha 0: the right eye at the left camera; hero right: the left eye at 1
            // − alpha).
            Some(c"Left".to_owned())
        } else if position == Some(1.0) {
            Some(c"Right".to_owned())
        } else {
            None
        };
        let Some(clip) = clip else { return Ok(kOfxStatReplyDefault) };
        out_args.set_string(kOfxPropName, 0, &clip)?;
        out_args.set_double(kOfxPropTime, 0, time)?;
        Ok(kOfxStatOK)
    }

    fn region_of_definition(&self, in_args: Props, out_args: Props) -> Result<OfxStatus> {
        let time = in_args.double(kOfxPropTime, 0)?;
        let clip = self.effect.clip(&self.main_clip())?;
        if !clip.connected() {
            return Ok(kOfxStatReplyDefault);
        }
        let rod = clip.region_of_definition(time)?;
        out_args.set_doubles(kOfxImageEffectPropRegionOfDefinition, &[rod.x1, rod.y1, rod.x2, rod.y2])?;
        Ok(kOfxStatOK)
    }

    /// Rows above and below the window the render reads, or `None` for the whole frame.
    fn vertical_reach(&self) -> Option<usize> {
        effect_vertical_reach(self.spec)
    }

    fn regions_of_interest(&self, in_args: Props, out_args: Props) -> Result<()> {
        let time = in_args.double(kOfxPropTime, 0)?;
        let [_, y1, _, y2] = in_args.doubles::<4>(kOfxImageEffectPropRegionOfInterest)?;
        let scale = in_args.doubles::<2>(kOfxImageEffectPropRenderScale).unwrap_or([1.0, 1.0]);
        for name in self.input_clips() {
            let clip = self.effect.clip(&name)?;
            if !clip.connected() {
                continue;
            }
            let rod = clip.region_of_definition(time)?;
            // Full rows always; only the needed rows when the stage is per scanline.
            let (roi_y1, roi_y2) = match self.vertical_reach() {
                Some(rows) => {
                    let margin = rows as f64 / scale[1].max(1e-9);
                    ((y1 - margin).max(rod.y1), (y2 + margin).min(rod.y2))
                }
                None => (rod.y1, rod.y2),
            };
            let property =
                cstring(&format!("{}{}", kOfxImageClipPropRoI.to_string_lossy(), name.to_string_lossy()));
            out_args.set_doubles(&property, &[rod.x1, roi_y1, rod.x2, roi_y2.max(roi_y1)])?;
        }
        Ok(())
    }

    /// Float everywhere, RGBA but on the clips of one map (disparity, confidence, mask,
    /// scalar), which keep the host's components: their first component is read, and an
    /// Alpha map is a quarter of the bytes of the same map as RGBA.
    fn clip_preferences(&self, out_args: Props) -> Result<()> {
        let mut clips = self.input_clips();
        clips.push(kOfxImageEffectOutputClipName.to_owned());
        let one_map = |name: &CStr| {
            self.spec.clips.iter().any(|clip| {
                clip.name.as_c_str() == name
                    && matches!(
                        clip.port_type,
                        PortType::Disparity | PortType::Confidence | PortType::Mask | PortType::Scalar
                    )
            })
        };
        for name in clips {
            let keep_components = one_map(&name);
            let name = name.to_string_lossy();
            let components = cstring(&format!("{}{name}", kOfxImageClipPropComponents.to_string_lossy()));
            let depth = cstring(&format!("{}{name}", kOfxImageClipPropDepth.to_string_lossy()));
            if !keep_components {
                out_args.set_string(&components, 0, kOfxImageComponentRGBA)?;
            }
            out_args.set_string(&depth, 0, kOfxBitDepthFloat)?;
        }
        Ok(())
    }

    fn frame_views_needed(&self, in_args: Props, out_args: Props) -> Result<()> {
        let time = in_args.double(kOfxPropTime, 0)?;
        for name in self.input_clips() {
            let property = cstring(&format!(
                "{}{}",
                kFnOfxImageClipPropFrameRangeView.to_string_lossy(),
                name.to_string_lossy()
            ));
            out_args.set_doubles(&property, &[time, time, 0.0, time, time, 1.0])?;
        }
        Ok(())
    }

    /// The left and right views: the `Left` and `Right` clips, or views 0 and 1 of one clip
    /// (`Source`, or `Left` with `Right` unconnected) through the Nuke plane suite.
    fn stereo_pair(&self, time: f64) -> Result<(HostImage, HostImage)> {
        let (left_clip, right_clip) = match self.context {
            Context::Filter => (self.effect.clip(kOfxImageEffectSimpleSourceClipName)?, None),
            Context::General => {
                let right = self.effect.clip(c"Right")?;
                (self.effect.clip(c"Left")?, right.connected().then_some(right))
            }
        };
        let fetch = |clip: &Clip, view: Option<i32>, name: &str| {
            clip.image(time, view)?.ok_or_else(|| {
                Failure::failed(format!("the host gave no image for clip {name} at time {time}"))
            })
        };
        match right_clip {
            Some(right) => Ok((fetch(&left_clip, None, "Left")?, fetch(&right, None, "Right")?)),
            None => {
                if self.effect.view_count().is_none_or(|count| count < 2) {
                    return Err(Failure::missing(match self.context {
                        Context::General => {
                            "this effect needs the left and right views: connect the Right clip, or give the Left \
                             clip both views (a view-aware host with a stereo project)"
                        }
                        Context::Filter => {
                            "this effect needs both views of the Source clip, which this host does not give: use a \
                             view-aware host (Nuke plane suite v2) with a stereo project, or, on a frame holding both \
                             views side by side or top-bottom, the packed-stereo Novel View"
                        }
                    }));
                }
                Ok((fetch(&left_clip, Some(0), "left view")?, fetch(&left_clip, Some(1), "right view")?))
            }
        }
    }

    fn render(&self, in_args: Props) -> Result<()> {
        let time = in_args.double(kOfxPropTime, 0)?;
        let [x1, y1, x2, y2] = in_args.ints::<4>(kOfxImageEffectPropRenderWindow)?;
        let window = OfxRectI { x1, y1, x2, y2 };
        let (width, height) = rect_size(window);
        if width == 0 || height == 0 {
            return Err(Failure::new(kOfxStatErrValue, format!("empty render window {x1},{y1}–{x2},{y2}")));
        }
        let scale = in_args.doubles::<2>(kOfxImageEffectPropRenderScale).unwrap_or([1.0, 1.0]);
        let view = Self::view(&in_args);
        let settings = self.settings(time)?;
        let mut remarks = Remarks::default();
        let result = self.render_window(time, window, scale[0], view, &settings, &mut remarks);
        self.post_remarks(remarks);
        result
    }

    /// Posts each warning (as a warning message) and each note (as a log message) this
    /// instance has not posted yet.
    fn post_remarks(&self, remarks: Remarks) {
        let (warnings, notes) = {
            let mut posted = self.warned.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
            let mut new = |lines: Vec<String>| -> Vec<String> {
                lines.into_iter().filter(|line| posted.insert(line.clone())).collect()
            };
            (new(remarks.warnings), new(remarks.notes))
        };
        for warning in &warnings {
            host_suites::post_warning(self.effect.handle.cast(), warning);
        }
        for note in &notes {
            host_suites::post_log(self.effect.handle.cast(), note);
        }
    }

    /// Renders `window` of the output; the nodes' warnings and notes go to `remarks`.
    fn render_window(
        &self,
        time: f64,
        window: OfxRectI,
        scale: f64,
        view: Option<i32>,
        settings: &Settings,
        remarks: &mut Remarks,
    ) -> Result<()> {
        let output_clip = self.effect.clip(kOfxImageEffectOutputClipName)?;
        let write = |region, value: &Value| {
            if self.effect.aborted() {
                return Ok(());
            }
            let mut output = output_clip
                .image(time, None)?
                .ok_or_else(|| Failure::failed(format!("the host gave no Output image at time {time}")))?;
            pixels::write_output(&mut output, window, region, value);
            Ok(())
        };
        match self.spec.kind {
            Kind::NovelView => {
                let mut kept = self.frames.take();
                let (region, value) =
                    self.render_novel_view(time, view, scale, settings, &mut kept, remarks)?;
                let written = write(region, &value);
                compute::keep_view(&mut kept.frame, value);
                written
            }
            Kind::PackedStereo => {
                let (region, value) =
                    self.render_packed(time, scale, settings, &mut self.frames.take(), remarks)?;
                write(region, &value)
            }
            Kind::Stage(node) => {
                let (region, value) = self.render_stage(node, time, window, scale, settings, remarks)?;
                write(region, &value)
            }
        }
    }

    /// The Novel View of the pair at `time`, on the instance's `kept` planes: the inputs are
    /// read into the planes of the last render, the stages run on its [`Frame`](interaxial_core::frame::Frame).
    fn render_novel_view(
        &self,
        time: f64,
        view: Option<i32>,
        scale: f64,
        settings: &Settings,
        kept: &mut Kept,
        remarks: &mut Remarks,
    ) -> Result<(OfxRectI, Value)> {
        let (left, right) = self.stereo_pair(time)?;
        let region = left.bounds;
        pixels::read_image_into(&left, region, Arc::make_mut(&mut kept.left));
        if view == Some(0) && self.pair_from_one_clip() {
            return Ok((region, Value::Image(Arc::clone(&kept.left))));
        }
        pixels::read_image_into(&right, region, Arc::make_mut(&mut kept.right));
        let given = self.disparities(time, region, scale as f32, settings, &mut kept.disparities)?;
        let encoded = self.display_encoded(settings)?;
        compute::decode(Arc::make_mut(&mut kept.left), encoded);
        compute::decode(Arc::make_mut(&mut kept.right), encoded);
        let Kept { frame, left, right, disparities } = kept;
        let disparities = given.then_some((&disparities.0, &disparities.1));
        let mut image = compute::novel_view(left, right, disparities, settings, scale, frame, remarks)?;
        compute::encode(&mut image, encoded);
        Ok((region, Value::Image(Arc::new(image))))
    }

    /// The disparities, in preference order: both disparity clips when connected (read in the
    /// `disparity_convention`), else the Nuke disparity planes of the source clip when the
    /// host offers both, else `None` (the matcher runs).
    fn disparities(
        &self,
        time: f64,
        region: OfxRectI,
        scale: f32,
        settings: &Settings,
        out: &mut (Plane, Plane),
    ) -> Result<bool> {
        if self.context != Context::General {
            return self.plane_disparities(time, region, scale, out);
        }
        let left = self.effect.clip(c"DisparityLeft")?;
        let right = self.effect.clip(c"DisparityRight")?;
        if !(left.connected() && right.connected()) {
            return self.plane_disparities(time, region, scale, out);
        }
        let convention = settings.word(effects::DISPARITY_CONVENTION)?;
        let read = |clip: &Clip, name: &str, eye: Eye, plane: &mut Plane| {
            let image = clip
                .image(time, None)?
                .ok_or_else(|| Failure::failed(format!("the host gave no image for clip {name}")))?;
            pixels::read_plane_into(&image, region, scale * effects::clip_factor(convention, eye), plane);
            Ok::<_, Failure>(())
        };
        read(&left, "DisparityLeft", Eye::Left, &mut out.0)?;
        read(&right, "DisparityRight", Eye::Right, &mut out.1)?;
        Ok(true)
    }

    /// Nuke's disparity planes of the clip holding the left view (view 0) into `out`, read as
    /// the EXR path reads the layers ([`Eye::nuke_x_factor`]); false unless the host offers
    /// both.
    fn plane_disparities(
        &self,
        time: f64,
        region: OfxRectI,
        scale: f32,
        out: &mut (Plane, Plane),
    ) -> Result<bool> {
        let source = match self.context {
            Context::Filter => kOfxImageEffectSimpleSourceClipName,
            Context::General => c"Left",
        };
        let source = self.effect.clip(source)?;
        let (Some(left), Some(right)) =
            (source.plane(time, 0, nuke_plane(Eye::Left))?, source.plane(time, 0, nuke_plane(Eye::Right))?)
        else {
            return Ok(false);
        };
        pixels::read_plane_into(&left, region, scale * Eye::Left.nuke_x_factor(), &mut out.0);
        pixels::read_plane_into(&right, region, scale * Eye::Right.nuke_x_factor(), &mut out.1);
        Ok(true)
    }

    fn render_packed(
        &self,
        time: f64,
        scale: f64,
        settings: &Settings,
        kept: &mut Kept,
        remarks: &mut Remarks,
    ) -> Result<(OfxRectI, Value)> {
        let source = self.effect.clip(kOfxImageEffectSimpleSourceClipName)?;
        let source =
            source.image(time, None)?.ok_or_else(|| Failure::failed("the host gave no Source image"))?;
        let region = source.bounds;
        let frame = pixels::read_image(&source, region);
        let side_by_side = settings.word("packing")? == effects::PACKINGS[0];
        let (width, height) = frame.size();
        let (view_width, view_height) = if side_by_side { (width / 2, height) } else { (width, height / 2) };
        if (side_by_side && width % 2 != 0)
            || (!side_by_side && height % 2 != 0)
            || view_width == 0
            || view_height == 0
        {
            return Err(Failure::failed(format!(
                "a {} frame needs an even, non-zero {}; got {width}x{height}",
                if side_by_side { "side-by-side" } else { "top-bottom" },
                if side_by_side { "width" } else { "height" }
            )));
        }
        let (dx, dy) = if side_by_side { (view_width, 0) } else { (0, view_height) };
        let channels = frame.channels();
        let encoded = self.display_encoded(settings)?;
        let view = |offset_x: usize, offset_y: usize| {
            let mut view = Image::from_fn(view_width, view_height, channels, |c, x, y| {
                frame.plane(c).get(x + offset_x, y + offset_y)
            });
            compute::decode(&mut view, encoded);
            Arc::new(view)
        };
        let (left, right) = (view(0, 0), view(dx, dy));
        let mut new_view =
            compute::novel_view(&left, &right, None, settings, scale, &mut kept.frame, remarks)?;
        compute::encode(&mut new_view, encoded);
        // The same packing out: the original left view as the host gave it, then the new view.
        let packed = Image::from_fn(width, height, channels, |c, x, y| {
            let in_first = if side_by_side { x < view_width } else { y < view_height };
            if in_first { frame.plane(c).get(x, y) } else { new_view.plane(c).get(x - dx, y - dy) }
        });
        compute::keep_view(&mut kept.frame, Value::Image(Arc::new(new_view)));
        Ok((region, Value::Image(Arc::new(packed))))
    }

    fn render_stage(
        &self,
        node: &interaxial_graph::NodeDeclaration,
        time: f64,
        window: OfxRectI,
        scale: f64,
        settings: &Settings,
        remarks: &mut Remarks,
    ) -> Result<(OfxRectI, Value)> {
        let uses_pair = self.spec.clips.iter().any(|clip| clip.port == "left")
            && self.spec.clips.iter().any(|clip| clip.port == "right");
        let mut inputs = Inputs::default();
        let mut region = None;
        if uses_pair {
            let (left, right) = self.stereo_pair(time)?;
            let rows = self.rows(left.bounds, window);
            inputs.insert("left".to_owned(), Value::Image(Arc::new(pixels::read_image(&left, rows))));
            inputs.insert("right".to_owned(), Value::Image(Arc::new(pixels::read_image(&right, rows))));
            region = Some(rows);
        }
        for clip in &self.spec.clips {
            if inputs.contains_key(clip.port.as_ref()) {
                continue;
            }
            let handle = self.effect.clip(&clip.name)?;
            if !handle.connected() {
                if clip.optional {
                    continue;
                }
                return Err(Failure::failed(format!(
                    "clip {} is not connected",
                    clip.name.to_string_lossy()
                )));
            }
            let image = handle.image(time, None)?.ok_or_else(|| {
                Failure::failed(format!("the host gave no image for clip {}", clip.name.to_string_lossy()))
            })?;
            let rows = *region.get_or_insert_with(|| self.rows(image.bounds, window));
            let factor = disparity_factor(settings, &clip.port)?;
            inputs.insert(clip.port.to_string(), read_port(clip, &image, rows, scale as f32 * factor));
        }
        let region = region.ok_or_else(|| Failure::failed("the effect has no input"))?;
        let (type_name, outputs) = (node.type_name.as_ref(), node.outputs.as_ref());
        let mut results = compute::run_node(type_name, inputs, settings, scale, remarks)?;
        let wanted = if outputs.len() > 1 {
            settings.word(effects::OUTPUT_PARAM)?.to_owned()
        } else {
            outputs[0].name.to_string()
        };
        let index = results
            .iter()
            .position(|(name, _)| *name == wanted)
            .ok_or_else(|| Failure::failed(format!("node `{type_name}` has no output `{wanted}`")))?;
        let value = match results.swap_remove(index).1 {
            // A disparity output in the clips' convention (the factor is its own inverse).
            Value::Disparity(plane) if disparity_factor(settings, &wanted)? != 1.0 => {
                let factor = disparity_factor(settings, &wanted)?;
                let mut plane = Arc::unwrap_or_clone(plane);
                plane.data_mut().iter_mut().for_each(|value| *value *= factor);
                Value::Disparity(Arc::new(plane))
            }
            other => other,
        };
        Ok((region, value))
    }

    /// The region a stage computes: full rows of the input, limited to the rows the window
    /// needs when the stage is per scanline.
    fn rows(&self, bounds: OfxRectI, window: OfxRectI) -> OfxRectI {
        match self.vertical_reach() {
            Some(reach) => {
                let reach = reach as i32;
                intersect(
                    bounds,
                    OfxRectI { x1: bounds.x1, y1: window.y1 - reach, x2: bounds.x2, y2: window.y2 + reach },
                )
            }
            None => bounds,
        }
    }
}

/// The Nuke plane holding `eye`'s map: `d_l` lives in `disparityR`, `d_r` in `disparityL`.
fn nuke_plane(eye: Eye) -> &'static CStr {
    match eye {
        Eye::Left => kFnOfxImagePlaneStereoDisparityRight,
        Eye::Right => kFnOfxImagePlaneStereoDisparityLeft,
    }
}

/// The factor between a disparity port's clip and the core's map (1 for other ports).
fn disparity_factor(settings: &Settings, port: &str) -> Result<f32> {
    match effects::eye_of_port(port) {
        Some(eye) => Ok(effects::clip_factor(settings.word(effects::DISPARITY_CONVENTION)?, eye)),
        None => Ok(1.0),
    }
}

/// A clip's pixels as the value its port carries (`scale` multiplies disparities).
fn read_port(clip: &ClipSpec, image: &HostImage, region: OfxRectI, scale: f32) -> Value {
    match clip.port_type {
        PortType::Image(_) | PortType::Raster => Value::Image(Arc::new(pixels::read_image(image, region))),
        PortType::Disparity => Value::Disparity(Arc::new(pixels::read_plane(image, region, scale))),
        PortType::Confidence => Value::Confidence(Arc::new(pixels::read_plane(image, region, 1.0))),
        PortType::Mask => Value::Mask(Arc::new(pixels::read_plane(image, region, 1.0))),
        PortType::BackwardMaps => {
            // R, G: the maps; B: alpha; A: the synthesis mode (see `pixels::mode_code`).
            let planes = pixels::read_image(image, region);
            let first =
                |channel: usize| planes.planes().get(channel).and_then(|plane| plane.data().first().copied());
            let alpha = first(2).unwrap_or(0.5);
            let mode =
                first(3).map_or(interaxial_core::backward_map::SynthesisMode::DEFAULT, pixels::mode_of_code);
            Value::BackwardMaps(Arc::new(pixels::read_maps(image, region, alpha, mode)))
        }
        PortType::Motion => Value::Motion(Arc::new(pixels::read_motion(image, region))),
        PortType::Scalar => Value::Scalar(f64::from(
            pixels::read_plane(image, region, 1.0).data().first().copied().unwrap_or(0.0),
        )),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn tidy_shows_f32_values_as_their_shortest_decimal() {
        assert_eq!(super::tidy(f64::from(0.05f32)), 0.05);
        assert_eq!(super::tidy(f64::from(0.3f32)), 0.3);
        assert_eq!(super::tidy(0.1), 0.1, "an f64 that is not an f32 stays");
        assert_eq!(0.05f64 as f32, 0.05f32, "the core still gets the same f32");
    }
}
