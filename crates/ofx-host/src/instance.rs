//! Running a plugin: an [`Instance`] of one context, with parameter values, rendered frame by
//! frame on planar `f32` images. Depths and components are negotiated from what the plugin
//! declares (supported depths, each clip's supported components, its clip preferences).

use std::collections::HashMap;
use std::ffi::CStr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use interaxial_core::Image;
use interaxial_ofx_abi::*;

use crate::effect::{ClipFeed, Effect, Param, ParamValue, Temporal, ValueShape, lock, name, strings};
use crate::error::{HostError, Result};
use crate::handles::Owned;
use crate::pixels::{
    BitDepth, BufferLayout, Components, PixelFormat, deinterleave, deinterleave_into, interleave,
};
use crate::plugin::{Context, ContextInfo, Plugin, call};
use crate::props::{Openness, PropValues, PropertySet, c_string};
use crate::suites::parametric::Curve;
use crate::time::{FrameSource, Keyframes};

/// The frame rate clips and the effect have unless told otherwise ([`Instance::set_frame_rate`]).
pub const DEFAULT_FRAME_RATE: f64 = 24.0;
/// The highest frame rate accepted.
pub const MAX_FRAME_RATE: f64 = 1000.0;

/// The views of a stereo input, in OFX view order.
pub const STEREO_VIEW_NAMES: [&str; 2] = ["left", "right"];

/// One frame to render: the images of each connected input clip, each with one view (mono)
/// or two (left, right).
#[derive(Debug, Clone, Copy)]
pub struct RenderRequest<'a> {
    /// The frame number.
    pub time: f64,
    /// `(clip name, views)` for each connected input clip.
    pub inputs: &'a [(&'a str, &'a [Image])],
}

/// A live plugin instance.
#[derive(Debug)]
pub struct Instance {
    pub(crate) plugin: Arc<Plugin>,
    context: Context,
    pub(crate) effect: Owned<Effect>,
    /// Serialises renders of this instance (clip feeds are per instance).
    render_lock: Mutex<()>,
    /// Set once `OfxActionDestroyInstance` ran (the test driver runs it itself).
    pub(crate) destroyed: AtomicBool,
}

impl Instance {
    /// Creates an instance in `context` (default: the plugin's preferred one).
    pub fn new(plugin: &Arc<Plugin>, context: Option<Context>) -> Result<Self> {
        let id = &plugin.info.identifier;
        let (context, descriptor) = match context {
            Some(wanted) => plugin.descriptors.iter().find(|(c, _)| *c == wanted),
            None => plugin.descriptors.first(),
        }
        .ok_or_else(|| HostError::Plugin {
            plugin: id.clone(),
            reason: format!(
                "does not support the {} context",
                context.map_or("requested", Context::short_name)
            ),
        })?;
        let effect = Owned::new(Effect::instance(descriptor, context.ofx_name()));
        let instance = Self {
            plugin: Arc::clone(plugin),
            context: *context,
            effect,
            render_lock: Mutex::new(()),
            destroyed: AtomicBool::new(false),
        };
        instance.action(kOfxActionCreateInstance, None, None, true)?;
        Ok(instance)
    }

    /// Sets the frame rate (frames per second) of the effect and of every clip
    /// (`OfxImageEffectPropFrameRate`, the clips' unmapped rate, the clip-preferences default);
    /// it must lie in `(0, MAX_FRAME_RATE]`.
    pub fn set_frame_rate(&self, fps: f64) -> Result<()> {
        if !(fps > 0.0 && fps <= MAX_FRAME_RATE) {
            return Err(HostError::Param {
                plugin: self.id().to_owned(),
                param: "frame_rate".to_owned(),
                reason: format!("{fps} frames per second is not in (0, {MAX_FRAME_RATE}]"),
            });
        }
        let rate = PropValues::Double(vec![fps]);
        self.effect.props.set_all(name(kOfxImageEffectPropFrameRate), rate.clone());
        for clip in lock(&self.effect.clips).iter() {
            for key in [kOfxImageEffectPropFrameRate, kOfxImageEffectPropUnmappedFrameRate] {
                clip.props.set_all(name(key), rate.clone());
            }
        }
        Ok(())
    }

    /// The effect's frame rate.
    pub fn frame_rate(&self) -> f64 {
        let rate = self.effect.props.doubles(name(kOfxImageEffectPropFrameRate));
        rate.first().copied().unwrap_or(DEFAULT_FRAME_RATE)
    }

    /// The plugin.
    pub fn plugin(&self) -> &Arc<Plugin> {
        &self.plugin
    }

    /// The context this instance runs in.
    pub fn context(&self) -> Context {
        self.context
    }

    /// What this context offers.
    pub fn context_info(&self) -> &ContextInfo {
        let found = self.plugin.info.contexts.iter().find(|c| c.context == self.context);
        found.unwrap_or(&self.plugin.info.contexts[0])
    }

    /// Messages the plugin posted, `(type, text)`, oldest first.
    pub fn messages(&self) -> Vec<(String, String)> {
        lock(&self.effect.messages).clone()
    }

    pub(crate) fn id(&self) -> &str {
        &self.plugin.info.identifier
    }

    /// Runs an action; `default_ok`: `kOfxStatReplyDefault` counts as success.
    pub(crate) fn action(
        &self,
        action: &CStr,
        in_args: Option<&Owned<PropertySet>>,
        out_args: Option<&Owned<PropertySet>>,
        default_ok: bool,
    ) -> Result<OfxStatus> {
        let status = call(self.plugin.entry, action, self.effect.handle(), in_args, out_args);
        let accepted = status == kOfxStatOK || (default_ok && status == kOfxStatReplyDefault);
        if accepted {
            Ok(status)
        } else {
            Err(HostError::Action {
                plugin: self.id().to_owned(),
                action: name(action).to_owned(),
                status,
                message: self.effect.last_error_message(),
            })
        }
    }

    /// The current value of a parameter.
    pub fn param(&self, param_name: &str) -> Option<ParamValue> {
        let params = lock(&self.effect.params.params);
        params.iter().find(|p| p.name == param_name).map(|p| lock(&p.value).clone())
    }

    /// Sets a parameter, checking its shape and declared range, and tells the plugin
    /// (`OfxActionInstanceChanged`).
    pub fn set_param(&self, param_name: &str, value: ParamValue) -> Result<()> {
        self.with_param(param_name, |param| {
            check_value(&param.props, param.shape, &param.param_type, &value)?;
            *lock(&param.value) = value;
            Ok(())
        })?;
        let in_args = Owned::new(PropertySet::new("instance-changed arguments", Openness::Closed));
        let define = |key: &CStr, values: PropValues| in_args.define(name(key), values, true, false);
        define(kOfxPropType, strings(&[kOfxTypeParameter]));
        define(kOfxPropName, PropValues::strings(&[param_name]));
        define(kOfxPropChangeReason, strings(&[kOfxChangeUserEdited]));
        define(kOfxPropTime, PropValues::Double(vec![0.0]));
        define(kOfxImageEffectPropRenderScale, PropValues::Double(vec![1.0, 1.0]));
        self.action(kOfxActionBeginInstanceChanged, Some(&in_args), None, true)?;
        self.action(kOfxActionInstanceChanged, Some(&in_args), None, true)?;
        self.action(kOfxActionEndInstanceChanged, Some(&in_args), None, true)?;
        Ok(())
    }

    /// Animates a (double-valued) parameter: its value at each time follows `keys`, checked
    /// against its shape and declared range key by key; the plugin reads it at any time
    /// (`paramGetValueAtTime`, derivative, integral; `paramGetValue` at the frame rendered).
    pub fn set_param_keys(&self, param_name: &str, keys: Keyframes) -> Result<()> {
        self.with_param(param_name, |param| {
            if !matches!(param.shape, ValueShape::Double(_)) {
                return Err("only number parameters animate here".into());
            }
            for (time, value) in keys.keys() {
                let value = ParamValue::Double(value.clone());
                check_value(&param.props, param.shape, &param.param_type, &value)
                    .map_err(|why| format!("key at {time}: {why}"))?;
            }
            *lock(&param.value) = ParamValue::Double(keys.keys()[0].1.clone());
            *lock(&param.keys) = Some(keys);
            param.props.set_all(name(kOfxParamPropIsAnimating), PropValues::Int(vec![1]));
            Ok(())
        })
    }

    /// Runs `f` on parameter `param_name`; its refusal (or a missing parameter) is an error
    /// naming the plugin and the parameter.
    fn with_param<R>(
        &self,
        param_name: &str,
        f: impl FnOnce(&Param) -> std::result::Result<R, String>,
    ) -> Result<R> {
        let params = lock(&self.effect.params.params);
        let found = params.iter().find(|p| p.name == param_name);
        found.ok_or_else(|| "no such parameter".to_owned()).and_then(|param| f(param)).map_err(|reason| {
            HostError::Param { plugin: self.id().to_owned(), param: param_name.to_owned(), reason }
        })
    }

    /// Replaces curve `index` of parametric parameter `param_name` (a colour lookup's red
    /// curve, say).
    pub fn set_curve(&self, param_name: &str, index: usize, curve: Curve) -> Result<()> {
        self.with_param(param_name, |param| {
            if param.param_type != name(kOfxParamTypeParametric) {
                return Err("is not a parametric (curve) parameter".into());
            }
            let count = crate::suites::parametric::dimension(param);
            if index >= count {
                return Err(format!("has {count} curve(s); there is no curve {index}"));
            }
            let mut curves = lock(&param.curves);
            let len = count.max(curves.len());
            curves.resize(len, Curve::default());
            curves[index] = curve;
            Ok(())
        })
    }

    /// The curves of parametric parameter `param_name`, if it is one.
    pub fn curves(&self, param_name: &str) -> Option<Vec<Curve>> {
        let params = lock(&self.effect.params.params);
        let param =
            params.iter().find(|p| p.name == param_name && p.param_type == name(kOfxParamTypeParametric))?;
        let mut curves = lock(&param.curves).clone();
        curves.resize(crate::suites::parametric::dimension(param), Curve::default());
        Some(curves)
    }

    /// Attaches an extra plane to input clip `clip`'s stream, as Nuke-style hosts attach
    /// layers (disparity, motion vectors): a plugin fetches it through the Nuke plane suite by
    /// `plane` (e.g. `uk.co.thefoundry.OfxImagePlaneStereoDisparityLeft`), for every view, in
    /// the clip's format, while the clip is connected. The image must have the clip's size at
    /// render time (else the fetch fails). Attaching a plane of the same name replaces it.
    pub fn attach_plane(&self, clip: &str, plane: &str, image: Image) -> Result<()> {
        let clips = lock(&self.effect.clips);
        let found = clips
            .iter()
            .find(|c| c.name == clip && c.name != name(kOfxImageEffectOutputClipName))
            .ok_or_else(|| self.clip_error(clip, "no such input clip"))?;
        let mut planes = lock(&found.planes);
        planes.retain(|(known, _)| known != plane);
        planes.push((plane.to_owned(), image));
        drop(planes);
        crate::planes::publish_planes_present(found);
        Ok(())
    }

    /// Renders one frame; returns one image per view (two when any input is stereo).
    pub fn render(&self, request: &RenderRequest<'_>) -> Result<Vec<Image>> {
        self.render_views(request, 1)
    }

    /// Renders one frame in at least `views` views (1 or 2): a view-aware plugin with mono
    /// inputs can still make two views (a joiner's Left and Right clips), and a plugin that is
    /// not view-aware is rendered once per view, each seeing its own view of every input.
    pub fn render_views(&self, request: &RenderRequest<'_>, views: usize) -> Result<Vec<Image>> {
        self.render_with(request, views, None)
    }

    /// [`Instance::render_views`], serving the input clips at other frames (temporal clip
    /// access: `clipGetImage` at another time) from `source`, which also gives each clip's
    /// frame range.
    pub fn render_with(
        &self,
        request: &RenderRequest<'_>,
        views: usize,
        source: Option<Arc<dyn FrameSource>>,
    ) -> Result<Vec<Image>> {
        let mut images = Vec::new();
        self.render_into(request, views, source, &mut images)?;
        Ok(images)
    }

    /// [`Instance::render_with`] into `images`, one per view, whose planes are reused (the
    /// last frame's views, say): with the clips' buffers, which the instance keeps from render
    /// to render, a frame of the size of the last one allocates no image memory. On an error
    /// the images' contents are unspecified.
    pub fn render_into(
        &self,
        request: &RenderRequest<'_>,
        views: usize,
        source: Option<Arc<dyn FrameSource>>,
        images: &mut Vec<Image>,
    ) -> Result<()> {
        let _instance = lock(&self.render_lock);
        let unsafe_plugin = self.plugin.info.thread_safety == name(kOfxImageEffectRenderUnsafe);
        let _plugin = unsafe_plugin.then(|| lock(&self.plugin.render_lock));
        crate::suites::misc::CURRENT_TIME.set(request.time);
        let result = self.render_locked(request, views.clamp(1, 2), source, images);
        self.clear_feeds();
        crate::suites::image_effect::release_leaked_images(&self.effect.what);
        result
    }

    pub(crate) fn clip_error(&self, clip: &str, reason: impl Into<String>) -> HostError {
        HostError::Clip { plugin: self.id().to_owned(), clip: clip.to_owned(), reason: reason.into() }
    }

    fn render_locked(
        &self,
        request: &RenderRequest<'_>,
        min_views: usize,
        source: Option<Arc<dyn FrameSource>>,
        images: &mut Vec<Image>,
    ) -> Result<()> {
        let inputs = self.check_inputs(request)?;
        let output_name = name(kOfxImageEffectOutputClipName);
        let (width, height) = inputs.first().map(|(_, views)| views[0].size()).ok_or_else(|| {
            self.clip_error(output_name, "no input is connected; generators are not supported")
        })?;
        let view_count = inputs.iter().map(|(_, views)| views.len()).max().unwrap_or(1).max(min_views);
        let (formats, graph_components) = self.negotiate(&inputs)?;
        self.set_project(width, height, view_count);
        let output_format = formats[output_name];
        self.install_feeds(request.time, &inputs, &formats, output_format);
        if let Some(source) = source {
            self.install_temporal(request.time, &inputs, &source);
        }
        // Clip preferences change the format the plugin works in, not the graph's: an output
        // the plugin remapped (RGB to RGBA, say) comes back in the components proposed for it.
        images.truncate(view_count);
        images.resize_with(view_count, || Image::zeros(0, 0, 0));
        for (view, image) in images.iter_mut().enumerate() {
            self.render_view(request.time, view, view_count, output_format, &inputs, image)?;
            let rendered = std::mem::replace(image, Image::zeros(0, 0, 0));
            *image = crate::pixels::conform(rendered, graph_components);
        }
        Ok(())
    }

    /// The connected inputs, checked: known clip names, 1 or 2 views of one size, every
    /// mandatory clip connected. Returned in clip definition order.
    fn check_inputs<'a>(&self, request: &RenderRequest<'a>) -> Result<Vec<(String, &'a [Image])>> {
        let info = self.context_info();
        let output_name = name(kOfxImageEffectOutputClipName);
        for (clip, _) in request.inputs {
            if *clip == output_name || !info.clips.iter().any(|c| c.name == *clip) {
                let known: Vec<&str> =
                    info.clips.iter().map(|c| c.name.as_str()).filter(|c| *c != output_name).collect();
                return Err(self.clip_error(
                    clip,
                    format!("no such input clip (the plugin's inputs: {})", known.join(", ")),
                ));
            }
        }
        let mut inputs = Vec::new();
        for clip in info.clips.iter().filter(|c| c.name != output_name) {
            match request.inputs.iter().find(|(name, _)| *name == clip.name) {
                Some((_, views)) => {
                    if views.is_empty() || views.len() > 2 {
                        return Err(self.clip_error(
                            &clip.name,
                            format!("{} views given; expected 1 or 2", views.len()),
                        ));
                    }
                    if views.len() == 2 && views[0].size() != views[1].size() {
                        return Err(self.clip_error(&clip.name, "left and right views differ in size"));
                    }
                    if views[0].width() == 0
                        || views[0].height() == 0
                        || views[0].width() > i32::MAX as usize / 16
                        || views[0].height() > i32::MAX as usize / 16
                    {
                        return Err(self.clip_error(
                            &clip.name,
                            format!("unusable image size {}x{}", views[0].width(), views[0].height()),
                        ));
                    }
                    inputs.push((clip.name.clone(), *views));
                }
                None if clip.optional => {}
                None => return Err(self.clip_error(&clip.name, "mandatory clip is not connected")),
            }
        }
        Ok(inputs)
    }

    /// The format of every connected clip (and the output), after the plugin's clip preferences,
    /// and the output components the host proposed (the graph's layout).
    fn negotiate(&self, inputs: &[(String, &[Image])]) -> Result<(HashMap<String, PixelFormat>, Components)> {
        let plugin_depths = &self.plugin.info.depths;
        let depth = *plugin_depths.last().ok_or_else(|| HostError::Plugin {
            plugin: self.id().to_owned(),
            reason: "declares no supported pixel depth (OfxImageEffectPropSupportedPixelDepths)".into(),
        })?;
        let info = self.context_info();
        let output_name = name(kOfxImageEffectOutputClipName);
        let mut proposed = HashMap::new();
        for (clip_name, views) in inputs {
            let clip = info.clips.iter().find(|c| c.name == *clip_name).expect("checked input");
            let components = choose_components(views[0].channels(), &clip.components)
                .ok_or_else(|| self.clip_error(clip_name, "accepts none of RGBA, RGB, Alpha"))?;
            proposed.insert(clip_name.clone(), PixelFormat { depth, components });
        }
        let output = info
            .clips
            .iter()
            .find(|c| c.name == output_name)
            .ok_or_else(|| self.clip_error(output_name, "the plugin defined no Output clip"))?;
        let first_input = inputs.first().map(|(clip, _)| proposed[clip].components);
        let output_components = first_input
            .filter(|c| output.components.is_empty() || output.components.contains(c))
            .or_else(|| choose_components(4, &output.components))
            .ok_or_else(|| self.clip_error(output_name, "accepts none of RGBA, RGB, Alpha"))?;
        proposed.insert(output_name.to_owned(), PixelFormat { depth, components: output_components });

        let out_args = Owned::new(PropertySet::new("clip-preferences results", Openness::Open));
        for (clip, format) in &proposed {
            out_args.set_all(
                &format!("{}{clip}", name(kOfxImageClipPropComponents)),
                PropValues::strings(&[format.components.ofx_name()]),
            );
            out_args.set_all(
                &format!("{}{clip}", name(kOfxImageClipPropDepth)),
                PropValues::strings(&[format.depth.ofx_name()]),
            );
            out_args.set_all(&format!("{}{clip}", name(kOfxImageClipPropPAR)), PropValues::Double(vec![1.0]));
        }
        out_args.set_all(name(kOfxImageEffectPropFrameRate), PropValues::Double(vec![self.frame_rate()]));
        out_args.set_all(name(kOfxImageClipPropFieldOrder), strings(&[kOfxImageFieldNone]));
        out_args.set_all(name(kOfxImageEffectPropPreMultiplication), strings(&[kOfxImageUnPreMultiplied]));
        out_args.set_all(name(kOfxImageClipPropContinuousSamples), PropValues::Int(vec![0]));
        out_args.set_all(name(kOfxImageEffectFrameVarying), PropValues::Int(vec![0]));
        // Clip properties must already say what is connected and in which format.
        for clip in lock(&self.effect.clips).iter() {
            let format = proposed.get(&clip.name);
            clip.set_connected(format.is_some(), 0.0);
            if let Some(format) = format {
                clip.set_format(*format, *format);
            }
        }
        self.action(kOfxImageEffectActionGetClipPreferences, None, Some(&out_args), true)?;

        let graph_components = proposed[output_name].components;
        let mut chosen = HashMap::new();
        for (clip, unmapped) in proposed {
            let components_key = format!("{}{clip}", name(kOfxImageClipPropComponents));
            let depth_key = format!("{}{clip}", name(kOfxImageClipPropDepth));
            let components_text = out_args.string(&components_key).unwrap_or_default();
            let depth_text = out_args.string(&depth_key).unwrap_or_default();
            let components = Components::from_ofx_name(&components_text).ok_or_else(|| {
                self.clip_error(
                    &clip,
                    format!("clip preferences ask for unsupported components {components_text:?}"),
                )
            })?;
            let depth = BitDepth::from_ofx_name(&depth_text)
                .filter(|d| plugin_depths.contains(d))
                .ok_or_else(|| {
                    self.clip_error(
                        &clip,
                        format!("clip preferences ask for unsupported depth {depth_text:?}"),
                    )
                })?;
            let format = PixelFormat { depth, components };
            self.effect.with_clip(&clip, |c| c.set_format(format, unmapped));
            chosen.insert(clip, format);
        }
        Ok((chosen, graph_components))
    }

    pub(crate) fn set_project(&self, width: usize, height: usize, view_count: usize) {
        let size = PropValues::Double(vec![width as f64, height as f64]);
        self.effect.props.set_all(name(kOfxImageEffectPropProjectSize), size.clone());
        self.effect.props.set_all(name(kOfxImageEffectPropProjectExtent), size);
        let names: Vec<_> = if view_count == 2 {
            STEREO_VIEW_NAMES.iter().map(|n| c_string(n)).collect()
        } else {
            vec![c_string("main")]
        };
        lock(&self.effect.views).names = names;
    }

    /// Feeds every input clip: a connected one its views, an unconnected one transparent
    /// black of the project size (as other hosts give). The output is fed per view, once its
    /// region of definition is known.
    fn install_feeds(
        &self,
        time: f64,
        inputs: &[(String, &[Image])],
        formats: &HashMap<String, PixelFormat>,
        output_format: PixelFormat,
    ) {
        let output_name = name(kOfxImageEffectOutputClipName);
        let project = inputs.first().map_or((0, 0), |(_, views)| views[0].size());
        for clip in lock(&self.effect.clips).iter() {
            let input = inputs.iter().find(|(n, _)| *n == clip.name);
            clip.set_connected(input.is_some() || clip.name == output_name, time);
            clip.set_feed(None);
            if clip.name == output_name {
                continue;
            }
            let spare = clip.take_spare();
            let feed = match (input, formats.get(&clip.name)) {
                (Some((_, views)), Some(format)) => ClipFeed::input(time, *format, views, false, spare),
                _ => ClipFeed { spare, ..ClipFeed::blank(time, output_format, project) },
            };
            clip.set_feed(Some(feed));
        }
    }

    /// Lets each connected input clip serve other frames from `source`, and gives it the
    /// source's frame range (with the current frame).
    fn install_temporal(&self, time: f64, inputs: &[(String, &[Image])], source: &Arc<dyn FrameSource>) {
        for clip in lock(&self.effect.clips).iter().filter(|c| inputs.iter().any(|(n, _)| *n == c.name)) {
            let (first, last) = source.range(&clip.name).unwrap_or((time as i64, time as i64));
            let range = PropValues::Double(vec![(first as f64).min(time), (last as f64).max(time)]);
            for key in [kOfxImageEffectPropFrameRange, kOfxImageEffectPropUnmappedFrameRange] {
                clip.props.set_all(name(key), range.clone());
            }
            let temporal = Temporal { source: Arc::clone(source), feeds: HashMap::new(), failure: None };
            *lock(&clip.temporal) = Some(temporal);
        }
    }

    /// Why the last frame a plugin asked for at another time could not be served, if so.
    fn temporal_failure(&self) -> Option<String> {
        lock(&self.effect.clips).iter().find_map(|clip| lock(&clip.temporal).as_ref()?.failure.clone())
    }

    /// Feeds the Output clip a zeroed buffer covering `rod`.
    fn install_output(&self, time: f64, format: PixelFormat, rod: [i32; 4]) {
        let [x1, y1, x2, y2] = rod;
        let size = ((x2 - x1) as usize, (y2 - y1) as usize);
        self.effect.with_clip(name(kOfxImageEffectOutputClipName), |clip| {
            // The last view's buffers (or the last render's) are this view's.
            clip.set_feed(None);
            let spare = clip.take_spare();
            clip.set_feed(Some(ClipFeed { origin: (x1, y1), spare, ..ClipFeed::output(time, format, size) }));
        });
    }

    /// Ends a render's feeds; their buffers stay with the clips for the next render.
    fn clear_feeds(&self) {
        for clip in lock(&self.effect.clips).iter() {
            clip.set_feed(None);
            *lock(&clip.temporal) = None;
        }
    }

    /// The arguments every per-frame action takes: time, render scale and, when rendering a
    /// stereo frame, the view (Nuke and Vegas properties).
    pub(crate) fn frame_args(
        &self,
        what: &str,
        time: f64,
        view: usize,
        view_count: usize,
    ) -> Owned<PropertySet> {
        let args = Owned::new(PropertySet::new(what, Openness::Open));
        let define = |key: &CStr, values: PropValues| args.define(name(key), values, true, false);
        define(kOfxPropTime, PropValues::Double(vec![time]));
        define(kOfxImageEffectPropRenderScale, PropValues::Double(vec![1.0, 1.0]));
        // The view properties only when rendering a stereo frame: a mono render is a render in
        // a host without views, which view-aware plugins must also handle.
        if view_count > 1 {
            define(kFnOfxImageEffectPropView, PropValues::Int(vec![view as i32]));
            define(kOfxImageEffectPropViewsToRender, PropValues::Int(vec![view_count as i32]));
            define(kOfxImageEffectPropRenderView, PropValues::Int(vec![view as i32]));
        }
        args
    }

    fn render_args(&self, time: f64, view: usize, view_count: usize, window: [i32; 4]) -> Owned<PropertySet> {
        let args = self.frame_args("render arguments", time, view, view_count);
        let define = |key: &CStr, values: PropValues| args.define(name(key), values, true, false);
        define(kOfxImageEffectPropFieldToRender, strings(&[kOfxImageFieldNone]));
        define(kOfxImageEffectPropRenderWindow, PropValues::Int(window.to_vec()));
        define(kOfxImageEffectPropSequentialRenderStatus, PropValues::Int(vec![0]));
        define(kOfxImageEffectPropInteractiveRenderStatus, PropValues::Int(vec![0]));
        define(kOfxImageEffectPropRenderQualityDraft, PropValues::Int(vec![0]));
        define(kOfxImageEffectPropFrameRange, PropValues::Double(vec![time, time]));
        define(kOfxImageEffectPropFrameStep, PropValues::Double(vec![1.0]));
        define(kOfxPropIsInteractive, PropValues::Int(vec![0]));
        crate::planes::define_render_planes(&args);
        args
    }

    /// One view: the region of definition sizes the output, an identity answer passes its
    /// clip through, else the plugin renders its whole region of definition.
    fn render_view(
        &self,
        time: f64,
        view: usize,
        view_count: usize,
        output_format: PixelFormat,
        inputs: &[(String, &[Image])],
        image: &mut Image,
    ) -> Result<()> {
        self.select_view(view);
        let rod = self.region_of_definition(time, view, view_count)?;
        // From here on the Output clip's region of definition is the effect's.
        self.install_output(time, output_format, rod);
        self.select_view(view);
        let args = self.render_args(time, view, view_count, rod);

        let identity_out = Owned::new(PropertySet::new("is-identity results", Openness::Open));
        identity_out.set_all(name(kOfxPropName), PropValues::strings(&[""]));
        identity_out.set_all(name(kOfxPropTime), PropValues::Double(vec![time]));
        let status = self.action(kOfxImageEffectActionIsIdentity, Some(&args), Some(&identity_out), true)?;
        if status == kOfxStatOK {
            let clip = identity_out.string(name(kOfxPropName)).unwrap_or_default();
            let at = identity_out.doubles(name(kOfxPropTime)).first().copied().unwrap_or(time);
            *image = self.identity_image(&clip, at, view, output_format, rod, inputs)?;
            return Ok(());
        }

        self.regions_of_interest(time, view, view_count, rod)?;
        self.frames_needed(time, view, view_count)?;
        self.check_clip_components(time, view, view_count)?;
        self.action(kOfxImageEffectActionBeginSequenceRender, Some(&args), None, true)?;
        let rendered =
            self.action(kOfxImageEffectActionRender, Some(&args), None, false).map_err(|err| match err {
                // A frame the host could not serve explains a plugin's silent failure.
                HostError::Action { plugin, action, status, message: None } => {
                    HostError::Action { plugin, action, status, message: self.temporal_failure() }
                }
                other => other,
            });
        let ended = self.action(kOfxImageEffectActionEndSequenceRender, Some(&args), None, true);
        rendered?;
        ended?;
        self.read_output(view, image)
    }

    /// Makes `view` the one being rendered: `clipGetImage` serves it, and the Output buffers
    /// start afresh.
    pub(crate) fn select_view(&self, view: usize) {
        for clip in lock(&self.effect.clips).iter() {
            if let Some(feed) = lock(&clip.feed).as_mut() {
                feed.current_view = view;
                if feed.is_output() {
                    feed.recycle_buffers();
                }
            }
            if let Some(temporal) = lock(&clip.temporal).as_mut() {
                temporal.feeds.values_mut().for_each(|feed| feed.current_view = view);
            }
        }
        lock(&self.effect.views).current = view;
    }

    /// The image of `clip` at `time` for `view`, as the plugin would have seen it, for an
    /// identity answer (a frame hold or a time offset names another frame, served as
    /// `clipGetImage` would serve it; the current frame's from the render's `inputs`); an
    /// unconnected optional clip passes transparent black of the output's `rod`.
    fn identity_image(
        &self,
        clip: &str,
        time: f64,
        view: usize,
        output_format: PixelFormat,
        rod: [i32; 4],
        inputs: &[(String, &[Image])],
    ) -> Result<Image> {
        let image = self.effect.with_clip(clip, |c| {
            let time = c.served_time(time);
            let mut feed = lock(&c.feed);
            let current = feed.as_mut().filter(|f| !f.is_output())?;
            if !time.is_finite() || (time - current.time).abs() <= 0.5 || !current.is_input() {
                let views = inputs.iter().find(|(name, _)| name == clip).map(|(_, views)| *views);
                let image =
                    views.and_then(|views| if views.len() == 1 { views.first() } else { views.get(view) });
                return Some(Ok(image.cloned()));
            }
            let mut temporal = lock(&c.temporal);
            let served = match temporal.as_mut() {
                Some(temporal) => temporal.feed(clip, time.round() as i64, current),
                None => Err(format!("only frame {} is available", current.time)),
            };
            Some(served.map(|feed| feed.view_image(view).cloned()))
        });
        let image = match image.flatten() {
            Some(Ok(image)) => Some(image),
            Some(Err(why)) => {
                return Err(HostError::Plugin {
                    plugin: self.id().to_owned(),
                    reason: format!(
                        "{} named clip {clip:?} at frame {time}, which the host cannot serve: {why}",
                        name(kOfxImageEffectActionIsIdentity)
                    ),
                });
            }
            None => None,
        };
        let not_input = || HostError::Plugin {
            plugin: self.id().to_owned(),
            reason: format!(
                "{} named {clip:?}, which is not an input clip",
                name(kOfxImageEffectActionIsIdentity)
            ),
        };
        let Some(image) = image.ok_or_else(not_input)? else {
            let [x1, y1, x2, y2] = rod;
            let channels = output_format.components.count();
            return Ok(Image::zeros((x2 - x1) as usize, (y2 - y1) as usize, channels));
        };
        // Round-trip through the output format, so identity and rendered frames match in kind.
        let (width, height) = image.size();
        let buffer = interleave(&image, output_format);
        let layout = BufferLayout::packed(width, height, output_format, false);
        deinterleave(&buffer, layout).map_err(|err| self.clip_error(clip, err.to_string()))
    }

    /// The Output buffer of `view` into `image` (its planes kept).
    fn read_output(&self, view: usize, image: &mut Image) -> Result<()> {
        let output_name = name(kOfxImageEffectOutputClipName);
        let read = self.effect.with_clip(output_name, |clip| {
            let mut feed = lock(&clip.feed);
            let feed = feed.as_mut()?;
            let layout = feed.layout();
            let fetched = feed.buffers.contains_key(&view);
            let buffer = feed.buffer(view)?;
            Some((fetched, deinterleave_into(buffer, layout, image)))
        });
        match read.flatten() {
            Some((true, Ok(()))) => Ok(()),
            Some((false, _)) => Err(HostError::Plugin {
                plugin: self.id().to_owned(),
                reason: format!(
                    "{} returned OK without fetching the Output image",
                    name(kOfxImageEffectActionRender)
                ),
            }),
            Some((true, Err(err))) => Err(self.clip_error(output_name, err.to_string())),
            None => Err(self.clip_error(output_name, "no output image")),
        }
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        if self.destroyed.load(Ordering::SeqCst) {
            return;
        }
        if let Err(err) = self.action(kOfxActionDestroyInstance, None, None, true) {
            crate::report::note(err.to_string());
        }
    }
}

/// The components to give a clip for an image of `channels` planes: the lossless ones if the
/// clip takes them, else the richest it takes (an empty list means "anything").
fn choose_components(channels: usize, supported: &[Components]) -> Option<Components> {
    let accepts = |c: &Components| supported.is_empty() || supported.contains(c);
    Components::natural_for(channels).filter(accepts).or_else(|| Components::ALL.into_iter().find(accepts))
}

/// Checks a user value against a parameter's shape and declared range.
fn check_value(
    props: &PropertySet,
    shape: ValueShape,
    param_type: &str,
    value: &ParamValue,
) -> std::result::Result<(), String> {
    let range = |values: &[f64]| -> std::result::Result<(), String> {
        let min = props.doubles(name(kOfxParamPropMin));
        let max = props.doubles(name(kOfxParamPropMax));
        for (i, v) in values.iter().enumerate() {
            if !v.is_finite() {
                return Err(format!("{v} is not a finite number"));
            }
            let lo = min.get(i).copied().unwrap_or(f64::NEG_INFINITY);
            let hi = max.get(i).copied().unwrap_or(f64::INFINITY);
            if *v < lo || *v > hi {
                return Err(format!("{v} is outside the declared range [{lo}, {hi}]"));
            }
        }
        Ok(())
    };
    match (shape, value) {
        (ValueShape::Int(n), ParamValue::Int(v)) if v.len() == n => {
            if param_type == name(kOfxParamTypeChoice) {
                let options = props.strings(name(kOfxParamPropChoiceOption)).len();
                if v[0] < 0 || v[0] as usize >= options.max(1) {
                    return Err(format!("choice index {} outside 0..{options}", v[0]));
                }
                return Ok(());
            }
            if param_type == name(kOfxParamTypeBoolean) {
                return if matches!(v[0], 0 | 1) {
                    Ok(())
                } else {
                    Err(format!("{} is not a boolean", v[0]))
                };
            }
            range(&v.iter().map(|x| f64::from(*x)).collect::<Vec<_>>())
        }
        (ValueShape::Double(n), ParamValue::Double(v)) if v.len() == n => range(v),
        (ValueShape::String, ParamValue::String(_)) => Ok(()),
        (ValueShape::None, _) => Err("has no value (group, page or button)".into()),
        (shape, value) => Err(format!("expects {}, got {value:?}", describe_shape(shape))),
    }
}

fn describe_shape(shape: ValueShape) -> String {
    match shape {
        ValueShape::Int(1) => "one integer".into(),
        ValueShape::Int(n) => format!("{n} integers"),
        ValueShape::Double(1) => "one number".into(),
        ValueShape::Double(n) => format!("{n} numbers"),
        ValueShape::String => "a string".into(),
        ValueShape::None => "nothing".into(),
    }
}
