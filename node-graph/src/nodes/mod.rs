//! The built-in node types, one file each: its declaration (ports, parameters with defaults,
//! ranges and docs), the mapping of its parameters to the core's parameter struct, and its
//! implementation, which wraps one `interaxial-core` function (or the `interaxial-io` readers
//! and writers); no algorithm lives here.
//!
//! [`BUILTIN`] is the one list of them: the registry, the catalog, the docs and the OpenFX
//! plugin's effects all derive from it. Adding a node type is adding its file and its entry.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use interaxial_core::backward_map::BackwardMaps;
use interaxial_core::{Image, Plane};

use interaxial_io::{ColourSpace, Format};

use crate::declaration::{Channels, ParamDeclaration, PortType};
use crate::error::NodeError;
use crate::frames::{FramePattern, View};
use crate::node::{NodeContext, NodeKind, PlanInput};
use crate::value::{Params, Value};

/// A [`NodeDeclaration`] of `&'static` parts (a macro, so the port and parameter arrays are
/// extended to `'static` in the `static` item).
macro_rules! node {
    ($type_name:expr, $label:expr, $doc:expr, $inputs:expr, $outputs:expr, $params:expr $(,)?) => {
        $crate::declaration::NodeDeclaration {
            type_name: ::std::borrow::Cow::Borrowed($type_name),
            label: ::std::borrow::Cow::Borrowed($label),
            doc: ::std::borrow::Cow::Borrowed($doc),
            inputs: ::std::borrow::Cow::Borrowed($inputs),
            outputs: ::std::borrow::Cow::Borrowed($outputs),
            params: ::std::borrow::Cow::Borrowed($params),
        }
    };
}

/// The names of every value of a core choice enum (`ALL` and `name()`), as a `'static` slice.
macro_rules! choice_names {
    ($choice:ty) => {{
        const COUNT: usize = <$choice>::ALL.len();
        const NAMES: [&str; COUNT] = {
            let mut names = [""; COUNT];
            let mut index = 0;
            while index < COUNT {
                names[index] = <$choice>::ALL[index].name();
                index += 1;
            }
            names
        };
        &NAMES
    }};
}

pub mod backward_maps;
pub mod compare;
pub mod confidence;
pub mod diffuse;
pub mod flow;
pub mod matching;
pub mod read;
pub mod retarget;
pub mod scene;
pub mod side_by_side;
pub mod synthesize;
pub mod write;

/// Every built-in node type, in the order the docs list them.
pub static BUILTIN: &[&dyn NodeKind] = &[
    &read::Read,
    &scene::Scene,
    &write::Write,
    &matching::Match,
    &flow::Flow,
    &backward_maps::BackwardMapsNode,
    &synthesize::Synthesize,
    &confidence::Confidence,
    &diffuse::Diffuse,
    &retarget::Retarget,
    &compare::Compare,
    &side_by_side::SideBySide,
];

/// The port type of every view: any channel count.
const IMAGE: PortType = PortType::Image(Channels::Any);

/// `path`: the file or frame pattern of `read` and `write`.
const PATH: &str = "path";

/// `colour_space`: the encoding of the images a `read` or `write` node's file holds.
const COLOUR_SPACE: &str = "colour_space";

/// The words of `colour_space`: `auto` (by file type), then every [`ColourSpace`].
const COLOUR_SPACES: &[&str] = &["auto", ColourSpace::Linear.name(), ColourSpace::Srgb.name()];

/// `colour_space`, declared once for `read` and `write`.
const COLOUR_SPACE_PARAM: ParamDeclaration = ParamDeclaration::choice(
    COLOUR_SPACE,
    COLOUR_SPACES,
    "auto",
    "encoding of the file's images; the graph works on scene-linear values (`srgb`: decoded on \
     read, encoded on write; `auto`: linear for EXR and PFM, sRGB for PNG, JPEG and PNM; maps are \
     never converted)",
);

/// The colour space of the images of a `read` or `write` node's file of `format`.
fn colour_space(params: &Params, format: Format) -> Result<ColourSpace, NodeError> {
    let name = params.text(COLOUR_SPACE)?;
    Ok(ColourSpace::from_name(name).unwrap_or(ColourSpace::of_format(format)))
}

/// The image on required input `port`.
fn image<'v>(context: &'v NodeContext<'_>, port: &str) -> Result<&'v Arc<Image>, NodeError> {
    match context.required(port)? {
        Value::Image(image) => Ok(image),
        other => Err(NodeError::new(format!("input `{port}` is {}, not an image", other.port_type()))),
    }
}

/// The map (disparity, artifact map or mask) on required input `port`.
fn plane<'v>(context: &'v NodeContext<'_>, port: &str) -> Result<&'v Arc<Plane>, NodeError> {
    match context.required(port)? {
        Value::Disparity(plane) | Value::Confidence(plane) | Value::Mask(plane) => Ok(plane),
        other => Err(NodeError::new(format!("input `{port}` is {}, not a map", other.port_type()))),
    }
}

/// The backward maps on required input `port`.
fn maps<'v>(context: &'v NodeContext<'_>, port: &str) -> Result<&'v Arc<BackwardMaps>, NodeError> {
    match context.required(port)? {
        Value::BackwardMaps(maps) => Ok(maps),
        other => Err(NodeError::new(format!("input `{port}` is {}, not backward maps", other.port_type()))),
    }
}

/// The alpha of the maps on input `maps`, when it is 0 or 1 (a view that is an original).
fn original_view(input: &PlanInput<'_>) -> Option<(f64, &'static str)> {
    match input.fact("maps").alpha {
        Some(alpha) if alpha == 0.0 => Some((alpha, "left")),
        Some(alpha) if alpha == 1.0 => Some((alpha, "right")),
        _ => None,
    }
}

/// The frame pattern of `path`.
fn pattern(params: &Params) -> Result<FramePattern, NodeError> {
    FramePattern::parse(params.text(PATH)?).map_err(NodeError::new)
}

/// The file of `view` on the context's frame, by the node's `path`.
fn file(context: &NodeContext<'_>, view: Option<View>) -> Result<PathBuf, NodeError> {
    Ok(context.resolve(&pattern(context.params)?.render(context.frame, view)))
}

/// The lower-case extension of `path` (empty when it has none).
fn extension(path: &Path) -> String {
    path.extension().and_then(|ext| ext.to_str()).unwrap_or("").to_ascii_lowercase()
}

#[cfg(test)]
mod tests;
