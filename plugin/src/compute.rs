//! What the effects compute: the graph's own node implementations (looked up in the built-in
//! catalog and run on one frame), with parameter values read by the names the node
//! declarations give them. The Novel View runs its four stages (backward maps, synthesis,
//! confidence, diffusion) through the core's [`Frame`], with core parameters built by the
//! nodes' own `core_params`: the same core code the nodes call, on planes an effect instance
//! keeps from render to render ([`FrameStore`]).

use std::collections::BTreeMap;
use std::ops::{Deref, DerefMut};
use std::path::Path;
use std::sync::{Arc, Mutex, MutexGuard, OnceLock, TryLockError};

use interaxial_core::colour::{srgb_decode, srgb_encode};
use interaxial_core::frame::{Frame, FrameParams};
use interaxial_core::matcher::MatchParams;
use interaxial_core::{Image, Plane};
use interaxial_graph::check::check_param_value;
use interaxial_graph::declaration::{DefaultValue, ParamDeclaration};
use interaxial_graph::node::{Catalog, NodeContext, ParamProblem};
use interaxial_graph::nodes::backward_maps::BackwardMapsNode;
use interaxial_graph::nodes::confidence::Confidence;
use interaxial_graph::nodes::diffuse::Diffuse;
use interaxial_graph::nodes::matching::MAX_DISPARITY;
use interaxial_graph::value::{ParamValue, Params, Value};
use rayon::prelude::*;

use crate::error::{Failure, Result};

/// The parameter values of one render, by declaration name, as the graph's values.
#[derive(Debug, Clone, Default)]
pub struct Settings {
    values: Vec<(String, ParamValue)>,
}

impl Settings {
    /// Every parameter at its declared default.
    pub fn defaults(params: &[ParamDeclaration]) -> Self {
        let values = params
            .iter()
            .filter_map(|param| {
                let value = match &param.default {
                    DefaultValue::Number(value) => ParamValue::Number(*value),
                    DefaultValue::Bool(value) => ParamValue::Bool(*value),
                    DefaultValue::Text(value) => ParamValue::Text(value.to_string()),
                    DefaultValue::Required => return None,
                };
                Some((param.name.to_string(), value))
            })
            .collect();
        Self { values }
    }

    /// Sets a value after checking it against its declaration.
    pub fn set(&mut self, param: &ParamDeclaration, value: ParamValue) -> Result<()> {
        check_param_value(param, &value)
            .map_err(|message| Failure::new(interaxial_ofx_abi::kOfxStatErrValue, message))?;
        match self.values.iter_mut().find(|(name, _)| *name == param.name) {
            Some((_, slot)) => *slot = value,
            None => self.values.push((param.name.to_string(), value)),
        }
        Ok(())
    }

    fn get(&self, name: &str) -> Result<&ParamValue> {
        self.values
            .iter()
            .find(|(known, _)| known == name)
            .map(|(_, value)| value)
            .ok_or_else(|| Failure::failed(format!("parameter `{name}` has no value")))
    }

    pub fn number(&self, name: &str) -> Result<f64> {
        match self.get(name)? {
            ParamValue::Number(value) => Ok(*value),
            other => Err(Failure::failed(format!("parameter `{name}` is {other:?}, not a number"))),
        }
    }

    pub fn word(&self, name: &str) -> Result<&str> {
        match self.get(name)? {
            ParamValue::Text(value) => Ok(value),
            other => Err(Failure::failed(format!("parameter `{name}` is {other:?}, not a choice"))),
        }
    }
}

impl Settings {
    /// The settings as the graph's parameter values. `scale` is the render scale: a given
    /// search range, in pixels of the full-resolution frame, shrinks with it (outwards).
    fn graph_params(&self, scale: f64) -> Params {
        let mut params = Params::default();
        for (name, value) in &self.values {
            let value = match value {
                ParamValue::Number(number) if name == MAX_DISPARITY.name => {
                    ParamValue::Number((number * scale).ceil())
                }
                ParamValue::Number(number) if name == MatchParams::MIN_DISPARITY.name => {
                    ParamValue::Number((number * scale).floor())
                }
                other => other.clone(),
            };
            params.insert(name.clone(), value);
        }
        params
    }
}

fn catalog() -> &'static Catalog {
    static CATALOG: OnceLock<Catalog> = OnceLock::new();
    CATALOG.get_or_init(Catalog::builtin)
}

/// The inputs of one node, by port name.
pub type Inputs = BTreeMap<String, Value>;

/// What the nodes of one render said, each line prefixed with its node type.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Remarks {
    /// Signs that a result may be wrong: posted as warnings.
    pub warnings: Vec<String>,
    /// What a node chose (the disparity range it searched): posted as log messages.
    pub notes: Vec<String>,
}

/// Runs the built-in node `type_name` on `inputs`; returns its outputs by port name, and adds
/// its warnings and notes to `remarks`.
pub fn run_node(
    type_name: &str,
    inputs: Inputs,
    settings: &Settings,
    scale: f64,
    remarks: &mut Remarks,
) -> Result<Vec<(String, Value)>> {
    let kind = catalog()
        .find(type_name)
        .ok_or_else(|| Failure::failed(format!("node type `{type_name}` is not built in")))?;
    let params = settings.graph_params(scale);
    kind.check_params(&params).map_err(bad_param)?;
    let demanded: Vec<String> = kind.declaration().outputs.iter().map(|port| port.name.to_string()).collect();
    let mut context = NodeContext::new(type_name, None, &params, Path::new("."), &demanded, inputs);
    pooled(|| kind.run(&mut context)).map_err(|error| Failure::failed(format!("{type_name}: {error}")))?;
    remarks.warnings.extend(context.warnings.drain(..).map(|warning| format!("{type_name}: {warning}")));
    remarks.notes.extend(context.notes.drain(..).map(|note| format!("{type_name}: {note}")));
    Ok(context.take_outputs())
}

/// A parameter value a node refuses, as the OpenFX error for a bad value.
fn bad_param(problem: ParamProblem) -> Failure {
    Failure::new(interaxial_ofx_abi::kOfxStatErrValue, problem.message)
}

/// Output `port` of a node's outputs.
fn output(outputs: Vec<(String, Value)>, port: &str) -> Result<Value> {
    outputs
        .into_iter()
        .find(|(name, _)| name == port)
        .map(|(_, value)| value)
        .ok_or_else(|| Failure::failed(format!("no output `{port}`")))
}

/// The four stages' parameters, each built by its node from the settings (one declaration
/// per node: names, defaults, ranges and checks are the nodes').
fn frame_params(settings: &Settings, scale: f64) -> Result<FrameParams> {
    let params = settings.graph_params(scale);
    Ok(FrameParams {
        maps: BackwardMapsNode::core_params(&params).map_err(bad_param)?,
        confidence: Confidence::core_params(&params).map_err(bad_param)?,
        diffusion: Diffuse::core_params(&params).map_err(bad_param)?,
    })
}

/// A disparity map on a node output.
fn disparity(outputs: Vec<(String, Value)>, port: &str) -> Result<Arc<Plane>> {
    match output(outputs, port)? {
        Value::Disparity(plane) => Ok(plane),
        other => {
            Err(Failure::failed(format!("match gave {} on `{port}`, not a disparity", other.port_type())))
        }
    }
}

/// The Novel View: disparities (given, or from the `match` node), then backward maps,
/// synthesis, confidence and diffusion through `frame`. Equals the chain of the
/// `backward_maps`, `synthesize`, `confidence` and `diffuse` nodes bit for bit. Returns the
/// new right view, its planes taken from `frame`: hand them back with [`keep_view`]. Adds the
/// stages' warnings and notes to `remarks`.
pub fn novel_view(
    left: &Arc<Image>,
    right: &Arc<Image>,
    disparities: Option<(&Plane, &Plane)>,
    settings: &Settings,
    scale: f64,
    frame: &mut Frame,
    remarks: &mut Remarks,
) -> Result<Image> {
    let params = frame_params(settings, scale)?;
    let matched;
    let (disparity_left, disparity_right) = match disparities {
        Some(pair) => pair,
        None => {
            let inputs = Inputs::from([
                ("left".to_owned(), Value::Image(left.clone())),
                ("right".to_owned(), Value::Image(right.clone())),
            ]);
            let outputs = run_node("match", inputs, settings, scale, remarks)?;
            matched = (disparity(outputs.clone(), "disparity_left")?, disparity(outputs, "disparity_right")?);
            (&*matched.0, &*matched.1)
        }
    };
    let stats = pooled(|| frame.run(left, right, disparity_left, disparity_right, &params))
        .map_err(|error| Failure::failed(format!("novel view: {error}")))?;
    remarks.warnings.extend(stats.warnings.into_iter().map(|warning| format!("diffuse: {warning}")));
    Ok(std::mem::replace(&mut frame.synthesis.image, Image::zeros(0, 0, 0)))
}

/// `image` in scene-linear values: its colour channels (the first three of RGB or RGBA; alpha
/// and Alpha-only images stay) sRGB-decoded when `encoded`, else as they are.
pub fn decode(image: &mut Image, encoded: bool) {
    map_colour(image, encoded, srgb_decode);
}

/// The inverse of [`decode`]: a linear image back in the host's encoding.
pub fn encode(image: &mut Image, encoded: bool) {
    map_colour(image, encoded, srgb_encode);
}

fn map_colour(image: &mut Image, apply: bool, curve: fn(f32) -> f32) {
    if apply && image.channels() >= 3 {
        pooled(|| {
            for plane in image.planes_mut().iter_mut().take(3) {
                plane.data_mut().par_iter_mut().for_each(|value| *value = curve(*value));
            }
        });
    }
}

/// Gives a view [`novel_view`] took from `frame` back to it: its planes are the next
/// render's to fill (whatever they hold is overwritten). Does nothing when the frame still
/// has a view or when the value is not an image only this render holds.
pub fn keep_view(frame: &mut Frame, view: Value) {
    let taken = frame.synthesis.image.channels() == 0;
    if let (true, Value::Image(image)) = (taken, view)
        && let Ok(image) = Arc::try_unwrap(image)
    {
        frame.synthesis.image = image;
    }
}

/// The planes one effect instance reuses from render to render: the four stages' [`Frame`]
/// and the inputs read from the host.
#[derive(Debug)]
pub struct Kept {
    /// The four stages' planes.
    pub frame: Frame,
    /// The left and right views as last read (shared with a node while it runs).
    pub left: Arc<Image>,
    pub right: Arc<Image>,
    /// The left and right disparity maps as last read.
    pub disparities: (Plane, Plane),
}

impl Default for Kept {
    fn default() -> Self {
        let empty = || Arc::new(Image::zeros(0, 0, 0));
        Self { frame: Frame::new(), left: empty(), right: empty(), disparities: Default::default() }
    }
}

/// The planes one effect instance reuses from render to render.
#[derive(Debug, Default)]
pub struct FrameStore(Mutex<Kept>);

/// The planes of one render: the instance's own, or fresh ones.
#[derive(Debug)]
pub enum FrameSlot<'a> {
    /// The instance's planes, held for this render.
    Kept(MutexGuard<'a, Kept>),
    /// Planes of this render only (another render holds the instance's).
    Fresh(Box<Kept>),
}

impl FrameStore {
    /// The instance's planes, or fresh ones while another render (hosts may render frames
    /// concurrently) holds them. A lock poisoned by a render that panicked (the panic was
    /// caught at the FFI edge) is taken over with fresh planes: never a panic here.
    pub fn take(&self) -> FrameSlot<'_> {
        match self.0.try_lock() {
            Ok(kept) => FrameSlot::Kept(kept),
            Err(TryLockError::WouldBlock) => FrameSlot::Fresh(Box::default()),
            Err(TryLockError::Poisoned(poisoned)) => {
                let mut kept = poisoned.into_inner();
                *kept = Kept::default();
                self.0.clear_poison();
                FrameSlot::Kept(kept)
            }
        }
    }
}

impl Deref for FrameSlot<'_> {
    type Target = Kept;

    fn deref(&self) -> &Kept {
        match self {
            Self::Kept(kept) => kept,
            Self::Fresh(kept) => kept,
        }
    }
}

impl DerefMut for FrameSlot<'_> {
    fn deref_mut(&mut self) -> &mut Kept {
        match self {
            Self::Kept(kept) => kept,
            Self::Fresh(kept) => kept,
        }
    }
}

/// Runs `work` (conversions, stages: the parallel parts of a render, never a call to the
/// host) on the plugin's render pool: its own, of as many threads as the host's multithread
/// suite offers CPUs (at most the machine's), built once; rayon's global pool when the host
/// has no such suite, when it offers as many threads as that pool has, or when a pool cannot
/// be built. Either way every render's threads are one bounded set.
pub fn pooled<R: Send>(work: impl FnOnce() -> R + Send) -> R {
    static POOL: OnceLock<Option<rayon::ThreadPool>> = OnceLock::new();
    let pool = POOL.get_or_init(|| {
        let machine = std::thread::available_parallelism().map_or(1, |n| n.get());
        let threads = crate::host_suites::suites().ok()?.cpus?.clamp(1, machine);
        if threads == rayon::current_num_threads() {
            return None;
        }
        let name = |index| format!("interaxial-render-{index}");
        rayon::ThreadPoolBuilder::new().num_threads(threads).thread_name(name).build().ok()
    });
    match pool {
        Some(pool) => pool.install(work),
        None => work(),
    }
}

/// How many rows above and below the render window the built-in node `type_name` needs, or
/// `None` when its result at a pixel depends on the whole frame (the node's own
/// [`NodeKind::vertical_reach`](interaxial_graph::node::NodeKind::vertical_reach)).
pub fn vertical_reach(type_name: &str) -> Option<usize> {
    catalog().find(type_name).and_then(|kind| kind.vertical_reach())
}

#[cfg(test)]
mod tests {
    use super::*;
    use interaxial_core::scene::SyntheticScene;

    /// The Novel View chain node by node, as a pipeline file wires it: what a render through
    /// a [`Frame`] must equal. Also says whether the diffusion changed the synthesized view.
    fn node_chain(
        left: &Arc<Image>,
        right: &Arc<Image>,
        disparities: Option<(Plane, Plane)>,
        settings: &Settings,
    ) -> (Image, bool) {
        let (left, right) = (Value::Image(left.clone()), Value::Image(right.clone()));
        let port = |name: &str, value: &Value| (name.to_owned(), value.clone());
        let run = |node: &str, inputs: Vec<(String, Value)>| {
            run_node(node, inputs.into_iter().collect(), settings, 1.0, &mut Remarks::default()).unwrap()
        };
        let (disparity_left, disparity_right) = match disparities {
            Some((dl, dr)) => (Value::Disparity(Arc::new(dl)), Value::Disparity(Arc::new(dr))),
            None => {
                let outputs = run("match", vec![port("left", &left), port("right", &right)]);
                (
                    output(outputs.clone(), "disparity_left").unwrap(),
                    output(outputs, "disparity_right").unwrap(),
                )
            }
        };
        let maps = run(
            "backward_maps",
            vec![port("disparity_left", &disparity_left), port("disparity_right", &disparity_right)],
        );
        let maps = output(maps, "maps").unwrap();
        let pair_and_maps = vec![port("left", &left), port("right", &right), port("maps", &maps)];
        let image = output(run("synthesize", pair_and_maps.clone()), "image").unwrap();
        let mut inputs = pair_and_maps;
        inputs.push(port("image", &image));
        let artifacts = output(run("confidence", inputs), "confidence").unwrap();
        let diffused = run("diffuse", vec![port("image", &image), port("confidence", &artifacts)]);
        match (output(diffused, "image").unwrap(), image) {
            (Value::Image(diffused), Value::Image(image)) => {
                let changed = diffused != image;
                (Arc::unwrap_or_clone(diffused), changed)
            }
            (other, _) => panic!("diffuse gave {}", other.port_type()),
        }
    }

    fn settings(changes: &[(&str, ParamValue)]) -> Settings {
        let params = &crate::effects::effects()[0].params;
        let mut settings = Settings::defaults(params);
        for (name, value) in changes {
            let param = params.iter().find(|param| param.name == *name).unwrap();
            settings.set(param, value.clone()).unwrap();
        }
        settings
    }

    fn bits(image: &Image) -> Vec<Vec<u32>> {
        image.planes().iter().map(|plane| plane.data().iter().map(|v| v.to_bits()).collect()).collect()
    }

    /// Frames of other content, size and settings through one [`Frame`] (each finding the
    /// last one's planes) equal the node chain bit for bit, with given and matched disparities.
    #[test]
    fn novel_view_through_one_frame_equals_the_node_chain() {
        let word = |text: &str| ParamValue::Text(text.to_owned());
        // Size, seed, setting changes, whether the diffusion changes the view (`None`: the
        // consistent detection may or may not find artifacts).
        let paper = ("detection", word("paper"));
        let frames = [
            (64, 48, 7, vec![], None),
            (
                64,
                48,
                11,
                vec![("alpha", ParamValue::Number(0.3)), ("mode", word("paper")), paper.clone()],
                Some(true),
            ),
            (40, 30, 3, vec![paper, ("iterations", ParamValue::Number(5.0))], Some(true)),
            // An all-zero artifact map: the diffuse node skips, the frame diffuses nothing.
            (40, 30, 5, vec![("max_fraction", ParamValue::Number(0.0))], Some(false)),
            (40, 30, 9, vec![("alpha", ParamValue::Number(0.0))], Some(false)),
        ];
        let mut frame = Frame::new();
        for (width, height, seed, mut changes, diffuses) in frames {
            let scene = SyntheticScene::with_seed(width, height, seed).unwrap();
            changes
                .push(("max_disparity", ParamValue::Number(f64::from(scene.disparity_max().ceil()) + 2.0)));
            let settings = settings(&changes);
            // A bright blotch in the right view only: the views disagree there (artifacts).
            let mut right = scene.right();
            for plane in right.planes_mut() {
                for (x, y) in (20..27).flat_map(|x| (8..14).map(move |y| (x, y))) {
                    plane.set(x, y, plane.get(x, y) + 0.8);
                }
            }
            let (left, right) = (Arc::new(scene.left()), Arc::new(right));
            for matched in [false, true] {
                let what = format!("{width}x{height} seed {seed} {changes:?} matched {matched}");
                // A patch of the left disparities off by 5 px: an artifact the detection finds.
                let damaged = Plane::from_fn(width, height, |x, y| match (x * 7 + y * 3) % 29 {
                    0 => f32::NAN,
                    _ if (12..26).contains(&x) && (6..18).contains(&y) => {
                        scene.disparity_left().get(x, y) + 5.0
                    }
                    _ => scene.disparity_left().get(x, y),
                });
                let given = (damaged, scene.disparity_right());
                let disparities = (!matched).then_some((&given.0, &given.1));
                let (expected, diffused) =
                    node_chain(&left, &right, disparities.map(|(l, r)| (l.clone(), r.clone())), &settings);
                if let Some(diffuses) = diffuses {
                    assert_eq!(diffused, diffuses, "{what}: the diffusion changed the view");
                }
                let view = novel_view(
                    &left,
                    &right,
                    disparities,
                    &settings,
                    1.0,
                    &mut frame,
                    &mut Remarks::default(),
                )
                .unwrap();
                assert_eq!(view.size(), (width, height), "{what}");
                assert!(bits(&view) == bits(&expected), "{what}: differs from the node chain");
                keep_view(&mut frame, Value::Image(Arc::new(view)));
                assert_eq!(frame.view().size(), (width, height), "{what}: the view's planes are kept");
            }
        }
    }

    #[test]
    fn a_bad_parameter_is_a_value_error_naming_it() {
        let scene = SyntheticScene::with_seed(16, 8, 1).unwrap();
        let (left, right) = (Arc::new(scene.left()), Arc::new(scene.right()));
        let mut bad = settings(&[]);
        bad.values.retain(|(name, _)| name != "iterations");
        bad.values.push(("iterations".to_owned(), ParamValue::Number(2.5)));
        let given = (scene.disparity_left(), scene.disparity_right());
        let pair = Some((&given.0, &given.1));
        let failure = novel_view(&left, &right, pair, &bad, 1.0, &mut Frame::new(), &mut Remarks::default())
            .unwrap_err();
        assert_eq!(failure.status, interaxial_ofx_abi::kOfxStatErrValue);
        assert!(failure.message.contains("iterations"), "{}", failure.message);
    }

    #[test]
    fn a_held_frame_gives_a_fresh_one_and_a_poisoned_one_is_taken_over() {
        let store = FrameStore::default();
        let mut held = store.take();
        assert!(matches!(held, FrameSlot::Kept(_)));
        held.frame.confidence = Plane::filled(4, 2, 1.0);
        assert!(matches!(store.take(), FrameSlot::Fresh(_)), "another render holds the frame");
        drop(held);
        assert_eq!(store.take().frame.confidence.size(), (4, 2), "the planes stay for the next render");

        let panicked = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let _held = store.take();
            panic!("a render panicked");
        }));
        assert!(panicked.is_err());
        let frame = store.take();
        assert!(matches!(frame, FrameSlot::Kept(_)), "the poisoned frame is taken over");
        assert_eq!(frame.frame.confidence.size(), (0, 0), "with fresh planes");
    }
}
