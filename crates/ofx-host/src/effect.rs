//! The objects a plugin sees: effects (descriptors and instances), clips, parameter sets and
//! parameters, each with the properties OpenFX predefines on it (`ofxPropsBySet.h`), so that a
//! plugin reading any standard property finds it with its default.

use std::collections::HashMap;
use std::ffi::{CStr, CString};
use std::sync::{Arc, Mutex};

use rayon::prelude::*;

use interaxial_core::Image;
use interaxial_ofx_abi as abi;

use crate::handles::{Kind, Owned, Target};
use crate::pixels::{BufferLayout, Components, PixelBuffer, PixelFormat};
use crate::props::{Openness, PropValues, PropertySet, c_string};

impl Target for PropertySet {
    const KIND: Kind = Kind::PropertySet;
}
impl Target for Effect {
    const KIND: Kind = Kind::Effect;
}
impl Target for ParamSet {
    const KIND: Kind = Kind::ParamSet;
}
impl Target for Param {
    const KIND: Kind = Kind::Param;
}
impl Target for Clip {
    const KIND: Kind = Kind::Clip;
}

/// A property name constant as `&str` (the ABI constants are `&CStr`).
pub(crate) fn name(constant: &CStr) -> &str {
    constant.to_str().unwrap_or_default()
}

pub(crate) fn strings(values: &[&CStr]) -> PropValues {
    PropValues::String(values.iter().map(|v| (*v).to_owned()).collect())
}

fn one_string(value: &CStr) -> PropValues {
    strings(&[value])
}

/// Locks a mutex, ignoring poisoning (a panic in a callback is already reported).
pub(crate) fn lock<T>(mutex: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    mutex.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// An effect descriptor or instance (`OfxImageEffectHandle`).
#[derive(Debug)]
pub(crate) struct Effect {
    /// `plugin <identifier>`, for reports.
    pub what: String,
    pub props: Owned<PropertySet>,
    pub params: Owned<ParamSet>,
    pub clips: Mutex<Vec<Owned<Clip>>>,
    pub is_instance: bool,
    /// Messages the plugin posted about this effect (type, text).
    pub messages: Mutex<Vec<(String, String)>>,
    /// The view being rendered and the number of views (instances only).
    pub views: Mutex<ViewState>,
}

/// Which views exist and which one is being rendered.
#[derive(Debug, Clone)]
pub(crate) struct ViewState {
    pub names: Vec<CString>,
    pub current: usize,
}

impl Effect {
    /// A fresh descriptor for plugin `identifier` (describe, and then one per context).
    pub(crate) fn descriptor(identifier: &str, file_path: &str) -> Self {
        let what = format!("plugin {identifier}");
        let props = PropertySet::new(format!("effect descriptor of {what}"), Openness::Open);
        define_descriptor_props(&props, file_path);
        Self::with_props(what, props, false)
    }

    fn with_props(what: String, props: PropertySet, is_instance: bool) -> Self {
        let params = ParamSet::new(&what);
        let views = ViewState { names: vec![c_string("main")], current: 0 };
        Self {
            what,
            props: Owned::new(props),
            params: Owned::new(params),
            clips: Mutex::new(Vec::new()),
            is_instance,
            messages: Mutex::new(Vec::new()),
            views: Mutex::new(views),
        }
    }

    /// A descriptor for `context`, starting from the properties the plugin set in describe.
    pub(crate) fn context_descriptor(describe: &Effect, context: &CStr) -> Self {
        let props = copy_set(&describe.props, format!("{} descriptor of {}", name(context), describe.what));
        props.set_all(name(abi::kOfxImageEffectPropContext), one_string(context));
        Self::with_props(describe.what.clone(), props, false)
    }

    /// An instance of a context descriptor: properties, clips and parameters copied over.
    pub(crate) fn instance(descriptor: &Effect, context: &CStr) -> Self {
        let props = copy_set(&descriptor.props, format!("instance of {}", descriptor.what));
        define_instance_props(&props, context);
        let effect = Self::with_props(descriptor.what.clone(), props, true);
        {
            let mut clips = lock(&effect.clips);
            for clip in lock(&descriptor.clips).iter() {
                clips.push(Owned::new(Clip::instance_of(clip, &descriptor.what)));
            }
        }
        {
            let mut params = lock(&effect.params.params);
            for param in lock(&descriptor.params.params).iter() {
                params.push(Owned::new(Param::instance_of(param, &descriptor.what)));
            }
        }
        effect
    }

    /// The clip called `clip_name`.
    pub(crate) fn with_clip<R>(&self, clip_name: &str, f: impl FnOnce(&Owned<Clip>) -> R) -> Option<R> {
        lock(&self.clips).iter().find(|c| c.name == clip_name).map(f)
    }

    /// The last error-level message the plugin posted, if any.
    pub(crate) fn last_error_message(&self) -> Option<String> {
        let messages = lock(&self.messages);
        let is_error =
            |kind: &str| kind == name(abi::kOfxMessageError) || kind == name(abi::kOfxMessageFatal);
        messages.iter().rev().find(|(kind, _)| is_error(kind)).map(|(_, text)| text.clone())
    }
}

fn copy_set(source: &PropertySet, what: String) -> PropertySet {
    let copy = PropertySet::new(what, Openness::Open);
    for property in source.names() {
        if let Some(values) = source.get_all(&property) {
            copy.set_all(&property, values);
        }
    }
    copy
}

fn define_descriptor_props(props: &PropertySet, file_path: &str) {
    let open = |key: &CStr, values: PropValues| props.define(name(key), values, false, true);
    let fixed = |key: &CStr, values: PropValues| props.define(name(key), values, true, true);
    props.define(name(abi::kOfxPropType), one_string(abi::kOfxTypeImageEffect), true, false);
    props.define(name(abi::kOfxPluginPropFilePath), PropValues::strings(&[file_path]), true, false);
    for key in
        [abi::kOfxPropLabel, abi::kOfxPropShortLabel, abi::kOfxPropLongLabel, abi::kOfxPropPluginDescription]
    {
        fixed(key, PropValues::strings(&[""]));
    }
    fixed(abi::kOfxPropVersionLabel, PropValues::strings(&[""]));
    open(abi::kOfxPropVersion, PropValues::Int(vec![0]));
    fixed(abi::kOfxImageEffectPluginPropGrouping, PropValues::strings(&[""]));
    open(abi::kOfxImageEffectPropSupportedContexts, PropValues::String(Vec::new()));
    open(abi::kOfxImageEffectPropSupportedPixelDepths, PropValues::String(Vec::new()));
    open(abi::kOfxImageEffectPropClipPreferencesSlaveParam, PropValues::String(Vec::new()));
    fixed(abi::kOfxImageEffectPluginPropSingleInstance, PropValues::Int(vec![0]));
    fixed(abi::kOfxImageEffectPluginRenderThreadSafety, one_string(abi::kOfxImageEffectRenderInstanceSafe));
    fixed(abi::kOfxImageEffectPluginPropHostFrameThreading, PropValues::Int(vec![1]));
    fixed(abi::kOfxImageEffectPluginPropOverlayInteractV1, PropValues::Pointer(vec![0]));
    fixed(abi::kOfxImageEffectPropSupportsMultiResolution, PropValues::Int(vec![1]));
    fixed(abi::kOfxImageEffectPropSupportsTiles, PropValues::Int(vec![1]));
    fixed(abi::kOfxImageEffectPropTemporalClipAccess, PropValues::Int(vec![0]));
    fixed(abi::kOfxImageEffectPluginPropFieldRenderTwiceAlways, PropValues::Int(vec![1]));
    fixed(abi::kOfxImageEffectPropSupportsMultipleClipDepths, PropValues::Int(vec![0]));
    fixed(abi::kOfxImageEffectPropSupportsMultipleClipPARs, PropValues::Int(vec![0]));
    fixed(abi::kOfxImageEffectPropOpenGLRenderSupported, PropValues::strings(&["false"]));
    fixed(abi::kFnOfxImageEffectPropViewAware, PropValues::Int(vec![0]));
    fixed(abi::kFnOfxImageEffectPropViewInvariance, PropValues::Int(vec![0]));
    fixed(abi::kFnOfxImageEffectPropMultiPlanar, PropValues::Int(vec![0]));
}

fn define_instance_props(props: &PropertySet, context: &CStr) {
    let host = |key: &CStr, values: PropValues| props.define(name(key), values, true, false);
    host(abi::kOfxPropType, one_string(abi::kOfxTypeImageEffectInstance));
    host(abi::kOfxImageEffectPropContext, one_string(context));
    props.define(name(abi::kOfxPropInstanceData), PropValues::Pointer(vec![0]), true, true);
    host(abi::kOfxImageEffectPropProjectSize, PropValues::Double(vec![0.0, 0.0]));
    host(abi::kOfxImageEffectPropProjectExtent, PropValues::Double(vec![0.0, 0.0]));
    host(abi::kOfxImageEffectPropProjectOffset, PropValues::Double(vec![0.0, 0.0]));
    host(abi::kOfxImageEffectPropProjectPixelAspectRatio, PropValues::Double(vec![1.0]));
    host(abi::kOfxImageEffectInstancePropEffectDuration, PropValues::Double(vec![1.0]));
    props.define(
        name(abi::kOfxImageEffectInstancePropSequentialRender),
        PropValues::Int(vec![0]),
        true,
        true,
    );
    host(abi::kOfxImageEffectPropFrameRate, PropValues::Double(vec![crate::instance::DEFAULT_FRAME_RATE]));
    host(abi::kOfxPropIsInteractive, PropValues::Int(vec![0]));
}

/// A clip descriptor or instance (`OfxImageClipHandle`).
#[derive(Debug)]
pub(crate) struct Clip {
    pub name: String,
    pub props: Owned<PropertySet>,
    /// The images the clip offers during a render (instances only).
    pub feed: Mutex<Option<ClipFeed>>,
    /// Extra planes attached to the clip's stream (Nuke plane suite names, such as
    /// `uk.co.thefoundry.OfxImagePlaneStereoDisparityLeft`), served while it is connected.
    pub planes: Mutex<Vec<(String, Image)>>,
    /// The clip at other frames during a render (temporal clip access).
    pub temporal: Mutex<Option<Temporal>>,
    /// The buffers of the clip's last feed, filled by the next one instead of new buffers.
    pub spare: Mutex<Vec<Box<[u8]>>>,
}

/// Where a clip's other frames come from during one render, and those already served.
#[derive(Debug)]
pub(crate) struct Temporal {
    pub source: std::sync::Arc<dyn crate::time::FrameSource>,
    pub feeds: HashMap<i64, ClipFeed>,
    /// Why the last frame asked for could not be served.
    pub failure: Option<String>,
}

impl Temporal {
    /// The feed of frame `frame`, like `current` (format, view, row order), asked from the
    /// source once; `Err` says why there is none.
    pub(crate) fn feed(
        &mut self,
        clip: &str,
        frame: i64,
        current: &ClipFeed,
    ) -> Result<&mut ClipFeed, String> {
        if !self.feeds.contains_key(&frame) {
            if self.feeds.len() >= crate::time::MAX_FRAMES_PER_RENDER {
                return Err(format!(
                    "more than {} other frames of clip {clip} in one render",
                    crate::time::MAX_FRAMES_PER_RENDER
                ));
            }
            let views = self.source.views(clip, frame).inspect_err(|why| self.failure = Some(why.clone()))?;
            let mut feed = ClipFeed::frames(frame as f64, current.format, views)
                .ok_or_else(|| format!("frame {frame} of clip {clip} has no image"))?;
            feed.current_view = current.current_view;
            feed.top_down = current.top_down;
            self.feeds.insert(frame, feed);
        }
        self.feeds.get_mut(&frame).ok_or_else(|| "lost frame".to_owned())
    }
}

/// What the buffers of a clip's feed show.
#[derive(Debug)]
pub(crate) enum FeedSource {
    /// The Output clip: buffers the plugin writes, zeroed.
    Output,
    /// An unconnected input: transparent black.
    Blank,
    /// A connected input at the frame being rendered: its views (1 or 2), converted when the
    /// feed was made.
    Converted(usize),
    /// A connected input at another frame: its views, converted on first use.
    Frames(Arc<[Image]>),
}

/// The frame a clip shows during one render: one image per view, in the plugin's format.
#[derive(Debug)]
pub(crate) struct ClipFeed {
    pub time: f64,
    pub format: PixelFormat,
    pub width: usize,
    pub height: usize,
    /// Pixel coordinates of the bottom-left pixel (an output sized by a region of definition
    /// that does not start at the origin).
    pub origin: (i32, i32),
    /// What the buffers show.
    pub source: FeedSource,
    /// Interleaved buffers handed to the plugin, per view (one for every view of a mono
    /// input); boxed so their addresses stay put.
    pub buffers: HashMap<usize, Box<[u8]>>,
    /// The view `clipGetImage` returns.
    pub current_view: usize,
    /// Whether buffers hold the top row first, with a negative row stride (as some hosts do).
    pub top_down: bool,
    /// Interleaved buffers of the extra planes handed to the plugin, by plane name.
    pub plane_buffers: HashMap<String, Box<[u8]>>,
    /// Buffers of an earlier feed of the clip, filled instead of new ones (no fresh pages).
    pub spare: Vec<Box<[u8]>>,
}

impl ClipFeed {
    /// A feed of bottom-up buffers showing `source`, `width × height`.
    fn showing(time: f64, format: PixelFormat, (width, height): (usize, usize), source: FeedSource) -> Self {
        Self {
            time,
            format,
            width,
            height,
            origin: (0, 0),
            source,
            buffers: HashMap::new(),
            current_view: 0,
            top_down: false,
            plane_buffers: HashMap::new(),
            spare: Vec::new(),
        }
    }

    /// The Output clip's feed: zeroed buffers of `size`, one per view, made when fetched.
    pub(crate) fn output(time: f64, format: PixelFormat, size: (usize, usize)) -> Self {
        Self::showing(time, format, size, FeedSource::Output)
    }

    /// An unconnected input clip read as transparent black of `size`, in `format`.
    pub(crate) fn blank(time: f64, format: PixelFormat, size: (usize, usize)) -> Self {
        Self::showing(time, format, size, FeedSource::Blank)
    }

    /// A connected input at another frame: `views`, converted when fetched.
    pub(crate) fn frames(time: f64, format: PixelFormat, views: Arc<[Image]>) -> Option<Self> {
        let size = views.first()?.size();
        Some(Self::showing(time, format, size, FeedSource::Frames(views)))
    }

    /// A connected input showing `views` (one or two of one size) at the frame being rendered,
    /// converted now (rows in parallel), into `spare` buffers where they fit.
    pub(crate) fn input(
        time: f64,
        format: PixelFormat,
        views: &[Image],
        top_down: bool,
        spare: Vec<Box<[u8]>>,
    ) -> Self {
        let size = views.first().map_or((0, 0), Image::size);
        let source = FeedSource::Converted(views.len());
        let mut feed = Self { top_down, spare, ..Self::showing(time, format, size, source) };
        for (index, image) in views.iter().enumerate() {
            let mut data = feed.take_buffer(false);
            if let Ok(mut rows) = PixelBuffer::new(&mut data[..], feed.layout()) {
                crate::pixels::write_image(image, &mut rows);
            }
            feed.buffers.insert(index, data);
        }
        feed
    }

    /// Whether the feed shows a connected input (not the output, nor transparent black).
    pub(crate) fn is_input(&self) -> bool {
        matches!(self.source, FeedSource::Converted(_) | FeedSource::Frames(_))
    }

    /// Whether this is the Output clip's feed.
    pub(crate) fn is_output(&self) -> bool {
        matches!(self.source, FeedSource::Output)
    }

    /// The pixel rectangle `[x1, y1, x2, y2]` the feed covers.
    pub(crate) fn bounds(&self) -> [i32; 4] {
        let (x, y) = self.origin;
        [x, y, x + self.width as i32, y + self.height as i32]
    }

    /// Where the rows lie in each buffer.
    pub(crate) fn layout(&self) -> BufferLayout {
        BufferLayout::packed(self.width, self.height, self.format, self.top_down)
    }

    /// The planar image of `view` of an input at another frame: a mono input serves every
    /// view, a stereo one only its own; `None` for other feeds.
    pub(crate) fn view_image(&self, view: usize) -> Option<&Image> {
        let FeedSource::Frames(views) = &self.source else { return None };
        if views.len() == 1 { views.first() } else { views.get(view) }
    }

    /// The key of `view`'s buffer: 0 for every view of a mono input.
    fn key(&self, view: usize) -> usize {
        match &self.source {
            FeedSource::Converted(1) => 0,
            FeedSource::Frames(views) if views.len() == 1 => 0,
            _ => view,
        }
    }

    /// A buffer for the feed's layout: a spare one (holding an earlier frame, zeroed when
    /// `zeroed`, rows in parallel), or a new zeroed one. Spare buffers of another size are
    /// dropped then, so that the spares never outgrow one feed's buffers.
    fn take_buffer(&mut self, zeroed: bool) -> Box<[u8]> {
        let len = self.layout().packed_len();
        match self.spare.iter().position(|buffer| buffer.len() == len) {
            Some(index) => {
                let mut buffer = self.spare.swap_remove(index);
                if zeroed {
                    buffer.par_chunks_mut(1 << 16).for_each(|chunk| chunk.fill(0));
                }
                buffer
            }
            None => {
                self.spare.clear();
                vec![0u8; len].into_boxed_slice()
            }
        }
    }

    /// Keeps the buffers handed out so far as spares (the Output, between two views).
    pub(crate) fn recycle_buffers(&mut self) {
        self.spare.extend(self.buffers.drain().map(|(_, buffer)| buffer));
    }

    /// Every buffer of the feed, for the clip's next one.
    pub(crate) fn into_buffers(self) -> Vec<Box<[u8]>> {
        let mut buffers = self.spare;
        buffers.extend(self.buffers.into_values().chain(self.plane_buffers.into_values()));
        buffers
    }

    /// The interleaved buffer of `view`, converting it on first use.
    pub(crate) fn buffer(&mut self, view: usize) -> Option<&mut [u8]> {
        let key = self.key(view);
        if !self.buffers.contains_key(&key) {
            let layout = self.layout();
            let data = match &self.source {
                // A view the input does not have.
                FeedSource::Converted(_) => return None,
                FeedSource::Frames(views) => {
                    let views = Arc::clone(views);
                    let image = if views.len() == 1 { views.first() } else { views.get(view) }?;
                    let mut data = self.take_buffer(false);
                    crate::pixels::write_image(image, &mut PixelBuffer::new(&mut data[..], layout).ok()?);
                    data
                }
                // An output, or an unconnected input read as transparent black, starts zeroed.
                FeedSource::Output | FeedSource::Blank => self.take_buffer(true),
            };
            self.buffers.insert(key, data);
        }
        self.buffers.get_mut(&key).map(|b| &mut b[..])
    }

    /// The interleaved buffer of the extra plane `plane` holding `image` (the clip's size), in
    /// the clip's format, converting it on first use.
    pub(crate) fn plane_buffer(&mut self, plane: &str, image: &Image) -> Option<&mut [u8]> {
        if image.size() != (self.width, self.height) {
            return None;
        }
        if !self.plane_buffers.contains_key(plane) {
            let layout = self.layout();
            let mut data = self.take_buffer(false);
            let mut rows = PixelBuffer::new(&mut data[..], layout).ok()?;
            crate::pixels::write_image(image, &mut rows);
            self.plane_buffers.insert(plane.to_owned(), data);
        }
        self.plane_buffers.get_mut(plane).map(|b| &mut b[..])
    }
}

impl Clip {
    pub(crate) fn descriptor(clip_name: &str, effect_what: &str) -> Self {
        let props = PropertySet::new(format!("clip {clip_name} of {effect_what}"), Openness::Open);
        let fixed = |key: &CStr, values: PropValues| props.define(name(key), values, true, true);
        props.define(name(abi::kOfxPropType), one_string(abi::kOfxTypeClip), true, false);
        props.define(name(abi::kOfxPropName), PropValues::strings(&[clip_name]), true, false);
        for key in [abi::kOfxPropLabel, abi::kOfxPropShortLabel, abi::kOfxPropLongLabel] {
            fixed(key, PropValues::strings(&[clip_name]));
        }
        props.define(
            name(abi::kOfxImageEffectPropSupportedComponents),
            PropValues::String(Vec::new()),
            false,
            true,
        );
        fixed(abi::kOfxImageEffectPropTemporalClipAccess, PropValues::Int(vec![0]));
        fixed(abi::kOfxImageClipPropOptional, PropValues::Int(vec![0]));
        fixed(abi::kOfxImageClipPropIsMask, PropValues::Int(vec![0]));
        fixed(abi::kOfxImageClipPropFieldExtraction, one_string(abi::kOfxImageFieldExtractDoubled));
        fixed(abi::kOfxImageEffectPropSupportsTiles, PropValues::Int(vec![1]));
        Self {
            name: clip_name.to_owned(),
            props: Owned::new(props),
            feed: Mutex::new(None),
            planes: Mutex::new(Vec::new()),
            temporal: Mutex::new(None),
            spare: Mutex::new(Vec::new()),
        }
    }

    fn instance_of(descriptor: &Clip, effect_what: &str) -> Self {
        let props =
            copy_set(&descriptor.props, format!("clip {} of instance of {effect_what}", descriptor.name));
        let host = |key: &CStr, values: PropValues| props.define(name(key), values, true, false);
        host(abi::kOfxImageEffectPropPixelDepth, one_string(abi::kOfxBitDepthNone));
        host(abi::kOfxImageEffectPropComponents, one_string(abi::kOfxImageComponentNone));
        host(abi::kOfxImageClipPropUnmappedPixelDepth, one_string(abi::kOfxBitDepthNone));
        host(abi::kOfxImageClipPropUnmappedComponents, one_string(abi::kOfxImageComponentNone));
        host(abi::kOfxImageEffectPropPreMultiplication, one_string(abi::kOfxImageUnPreMultiplied));
        host(abi::kOfxImagePropPixelAspectRatio, PropValues::Double(vec![1.0]));
        for key in [abi::kOfxImageEffectPropFrameRate, abi::kOfxImageEffectPropUnmappedFrameRate] {
            host(key, PropValues::Double(vec![crate::instance::DEFAULT_FRAME_RATE]));
        }
        host(abi::kOfxImageEffectPropFrameRange, PropValues::Double(vec![0.0, 0.0]));
        host(abi::kOfxImageEffectPropUnmappedFrameRange, PropValues::Double(vec![0.0, 0.0]));
        host(abi::kOfxImageClipPropFieldOrder, one_string(abi::kOfxImageFieldNone));
        host(abi::kOfxImageClipPropConnected, PropValues::Int(vec![0]));
        host(abi::kOfxImageClipPropContinuousSamples, PropValues::Int(vec![0]));
        host(abi::kFnOfxImageEffectPropComponentsPresent, one_string(abi::kFnOfxImagePlaneColour));
        Self {
            name: descriptor.name.clone(),
            props: Owned::new(props),
            feed: Mutex::new(None),
            planes: Mutex::new(Vec::new()),
            temporal: Mutex::new(None),
            spare: Mutex::new(Vec::new()),
        }
    }

    /// Gives the clip `feed` (or none); the buffers of the feed it had become its spares.
    pub(crate) fn set_feed(&self, feed: Option<ClipFeed>) {
        let old = std::mem::replace(&mut *lock(&self.feed), feed);
        if let Some(old) = old {
            lock(&self.spare).extend(old.into_buffers());
        }
    }

    /// The clip's spare buffers, for a feed to fill.
    pub(crate) fn take_spare(&self) -> Vec<Box<[u8]>> {
        std::mem::take(&mut *lock(&self.spare))
    }

    /// The components this clip accepts, in the plugin's order.
    pub(crate) fn supported_components(&self) -> Vec<Components> {
        let key = name(abi::kOfxImageEffectPropSupportedComponents);
        self.props.strings(key).iter().filter_map(|c| Components::from_ofx_name(c)).collect()
    }

    pub(crate) fn is_optional(&self) -> bool {
        self.props.int(name(abi::kOfxImageClipPropOptional)).unwrap_or(0) != 0
    }

    /// Records the negotiated format in the clip's properties.
    pub(crate) fn set_format(&self, format: PixelFormat, unmapped: PixelFormat) {
        let set = |key: &CStr, value: &str| self.props.set_all(name(key), PropValues::strings(&[value]));
        set(abi::kOfxImageEffectPropPixelDepth, format.depth.ofx_name());
        set(abi::kOfxImageEffectPropComponents, format.components.ofx_name());
        set(abi::kOfxImageClipPropUnmappedPixelDepth, unmapped.depth.ofx_name());
        set(abi::kOfxImageClipPropUnmappedComponents, unmapped.components.ofx_name());
        let premultiplication = if format.components == Components::Rgb {
            abi::kOfxImageOpaque
        } else {
            abi::kOfxImageUnPreMultiplied
        };
        self.props.set_all(name(abi::kOfxImageEffectPropPreMultiplication), one_string(premultiplication));
    }

    /// The frame served when a plugin asks for this clip at `time`: with a source of other
    /// frames, `time` clamped to the clip's frame range (`OfxImageEffectPropFrameRange`), as
    /// Nuke and Natron hold the first or last frame of an input outside its range (a frame hold
    /// of frame 0 on a sequence starting at 1 holds frame 1); without one, `time` (only the
    /// current frame exists, and another is an error). Non-finite times are left as they are.
    /// Call it before locking the clip's feeds.
    pub(crate) fn served_time(&self, time: f64) -> f64 {
        if lock(&self.temporal).is_none() {
            return time;
        }
        match self.props.doubles(name(abi::kOfxImageEffectPropFrameRange))[..] {
            [first, last] if time.is_finite() && first <= last => time.clamp(first, last),
            _ => time,
        }
    }

    pub(crate) fn set_connected(&self, connected: bool, time: f64) {
        self.props
            .set_all(name(abi::kOfxImageClipPropConnected), PropValues::Int(vec![i32::from(connected)]));
        for key in [abi::kOfxImageEffectPropFrameRange, abi::kOfxImageEffectPropUnmappedFrameRange] {
            self.props.set_all(name(key), PropValues::Double(vec![time, time]));
        }
    }
}

/// An effect's parameters (`OfxParamSetHandle`).
#[derive(Debug)]
pub(crate) struct ParamSet {
    pub props: Owned<PropertySet>,
    pub params: Mutex<Vec<Owned<Param>>>,
    pub what: String,
}

impl ParamSet {
    fn new(effect_what: &str) -> Self {
        let props = PropertySet::new(format!("parameters of {effect_what}"), Openness::Open);
        props.define(name(abi::kOfxPropParamSetNeedsSyncing), PropValues::Int(vec![0]), true, true);
        Self { props: Owned::new(props), params: Mutex::new(Vec::new()), what: effect_what.to_owned() }
    }
}

/// How a parameter's value travels through the variadic suite entries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ValueShape {
    /// `dimension` ints (integer, boolean, choice, integer 2D/3D).
    Int(usize),
    /// `dimension` doubles (double, 2D/3D, RGB, RGBA).
    Double(usize),
    /// One string (string, string choice, custom).
    String,
    /// No value (group, page, push button, parametric, bytes).
    None,
}

/// The value shape of OFX parameter type `param_type`, if the type is known.
pub fn value_shape(param_type: &str) -> Option<ValueShape> {
    let shape = [
        (abi::kOfxParamTypeInteger, ValueShape::Int(1)),
        (abi::kOfxParamTypeBoolean, ValueShape::Int(1)),
        (abi::kOfxParamTypeChoice, ValueShape::Int(1)),
        (abi::kOfxParamTypeInteger2D, ValueShape::Int(2)),
        (abi::kOfxParamTypeInteger3D, ValueShape::Int(3)),
        (abi::kOfxParamTypeDouble, ValueShape::Double(1)),
        (abi::kOfxParamTypeDouble2D, ValueShape::Double(2)),
        (abi::kOfxParamTypeDouble3D, ValueShape::Double(3)),
        (abi::kOfxParamTypeRGB, ValueShape::Double(3)),
        (abi::kOfxParamTypeRGBA, ValueShape::Double(4)),
        (abi::kOfxParamTypeString, ValueShape::String),
        (abi::kOfxParamTypeStrChoice, ValueShape::String),
        (abi::kOfxParamTypeCustom, ValueShape::String),
        (abi::kOfxParamTypeGroup, ValueShape::None),
        (abi::kOfxParamTypePage, ValueShape::None),
        (abi::kOfxParamTypePushButton, ValueShape::None),
        (abi::kOfxParamTypeParametric, ValueShape::None),
        (abi::kOfxParamTypeBytes, ValueShape::None),
        (abi::kFnOfxParamTypeViewChooser, ValueShape::Int(1)),
        (abi::kFnOfxParamTypeViewPair, ValueShape::Int(2)),
    ];
    shape.iter().find(|(t, _)| name(t) == param_type).map(|(_, s)| *s)
}

/// A parameter value.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    /// Integer components.
    Int(Vec<i32>),
    /// Double components.
    Double(Vec<f64>),
    /// A string.
    String(CString),
    /// No value.
    None,
}

/// One parameter (`OfxParamHandle`).
#[derive(Debug)]
pub(crate) struct Param {
    pub name: String,
    pub param_type: String,
    pub shape: ValueShape,
    pub props: Owned<PropertySet>,
    pub value: Mutex<ParamValue>,
    /// Keys of an animated (double) parameter; its value then depends on the time.
    pub keys: Mutex<Option<crate::time::Keyframes>>,
    /// The control points `(position, value)` of each curve of a parametric parameter.
    pub curves: Mutex<Vec<crate::suites::parametric::Curve>>,
}

impl Param {
    pub(crate) fn descriptor(param_name: &str, param_type: &str, shape: ValueShape, set_what: &str) -> Self {
        let props = PropertySet::new(format!("parameter {param_name} of {set_what}"), Openness::Open);
        define_param_props(&props, param_name, param_type, shape);
        let value = Mutex::new(ParamValue::None);
        Self {
            name: param_name.to_owned(),
            param_type: param_type.to_owned(),
            shape,
            props: Owned::new(props),
            value,
            keys: Mutex::new(None),
            curves: Mutex::new(Vec::new()),
        }
    }

    fn instance_of(descriptor: &Param, effect_what: &str) -> Self {
        let what = format!("parameter {} of instance of {effect_what}", descriptor.name);
        let props = copy_set(&descriptor.props, what);
        props.set_all(name(abi::kOfxPropType), one_string(abi::kOfxTypeParameterInstance));
        let default = default_value(&props, descriptor.shape);
        Self {
            name: descriptor.name.clone(),
            param_type: descriptor.param_type.clone(),
            shape: descriptor.shape,
            props: Owned::new(props),
            value: Mutex::new(default),
            keys: Mutex::new(None),
            curves: Mutex::new(lock(&descriptor.curves).clone()),
        }
    }
}

/// The declared default of a parameter, padded or cut to its shape.
pub(crate) fn default_value(props: &PropertySet, shape: ValueShape) -> ParamValue {
    let key = name(abi::kOfxParamPropDefault);
    match shape {
        ValueShape::Int(n) => {
            let mut v = props.ints(key);
            v.resize(n, 0);
            ParamValue::Int(v)
        }
        ValueShape::Double(n) => {
            let mut v = props.doubles(key);
            v.resize(n, 0.0);
            ParamValue::Double(v)
        }
        ValueShape::String => ParamValue::String(c_string(&props.string(key).unwrap_or_default())),
        ValueShape::None => ParamValue::None,
    }
}

fn define_param_props(props: &PropertySet, param_name: &str, param_type: &str, shape: ValueShape) {
    let fixed = |key: &CStr, values: PropValues| props.define(name(key), values, true, true);
    let open = |key: &CStr, values: PropValues| props.define(name(key), values, false, true);
    props.define(name(abi::kOfxPropType), one_string(abi::kOfxTypeParameter), true, false);
    props.define(name(abi::kOfxParamPropType), PropValues::strings(&[param_type]), true, false);
    props.define(name(abi::kOfxPropName), PropValues::strings(&[param_name]), true, false);
    for key in
        [abi::kOfxPropLabel, abi::kOfxPropShortLabel, abi::kOfxPropLongLabel, abi::kOfxParamPropScriptName]
    {
        fixed(key, PropValues::strings(&[param_name]));
    }
    fixed(abi::kOfxParamPropHint, PropValues::strings(&[""]));
    fixed(abi::kOfxParamPropParent, PropValues::strings(&[""]));
    open(abi::kOfxPropIcon, PropValues::strings(&["", ""]));
    for (key, value) in [
        (abi::kOfxParamPropEnabled, 1),
        (abi::kOfxParamPropSecret, 0),
        (abi::kOfxParamPropCanUndo, 1),
        (abi::kOfxParamPropEvaluateOnChange, 1),
        (abi::kOfxParamPropPersistant, 1),
        (abi::kOfxParamPropPluginMayWrite, 0),
        (abi::kOfxParamPropHasHostOverlayHandle, 0),
        (abi::kOfxParamPropUseHostOverlayHandle, 0),
    ] {
        fixed(key, PropValues::Int(vec![value]));
    }
    fixed(abi::kOfxParamPropDataPtr, PropValues::Pointer(vec![0]));
    fixed(abi::kOfxParamPropCacheInvalidation, one_string(abi::kOfxParamInvalidateValueChange));
    fixed(abi::kOfxParamPropInteractV1, PropValues::Pointer(vec![0]));
    fixed(abi::kOfxParamPropInteractSize, PropValues::Double(vec![0.0, 0.0]));
    fixed(abi::kOfxParamPropInteractSizeAspect, PropValues::Double(vec![1.0]));
    fixed(abi::kOfxParamPropInteractMinimumSize, PropValues::Int(vec![10, 10]));
    fixed(abi::kOfxParamPropInteractPreferedSize, PropValues::Int(vec![10, 10]));
    let animates = i32::from(matches!(shape, ValueShape::Double(_)));
    match shape {
        ValueShape::Int(n) => {
            fixed(abi::kOfxParamPropDefault, PropValues::Int(vec![0; n]));
            for (key, bound) in [
                (abi::kOfxParamPropMin, i32::MIN),
                (abi::kOfxParamPropDisplayMin, i32::MIN),
                (abi::kOfxParamPropMax, i32::MAX),
                (abi::kOfxParamPropDisplayMax, i32::MAX),
            ] {
                fixed(key, PropValues::Int(vec![bound; n]));
            }
        }
        ValueShape::Double(n) => {
            fixed(abi::kOfxParamPropDefault, PropValues::Double(vec![0.0; n]));
            for (key, bound) in [
                (abi::kOfxParamPropMin, -f64::MAX),
                (abi::kOfxParamPropDisplayMin, -f64::MAX),
                (abi::kOfxParamPropMax, f64::MAX),
                (abi::kOfxParamPropDisplayMax, f64::MAX),
            ] {
                fixed(key, PropValues::Double(vec![bound; n]));
            }
            fixed(abi::kOfxParamPropIncrement, PropValues::Double(vec![1.0]));
            fixed(abi::kOfxParamPropDigits, PropValues::Int(vec![2]));
            fixed(abi::kOfxParamPropDoubleType, one_string(abi::kOfxParamDoubleTypePlain));
            fixed(abi::kOfxParamPropDefaultCoordinateSystem, one_string(abi::kOfxParamCoordinatesCanonical));
            fixed(abi::kOfxParamPropShowTimeMarker, PropValues::Int(vec![0]));
        }
        ValueShape::String => {
            fixed(abi::kOfxParamPropDefault, PropValues::strings(&[""]));
            fixed(abi::kOfxParamPropStringMode, one_string(abi::kOfxParamStringIsSingleLine));
            fixed(abi::kOfxParamPropStringFilePathExists, PropValues::Int(vec![1]));
        }
        ValueShape::None => {}
    }
    if shape != ValueShape::None {
        fixed(abi::kOfxParamPropAnimates, PropValues::Int(vec![animates]));
        fixed(abi::kOfxParamPropIsAnimating, PropValues::Int(vec![0]));
        fixed(abi::kOfxParamPropIsAutoKeying, PropValues::Int(vec![0]));
    }
    if matches!(shape, ValueShape::Int(n) | ValueShape::Double(n) if n > 1) {
        let labels = ["x", "y", "z", "w"];
        let labels = if param_type.contains("RGB") { &["r", "g", "b", "a"] } else { &labels };
        let n = match shape {
            ValueShape::Int(n) | ValueShape::Double(n) => n,
            _ => 0,
        };
        open(abi::kOfxParamPropDimensionLabel, PropValues::strings(&labels[..n.min(4)]));
    }
    if param_type == name(abi::kOfxParamTypeChoice) || param_type == name(abi::kOfxParamTypeStrChoice) {
        open(abi::kOfxParamPropChoiceOption, PropValues::String(Vec::new()));
        open(abi::kOfxParamPropChoiceOrder, PropValues::Int(Vec::new()));
    }
    if param_type == name(abi::kOfxParamTypeParametric) {
        fixed(abi::kOfxParamPropParametricDimension, PropValues::Int(vec![1]));
        fixed(abi::kOfxParamPropParametricRange, PropValues::Double(vec![0.0, 1.0]));
        open(abi::kOfxParamPropParametricUIColour, PropValues::Double(Vec::new()));
        fixed(abi::kOfxParamPropParametricInteractBackground, PropValues::Pointer(vec![0]));
        fixed(abi::kOfxParamPropAnimates, PropValues::Int(vec![0]));
        fixed(abi::kOfxParamPropIsAnimating, PropValues::Int(vec![0]));
        open(abi::kOfxParamPropDimensionLabel, PropValues::String(Vec::new()));
    }
    if param_type == name(abi::kOfxParamTypeGroup) {
        fixed(abi::kOfxParamPropGroupOpen, PropValues::Int(vec![1]));
    }
    if param_type == name(abi::kOfxParamTypePage) {
        open(abi::kOfxParamPropPageChild, PropValues::String(Vec::new()));
    }
}
