//! The plugin's effects, generated from the node declarations: one per image-processing stage
//! node (a node type whose outputs keep the size of its inputs), plus the all-in-one Novel
//! View and its packed-stereo variant. Clip names are the node's port names in CamelCase
//! (`disparity_left` → `DisparityLeft`), parameters are the node's parameters with their
//! defaults, ranges and docs.

use std::borrow::Cow;
use std::ffi::CString;
use std::sync::OnceLock;

use interaxial_core::nuke::Eye;
use interaxial_graph::declaration::{NodeDeclaration, ParamDeclaration, PortDeclaration, PortType};
use interaxial_graph::node::NodeKind;
use interaxial_graph::nodes::{BUILTIN, backward_maps, confidence, diffuse, matching};

/// What an effect computes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    /// One node of the registry.
    Stage(&'static NodeDeclaration),
    /// Left + right (+ optional disparities) → the new right view, artifacts removed.
    NovelView,
    /// The same on one packed (side-by-side or top-bottom) stereo frame.
    PackedStereo,
}

/// An input clip of an effect in the General context.
#[derive(Debug, Clone)]
pub struct ClipSpec {
    /// The clip name (`Left`, `DisparityLeft`).
    pub name: CString,
    /// The port it feeds (`left`, `disparity_left`).
    pub port: Cow<'static, str>,
    /// What it carries.
    pub port_type: PortType,
    /// Whether the effect renders without it.
    pub optional: bool,
    /// Tooltip.
    pub doc: Cow<'static, str>,
}

/// One effect as the plugin describes it.
#[derive(Debug, Clone)]
pub struct EffectSpec {
    pub kind: Kind,
    /// Reverse-DNS plugin identifier.
    pub identifier: CString,
    pub label: CString,
    pub description: CString,
    /// Input clips of the General context (the Filter context has only `Source`).
    pub clips: Vec<ClipSpec>,
    /// Parameters, in the order they are shown.
    pub params: Vec<ParamDeclaration>,
    /// Whether the effect also offers the Filter context (one stereo `Source` clip).
    pub filter: bool,
    /// Whether it offers the General context.
    pub general: bool,
}

/// The plugin-only parameter of the packed-stereo effect: how the two views share a frame.
pub const PACKINGS: &[&str] = &["side_by_side", "top_bottom"];
/// The parameter choosing which output port of a multi-output node the Output clip shows.
pub const OUTPUT_PARAM: &str = "output";

/// The parameter saying how the disparity clips hold the maps, and its choices (the first is
/// the default): `nuke`, R holds Nuke's `.x` of the clip's layer (`disparityR` for
/// DisparityLeft, the map on left-view pixels; `disparityL` for DisparityRight); `interaxial`,
/// R holds the core's `d_l` / `d_r`.
pub const DISPARITY_CONVENTION: &str = "disparity_convention";
pub const CONVENTIONS: &[&str] = &["nuke", "interaxial"];

fn disparity_convention_param() -> ParamDeclaration {
    ParamDeclaration::choice(
        DISPARITY_CONVENTION,
        CONVENTIONS,
        CONVENTIONS[0],
        "what R of the disparity clips holds: nuke = Nuke's x of the clip's layer (disparityR for DisparityLeft, \
         disparityL for DisparityRight), interaxial = the core's d_l / d_r",
    )
}

/// The map a disparity port carries (`disparity_left` → `d_l`).
pub fn eye_of_port(port: &str) -> Option<Eye> {
    match port {
        "disparity_left" => Some(Eye::Left),
        "disparity_right" => Some(Eye::Right),
        _ => None,
    }
}

/// The factor between R of a disparity clip carrying `eye`'s map under `convention` and the
/// core's map (its own inverse: reading and writing use it alike).
pub fn clip_factor(convention: &str, eye: Eye) -> f32 {
    if convention == CONVENTIONS[0] { eye.nuke_x_factor() } else { 1.0 }
}

/// Whether an effect with these ports has disparity clips (and so the convention parameter).
fn has_disparity_ports<'a>(mut ports: impl Iterator<Item = &'a PortDeclaration>) -> bool {
    ports.any(|port| port.port_type == PortType::Disparity)
}

/// The plugin-only parameter of the Novel View effects saying how the host's pixels are
/// encoded, and its choices (the first is the default): `auto` (`srgb` in a host whose frames
/// are display-encoded video, [`display_encoded_host`]; else `linear`), `linear`, `srgb`.
pub const COLOUR_SPACE: &str = "colour_space";
pub const COLOUR_SPACES: &[&str] = &["auto", "linear", "srgb"];

fn colour_space_param() -> ParamDeclaration {
    ParamDeclaration::choice(
        COLOUR_SPACE,
        COLOUR_SPACES,
        COLOUR_SPACES[0],
        "encoding of the host's pixels: linear (compositing hosts), srgb (display-encoded video frames: decoded \
         before matching and synthesis, the new view encoded again), auto = srgb in MLT (Shotcut, Kdenlive), \
         linear elsewhere",
    )
}

/// Whether a host named `name` (its `OfxPropName`) hands effects display-encoded video frames
/// rather than scene-linear ones: MLT, the framework of Shotcut and Kdenlive, which names
/// itself `MLT`.
pub fn display_encoded_host(name: &str) -> bool {
    name == "MLT"
}

fn packing_param() -> ParamDeclaration {
    ParamDeclaration::choice(
        "packing",
        PACKINGS,
        PACKINGS[0],
        "how the frame holds the two views: left | right side by side, or left above right",
    )
}

/// `disparity_left` → `DisparityLeft`.
pub fn clip_name(port: &str) -> CString {
    let name: String = port
        .split('_')
        .map(|word| {
            let mut chars = word.chars();
            chars
                .next()
                .map(|first| first.to_ascii_uppercase().to_string() + chars.as_str())
                .unwrap_or_default()
        })
        .collect();
    CString::new(name).expect("port names have no NUL")
}

/// `expansion_threshold` → `Expansion threshold`.
pub fn label_of(name: &str) -> String {
    let spaced = name.replace('_', " ");
    let mut chars = spaced.chars();
    chars.next().map(|first| first.to_ascii_uppercase().to_string() + chars.as_str()).unwrap_or_default()
}

fn c(text: &str) -> CString {
    CString::new(text.replace('\0', " ")).expect("NULs removed")
}

fn clip_of(port: &PortDeclaration, optional: bool) -> ClipSpec {
    ClipSpec {
        name: clip_name(&port.name),
        port: port.name.clone(),
        port_type: port.port_type,
        optional: optional || !port.required,
        doc: port.doc.clone(),
    }
}

/// The parameters of several nodes, each name once, in order.
fn merged_params(nodes: &[&NodeDeclaration]) -> Vec<ParamDeclaration> {
    let mut params: Vec<ParamDeclaration> = Vec::new();
    for node in nodes {
        for param in node.params.iter() {
            if !params.iter().any(|known| known.name == param.name) {
                params.push(param.clone());
            }
        }
    }
    params
}

fn stage(node: &'static NodeDeclaration) -> EffectSpec {
    let has_left = node.input("left").is_some();
    // With a view-aware host, `Right` may stay unconnected: the right view of `Left` is used.
    let clips = node.inputs.iter().map(|port| clip_of(port, has_left && port.name == "right")).collect();
    let mut params = node.params.to_vec();
    if has_disparity_ports(node.inputs.iter().chain(node.outputs.iter())) {
        params.push(disparity_convention_param());
    }
    if node.outputs.len() > 1 {
        let choices: Vec<&'static str> = node.outputs.iter().map(|port| leak_name(&port.name)).collect();
        params.push(ParamDeclaration {
            name: Cow::Borrowed(OUTPUT_PARAM),
            param_type: interaxial_graph::declaration::ParamType::Choice(Cow::Owned(choices.clone())),
            default: interaxial_graph::declaration::DefaultValue::Text(Cow::Borrowed(choices[0])),
            range: None,
            doc: Cow::Borrowed("which output of the node the Output clip shows"),
        });
    }
    // A stage reading only the two views also runs on one stereo Source clip (Filter).
    let pair_only = has_left && node.inputs.iter().all(|port| port.name == "left" || port.name == "right");
    EffectSpec {
        kind: Kind::Stage(node),
        identifier: c(&format!("org.interaxial.{}", node.type_name)),
        label: c(&format!("{} (Interaxial)", node.label)),
        description: c(&node.doc),
        clips,
        params,
        filter: pair_only,
        general: true,
    }
}

/// Output port names of built-in nodes are `'static`; owned ones (never built in) are leaked
/// once, as the effect table lives for the whole process.
#[allow(clippy::ptr_arg)] // the Borrowed case is what makes it 'static
fn leak_name(name: &Cow<'static, str>) -> &'static str {
    match name {
        Cow::Borrowed(name) => name,
        Cow::Owned(name) => Box::leak(name.clone().into_boxed_str()),
    }
}

/// The nodes whose parameters the Novel View has.
const NOVEL_VIEW_NODES: [&NodeDeclaration; 4] =
    [&backward_maps::DECLARATION, &matching::DECLARATION, &confidence::DECLARATION, &diffuse::DECLARATION];

fn novel_view_params() -> Vec<ParamDeclaration> {
    merged_params(&NOVEL_VIEW_NODES)
}

fn novel_view() -> EffectSpec {
    let mut clips: Vec<ClipSpec> =
        matching::DECLARATION.inputs.iter().map(|port| clip_of(port, port.name == "right")).collect();
    clips.extend(backward_maps::DECLARATION.inputs.iter().map(|port| clip_of(port, true)));
    EffectSpec {
        kind: Kind::NovelView,
        identifier: c("org.interaxial.NovelView"),
        label: c("Novel View (Interaxial)"),
        description: c(
            "Changes the camera baseline of a stereo pair: keeps the left view and synthesizes the right view at \
             position alpha between the cameras (backward maps, synthesis), then finds the synthesis artifacts and \
             diffuses them away. Disparities come from the disparity clips when both are connected, else from the \
             Nuke disparity planes of the source clip when the host offers them, else from the block matcher. In \
             the Filter context the Source clip must carry both views (view-aware hosts).",
        ),
        clips,
        params: novel_view_params()
            .into_iter()
            .chain([disparity_convention_param(), colour_space_param()])
            .collect(),
        filter: true,
        general: true,
    }
}

fn packed_stereo() -> EffectSpec {
    let mut params = vec![packing_param()];
    params.extend(novel_view_params());
    params.push(colour_space_param());
    EffectSpec {
        kind: Kind::PackedStereo,
        identifier: c("org.interaxial.NovelViewPacked"),
        label: c("Novel View, packed stereo (Interaxial)"),
        description: c(
            "Novel View on one frame holding both views side by side (left | right) or top-bottom (left above \
             right); disparities come from the matcher (`method`) and the output keeps the packing.",
        ),
        clips: Vec::new(),
        params,
        filter: true,
        general: false,
    }
}

impl EffectSpec {
    /// Whether the effect offers the Filter context in a host with (`host_views`) or without a
    /// view suite (Nuke plane suite v2, Vegas stereoscopic suite). Every Filter-context effect
    /// but the packed-stereo one reads both views of its one Source clip, which a host without
    /// views (MLT) cannot give: there it is not offered, so the host lists only effects that run.
    pub fn offers_filter(&self, host_views: bool) -> bool {
        self.filter && (host_views || self.kind == Kind::PackedStereo)
    }
}

/// The effects of a plugin built on the node types `kinds`: the Novel View, its packed-stereo
/// variant, and one single-stage effect per node type whose outputs keep the size of its
/// inputs ([`NodeKind::keeps_size`], which an effect's output clip needs: the paper's four
/// stages and its matcher); the other nodes (files, the synthetic scene, side-by-side
/// viewing, comparison) stay graph-only.
pub fn describe(kinds: &[&'static dyn NodeKind]) -> Vec<EffectSpec> {
    let mut effects: Vec<EffectSpec> = vec![novel_view(), packed_stereo()];
    effects
        .extend(kinds.iter().copied().filter(|kind| kind.keeps_size()).map(|kind| stage(kind.declaration())));
    effects
}

/// Every effect of the built-in node types, built once on first use (no global constructor
/// runs at library load).
pub fn effects() -> &'static [EffectSpec] {
    static EFFECTS: OnceLock<Vec<EffectSpec>> = OnceLock::new();
    EFFECTS.get_or_init(|| describe(BUILTIN))
}

#[cfg(test)]
mod tests {
    use interaxial_graph::declaration::{Channels, DefaultValue, ParamType};
    use interaxial_graph::error::NodeError;
    use interaxial_graph::node::NodeContext;

    use super::*;

    #[test]
    fn clip_names_are_camel_case_ports() {
        assert_eq!(clip_name("disparity_left").to_str().unwrap(), "DisparityLeft");
        assert_eq!(clip_name("left").to_str().unwrap(), "Left");
        assert_eq!(label_of("max_fraction"), "Max fraction");
    }

    #[test]
    fn every_stage_node_is_an_effect_and_graph_only_nodes_are_not() {
        let names: Vec<String> = effects()
            .iter()
            .filter_map(|effect| match effect.kind {
                Kind::Stage(node) => Some(node.type_name.to_string()),
                _ => None,
            })
            .collect();
        for expected in ["match", "backward_maps", "synthesize", "confidence", "diffuse"] {
            assert!(names.iter().any(|name| name == expected), "{expected} missing from {names:?}");
        }
        for graph_only in ["read", "write", "compare", "scene", "side_by_side"] {
            assert!(!names.iter().any(|name| name == graph_only), "{graph_only} must not be an effect");
        }
    }

    #[test]
    fn novel_view_has_every_stage_parameter_once_and_the_general_clips() {
        let effect = &effects()[0];
        assert_eq!(effect.kind, Kind::NovelView);
        let clips: Vec<&str> = effect.clips.iter().map(|clip| clip.name.to_str().unwrap()).collect();
        assert_eq!(clips, ["Left", "Right", "DisparityLeft", "DisparityRight"]);
        assert!(
            effect
                .clips
                .iter()
                .filter(|clip| clip.name.to_str().unwrap().starts_with("Disparity"))
                .all(|clip| clip.optional)
        );
        for node in NOVEL_VIEW_NODES {
            for param in node.params.iter() {
                assert_eq!(
                    effect.params.iter().filter(|p| p.name == param.name).count(),
                    1,
                    "{}",
                    param.name
                );
            }
        }
    }

    #[test]
    fn effects_with_disparity_clips_have_the_convention_parameter_defaulting_to_nuke() {
        let with: Vec<&str> = effects()
            .iter()
            .filter(|effect| effect.params.iter().any(|param| param.name == DISPARITY_CONVENTION))
            .map(|effect| effect.identifier.to_str().unwrap())
            .collect();
        assert_eq!(
            with,
            ["org.interaxial.NovelView", "org.interaxial.match", "org.interaxial.backward_maps"]
        );
        let param = effects()[0].params.iter().find(|param| param.name == DISPARITY_CONVENTION).unwrap();
        assert_eq!(param.default, DefaultValue::Text(Cow::Borrowed("nuke")));
        assert_eq!(clip_factor("nuke", Eye::Left), -1.0, "DisparityLeft holds disparityR.x = −d_l");
        assert_eq!(clip_factor("nuke", Eye::Right), 1.0, "DisparityRight holds disparityL.x = d_r");
        assert_eq!(clip_factor("interaxial", Eye::Left), 1.0);
    }

    /// A node type only this test knows, whose output keeps the size of its input.
    #[derive(Debug)]
    struct Sharpen;

    static SHARPEN: NodeDeclaration = NodeDeclaration {
        type_name: Cow::Borrowed("sharpen"),
        label: Cow::Borrowed("Sharpen"),
        doc: Cow::Borrowed("a test node"),
        inputs: Cow::Borrowed(&[PortDeclaration::required("image", PortType::Image(Channels::Any), "in")]),
        outputs: Cow::Borrowed(&[
            PortDeclaration::required("image", PortType::Image(Channels::Any), "out"),
            PortDeclaration::required("edges", PortType::Mask, "where it sharpened"),
        ]),
        params: Cow::Borrowed(&[]),
    };

    impl NodeKind for Sharpen {
        fn declaration(&self) -> &NodeDeclaration {
            &SHARPEN
        }
        fn keeps_size(&self) -> bool {
            true
        }
        fn run(&self, _context: &mut NodeContext<'_>) -> Result<(), NodeError> {
            Ok(())
        }
    }

    #[test]
    fn an_added_node_that_keeps_its_size_is_described_as_an_effect() {
        let kinds: Vec<&'static dyn NodeKind> = BUILTIN.iter().copied().chain([&Sharpen as _]).collect();
        let described = describe(&kinds);
        assert_eq!(described.len(), effects().len() + 1);
        let effect = described.last().unwrap();
        assert_eq!(effect.kind, Kind::Stage(&SHARPEN));
        assert_eq!(effect.identifier.to_str().unwrap(), "org.interaxial.sharpen");
        assert_eq!(effect.label.to_str().unwrap(), "Sharpen (Interaxial)");
        let clips: Vec<&str> = effect.clips.iter().map(|clip| clip.name.to_str().unwrap()).collect();
        assert_eq!(clips, ["Image"]);
        let output = effect.params.iter().find(|param| param.name == OUTPUT_PARAM).expect("two outputs");
        assert_eq!(output.param_type, ParamType::Choice(Cow::Owned(vec!["image", "edges"])));
    }

    #[test]
    fn without_host_views_only_the_packed_stereo_effect_offers_the_filter_context() {
        let filter = |host_views: bool| -> Vec<&str> {
            effects()
                .iter()
                .filter(|effect| effect.offers_filter(host_views))
                .map(|effect| effect.identifier.to_str().unwrap())
                .collect()
        };
        assert_eq!(
            filter(true),
            ["org.interaxial.NovelView", "org.interaxial.NovelViewPacked", "org.interaxial.match"]
        );
        assert_eq!(filter(false), ["org.interaxial.NovelViewPacked"]);
    }

    #[test]
    fn the_novel_views_take_the_hosts_colour_space_and_only_mlt_is_display_encoded() {
        for effect in &effects()[..2] {
            let param = effect.params.iter().find(|param| param.name == COLOUR_SPACE).expect("colour_space");
            assert_eq!(param.default, DefaultValue::Text(Cow::Borrowed("auto")));
        }
        assert!(
            effects()[2..].iter().all(|effect| effect.params.iter().all(|param| param.name != COLOUR_SPACE))
        );
        assert!(display_encoded_host("MLT"));
        for compositor in ["Nuke", "Natron", "interaxial", "DaVinciResolve", ""] {
            assert!(!display_encoded_host(compositor), "{compositor}");
        }
    }

    #[test]
    fn identifiers_are_unique_reverse_dns_without_spaces() {
        let mut ids: Vec<&str> = effects().iter().map(|effect| effect.identifier.to_str().unwrap()).collect();
        assert!(ids.iter().all(|id| id.starts_with("org.interaxial.") && !id.contains(' ')));
        ids.sort_unstable();
        let count = ids.len();
        ids.dedup();
        assert_eq!(ids.len(), count);
    }
}
