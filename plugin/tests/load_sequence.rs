//! The OpenFX load sequence on the Novel View effect, renders against the core pipeline, and
//! bad host use.

use std::ffi::{CStr, CString};
use std::sync::Arc;

use interaxial_core::backward_map::{BackwardMapParams, SynthesisMode, backward_maps};
use interaxial_core::confidence::{ConfidenceParams, confidence};
use interaxial_core::diffusion::{DiffusionParams, diffuse};
use interaxial_core::nuke::Eye;
use interaxial_core::retarget::Hero;
use interaxial_core::scene::SyntheticScene;
use interaxial_core::synthesis::synthesize;
use interaxial_core::{Image, Plane};
use interaxial_ofx_abi::pixels::{BitDepth, Components, PixelFormat};
use interaxial_ofx_abi::*;
use interaxial_ofx_host::testing::{Args, PropValues, Target, call_action, live_images};
use interaxial_ofx_host::{Context, HostSuites, Instance, ParamValue, Plugin, Scan, scan_offering};

const NOVEL_VIEW: &str = "org.interaxial.NovelView";
pub const WIDTH: usize = 48;
pub const HEIGHT: usize = 24;

/// A mono host without the optional memory and multithread suites (the plugin needs neither).
pub const MONO: HostSuites =
    HostSuites { nuke_planes: false, vegas_stereo: false, memory: false, multithread: false };
/// A view-aware host with the Nuke plane suite (v1, v2) only.
pub const NUKE: HostSuites = HostSuites { nuke_planes: true, ..MONO };
/// A stereo host with the Sony Vegas stereoscopic suite only.
pub const VEGAS: HostSuites = HostSuites { vegas_stereo: true, ..MONO };

/// The frame every test renders.
const TIME: f64 = 1.0;

/// Float RGBA, the format of every clip unless a test says otherwise.
pub const FLOAT_RGBA: PixelFormat = PixelFormat { depth: BitDepth::Float, components: Components::Rgba };

/// The library scanned as a host offering `suites`, with one plugin instantiated.
pub struct Session {
    pub instance: Instance,
    pub plugin: Arc<Plugin>,
    pub context: Context,
    suites: HostSuites,
    scan: Scan,
    _bundle: tempfile::TempDir,
}

/// A double-valued property.
pub fn doubles(values: &[f64]) -> PropValues {
    PropValues::Double(values.to_vec())
}

/// An int-valued property.
pub fn ints(values: &[i32]) -> PropValues {
    PropValues::Int(values.to_vec())
}

impl Session {
    fn start(context: Context, suites: HostSuites) -> Self {
        Self::start_effect(NOVEL_VIEW, context, suites)
    }

    /// Loads the library (setHost, load, describe, describe-in-context) and creates an instance
    /// of `identifier` in `context`.
    pub fn start_effect(identifier: &str, context: Context, suites: HostSuites) -> Self {
        let (bundle, root) = crate::bundle();
        let scan = scan_offering(&[root], suites);
        assert!(scan.problems.is_empty(), "{:?}", scan.problems);
        let plugin = Arc::clone(scan.find(identifier).unwrap_or_else(|err| panic!("{err}")));
        let instance = Instance::new(&plugin, Some(context)).unwrap_or_else(|err| panic!("{err}"));
        Self { instance, plugin, context, suites, scan, _bundle: bundle }
    }

    pub fn action(&self, action: &CStr, in_args: Option<&Args>, out_args: Option<&Args>) -> OfxStatus {
        self.instance.call_action(action, in_args, out_args)
    }

    /// Connects input `clip` with its views as RGBA of `depth`.
    pub fn connect(&self, clip: &str, views: &[Image], depth: BitDepth, top_down: bool) {
        let format = PixelFormat { depth, components: Components::Rgba };
        assert!(self.instance.feed(clip, TIME, views, format, top_down), "no clip {clip}");
    }

    /// Sets a parameter the way it travels (ints, booleans and choice indices as whole numbers).
    pub fn set_param(&self, name: &str, value: f64) {
        let value = match self.instance.param(name) {
            Some(ParamValue::Int(_)) => ParamValue::Int(vec![value as i32]),
            // A number-or-`auto` parameter: a string field.
            Some(ParamValue::String(_)) => {
                ParamValue::String(std::ffi::CString::new(value.to_string()).unwrap())
            }
            _ => ParamValue::Double(vec![value]),
        };
        self.instance.set_param(name, value).unwrap_or_else(|err| panic!("{err}"));
    }

    /// The text of every message the plugin posted on the instance or its descriptor.
    pub fn messages(&self) -> Vec<String> {
        let posted =
            self.instance.messages().into_iter().chain(self.plugin.descriptor_messages(self.context));
        posted.map(|(_, text)| text).collect()
    }

    /// The arguments of a render of `window` at `scale` (and `view`, if any).
    pub fn render_args(&self, window: OfxRectI, scale: f64, view: Option<i32>) -> Args {
        let args = Args::new()
            .with(kOfxPropTime, doubles(&[TIME]))
            .with(kOfxImageEffectPropRenderWindow, ints(&[window.x1, window.y1, window.x2, window.y2]))
            .with(kOfxImageEffectPropRenderScale, doubles(&[scale, scale]))
            .with(kOfxImageEffectPropFieldToRender, PropValues::String(vec![kOfxImageFieldNone.to_owned()]));
        match view {
            Some(view) => args.with(self.view_property(), ints(&[view])),
            None => args,
        }
    }

    /// The render argument naming the view: the Vegas one on a Vegas host, else Nuke's.
    pub fn view_property(&self) -> &'static CStr {
        if self.suites.vegas_stereo && !self.suites.nuke_planes {
            kOfxImageEffectPropRenderView
        } else {
            kFnOfxImageEffectPropView
        }
    }

    /// Renders `window` at `scale` (and `view`, if any) into a fresh float RGBA output of
    /// `size`; returns the status and the output (`None` if the plugin never fetched it).
    pub fn render(
        &self,
        window: OfxRectI,
        scale: f64,
        size: (usize, usize),
        view: Option<i32>,
    ) -> (OfxStatus, Option<Image>) {
        self.render_into(window, scale, size, view, FLOAT_RGBA, false)
    }

    /// [`Session::render`] into an output of `format`, top row first when `top_down`.
    pub fn render_into(
        &self,
        window: OfxRectI,
        scale: f64,
        size: (usize, usize),
        view: Option<i32>,
        format: PixelFormat,
        top_down: bool,
    ) -> (OfxStatus, Option<Image>) {
        assert!(self.instance.feed_output(TIME, size, format, top_down));
        let view_index = view.map_or(0, |view| view.max(0) as usize);
        self.instance.set_render_view(view_index);
        let args = self.render_args(window, scale, view);
        let status = self.action(kOfxImageEffectActionRender, Some(&args), None);
        (status, self.instance.output(view_index))
    }

    /// Destroys the instance and unloads the library: both must succeed, the plugin must free
    /// its instance data and release every image.
    pub fn finish(self) {
        let Self { instance, plugin, scan, _bundle, .. } = self;
        let (status, data) = instance.destroy();
        assert_eq!(status, kOfxStatOK);
        assert_eq!(data, 0, "instance data freed");
        assert_eq!(live_images(), 0, "every image released");
        interaxial_ofx_host::take_diagnostics();
        drop((plugin, scan));
        let unload_failures: Vec<String> = interaxial_ofx_host::take_diagnostics()
            .into_iter()
            .filter(|note| note.contains(kOfxActionUnload.to_str().unwrap()))
            .collect();
        assert!(unload_failures.is_empty(), "{unload_failures:?}");
    }
}

pub fn rect((width, height): (usize, usize)) -> OfxRectI {
    OfxRectI { x1: 0, y1: 0, x2: width as i32, y2: height as i32 }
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

pub fn scene(width: usize, height: usize) -> SyntheticScene {
    SyntheticScene::with_seed(width, height, 7).unwrap()
}

/// Connects the synthetic scene's RGBA pair and exact disparities as float clips; returns them
/// for the expected results.
fn connect_float_scene(session: &Session) -> (Image, Image, Plane, Plane) {
    let full = scene(WIDTH, HEIGHT);
    let (left, right) = (rgba(full.left()), rgba(full.right()));
    let (dl, dr) = (full.disparity_left(), full.disparity_right());
    connect_pair(session, &left, &right, &dl, &dr, BitDepth::Float);
    (left, right, dl, dr)
}

/// The core's `eye` map as Nuke's `.x` of its layer (the default convention of the clips).
pub fn in_nuke_convention(eye: Eye, plane: &Plane) -> Plane {
    let (width, height) = plane.size();
    Plane::from_fn(width, height, |x, y| eye.nuke_x_factor() * plane.get(x, y))
}

/// One float grey view of `plane`.
pub fn grey(plane: &Plane) -> [Image; 1] {
    [Image::from_planes(vec![plane.clone()]).unwrap()]
}

/// Connects Left, Right and both disparity clips (the core's `dl`, `dr` in the clips' default
/// Nuke convention, as float grey), every second one top row first (a negative row stride).
pub fn connect_pair(session: &Session, left: &Image, right: &Image, dl: &Plane, dr: &Plane, depth: BitDepth) {
    session.connect("Left", std::slice::from_ref(left), depth, false);
    session.connect("Right", std::slice::from_ref(right), depth, true);
    session.connect("DisparityLeft", &grey(&in_nuke_convention(Eye::Left, dl)), BitDepth::Float, false);
    session.connect("DisparityRight", &grey(&in_nuke_convention(Eye::Right, dr)), BitDepth::Float, true);
}

#[test]
fn describe_lists_contexts_depths_clips_and_parameters_from_the_declarations() {
    let _lock = crate::lock();
    // A view-aware host: one without views is offered no Filter context for the Novel View
    // (`every_effect_loads_describes_and_describes_in_its_contexts`).
    let session = Session::start(Context::General, NUKE);
    let props = session.plugin.describe_props();
    assert_eq!(
        props.strings("OfxImageEffectPropSupportedContexts"),
        ["OfxImageEffectContextGeneral", "OfxImageEffectContextFilter"]
    );
    assert_eq!(
        props.strings("OfxImageEffectPropSupportedPixelDepths"),
        ["OfxBitDepthByte", "OfxBitDepthShort", "OfxBitDepthFloat"]
    );
    assert_eq!(props.ints("uk.co.thefoundry.OfxImageEffectPropViewAware"), [1]);
    assert_eq!(props.strings("OfxPropVersionLabel"), [env!("CARGO_PKG_VERSION")]);
    assert_eq!(props.ints("OfxPropVersion"), [0, 1]);
    assert_eq!(
        props.ints("OfxImageEffectPropSupportsTiles"),
        [0],
        "a whole-frame effect asks for whole frames"
    );
    let described = session.plugin.info.context(Some(Context::General)).unwrap();
    let clips: Vec<&str> = described.clips.iter().map(|clip| clip.name.as_str()).collect();
    assert_eq!(clips, ["Left", "Right", "DisparityLeft", "DisparityRight", "Output"]);
    let clip = |name: &str| described.clips.iter().find(|clip| clip.name == name).unwrap();
    assert!(clip("DisparityLeft").optional);
    assert!(!clip("Left").optional);
    let param = |name: &str| {
        described
            .params
            .iter()
            .find(|param| param.name == name)
            .unwrap_or_else(|| panic!("{name} not defined"))
    };
    let declared = [
        &interaxial_graph::nodes::backward_maps::DECLARATION,
        &interaxial_graph::nodes::matching::DECLARATION,
        &interaxial_graph::nodes::confidence::DECLARATION,
        &interaxial_graph::nodes::diffuse::DECLARATION,
    ];
    for node in declared {
        for declaration in node.params.iter() {
            let defined = param(&declaration.name);
            assert_eq!(defined.hint, declaration.doc, "{}", declaration.name);
            // A number-or-`auto` parameter is a text field: the plugin checks its range.
            let numeric = declaration.param_type != interaxial_graph::declaration::ParamType::IntOrAuto;
            if let Some(range) = declaration.range.filter(|_| numeric) {
                assert_eq!(defined.min, [range.min], "{} ({})", declaration.name, defined.param_type);
                assert_eq!(defined.max, [range.max], "{} ({})", declaration.name, defined.param_type);
            }
        }
    }
    let alpha = param("alpha");
    assert_eq!(alpha.param_type, "OfxParamTypeDouble");
    assert_eq!(alpha.default, ParamValue::Double(vec![f64::from(BackwardMapParams::DEFAULT.alpha)]));
    let scheme = param("scheme");
    assert_eq!(scheme.param_type, "OfxParamTypeChoice");
    // The options are the declared words, as pipeline files spell them.
    assert_eq!(scheme.choices, ["paper", "stable", "exact"]);
    for bound in ["min_disparity", "max_disparity"] {
        assert_eq!(param(bound).param_type, "OfxParamTypeString", "{bound}");
        assert_eq!(param(bound).default, ParamValue::String(c"auto".into()), "{bound}: estimated by default");
    }
    let convention = param("disparity_convention");
    assert_eq!(convention.choices, ["nuke", "interaxial"]);
    assert_eq!(convention.default, ParamValue::Int(vec![0]), "nuke by default");
    let colour_space = param("colour_space");
    assert_eq!(colour_space.choices, ["auto", "linear", "srgb"]);
    assert_eq!(colour_space.default, ParamValue::Int(vec![0]), "by the host by default");
    session.finish();
}

#[test]
fn general_context_renders_the_core_pipeline_bit_for_bit_at_full_and_half_scale() {
    let _lock = crate::lock();
    let session = Session::start(Context::General, MONO);
    let (left, right, dl, dr) = connect_float_scene(&session);

    // Clip preferences: float everywhere, RGBA but on the disparity clips (one map each),
    // which keep the host's components.
    let prefs = Args::new();
    assert_eq!(session.action(kOfxImageEffectActionGetClipPreferences, None, Some(&prefs)), kOfxStatOK);
    for clip in ["Left", "Right", "DisparityLeft", "DisparityRight", "Output"] {
        assert_eq!(
            prefs.string(&format!("OfxImageClipPropDepth_{clip}")).as_deref(),
            Some("OfxBitDepthFloat")
        );
        let rgba = (!clip.starts_with("Disparity")).then_some("OfxImageComponentRGBA");
        assert_eq!(prefs.string(&format!("OfxImageClipPropComponents_{clip}")).as_deref(), rgba, "{clip}");
    }

    // Regions of interest: full rows (and, for the whole chain, whole frames).
    let roi_in = Args::new()
        .with(kOfxPropTime, doubles(&[TIME]))
        .with(kOfxImageEffectPropRegionOfInterest, doubles(&[10.0, 5.0, 20.0, 9.0]))
        .with(kOfxImageEffectPropRenderScale, doubles(&[1.0, 1.0]));
    let roi_out = Args::new();
    assert_eq!(
        session.action(kOfxImageEffectActionGetRegionsOfInterest, Some(&roi_in), Some(&roi_out)),
        kOfxStatOK
    );
    assert_eq!(roi_out.doubles("OfxImageClipPropRoI_Left"), [0.0, 0.0, WIDTH as f64, HEIGHT as f64]);

    // isIdentity: alpha 0.5 renders; alpha 0 is the Left clip, alpha 1 the Right clip.
    let identity_in = Args::new()
        .with(kOfxPropTime, doubles(&[TIME]))
        .with(kOfxImageEffectPropRenderWindow, ints(&[0, 0, WIDTH as i32, HEIGHT as i32]));
    let identity_out = Args::new();
    assert_eq!(
        session.action(kOfxImageEffectActionIsIdentity, Some(&identity_in), Some(&identity_out)),
        kOfxStatReplyDefault
    );
    for (alpha, clip) in [(0.0, "Left"), (1.0, "Right")] {
        session.set_param("alpha", alpha);
        let out = Args::new();
        assert_eq!(
            session.action(kOfxImageEffectActionIsIdentity, Some(&identity_in), Some(&out)),
            kOfxStatOK
        );
        assert_eq!(out.string("OfxPropName").as_deref(), Some(clip));
    }
    // With the right view as the hero the output is the left eye at 1 − alpha: alpha 0 puts
    // it at the right camera (the Right clip), alpha 1 at the left one; at 0.5 it renders.
    // With both eyes moved, alpha 0 puts each at the centre: no identity.
    let choice = |hero: Hero| Hero::ALL.iter().position(|&h| h == hero).unwrap() as f64;
    session.set_param("hero", choice(Hero::Right));
    session.set_param("eye", 0.0);
    for (alpha, clip) in [(0.0, Some("Right")), (1.0, Some("Left")), (0.5, None)] {
        session.set_param("alpha", alpha);
        let out = Args::new();
        let status = session.action(kOfxImageEffectActionIsIdentity, Some(&identity_in), Some(&out));
        assert_eq!(status, if clip.is_some() { kOfxStatOK } else { kOfxStatReplyDefault }, "alpha {alpha}");
        assert_eq!(out.string("OfxPropName").as_deref(), clip, "alpha {alpha}");
    }
    session.set_param("hero", choice(Hero::None));
    session.set_param("alpha", 0.0);
    let out = Args::new();
    assert_eq!(
        session.action(kOfxImageEffectActionIsIdentity, Some(&identity_in), Some(&out)),
        kOfxStatReplyDefault
    );
    session.set_param("hero", 0.0);
    session.set_param("eye", 1.0);
    session.set_param("alpha", f64::from(BackwardMapParams::DEFAULT.alpha));

    // Full scale: equal to the core pipeline, bit for bit.
    let (status, output) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), None);
    assert_eq!(status, kOfxStatOK, "{:?}", session.messages());
    let expected = core_novel_view(&left, &right, &dl, &dr);
    assert_eq!(output.unwrap(), expected);

    // A window of rows only fills those rows.
    let window = OfxRectI { x1: 5, y1: 4, x2: 30, y2: 10 };
    let (status, output) = session.render(window, 1.0, (WIDTH, HEIGHT), None);
    assert_eq!(status, kOfxStatOK);
    let rendered = output.unwrap();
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
    connect_pair(&session, &left_h, &right_h, &dl_full_units, &dr_full_units, BitDepth::Float);
    let (status, output) = session.render(rect((WIDTH / 2, HEIGHT / 2)), 0.5, (WIDTH / 2, HEIGHT / 2), None);
    assert_eq!(status, kOfxStatOK);
    let expected = core_novel_view(&left_h, &right_h, &half.disparity_left(), &half.disparity_right());
    assert_eq!(output.unwrap(), expected);
    session.finish();
}

#[test]
fn parameter_values_set_in_the_host_reach_the_core() {
    let _lock = crate::lock();
    let session = Session::start(Context::General, MONO);
    let (left, right, dl, dr) = connect_float_scene(&session);
    let paper = SynthesisMode::Paper;
    let mode_index = SynthesisMode::ALL.iter().position(|m| *m == paper).unwrap();
    session.set_param("alpha", 0.25);
    session.set_param("mode", mode_index as f64);
    session.set_param("iterations", 5.0);
    session.set_param("max_fraction", 0.2);
    let (status, output) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), None);
    assert_eq!(status, kOfxStatOK, "{:?}", session.messages());

    let maps_params = BackwardMapParams { alpha: 0.25, mode: paper, ..BackwardMapParams::DEFAULT };
    let maps = backward_maps(&dl, &dr, &maps_params).unwrap();
    let synthesis = synthesize(&left, &right, &maps).unwrap();
    let confidence_params = ConfidenceParams { max_fraction: 0.2, ..ConfidenceParams::DEFAULT };
    let artifacts = confidence(&synthesis.image, &left, &right, &maps, &confidence_params).unwrap();
    let diffusion_params = DiffusionParams { iterations: 5, ..DiffusionParams::DEFAULT };
    let expected = diffuse(&synthesis.image, &artifacts, &diffusion_params).unwrap().image;
    let rendered = output.unwrap();
    assert_eq!(rendered, expected);
    assert_ne!(rendered, core_novel_view(&left, &right, &dl, &dr), "the settings changed the result");
    session.finish();
}

/// Renders of one instance, frame after frame (each finding the planes the last one left):
/// frames of other content and of another size equal the core's allocating stages exactly.
#[test]
fn successive_renders_of_one_instance_equal_the_core_pipeline_frame_by_frame() {
    let _lock = crate::lock();
    let session = Session::start(Context::General, MONO);
    // The paper's detection: every frame has artifacts, so the diffusion changes the view.
    let paper = interaxial_core::confidence::Detection::Paper;
    let detection_index =
        interaxial_core::confidence::Detection::ALL.iter().position(|d| *d == paper).unwrap();
    session.set_param("detection", detection_index as f64);
    let confidence_params = ConfidenceParams { detection: paper, ..ConfidenceParams::DEFAULT };
    let mut last = None;
    for (width, height, seed) in
        [(WIDTH, HEIGHT, 7), (WIDTH, HEIGHT, 11), (WIDTH + 8, HEIGHT - 6, 3), (WIDTH, HEIGHT, 7)]
    {
        let what = format!("{width}x{height}, seed {seed}");
        let frame = SyntheticScene::with_seed(width, height, seed).unwrap();
        let (left, right) = (rgba(frame.left()), rgba(frame.right()));
        let (dl, dr) = (frame.disparity_left(), frame.disparity_right());
        connect_pair(&session, &left, &right, &dl, &dr, BitDepth::Float);
        let (status, output) = session.render(rect((width, height)), 1.0, (width, height), None);
        assert_eq!(status, kOfxStatOK, "{what}: {:?}", session.messages());

        let maps = backward_maps(&dl, &dr, &BackwardMapParams::DEFAULT).unwrap();
        let synthesis = synthesize(&left, &right, &maps).unwrap();
        let artifacts = confidence(&synthesis.image, &left, &right, &maps, &confidence_params).unwrap();
        let expected = diffuse(&synthesis.image, &artifacts, &DiffusionParams::DEFAULT).unwrap().image;
        assert_ne!(expected, synthesis.image, "{what}: the comparison includes the diffusion");
        let rendered = output.unwrap();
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
    let _lock = crate::lock();
    let session = Session::start(Context::General, NUKE);
    let (left, right, dl, dr) = connect_float_scene(&session);
    let identity_in =
        Args::new().with(kOfxPropTime, doubles(&[TIME])).with(kFnOfxImageEffectPropView, ints(&[0]));
    let out = Args::new();
    assert_eq!(
        session.action(kOfxImageEffectActionIsIdentity, Some(&identity_in), Some(&out)),
        kOfxStatReplyDefault
    );
    let expected = core_novel_view(&left, &right, &dl, &dr);
    for view in [0, 1] {
        let (status, output) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), Some(view));
        assert_eq!(status, kOfxStatOK);
        assert_eq!(output.unwrap(), expected, "view {view}");
    }
    session.finish();
}

#[test]
fn byte_and_short_inputs_render_to_within_one_level_of_the_core_pipeline() {
    let _lock = crate::lock();
    let session = Session::start(Context::General, MONO);
    let full = scene(WIDTH, HEIGHT);
    let (dl, dr) = (full.disparity_left(), full.disparity_right());
    for (depth, levels) in [(BitDepth::Byte, 255.0f32), (BitDepth::Short, 65535.0)] {
        let quantize = |image: &Image| {
            let image = rgba(image.clone());
            Image::from_fn(WIDTH, HEIGHT, 4, |c, x, y| {
                (image.plane(c).get(x, y).clamp(0.0, 1.0) * levels).round() / levels
            })
        };
        let (left, right) = (quantize(&full.left()), quantize(&full.right()));
        connect_pair(&session, &left, &right, &dl, &dr, depth);
        let format = PixelFormat { depth, components: Components::Rgba };
        let (status, output) =
            session.render_into(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), None, format, true);
        assert_eq!(status, kOfxStatOK);
        let expected = core_novel_view(&left, &right, &dl, &dr);
        let rendered = output.unwrap();
        let mut worst = 0.0f32;
        for c in 0..4 {
            for (got, want) in rendered.plane(c).data().iter().zip(expected.plane(c).data()) {
                worst = worst.max((got - want.clamp(0.0, 1.0)).abs());
            }
        }
        assert!(worst <= 1.0 / levels, "{depth:?}: largest error {worst}");
    }
    session.finish();
}

#[test]
fn filter_context_reads_both_views_of_source_through_the_nuke_or_vegas_suite() {
    let _lock = crate::lock();
    for suites in [NUKE, VEGAS] {
        filter_context_renders_both_views(suites);
    }
}

fn filter_context_renders_both_views(suites: HostSuites) {
    let session = Session::start(Context::Filter, suites);
    let described = session.plugin.info.context(Some(Context::Filter)).unwrap();
    let clips: Vec<&str> = described.clips.iter().map(|clip| clip.name.as_str()).collect();
    assert_eq!(clips, ["Source", "Output"]);
    let full = scene(WIDTH, HEIGHT);
    let (left, right) = (rgba(full.left()), rgba(full.right()));
    session.connect("Source", &[left.clone(), right.clone()], BitDepth::Float, false);
    session.set_param("max_disparity", (full.disparity_max().ceil() + 2.0).into());

    // Both views of Source are needed for every output view.
    let in_args = Args::new().with(kOfxPropTime, doubles(&[3.0])).with(kFnOfxImageEffectPropView, ints(&[1]));
    let out_args = Args::new();
    assert_eq!(
        session.action(kFnOfxImageEffectActionGetFrameViewsNeeded, Some(&in_args), Some(&out_args)),
        kOfxStatOK
    );
    assert_eq!(out_args.doubles("OfxImageClipPropFrameRangeView_Source"), [3.0, 3.0, 0.0, 3.0, 3.0, 1.0]);

    // isIdentity: view 0 is Source's own view; view 1 at alpha 0.5 renders.
    for (view, expected) in [(0, kOfxStatOK), (1, kOfxStatReplyDefault)] {
        let identity_in =
            Args::new().with(kOfxPropTime, doubles(&[TIME])).with(session.view_property(), ints(&[view]));
        let out = Args::new();
        assert_eq!(session.action(kOfxImageEffectActionIsIdentity, Some(&identity_in), Some(&out)), expected);
    }

    // View 0 stays the original left view; view 1 is the new view, from the matcher's disparities.
    let (status, output) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), Some(0));
    assert_eq!(status, kOfxStatOK, "{:?}", session.messages());
    assert_eq!(output.unwrap(), left, "{suites:?}");
    let (status, output) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), Some(1));
    assert_eq!(status, kOfxStatOK, "{:?}", session.messages());
    let pair = crate::stages::matched(&left, &right, full.disparity_max().ceil() as i32 + 2);
    assert_eq!(output.unwrap(), core_novel_view(&left, &right, &pair.left, &pair.right), "{suites:?}");
    session.finish();
}

#[test]
fn bad_host_use_gets_status_codes_and_messages_not_crashes() {
    let _lock = crate::lock();
    let session = Session::start(Context::General, MONO);
    let full_window = session.render_args(rect((WIDTH, HEIGHT)), 1.0, None);
    // Render on the descriptor (no instance) and on a null handle.
    let plugin = &session.plugin;
    let on_descriptor = Target::Descriptor(Context::General);
    let render = Some(kOfxImageEffectActionRender);
    let status = call_action(plugin, on_descriptor, render, Some(&full_window), None);
    assert_eq!(status, kOfxStatErrBadHandle);
    assert!(session.messages().iter().any(|m| m.contains("instance")), "{:?}", session.messages());
    assert_eq!(call_action(plugin, Target::Null, render, Some(&full_window), None), kOfxStatErrBadHandle);
    // Null arguments, a null action, unknown actions.
    assert_eq!(session.action(kOfxImageEffectActionRender, None, None), kOfxStatErrBadHandle);
    let on_instance = Target::Instance(&session.instance);
    assert_eq!(call_action(plugin, on_instance, None, None, None), kOfxStatErrValue);
    assert_eq!(session.action(c"OfxActionNoSuchThing", None, None), kOfxStatReplyDefault);
    assert_eq!(session.action(kOfxActionPurgeCaches, None, None), kOfxStatReplyDefault);

    // Nothing connected yet: a status, not a crash.
    let (status, _) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), None);
    assert_ne!(status, kOfxStatOK);

    // Zero-size window.
    let full = scene(WIDTH, HEIGHT);
    let (left, right) = (rgba(full.left()), rgba(full.right()));
    connect_pair(&session, &left, &right, &full.disparity_left(), &full.disparity_right(), BitDepth::Float);
    let (status, _) = session.render(OfxRectI { x1: 4, y1: 4, x2: 4, y2: 9 }, 1.0, (WIDTH, HEIGHT), None);
    assert_eq!(status, kOfxStatErrValue);

    // Wrong depth: half floats are not supported.
    session.connect("Left", &[Image::zeros(WIDTH, HEIGHT, 4)], BitDepth::Half, false);
    let (status, _) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), None);
    assert_eq!(status, kOfxStatErrUnsupported);

    // An out-of-range parameter value from the host names the parameter.
    session.connect("Left", &[left], BitDepth::Float, false);
    assert!(session.instance.set_param_unchecked("alpha", ParamValue::Double(vec![7.0])));
    session.instance.clear_messages();
    let (status, _) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), None);
    assert_eq!(status, kOfxStatErrValue);
    assert!(session.instance.messages().iter().any(|(_, m)| m.contains("alpha")), "{:?}", session.messages());
    session.set_param("alpha", 0.5);

    // Unknown clip: an instance the host built without the Right clip.
    session.instance.remove_clip("Right");
    let (status, _) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), None);
    assert_eq!(status, kOfxStatErrUnknown);
    session.finish();
}

#[test]
fn the_library_exports_exactly_the_two_openfx_entry_points() {
    let path = crate::library_path();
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

/// Every effect passes the scan (entry points, `OfxImageEffectPluginAPI` version 1, load,
/// describe, describe-in-context), describes itself in each context it declares, and refuses one
/// it does not.
#[test]
fn every_effect_loads_describes_and_describes_in_its_contexts() {
    let _lock = crate::lock();
    let (_bundle, root) = crate::bundle();
    let scan = scan_offering(&[root], MONO);
    assert!(scan.problems.is_empty(), "{:?}", scan.problems);
    let ids: Vec<&str> = scan.plugins.iter().map(|plugin| plugin.info.identifier.as_str()).collect();
    for id in [
        "org.interaxial.NovelView",
        "org.interaxial.NovelViewPacked",
        "org.interaxial.match",
        "org.interaxial.diffuse",
    ] {
        assert!(ids.contains(&id), "{id} missing from {ids:?}");
    }
    for plugin in &scan.plugins {
        let declared = plugin.describe_props().strings("OfxImageEffectPropSupportedContexts");
        assert!(!declared.is_empty(), "{}", plugin.info.identifier);
        for context in declared {
            let (status, clips) = plugin.describe_in_context(&CString::new(context.clone()).unwrap());
            assert_eq!(status, kOfxStatOK, "{context}");
            assert!(clips.iter().any(|clip| clip == "Output"), "{context}: {clips:?}");
        }
        // A context it did not declare is refused, quietly (hosts show messages to users).
        let (status, messages) = plugin.describe_in_context_messages(kOfxImageEffectContextGenerator);
        assert_eq!(status, kOfxStatErrUnsupported);
        assert!(messages.is_empty(), "{}: {messages:?}", plugin.info.identifier);
    }
    // In a host without views (MLT) only the packed-stereo effect offers the Filter context:
    // the others read both views of their Source clip, which such a host cannot give.
    assert_eq!(filter_context_effects(&scan), ["org.interaxial.NovelViewPacked"]);
    interaxial_ofx_host::take_diagnostics();
    drop(scan);
    let notes = interaxial_ofx_host::take_diagnostics();
    assert!(!notes.iter().any(|note| note.contains("OfxActionUnload")), "{notes:?}");

    // In a view-aware host the Novel View and the matcher (which reads only the two views of
    // its Source clip) offer it too.
    for suites in [NUKE, VEGAS] {
        let (_bundle, root) = crate::bundle();
        let scan = scan_offering(&[root], suites);
        assert_eq!(
            filter_context_effects(&scan),
            ["org.interaxial.NovelView", "org.interaxial.NovelViewPacked", "org.interaxial.match"],
            "{suites:?}"
        );
    }
}

/// The effects that declare the Filter context and describe themselves in it, quietly.
fn filter_context_effects(scan: &interaxial_ofx_host::Scan) -> Vec<&str> {
    scan.plugins
        .iter()
        .filter(|plugin| {
            let declared = plugin.describe_props().strings("OfxImageEffectPropSupportedContexts");
            let (status, messages) = plugin.describe_in_context_messages(kOfxImageEffectContextFilter);
            assert!(messages.is_empty(), "{}: {messages:?}", plugin.info.identifier);
            assert_eq!(
                declared.iter().any(|context| context == "OfxImageEffectContextFilter"),
                status == kOfxStatOK,
                "{}: declared {declared:?}, described with {status}",
                plugin.info.identifier
            );
            status == kOfxStatOK
        })
        .map(|plugin| plugin.info.identifier.as_str())
        .collect()
}

/// Renders the whole frame (of `view`, if any) and checks the status.
fn render_frame(session: &Session, view: Option<i32>) -> Image {
    let (status, output) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), view);
    assert_eq!(status, kOfxStatOK, "{:?}", session.messages());
    output.unwrap()
}

/// Attaches Nuke's disparity planes holding the core's `dl`, `dr` to `clip`: `disparityR`
/// (`−d_l`) and `disparityL` (`d_r`), x in R.
fn attach_nuke_planes(session: &Session, clip: &str, dl: &Plane, dr: &Plane) {
    for (plane, eye, map) in [
        (kFnOfxImagePlaneStereoDisparityRight, Eye::Left, dl),
        (kFnOfxImagePlaneStereoDisparityLeft, Eye::Right, dr),
    ] {
        let [image] = grey(&in_nuke_convention(eye, map));
        let plane = plane.to_str().unwrap();
        session.instance.attach_plane(clip, plane, image).unwrap_or_else(|err| panic!("{err}"));
    }
}

/// Every disparity source gives the core pipeline's view bit for bit: disparity clips in the
/// Nuke convention (the default) and in the core's, which win over planes; then, without
/// disparity clips, Nuke's disparity planes of the source clip (Left, or the stereo Source).
#[test]
fn disparity_clips_in_both_conventions_and_nuke_planes_give_the_core_pipeline_bit_for_bit() {
    let _lock = crate::lock();
    let full = scene(WIDTH, HEIGHT);
    let (left, right) = (rgba(full.left()), rgba(full.right()));
    let (dl, dr) = (full.disparity_left(), full.disparity_right());
    let expected = core_novel_view(&left, &right, &dl, &dr);

    let session = Session::start(Context::General, NUKE);
    connect_pair(&session, &left, &right, &dl, &dr, BitDepth::Float);
    assert_eq!(render_frame(&session, None), expected, "Nuke-convention clips");
    session.set_param("disparity_convention", 1.0);
    session.connect("DisparityLeft", &grey(&dl), BitDepth::Float, false);
    session.connect("DisparityRight", &grey(&dr), BitDepth::Float, false);
    assert_eq!(render_frame(&session, None), expected, "core-convention clips");
    // Planes of other disparities on the source clip: the connected clips come first.
    let zeros = Plane::zeros(WIDTH, HEIGHT);
    attach_nuke_planes(&session, "Left", &zeros, &zeros);
    assert_eq!(render_frame(&session, None), expected, "the clips win over the planes");
    session.finish();

    let session = Session::start(Context::General, NUKE);
    session.connect("Left", std::slice::from_ref(&left), BitDepth::Float, false);
    session.connect("Right", std::slice::from_ref(&right), BitDepth::Float, false);
    attach_nuke_planes(&session, "Left", &dl, &dr);
    assert_eq!(render_frame(&session, None), expected, "planes of the Left clip");
    session.finish();

    let session = Session::start(Context::Filter, NUKE);
    session.connect("Source", &[left.clone(), right.clone()], BitDepth::Float, false);
    attach_nuke_planes(&session, "Source", &dl, &dr);
    assert_eq!(render_frame(&session, Some(1)), expected, "planes of the stereo Source clip");
    session.finish();
}
