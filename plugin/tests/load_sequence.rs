//! The OpenFX load sequence on the Novel View effect, renders against the core pipeline, and
//! bad host use.

use std::ffi::CStr;
use std::sync::Arc;

use interaxial_core::backward_map::{BackwardMapParams, SynthesisMode, backward_maps};
use interaxial_core::confidence::{ConfidenceParams, confidence};
use interaxial_core::diffusion::{DiffusionParams, diffuse};
use interaxial_core::scene::SyntheticScene;
use interaxial_core::synthesis::synthesize;
use interaxial_core::{Image, Plane};
use interaxial_ofx_abi::*;

use crate::host::{self, EffectObj, Host, Pixels, Plugin, Prop, PropSet, ViewSuite, call};

const NOVEL_VIEW: &str = "org.interaxial.NovelView";
pub const WIDTH: usize = 48;
pub const HEIGHT: usize = 24;

/// A loaded, described Novel View with one instance in `context`.
pub struct Session {
    plugin: Plugin,
    pub entry: OfxPlugin,
    _host: Host,
    pub descriptor: Box<EffectObj>,
    pub described: Box<EffectObj>,
    pub instance: Box<EffectObj>,
    views: ViewSuite,
}

impl Session {
    fn start(context: &CStr, views: ViewSuite) -> Self {
        Self::start_effect(NOVEL_VIEW, context, views)
    }

    /// Loads the library and takes `identifier` up to a created instance in `context`.
    pub fn start_effect(identifier: &str, context: &CStr, views: ViewSuite) -> Self {
        let plugin = Plugin::load();
        let entry = plugin.find(identifier);
        let host = Host::new(views);
        host::set_host(&entry, &host);
        assert_eq!(call(&entry, kOfxActionLoad, None, None, None), kOfxStatOK);
        let descriptor = Box::new(EffectObj::default());
        assert_eq!(call(&entry, kOfxActionDescribe, Some(&descriptor), None, None), kOfxStatOK);
        let described = Box::new(EffectObj::default());
        let in_args = PropSet::default();
        in_args.set_str(kOfxImageEffectPropContext, context);
        let status =
            call(&entry, kOfxImageEffectActionDescribeInContext, Some(&described), Some(&in_args), None);
        assert_eq!(status, kOfxStatOK);
        let instance = EffectObj::instance_of(&described, context);
        assert_eq!(call(&entry, kOfxActionCreateInstance, Some(&instance), None, None), kOfxStatOK);
        Self { plugin, entry, _host: host, descriptor, described, instance, views }
    }

    pub fn action(&self, action: &CStr, in_args: Option<&PropSet>, out_args: Option<&PropSet>) -> OfxStatus {
        call(&self.entry, action, Some(&self.instance), in_args, out_args)
    }

    /// Renders `window` at `scale` (and `view`, if any) into a fresh float RGBA output of
    /// `size`; returns the status and the output.
    pub fn render(
        &self,
        window: OfxRectI,
        scale: f64,
        size: (usize, usize),
        view: Option<i32>,
    ) -> (OfxStatus, Arc<Pixels>) {
        let output = Arc::new(Pixels::new(rect(size), kOfxBitDepthFloat, 4, false));
        self.instance.connect("Output", vec![(0, output.clone())]);
        let in_args = PropSet::default();
        in_args.set(kOfxPropTime, Prop::Double(vec![1.0]));
        in_args.set(
            kOfxImageEffectPropRenderWindow,
            Prop::Int(vec![window.x1, window.y1, window.x2, window.y2]),
        );
        in_args.set(kOfxImageEffectPropRenderScale, Prop::Double(vec![scale, scale]));
        in_args.set_str(kOfxImageEffectPropFieldToRender, kOfxImageFieldNone);
        match (view, self.views) {
            (Some(view), ViewSuite::Vegas) => in_args.set_int(kOfxImageEffectPropRenderView, view),
            (Some(view), _) => in_args.set_int(kFnOfxImageEffectPropView, view),
            (None, _) => {}
        }
        (self.action(kOfxImageEffectActionRender, Some(&in_args), None), output)
    }

    pub fn finish(self) {
        assert_eq!(self.action(kOfxActionDestroyInstance, None, None), kOfxStatOK);
        assert_eq!(self.instance.props.pointer("OfxPropInstanceData"), 0, "instance data freed");
        assert_eq!(call(&self.entry, kOfxActionUnload, None, None, None), kOfxStatOK);
        assert_eq!(host::LIVE_IMAGES.load(std::sync::atomic::Ordering::SeqCst), 0, "every image released");
        drop(self.plugin);
    }
}

pub fn rect((width, height): (usize, usize)) -> OfxRectI {
    OfxRectI { x1: 0, y1: 0, x2: width as i32, y2: height as i32 }
}

/// A core image as host pixels (core row 0 = top = host row height − 1).
pub fn to_host(image: &Image, depth: &CStr, negative_stride: bool) -> Arc<Pixels> {
    let (width, height) = image.size();
    let pixels = Pixels::new(rect((width, height)), depth, 4, negative_stride);
    for y in 0..height {
        for x in 0..width {
            for c in 0..4 {
                let value = if c < image.channels() { image.plane(c).get(x, y) } else { 1.0 };
                pixels.set(x as i32, (height - 1 - y) as i32, c, value);
            }
        }
    }
    Arc::new(pixels)
}

pub fn plane_to_host(plane: &Plane, negative_stride: bool) -> Arc<Pixels> {
    to_host(&Image::from_planes(vec![plane.clone()]).unwrap(), kOfxBitDepthFloat, negative_stride)
}

/// The scene's views with an alpha channel of 1 (RGBA, as the host delivers them).
pub fn rgba(image: Image) -> Image {
    let (width, height) = image.size();
    let mut planes = image.into_planes();
    planes.truncate(3);
    while planes.len() < 3 {
        planes.push(planes[0].clone());
    }
    planes.push(Plane::filled(width, height, 1.0));
    Image::from_planes(planes).unwrap()
}

/// The core pipeline with the declared defaults: what the render must equal.
pub fn core_novel_view(
    left: &Image,
    right: &Image,
    disparity_left: &Plane,
    disparity_right: &Plane,
) -> Image {
    let maps = backward_maps(disparity_left, disparity_right, &BackwardMapParams::DEFAULT).unwrap();
    let synthesis = synthesize(left, right, &maps).unwrap();
    let artifacts = confidence(&synthesis.image, left, right, &maps, &ConfidenceParams::DEFAULT).unwrap();
    diffuse(&synthesis.image, &artifacts, &DiffusionParams::DEFAULT).unwrap().image
}

/// Output pixels as a core image (`scale` = 255 for byte outputs read as integers).
pub fn from_host(pixels: &Pixels, width: usize, height: usize) -> Image {
    Image::from_fn(width, height, 4, |c, x, y| pixels.get(x as i32, (height - 1 - y) as i32, c))
}

pub fn scene(width: usize, height: usize) -> SyntheticScene {
    SyntheticScene::with_seed(width, height, 7).unwrap()
}

/// Connects Left, Right and both disparity clips (disparities given at full resolution).
/// Connects the synthetic scene's RGBA pair and exact disparities as float clips; returns them
/// for the expected results.
fn connect_float_scene(instance: &EffectObj) -> (Image, Image, Plane, Plane) {
    let full = scene(WIDTH, HEIGHT);
    let (left, right) = (rgba(full.left()), rgba(full.right()));
    let (dl, dr) = (full.disparity_left(), full.disparity_right());
    connect_pair(instance, &left, &right, &dl, &dr, kOfxBitDepthFloat);
    (left, right, dl, dr)
}

fn connect_pair(instance: &EffectObj, left: &Image, right: &Image, dl: &Plane, dr: &Plane, depth: &CStr) {
    instance.connect("Left", vec![(0, to_host(left, depth, false))]);
    instance.connect("Right", vec![(0, to_host(right, depth, true))]);
    instance.connect("DisparityLeft", vec![(0, plane_to_host(dl, false))]);
    instance.connect("DisparityRight", vec![(0, plane_to_host(dr, true))]);
}

#[test]
fn describe_lists_contexts_depths_clips_and_parameters_from_the_declarations() {
    let _lock = host::lock();
    let session = Session::start(kOfxImageEffectContextGeneral, ViewSuite::None);
    let props = &session.descriptor.props;
    assert_eq!(
        props.strings("OfxImageEffectPropSupportedContexts"),
        ["OfxImageEffectContextGeneral", "OfxImageEffectContextFilter"]
    );
    assert_eq!(
        props.strings("OfxImageEffectPropSupportedPixelDepths"),
        ["OfxBitDepthByte", "OfxBitDepthShort", "OfxBitDepthFloat"]
    );
    assert_eq!(props.ints("uk.co.thefoundry.OfxImageEffectPropViewAware"), [1]);
    assert_eq!(
        props.ints("OfxImageEffectPropSupportsTiles"),
        [0],
        "a whole-frame effect asks for whole frames"
    );
    let clips: Vec<String> =
        session.described.clips.lock().unwrap().iter().map(|clip| clip.name.clone()).collect();
    assert_eq!(clips, ["Left", "Right", "DisparityLeft", "DisparityRight", "Output"]);
    session
        .described
        .with_clip("DisparityLeft", |clip| assert_eq!(clip.props.ints("OfxImageClipPropOptional"), [1]));
    session.described.with_clip("Left", |clip| assert_eq!(clip.props.ints("OfxImageClipPropOptional"), [0]));
    let declared = [
        &interaxial_graph::nodes::backward_maps::DECLARATION,
        &interaxial_graph::nodes::matching::DECLARATION,
        &interaxial_graph::nodes::confidence::DECLARATION,
        &interaxial_graph::nodes::diffuse::DECLARATION,
    ];
    for node in declared {
        for param in node.params.iter() {
            let (kind, props) =
                session.described.param(&param.name).unwrap_or_else(|| panic!("{} not defined", param.name));
            assert_eq!(props.strings("OfxParamPropHint"), [param.doc.to_string()], "{}", param.name);
            if let Some(range) = param.range {
                assert_eq!(props.doubles("OfxParamPropMin"), [range.min], "{} ({kind})", param.name);
                assert_eq!(props.doubles("OfxParamPropMax"), [range.max], "{} ({kind})", param.name);
            }
        }
    }
    let (kind, alpha) = session.described.param("alpha").unwrap();
    assert_eq!(kind, "OfxParamTypeDouble");
    assert_eq!(alpha.doubles("OfxParamPropDefault"), [f64::from(BackwardMapParams::DEFAULT.alpha)]);
    let (kind, scheme) = session.described.param("scheme").unwrap();
    assert_eq!(kind, "OfxParamTypeChoice");
    assert_eq!(scheme.strings("OfxParamPropChoiceOption"), ["Paper", "Stable", "Exact"]);
    session.finish();
}

#[test]
fn general_context_renders_the_core_pipeline_bit_for_bit_at_full_and_half_scale() {
    let _lock = host::lock();
    let session = Session::start(kOfxImageEffectContextGeneral, ViewSuite::None);
    let (left, right, dl, dr) = connect_float_scene(&session.instance);

    // Clip preferences: float RGBA everywhere.
    let prefs = PropSet::default();
    assert_eq!(session.action(kOfxImageEffectActionGetClipPreferences, None, Some(&prefs)), kOfxStatOK);
    for clip in ["Left", "Right", "DisparityLeft", "DisparityRight", "Output"] {
        assert_eq!(
            prefs.string(&format!("OfxImageClipPropDepth_{clip}")).as_deref(),
            Some("OfxBitDepthFloat")
        );
        assert_eq!(
            prefs.string(&format!("OfxImageClipPropComponents_{clip}")).as_deref(),
            Some("OfxImageComponentRGBA")
        );
    }

    // Regions of interest: full rows (and, for the whole chain, whole frames).
    let roi_in = PropSet::default();
    roi_in.set(kOfxPropTime, Prop::Double(vec![1.0]));
    roi_in.set(kOfxImageEffectPropRegionOfInterest, Prop::Double(vec![10.0, 5.0, 20.0, 9.0]));
    roi_in.set(kOfxImageEffectPropRenderScale, Prop::Double(vec![1.0, 1.0]));
    let roi_out = PropSet::default();
    assert_eq!(
        session.action(kOfxImageEffectActionGetRegionsOfInterest, Some(&roi_in), Some(&roi_out)),
        kOfxStatOK
    );
    assert_eq!(roi_out.doubles("OfxImageClipPropRoI_Left"), [0.0, 0.0, WIDTH as f64, HEIGHT as f64]);

    // isIdentity: alpha 0.5 renders; alpha 0 is the Left clip, alpha 1 the Right clip.
    let identity_in = PropSet::default();
    identity_in.set(kOfxPropTime, Prop::Double(vec![1.0]));
    identity_in.set(kOfxImageEffectPropRenderWindow, Prop::Int(vec![0, 0, WIDTH as i32, HEIGHT as i32]));
    let identity_out = PropSet::default();
    assert_eq!(
        session.action(kOfxImageEffectActionIsIdentity, Some(&identity_in), Some(&identity_out)),
        kOfxStatReplyDefault
    );
    for (alpha, clip) in [(0.0, "Left"), (1.0, "Right")] {
        session.instance.set_param("alpha", alpha);
        let out = PropSet::default();
        assert_eq!(
            session.action(kOfxImageEffectActionIsIdentity, Some(&identity_in), Some(&out)),
            kOfxStatOK
        );
        assert_eq!(out.string("OfxPropName").as_deref(), Some(clip));
    }
    session.instance.set_param("alpha", f64::from(BackwardMapParams::DEFAULT.alpha));

    // Full scale: equal to the core pipeline, bit for bit.
    let (status, output) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), None);
    assert_eq!(status, kOfxStatOK, "{:?}", host::MESSAGES.lock().unwrap());
    let expected = core_novel_view(&left, &right, &dl, &dr);
    assert_eq!(from_host(&output, WIDTH, HEIGHT), expected);

    // A window of rows only fills those rows.
    let window = OfxRectI { x1: 5, y1: 4, x2: 30, y2: 10 };
    let (status, output) = session.render(window, 1.0, (WIDTH, HEIGHT), None);
    assert_eq!(status, kOfxStatOK);
    let rendered = from_host(&output, WIDTH, HEIGHT);
    for y in 0..HEIGHT {
        for x in 0..WIDTH {
            let host_y = (HEIGHT - 1 - y) as i32;
            let inside =
                (window.x1..window.x2).contains(&(x as i32)) && (window.y1..window.y2).contains(&host_y);
            let want = if inside { expected.plane(0).get(x, y) } else { 0.0 };
            assert_eq!(rendered.plane(0).get(x, y), want, "pixel {x},{y}");
        }
    }

    // Half scale: half-size images, disparities still in full-resolution pixels.
    let half = scene(WIDTH / 2, HEIGHT / 2);
    let (left_h, right_h) = (rgba(half.left()), rgba(half.right()));
    let double = |plane: &Plane| Plane::from_fn(WIDTH / 2, HEIGHT / 2, |x, y| plane.get(x, y) * 2.0);
    let (dl_full_units, dr_full_units) = (double(&half.disparity_left()), double(&half.disparity_right()));
    connect_pair(&session.instance, &left_h, &right_h, &dl_full_units, &dr_full_units, kOfxBitDepthFloat);
    let (status, output) = session.render(rect((WIDTH / 2, HEIGHT / 2)), 0.5, (WIDTH / 2, HEIGHT / 2), None);
    assert_eq!(status, kOfxStatOK);
    let expected = core_novel_view(&left_h, &right_h, &half.disparity_left(), &half.disparity_right());
    assert_eq!(from_host(&output, WIDTH / 2, HEIGHT / 2), expected);
    session.finish();
}

#[test]
fn parameter_values_set_in_the_host_reach_the_core() {
    let _lock = host::lock();
    let session = Session::start(kOfxImageEffectContextGeneral, ViewSuite::None);
    let (left, right, dl, dr) = connect_float_scene(&session.instance);
    let paper = SynthesisMode::Paper;
    let mode_index = SynthesisMode::ALL.iter().position(|m| *m == paper).unwrap();
    session.instance.set_param("alpha", 0.25);
    session.instance.set_param("mode", mode_index as f64);
    session.instance.set_param("iterations", 5.0);
    session.instance.set_param("max_fraction", 0.2);
    let (status, output) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), None);
    assert_eq!(status, kOfxStatOK, "{:?}", host::MESSAGES.lock().unwrap());

    let maps_params = BackwardMapParams { alpha: 0.25, mode: paper, ..BackwardMapParams::DEFAULT };
    let maps = backward_maps(&dl, &dr, &maps_params).unwrap();
    let synthesis = synthesize(&left, &right, &maps).unwrap();
    let confidence_params = ConfidenceParams { max_fraction: 0.2, ..ConfidenceParams::DEFAULT };
    let artifacts = confidence(&synthesis.image, &left, &right, &maps, &confidence_params).unwrap();
    let diffusion_params = DiffusionParams { iterations: 5, ..DiffusionParams::DEFAULT };
    let expected = diffuse(&synthesis.image, &artifacts, &diffusion_params).unwrap().image;
    let rendered = from_host(&output, WIDTH, HEIGHT);
    assert_eq!(rendered, expected);
    assert_ne!(rendered, core_novel_view(&left, &right, &dl, &dr), "the settings changed the result");
    session.finish();
}

/// Renders of one instance, frame after frame (each finding the planes the last one left):
/// frames of other content and of another size equal the core's allocating stages exactly.
#[test]
fn successive_renders_of_one_instance_equal_the_core_pipeline_frame_by_frame() {
    let _lock = host::lock();
    let session = Session::start(kOfxImageEffectContextGeneral, ViewSuite::None);
    // The paper's detection: every frame has artifacts, so the diffusion changes the view.
    let paper = interaxial_core::confidence::Detection::Paper;
    let detection_index =
        interaxial_core::confidence::Detection::ALL.iter().position(|d| *d == paper).unwrap();
    session.instance.set_param("detection", detection_index as f64);
    let confidence_params = ConfidenceParams { detection: paper, ..ConfidenceParams::DEFAULT };
    let mut last = None;
    for (width, height, seed) in
        [(WIDTH, HEIGHT, 7), (WIDTH, HEIGHT, 11), (WIDTH + 8, HEIGHT - 6, 3), (WIDTH, HEIGHT, 7)]
    {
        let what = format!("{width}x{height}, seed {seed}");
        let frame = SyntheticScene::with_seed(width, height, seed).unwrap();
        let (left, right) = (rgba(frame.left()), rgba(frame.right()));
        let (dl, dr) = (frame.disparity_left(), frame.disparity_right());
        connect_pair(&session.instance, &left, &right, &dl, &dr, kOfxBitDepthFloat);
        let (status, output) = session.render(rect((width, height)), 1.0, (width, height), None);
        assert_eq!(status, kOfxStatOK, "{what}: {:?}", host::MESSAGES.lock().unwrap());

        let maps = backward_maps(&dl, &dr, &BackwardMapParams::DEFAULT).unwrap();
        let synthesis = synthesize(&left, &right, &maps).unwrap();
        let artifacts = confidence(&synthesis.image, &left, &right, &maps, &confidence_params).unwrap();
        let expected = diffuse(&synthesis.image, &artifacts, &DiffusionParams::DEFAULT).unwrap().image;
        assert_ne!(expected, synthesis.image, "{what}: the comparison includes the diffusion");
        let rendered = from_host(&output, width, height);
        assert_eq!(rendered, expected, "{what}");
        assert_ne!(last.as_ref(), Some(&rendered), "{what}: another frame than the last");
        last = Some(rendered);
    }
    session.finish();
}

#[test]
fn a_view_aware_host_with_separate_left_and_right_clips_gets_the_new_view_in_every_view() {
    // A view-aware host rendering mono clips asks for view 0: with explicit Left and Right
    // clips that view is still the new view, not a pass-through of Left.
    let _lock = host::lock();
    let session = Session::start(kOfxImageEffectContextGeneral, ViewSuite::Nuke);
    let (left, right, dl, dr) = connect_float_scene(&session.instance);
    let identity_in = PropSet::default();
    identity_in.set(kOfxPropTime, Prop::Double(vec![1.0]));
    identity_in.set_int(kFnOfxImageEffectPropView, 0);
    let out = PropSet::default();
    assert_eq!(
        session.action(kOfxImageEffectActionIsIdentity, Some(&identity_in), Some(&out)),
        kOfxStatReplyDefault
    );
    let expected = core_novel_view(&left, &right, &dl, &dr);
    for view in [0, 1] {
        let (status, output) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), Some(view));
        assert_eq!(status, kOfxStatOK);
        assert_eq!(from_host(&output, WIDTH, HEIGHT), expected, "view {view}");
    }
    session.finish();
}

#[test]
fn byte_and_short_inputs_render_to_within_one_level_of_the_core_pipeline() {
    let _lock = host::lock();
    let session = Session::start(kOfxImageEffectContextGeneral, ViewSuite::None);
    let full = scene(WIDTH, HEIGHT);
    let (dl, dr) = (full.disparity_left(), full.disparity_right());
    for (depth, levels) in [(kOfxBitDepthByte, 255.0f32), (kOfxBitDepthShort, 65535.0)] {
        let quantize = |image: &Image| {
            let image = rgba(image.clone());
            Image::from_fn(WIDTH, HEIGHT, 4, |c, x, y| {
                (image.plane(c).get(x, y).clamp(0.0, 1.0) * levels).round() / levels
            })
        };
        let (left, right) = (quantize(&full.left()), quantize(&full.right()));
        connect_pair(&session.instance, &left, &right, &dl, &dr, depth);
        let output = Arc::new(Pixels::new(rect((WIDTH, HEIGHT)), depth, 4, true));
        session.instance.connect("Output", vec![(0, output.clone())]);
        let in_args = PropSet::default();
        in_args.set(kOfxPropTime, Prop::Double(vec![1.0]));
        in_args.set(kOfxImageEffectPropRenderWindow, Prop::Int(vec![0, 0, WIDTH as i32, HEIGHT as i32]));
        in_args.set(kOfxImageEffectPropRenderScale, Prop::Double(vec![1.0, 1.0]));
        assert_eq!(session.action(kOfxImageEffectActionRender, Some(&in_args), None), kOfxStatOK);
        let expected = core_novel_view(&left, &right, &dl, &dr);
        let rendered = from_host(&output, WIDTH, HEIGHT);
        let mut worst = 0.0f32;
        for c in 0..4 {
            for (got, want) in rendered.plane(c).data().iter().zip(expected.plane(c).data()) {
                worst = worst.max((got / levels - want.clamp(0.0, 1.0)).abs());
            }
        }
        assert!(worst <= 1.0 / levels, "{depth:?}: largest error {worst}");
    }
    session.finish();
}

#[test]
fn filter_context_reads_both_views_of_source_through_the_nuke_or_vegas_suite() {
    let _lock = host::lock();
    for suite in [ViewSuite::Nuke, ViewSuite::Vegas] {
        filter_context_renders_both_views(suite);
    }
}

fn filter_context_renders_both_views(suite: ViewSuite) {
    let session = Session::start(kOfxImageEffectContextFilter, suite);
    let clips: Vec<String> =
        session.described.clips.lock().unwrap().iter().map(|clip| clip.name.clone()).collect();
    assert_eq!(clips, ["Source", "Output"]);
    let full = scene(WIDTH, HEIGHT);
    let (left, right) = (rgba(full.left()), rgba(full.right()));
    session.instance.connect(
        "Source",
        vec![(0, to_host(&left, kOfxBitDepthFloat, false)), (1, to_host(&right, kOfxBitDepthFloat, false))],
    );
    session.instance.set_param("max_disparity", (full.disparity_max().ceil() + 2.0).into());

    // Both views of Source are needed for every output view.
    let in_args = PropSet::default();
    in_args.set(kOfxPropTime, Prop::Double(vec![3.0]));
    in_args.set_int(kFnOfxImageEffectPropView, 1);
    let out_args = PropSet::default();
    assert_eq!(
        session.action(kFnOfxImageEffectActionGetFrameViewsNeeded, Some(&in_args), Some(&out_args)),
        kOfxStatOK
    );
    assert_eq!(out_args.doubles("OfxImageClipPropFrameRangeView_Source"), [3.0, 3.0, 0.0, 3.0, 3.0, 1.0]);

    // isIdentity: view 0 is Source's own view; view 1 at alpha 0.5 renders.
    for (view, expected) in [(0, kOfxStatOK), (1, kOfxStatReplyDefault)] {
        let identity_in = PropSet::default();
        identity_in.set(kOfxPropTime, Prop::Double(vec![1.0]));
        match suite {
            ViewSuite::Vegas => identity_in.set_int(kOfxImageEffectPropRenderView, view),
            _ => identity_in.set_int(kFnOfxImageEffectPropView, view),
        }
        let out = PropSet::default();
        assert_eq!(session.action(kOfxImageEffectActionIsIdentity, Some(&identity_in), Some(&out)), expected);
    }

    // View 0 stays the original left view; view 1 is the new view, from the matcher's disparities.
    let (status, output) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), Some(0));
    assert_eq!(status, kOfxStatOK, "{:?}", host::MESSAGES.lock().unwrap());
    assert_eq!(from_host(&output, WIDTH, HEIGHT), left, "{suite:?}");
    let (status, output) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), Some(1));
    assert_eq!(status, kOfxStatOK, "{:?}", host::MESSAGES.lock().unwrap());
    let params = interaxial_core::matcher::MatchParams {
        max_disparity: full.disparity_max().ceil() as usize + 2,
        ..interaxial_core::matcher::MatchParams::DEFAULT
    };
    // The match node matches the views' perceptual encoding.
    let (seen_left, seen_right) = interaxial_core::colour::perceptual_pair(&left, &right);
    let pair = interaxial_core::matcher::block_match(&seen_left, &seen_right, &params).unwrap();
    let pair = interaxial_core::refine::refine_pair(
        &seen_left,
        &seen_right,
        pair,
        interaxial_core::refine::Refinement::DEFAULT,
    )
    .unwrap();
    assert_eq!(
        from_host(&output, WIDTH, HEIGHT),
        core_novel_view(&left, &right, &pair.left, &pair.right),
        "{suite:?}"
    );
    session.finish();
}

#[test]
fn bad_host_use_gets_status_codes_and_messages_not_crashes() {
    let _lock = host::lock();
    let session = Session::start(kOfxImageEffectContextGeneral, ViewSuite::None);
    host::MESSAGES.lock().unwrap().clear();
    let render_args = |window: [i32; 4]| {
        let args = PropSet::default();
        args.set(kOfxPropTime, Prop::Double(vec![1.0]));
        args.set(kOfxImageEffectPropRenderWindow, Prop::Int(window.to_vec()));
        args.set(kOfxImageEffectPropRenderScale, Prop::Double(vec![1.0, 1.0]));
        args
    };
    let full_window = render_args([0, 0, WIDTH as i32, HEIGHT as i32]);
    // Render on the descriptor (no instance) and on a null handle.
    let status =
        call(&session.entry, kOfxImageEffectActionRender, Some(&session.described), Some(&full_window), None);
    assert_eq!(status, kOfxStatErrBadHandle);
    assert!(
        host::MESSAGES.lock().unwrap().iter().any(|m| m.contains("instance")),
        "{:?}",
        host::MESSAGES.lock().unwrap()
    );
    let status = call(&session.entry, kOfxImageEffectActionRender, None, Some(&full_window), None);
    assert_eq!(status, kOfxStatErrBadHandle);
    // Null arguments, a null action, unknown actions.
    assert_eq!(session.action(kOfxImageEffectActionRender, None, None), kOfxStatErrBadHandle);
    let entry = session.entry.mainEntry.unwrap();
    // SAFETY: the plugin's entry point, called with a null action on purpose.
    let status = unsafe {
        entry(std::ptr::null(), session.instance.handle(), std::ptr::null_mut(), std::ptr::null_mut())
    };
    assert_eq!(status, kOfxStatErrValue);
    assert_eq!(session.action(c"OfxActionNoSuchThing", None, None), kOfxStatReplyDefault);
    assert_eq!(session.action(kOfxActionPurgeCaches, None, None), kOfxStatReplyDefault);

    // Nothing connected yet: a status, not a crash.
    let (status, _) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), None);
    assert_ne!(status, kOfxStatOK);

    // Zero-size window.
    let full = scene(WIDTH, HEIGHT);
    let (left, right) = (rgba(full.left()), rgba(full.right()));
    connect_pair(
        &session.instance,
        &left,
        &right,
        &full.disparity_left(),
        &full.disparity_right(),
        kOfxBitDepthFloat,
    );
    let (status, _) = session.render(OfxRectI { x1: 4, y1: 4, x2: 4, y2: 9 }, 1.0, (WIDTH, HEIGHT), None);
    assert_eq!(status, kOfxStatErrValue);

    // Wrong depth: half floats are not supported.
    session
        .instance
        .connect("Left", vec![(0, Arc::new(Pixels::new(rect((WIDTH, HEIGHT)), kOfxBitDepthHalf, 4, false)))]);
    let (status, _) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), None);
    assert_eq!(status, kOfxStatErrUnsupported);

    // An out-of-range parameter value from the host names the parameter.
    session.instance.connect("Left", vec![(0, to_host(&left, kOfxBitDepthFloat, false))]);
    session.instance.set_param("alpha", 7.0);
    host::MESSAGES.lock().unwrap().clear();
    let (status, _) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), None);
    assert_eq!(status, kOfxStatErrValue);
    assert!(host::MESSAGES.lock().unwrap().iter().any(|m| m.contains("alpha")));
    session.instance.set_param("alpha", 0.5);

    // Unknown clip: an instance the host built without the Right clip.
    session.instance.clips.lock().unwrap().retain(|clip| clip.name != "Right");
    let (status, _) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), None);
    assert_eq!(status, kOfxStatErrUnknown);
    session.finish();
}

#[test]
fn the_library_exports_exactly_the_two_openfx_entry_points() {
    let path = host::library_path();
    let output = std::process::Command::new("nm")
        .args(["-D", "--defined-only"])
        .arg(&path)
        .output()
        .expect("`nm` (binutils) is needed to list the library's exports");
    assert!(output.status.success(), "nm failed on {}", path.display());
    let mut symbols: Vec<String> = String::from_utf8_lossy(&output.stdout)
        .lines()
        .filter_map(|line| line.split_whitespace().last().map(str::to_owned))
        .collect();
    symbols.sort();
    assert_eq!(symbols, ["OfxGetNumberOfPlugins", "OfxGetPlugin"]);
}

#[test]
fn every_effect_loads_describes_and_describes_in_its_contexts() {
    let _lock = host::lock();
    let plugin = Plugin::load();
    let ids = plugin.identifiers();
    for id in [
        "org.interaxial.NovelView",
        "org.interaxial.NovelViewPacked",
        "org.interaxial.match",
        "org.interaxial.diffuse",
    ] {
        assert!(ids.iter().any(|known| known == id), "{id} missing from {ids:?}");
    }
    let host = Host::new(ViewSuite::None);
    for entry in &plugin.plugins {
        // SAFETY: NUL-terminated strings owned by the library.
        assert_eq!(unsafe { CStr::from_ptr(entry.pluginApi) }, kOfxImageEffectPluginApi);
        assert_eq!(entry.apiVersion, 1);
        host::set_host(entry, &host);
        assert_eq!(call(entry, kOfxActionLoad, None, None, None), kOfxStatOK);
        let descriptor = EffectObj::default();
        assert_eq!(call(entry, kOfxActionDescribe, Some(&descriptor), None, None), kOfxStatOK);
        for context in descriptor.props.strings("OfxImageEffectPropSupportedContexts") {
            let described = EffectObj::default();
            let in_args = PropSet::default();
            in_args.set_str(kOfxImageEffectPropContext, &std::ffi::CString::new(context.clone()).unwrap());
            let status =
                call(entry, kOfxImageEffectActionDescribeInContext, Some(&described), Some(&in_args), None);
            assert_eq!(status, kOfxStatOK, "{context}");
            assert!(described.clip("Output").is_some());
        }
        // A context it did not declare is refused.
        let described = EffectObj::default();
        let in_args = PropSet::default();
        in_args.set_str(kOfxImageEffectPropContext, kOfxImageEffectContextGenerator);
        let status =
            call(entry, kOfxImageEffectActionDescribeInContext, Some(&described), Some(&in_args), None);
        assert_eq!(status, kOfxStatErrUnsupported);
        assert_eq!(call(entry, kOfxActionUnload, None, None, None), kOfxStatOK);
    }
}
