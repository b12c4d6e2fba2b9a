//! The `ofx` node type of the graph: `type = "ofx"`, `plugin = "<identifier>"` (optionally
//! `path`, a folder searched before the default search path, `context`, and `version` when a
//! binary holds several versions of one plugin).
//!
//! The plugin's clips become image ports named exactly as the clips (`Source`, `Output`,
//! `Left`…). Every input clip also has a `<clip>_right` input and the node an `Output_right`
//! output: a stereo input is rendered in both views, a view-aware plugin fetching either view
//! through the Nuke plane suite, any other through the Vegas stereoscopic suite or, simply,
//! seeing each view in turn. A view-aware General-context plugin (a joiner of Left and Right
//! clips) makes two views from mono inputs; for any other, `Output_right` of mono inputs is
//! refused when the graph is checked. Its parameters become node parameters with their
//! declared defaults and ranges; 2D/3D and colour parameters become one parameter per component
//! (`offset_x`, `offset_y`; `colour_r` … `colour_a`).
//!
//! A plugin with temporal clip access (FrameHold, TimeOffset, Retime…) gets its clips at any
//! frame of the shot during a run: `clipGetImage` at another time is served by the graph, the
//! upstream of the clip's input evaluated at that frame through the runner (see
//! `interaxial_graph::other_frames`, which keeps the last values asked for); times outside the
//! shot read its nearest end.

use std::borrow::Cow;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use interaxial_core::{Image, Plane};
use interaxial_graph::declaration::{
    Channels, DefaultValue, NodeDeclaration, ParamDeclaration, ParamType, PortDeclaration, PortType,
    ValueRange,
};
use interaxial_graph::error::NodeError;
use interaxial_graph::node::{NodeContext, NodeFamily, NodeKind, ParamProblem};
use interaxial_graph::other_frames::OtherFrames;
use interaxial_graph::value::{Interpolation as GraphInterpolation, ParamValue as GraphValue, Params, Value};

use crate::Curve;
use crate::effect::{ParamValue, ValueShape, lock};
use crate::instance::{Instance, RenderRequest};
use crate::plugin::{Context, ContextInfo, ParamInfo, Plugin, Scan, scan};
use crate::props::c_string;
use crate::time::{FrameCache, FrameSource, Interpolation, Keyframes};

/// The type name pipeline files use.
pub const TYPE_NAME: &str = "ofx";
/// Suffix of the right-view ports of view-aware plugins.
pub const RIGHT_SUFFIX: &str = "_right";
const OUTPUT: &str = "Output";
const OUTPUT_RIGHT: &str = "Output_right";

/// The `ofx` family: resolves each node to the node type of the plugin it names.
#[derive(Debug)]
pub struct OfxFamily {
    roots: Vec<PathBuf>,
    scans: Mutex<HashMap<Vec<PathBuf>, Arc<Scan>>>,
}

impl OfxFamily {
    /// A family searching `roots` (after a node's own `path`).
    pub fn new(roots: Vec<PathBuf>) -> Self {
        Self { roots, scans: Mutex::new(HashMap::new()) }
    }

    /// A family searching the default path (`OFX_PLUGIN_PATH`, then `/usr/OFX/Plugins`).
    pub fn with_default_path() -> Self {
        Self::new(crate::discovery::default_search_roots())
    }

    /// The scan of `roots`, done once.
    pub fn scan(&self, roots: &[PathBuf]) -> Arc<Scan> {
        let mut scans = lock(&self.scans);
        Arc::clone(scans.entry(roots.to_vec()).or_insert_with(|| Arc::new(scan(roots))))
    }
}

impl NodeFamily for OfxFamily {
    fn type_name(&self) -> &str {
        TYPE_NAME
    }

    fn resolve(
        &self,
        setting: &dyn Fn(&str) -> Option<String>,
        base_dir: &Path,
    ) -> Result<Arc<dyn NodeKind>, String> {
        let identifier = setting("plugin").ok_or("an `ofx` node needs `plugin = \"<identifier>\"`")?;
        let mut roots = Vec::new();
        if let Some(path) = setting("path").filter(|p| !p.is_empty()) {
            roots.push(base_dir.join(path));
        }
        roots.extend(self.roots.iter().cloned());
        let scan = self.scan(&roots);
        let plugin = scan.find_version(&identifier, setting("version").as_deref()).map_err(|err| {
            let known: Vec<&str> = scan.plugins.iter().map(|p| p.info.identifier.as_str()).collect();
            let known = if known.is_empty() { "none".to_owned() } else { known.join(", ") };
            format!("{err}; plugins found: {known}")
        })?;
        let context = match setting("context") {
            Some(text) => Some(
                Context::from_short_name(&text)
                    .ok_or_else(|| format!("`context` must be `general` or `filter`, not `{text}`"))?,
            ),
            None => None,
        };
        Ok(Arc::new(OfxNode::new(plugin, context)?))
    }
}

/// How one OFX parameter is spelled in the graph.
#[derive(Debug, Clone)]
struct ParamMapping {
    ofx_name: String,
    shape: ValueShape,
    kind: MappedKind,
    /// The graph parameter of each component (one for scalars).
    graph_names: Vec<String>,
}

#[derive(Debug, Clone, PartialEq)]
enum MappedKind {
    Number,
    Bool,
    Choice(Vec<String>),
    Text,
    /// A parametric parameter: one text parameter per curve (`"x y, x y"`), with its default.
    Curves(Vec<Curve>),
}

/// The node type of one plugin in one context.
#[derive(Debug)]
pub struct OfxNode {
    plugin: Arc<Plugin>,
    context: Context,
    declaration: NodeDeclaration,
    params: Vec<ParamMapping>,
    /// Input clips (without the output).
    clips: Vec<String>,
    /// Idle instances (frames may render in parallel, one instance each).
    pool: Mutex<Vec<Instance>>,
    /// For a plugin reading other frames (temporal clip access) run outside a graph run, the
    /// inputs of the frames run last; `None` for other plugins.
    history: Option<Arc<FrameCache>>,
}

/// How many (clip, frame) inputs a temporal plugin's node keeps.
pub const HISTORY_FRAMES: usize = 16;

impl OfxNode {
    /// The node type of `plugin` in `context` (default: the plugin's preferred context).
    pub fn new(plugin: &Arc<Plugin>, context: Option<Context>) -> Result<Self, String> {
        let info = plugin.info.context(context).ok_or_else(|| {
            let offered: Vec<&str> = plugin.info.contexts.iter().map(|c| c.context.short_name()).collect();
            format!("plugin {} offers the contexts {}", plugin.info.identifier, offered.join(", "))
        })?;
        let clips: Vec<String> =
            info.clips.iter().filter(|c| c.name != OUTPUT).map(|c| c.name.clone()).collect();
        let params = map_params(info, &clips);
        let declaration = declaration(plugin, info, &params);
        Ok(Self {
            plugin: Arc::clone(plugin),
            context: info.context,
            declaration,
            params,
            clips,
            pool: Mutex::new(Vec::new()),
            history: plugin.info.temporal.then(|| Arc::new(FrameCache::new(HISTORY_FRAMES))),
        })
    }

    /// The plugin.
    pub fn plugin(&self) -> &Arc<Plugin> {
        &self.plugin
    }

    fn plugin_values(&self, params: &Params) -> Result<Vec<(String, ParamValue)>, NodeError> {
        self.params
            .iter()
            .map(|mapping| Ok((mapping.ofx_name.clone(), plugin_value(mapping, params)?)))
            .collect()
    }

    /// The keyframes of every animated number parameter, by plugin name: each component at
    /// every frame any component has a key, so a component that is not animated holds.
    fn plugin_keys(&self, params: &Params) -> Result<Vec<(String, Keyframes)>, NodeError> {
        let mut animated = Vec::new();
        for mapping in self.params.iter().filter(|m| matches!(m.kind, MappedKind::Number)) {
            let keyed: Vec<_> = mapping.graph_names.iter().filter_map(|name| params.keys(name)).collect();
            let Some(first) = keyed.first() else { continue };
            let interpolation = match first.interpolation() {
                GraphInterpolation::Linear => Interpolation::Linear,
                GraphInterpolation::Constant => Interpolation::Constant,
            };
            let mut frames: Vec<i64> =
                keyed.iter().flat_map(|keys| keys.keys().iter().map(|(f, _)| *f)).collect();
            frames.sort_unstable();
            frames.dedup();
            let keys = frames
                .into_iter()
                .map(|frame| {
                    let at = params.at_frame(Some(frame));
                    let values =
                        mapping.graph_names.iter().map(|name| at.number(name)).collect::<Result<_, _>>()?;
                    Ok((frame as f64, values))
                })
                .collect::<Result<Vec<_>, NodeError>>()?;
            let keys = Keyframes::new(keys, interpolation)
                .map_err(|why| NodeError::new(format!("parameter `{}`: {why}", mapping.graph_names[0])))?;
            animated.push((mapping.ofx_name.clone(), keys));
        }
        Ok(animated)
    }

    /// Whether the plugin makes a right view of mono inputs: view-aware in the General
    /// context, where each clip is one view's input (a joiner).
    fn makes_views(&self) -> bool {
        self.plugin.info.view_aware && self.context == Context::General
    }

    /// Outside a run (a node run alone): keeps this frame's inputs for later frames of a
    /// temporal plugin; the frames kept, as the render's source of other frames. A plugin
    /// reading another frame finds it here if the node ran that frame before (every earlier
    /// frame within [`HISTORY_FRAMES`]). In a run, [`GraphFrames`] serves any frame instead.
    fn remember(&self, frame: Option<i64>, inputs: &[(String, Vec<Image>)]) -> Option<Arc<dyn FrameSource>> {
        let history = self.history.as_ref()?;
        if let Some(frame) = frame {
            for (clip, views) in inputs {
                history.insert(clip, frame, Arc::from(views.clone()));
            }
        }
        Some(Arc::clone(history) as Arc<dyn FrameSource>)
    }

    /// The render's source of other frames in a run: each clip's input at that frame, computed
    /// by the graph upstream.
    fn graph_frames(&self, other: &OtherFrames) -> Arc<dyn FrameSource> {
        Arc::new(GraphFrames { other: other.clone() })
    }

    /// A render error, with the way out when a frame the plugin asked for was not kept.
    fn explain_time(&self, err: crate::HostError) -> NodeError {
        let text = err.to_string();
        let mut error = NodeError::caused_by(err);
        if self.history.is_some() && text.contains("is not available (frames kept") {
            error.message.push_str(
                "; this node serves other frames from those it ran before: run frames in order with one \
                 worker thread (`threads = 1`), from a first frame the plugin can render alone",
            );
        }
        error
    }

    fn instance(&self) -> Result<Instance, NodeError> {
        if let Some(instance) = lock(&self.pool).pop() {
            return Ok(instance);
        }
        Instance::new(&self.plugin, Some(self.context)).map_err(NodeError::caused_by)
    }
}

fn map_params(info: &ContextInfo, clips: &[String]) -> Vec<ParamMapping> {
    let reserved = |name: &str| {
        ["plugin", "path", "context", "version", "frame_rate"].contains(&name)
            || clips.iter().any(|c| c == name)
    };
    info.params
        .iter()
        .filter(|p| (p.has_value() || !p.curves.is_empty()) && !p.secret && !p.is_dynamic_choice())
        .map(|p| {
            let base = if reserved(&p.name) { format!("param_{}", p.name) } else { p.name.clone() };
            if !p.curves.is_empty() {
                let graph_names =
                    p.curves.iter().map(|(label, _)| format!("{base}_{}", word(label))).collect();
                let defaults = p.curves.iter().map(|(_, curve)| curve.clone()).collect();
                return ParamMapping {
                    ofx_name: p.name.clone(),
                    shape: p.shape,
                    kind: MappedKind::Curves(defaults),
                    graph_names,
                };
            }
            let kind = if p.param_type == "OfxParamTypeBoolean" {
                MappedKind::Bool
            } else if p.param_type == "OfxParamTypeChoice" {
                MappedKind::Choice(p.choices.clone())
            } else if p.shape == ValueShape::String {
                MappedKind::Text
            } else {
                MappedKind::Number
            };
            let graph_names = match p.shape {
                ValueShape::Int(n) | ValueShape::Double(n) if n > 1 => {
                    let labels = if p.param_type.contains("RGB") {
                        ["r", "g", "b", "a"]
                    } else {
                        ["x", "y", "z", "w"]
                    };
                    labels[..n.min(4)].iter().map(|l| format!("{base}_{l}")).collect()
                }
                _ => vec![base],
            };
            ParamMapping { ofx_name: p.name.clone(), shape: p.shape, kind, graph_names }
        })
        .collect()
}

/// A curve label as a parameter-name word: lower case, runs of other characters as `_`.
fn word(label: &str) -> String {
    let lower = label.to_lowercase();
    let parts: Vec<&str> =
        lower.split(|c: char| !c.is_ascii_alphanumeric()).filter(|p| !p.is_empty()).collect();
    parts.join("_")
}

/// A declared bound, unless it is the "unbounded" default (±f64::MAX, i32 extremes).
fn bound(values: &[f64], index: usize) -> Option<f64> {
    values.get(index).copied().filter(|v| v.is_finite() && v.abs() < f64::from(i32::MAX))
}

fn graph_params(info: &ParamInfo, mapping: &ParamMapping) -> Vec<ParamDeclaration> {
    let doc =
        if info.hint.is_empty() { info.label.clone() } else { format!("{} — {}", info.label, info.hint) };
    mapping
        .graph_names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let (param_type, default, range) = match (&mapping.kind, &info.default) {
                (MappedKind::Curves(defaults), _) => {
                    let text = defaults.get(i).map(Curve::text).unwrap_or_default();
                    (ParamType::Text, DefaultValue::Text(Cow::Owned(text)), None)
                }
                (MappedKind::Bool, ParamValue::Int(v)) => {
                    (ParamType::Bool, DefaultValue::Bool(v.first() == Some(&1)), None)
                }
                (MappedKind::Choice(options), ParamValue::Int(v)) => {
                    let index = v.first().and_then(|i| usize::try_from(*i).ok()).unwrap_or(0);
                    let default = options.get(index).cloned().unwrap_or_default();
                    // Choice lists are `'static` in declarations; a plugin's node type lives as
                    // long as the process, so its option words are kept for that long.
                    let words: Vec<&'static str> =
                        options.iter().map(|o| &*Box::leak(o.clone().into_boxed_str())).collect();
                    (ParamType::Choice(Cow::Owned(words)), DefaultValue::Text(Cow::Owned(default)), None)
                }
                (MappedKind::Text, ParamValue::String(s)) => {
                    (ParamType::Text, DefaultValue::Text(Cow::Owned(s.to_string_lossy().into_owned())), None)
                }
                (_, value) => {
                    let default = match value {
                        ParamValue::Int(v) => v.get(i).map_or(0.0, |x| f64::from(*x)),
                        ParamValue::Double(v) => v.get(i).copied().unwrap_or(0.0),
                        _ => 0.0,
                    };
                    let param_type = if matches!(mapping.shape, ValueShape::Int(_)) {
                        ParamType::Int
                    } else {
                        ParamType::Float
                    };
                    let range = match (bound(&info.min, i), bound(&info.max, i)) {
                        (Some(min), Some(max)) if min <= max => Some(ValueRange { min, max }),
                        (Some(min), None) => Some(ValueRange { min, max: f64::MAX }),
                        (None, Some(max)) => Some(ValueRange { min: -f64::MAX, max }),
                        _ => None,
                    };
                    (param_type, DefaultValue::Number(default), range)
                }
            };
            ParamDeclaration {
                name: Cow::Owned(name.clone()),
                param_type,
                default,
                range,
                doc: Cow::Owned(doc.clone()),
            }
        })
        .collect()
}

fn declaration(plugin: &Plugin, info: &ContextInfo, params: &[ParamMapping]) -> NodeDeclaration {
    let raster = PortType::Raster;
    let image = PortType::Image(Channels::Any);
    let mut inputs = Vec::new();
    for clip in info.clips.iter().filter(|c| c.name != OUTPUT) {
        let components: Vec<&str> =
            clip.components.iter().map(|c| c.ofx_name().trim_start_matches("OfxImageComponent")).collect();
        let doc = format!(
            "clip {} ({})",
            clip.label,
            if components.is_empty() { "any".to_owned() } else { components.join(", ") }
        );
        inputs.push(PortDeclaration {
            name: Cow::Owned(clip.name.clone()),
            port_type: raster,
            required: !clip.optional,
            doc: Cow::Owned(doc),
        });
        let doc = format!("right view of clip {}: with it the plugin renders both views", clip.label);
        inputs.push(PortDeclaration {
            name: Cow::Owned(format!("{}{RIGHT_SUFFIX}", clip.name)),
            port_type: raster,
            required: false,
            doc: Cow::Owned(doc),
        });
    }
    let right_doc = if plugin.info.view_aware && info.context == Context::General {
        "the rendered right view (a stereo input, or the plugin's own right view)"
    } else {
        "the rendered right view (needs a right-view input)"
    };
    let outputs = vec![
        PortDeclaration::required(OUTPUT, image, "the rendered image (left view of a stereo input)"),
        PortDeclaration::required(OUTPUT_RIGHT, image, right_doc),
    ];
    let id = &plugin.info.identifier;
    let contexts: Vec<&'static str> = plugin.info.contexts.iter().map(|c| c.context.short_name()).collect();
    let mut declared = vec![
        ParamDeclaration {
            name: Cow::Borrowed("plugin"),
            param_type: ParamType::Text,
            default: DefaultValue::Text(Cow::Owned(id.clone())),
            range: None,
            doc: Cow::Borrowed("OpenFX plugin identifier"),
        },
        ParamDeclaration {
            name: Cow::Borrowed("path"),
            param_type: ParamType::Path,
            default: DefaultValue::Text(Cow::Borrowed("")),
            range: None,
            doc: Cow::Borrowed("folder searched for the plugin before OFX_PLUGIN_PATH and /usr/OFX/Plugins"),
        },
        ParamDeclaration {
            name: Cow::Borrowed("version"),
            param_type: ParamType::Text,
            default: DefaultValue::Text(Cow::Owned(format!(
                "{}.{}",
                plugin.info.version.0, plugin.info.version.1
            ))),
            range: None,
            doc: Cow::Borrowed("plugin version, MAJOR or MAJOR.MINOR (default: the highest found)"),
        },
        ParamDeclaration {
            name: Cow::Borrowed("frame_rate"),
            param_type: ParamType::Float,
            default: DefaultValue::Number(crate::DEFAULT_FRAME_RATE),
            range: Some(ValueRange { min: 0.001, max: crate::MAX_FRAME_RATE }),
            doc: Cow::Borrowed("frames per second of the effect and its clips (OfxImageEffectPropFrameRate)"),
        },
        ParamDeclaration {
            name: Cow::Borrowed("context"),
            param_type: ParamType::Choice(Cow::Owned(contexts)),
            default: DefaultValue::Text(Cow::Borrowed(info.context.short_name())),
            range: None,
            doc: Cow::Borrowed("OpenFX context the plugin runs in"),
        },
    ];
    for mapping in params {
        if let Some(param) = info.params.iter().find(|p| p.name == mapping.ofx_name) {
            declared.extend(graph_params(param, mapping));
        }
    }
    let label = if plugin.info.label.is_empty() { id.clone() } else { plugin.info.label.clone() };
    let (major, minor) = plugin.info.version;
    let mut doc = format!("OpenFX plugin {id} {major}.{minor}, {} context", info.context.short_name());
    if plugin.info.view_aware {
        doc.push_str(", view-aware");
    }
    if plugin.info.multi_planar {
        doc.push_str(", multi-planar");
    }
    if !plugin.info.description.is_empty() {
        doc.push_str(": ");
        doc.push_str(plugin.info.description.lines().next().unwrap_or_default());
    }
    NodeDeclaration {
        type_name: Cow::Borrowed(TYPE_NAME),
        label: Cow::Owned(label),
        doc: Cow::Owned(doc),
        inputs: Cow::Owned(inputs),
        outputs: Cow::Owned(outputs),
        params: Cow::Owned(declared),
    }
}

/// The curves of a mapped parametric parameter, read from their text parameters.
fn plugin_curves(mapping: &ParamMapping, params: &Params) -> Result<Vec<Curve>, NodeError> {
    mapping
        .graph_names
        .iter()
        .map(|name| {
            Curve::parse(params.text(name)?)
                .map_err(|why| NodeError::new(format!("parameter `{name}`: {why} (write \"x y, x y, …\")")))
        })
        .collect()
}

/// The plugin-side value of one mapped parameter (`None` for curves: see [`plugin_curves`]).
fn plugin_value(mapping: &ParamMapping, params: &Params) -> Result<ParamValue, NodeError> {
    let first = &mapping.graph_names[0];
    Ok(match &mapping.kind {
        MappedKind::Curves(_) => {
            plugin_curves(mapping, params)?;
            ParamValue::None
        }
        MappedKind::Bool => match params.get(first) {
            Some(GraphValue::Bool(b)) => ParamValue::Int(vec![i32::from(*b)]),
            other => return Err(NodeError::new(format!("parameter `{first}` is not a boolean: {other:?}"))),
        },
        MappedKind::Choice(options) => {
            let word = params.text(first)?;
            let index = options.iter().position(|o| o == word).ok_or_else(|| {
                NodeError::new(format!("parameter `{first}`: `{word}` is not one of {}", options.join(", ")))
            })?;
            ParamValue::Int(vec![index as i32])
        }
        MappedKind::Text => ParamValue::String(c_string(params.text(first)?)),
        MappedKind::Number => {
            let numbers = mapping
                .graph_names
                .iter()
                .map(|name| params.number(name))
                .collect::<Result<Vec<f64>, _>>()?;
            match mapping.shape {
                ValueShape::Int(_) => ParamValue::Int(numbers.iter().map(|v| *v as i32).collect()),
                _ => ParamValue::Double(numbers),
            }
        }
    })
}

/// Other frames of a node's clips, from the graph: the clip's input (and its right view, when
/// connected) at the frame asked for, computed upstream through the runner, which keeps the
/// last values asked for; frames outside the shot read its nearest end.
#[derive(Debug)]
struct GraphFrames {
    other: OtherFrames,
}

impl FrameSource for GraphFrames {
    fn views(&self, clip: &str, frame: i64) -> Result<Arc<[Image]>, String> {
        let view = |port: &str| {
            let value = self.other.input_at(port, frame).map_err(|err| err.to_string())?;
            as_image(port, &value).map_err(|err| err.to_string())
        };
        let mut views = vec![view(clip)?];
        let right = format!("{clip}{RIGHT_SUFFIX}");
        if self.other.is_connected(&right) {
            views.push(view(&right)?);
        }
        Ok(Arc::from(views))
    }

    fn range(&self, _clip: &str) -> Option<(i64, i64)> {
        self.other.span()
    }
}

/// A graph value as an image the plugin can read: disparity maps become two channels (x in R,
/// y = 0 in G), other maps one channel.
fn as_image(port: &str, value: &Value) -> Result<Image, NodeError> {
    let image = match value {
        Value::Image(image) => Image::clone(image),
        Value::Disparity(plane) => {
            let (width, height) = plane.size();
            Image::from_planes(vec![Plane::clone(plane), Plane::zeros(width, height)])
                .map_err(NodeError::caused_by)?
        }
        Value::Confidence(plane) | Value::Mask(plane) => {
            Image::from_planes(vec![Plane::clone(plane)]).map_err(NodeError::caused_by)?
        }
        other => {
            return Err(NodeError::new(format!(
                "input `{port}`: a {} cannot be given to a plugin clip",
                other.port_type()
            )));
        }
    };
    Ok(image)
}

impl NodeKind for OfxNode {
    fn declaration(&self) -> &NodeDeclaration {
        &self.declaration
    }

    fn check(&self, connected: &[&str], _params: &Params) -> Result<(), String> {
        for clip in &self.clips {
            let right = format!("{clip}{RIGHT_SUFFIX}");
            if connected.contains(&right.as_str()) && !connected.contains(&clip.as_str()) {
                return Err(format!("input `{right}` is connected but `{clip}` (its left view) is not"));
            }
        }
        Ok(())
    }

    fn check_outputs(&self, connected: &[&str], used: &[&str]) -> Result<(), String> {
        let stereo_input = connected.iter().any(|port| port.ends_with(RIGHT_SUFFIX));
        if used.contains(&OUTPUT_RIGHT) && !stereo_input && !self.makes_views() {
            let ports: Vec<String> =
                self.clips.iter().map(|clip| format!("`{clip}{RIGHT_SUFFIX}`")).collect();
            return Err(format!(
                "`{OUTPUT_RIGHT}` is used but every input is mono: connect a right view ({}), or use `{OUTPUT}`",
                ports.join(", ")
            ));
        }
        Ok(())
    }

    fn check_params(&self, params: &Params) -> Result<(), ParamProblem> {
        for mapping in &self.params {
            plugin_value(mapping, params).map_err(|err| {
                // The component at fault, when the message names one (`offset_y`, `lookup_blue`).
                let at_fault =
                    mapping.graph_names.iter().find(|name| err.message.contains(&format!("`{name}`")));
                ParamProblem {
                    param: Some(at_fault.unwrap_or(&mapping.graph_names[0]).clone()),
                    message: err.message,
                }
            })?;
        }
        Ok(())
    }

    fn describe(&self, _params: &Params, _frame: Option<i64>, _base_dir: &Path) -> Option<String> {
        Some(format!("OpenFX plugin {} ({})", self.plugin.info.identifier, self.plugin.info.binary.display()))
    }

    fn takes_keys(&self) -> bool {
        true
    }

    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        let values = self.plugin_values(&context.params.at_frame(context.frame))?;
        let animated = self.plugin_keys(context.params)?;
        let mut inputs: Vec<(String, Vec<Image>)> = Vec::new();
        for clip in &self.clips {
            let Some(left) = context.input(clip) else { continue };
            let mut views = vec![as_image(clip, left)?];
            let right_port = format!("{clip}{RIGHT_SUFFIX}");
            if let Some(right) = context.input(&right_port) {
                views.push(as_image(&right_port, right)?);
            }
            inputs.push((clip.clone(), views));
        }
        let instance = self.instance()?;
        let result = (|| {
            let fps = match context.params.get("frame_rate") {
                Some(_) => context.params.number("frame_rate")?,
                None => crate::DEFAULT_FRAME_RATE,
            };
            instance.set_frame_rate(fps).map_err(NodeError::caused_by)?;
            for mapping in self.params.iter().filter(|m| matches!(m.kind, MappedKind::Curves(_))) {
                for (index, curve) in plugin_curves(mapping, context.params)?.into_iter().enumerate() {
                    instance.set_curve(&mapping.ofx_name, index, curve).map_err(NodeError::caused_by)?;
                }
            }
            for (name, value) in values.into_iter().filter(|(_, value)| *value != ParamValue::None) {
                let keys = animated.iter().find(|(animated, _)| *animated == name);
                if let Some((_, keys)) = keys {
                    instance.set_param_keys(&name, keys.clone()).map_err(NodeError::caused_by)?;
                } else if instance.param(&name).as_ref() != Some(&value) {
                    instance.set_param(&name, value).map_err(NodeError::caused_by)?;
                }
            }
            let borrowed: Vec<(&str, &[Image])> =
                inputs.iter().map(|(clip, views)| (clip.as_str(), views.as_slice())).collect();
            let time = context.frame.unwrap_or(0) as f64;
            let views = if context.is_demanded(OUTPUT_RIGHT) { 2 } else { 1 };
            let history = match context.other_frames() {
                Some(other) if self.history.is_some() => Some(self.graph_frames(other)),
                _ => self.remember(context.frame, &inputs),
            };
            let request = RenderRequest { time, inputs: &borrowed };
            instance.render_with(&request, views, history).map_err(|err| self.explain_time(err))
        })();
        lock(&self.pool).push(instance);
        let mut views = result?.into_iter();
        if let Some(left) = views.next() {
            context.set_output(OUTPUT, Value::Image(Arc::new(left)));
        }
        if let Some(right) = views.next() {
            context.set_output(OUTPUT_RIGHT, Value::Image(Arc::new(right)));
        }
        Ok(())
    }
}
