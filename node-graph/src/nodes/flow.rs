//! `flow`: the backward motion of a frame from the frame before it, by the core's optical
//! flow ([`optical_flow`], Dense Inverse Search).

use std::sync::Arc;

use interaxial_core::flow::{FlowParams, FlowPreset, optical_flow};

use super::{IMAGE, image};
use crate::declaration::{NodeDeclaration, ParamDeclaration, PortDeclaration, PortType};
use crate::error::NodeError;
use crate::node::{NodeContext, NodeKind, ParamProblem};
use crate::value::{Params, Value};

/// `preset`: the flow's parameters by name, or `custom` for the node's own.
pub const PRESET: &str = "preset";

/// The word of `preset` that takes `patch_size`, `patch_stride`, `iterations`,
/// `finest_level`, `levels` and `refinement_iterations` from the node.
pub const CUSTOM: &str = "custom";

/// The words of `preset`.
pub const PRESETS: &[&str] = &["ultrafast", "fast", "medium", CUSTOM];

/// The declaration of `flow`.
pub static DECLARATION: NodeDeclaration = node!(
    "flow",
    "Optical flow",
    "The backward motion of `image` (frame t) from `previous` (frame t − 1; wire it as \
     `plate.left@-1`): the pixel at p shows the point that was at p − m(p), by Dense Inverse \
     Search (Kroeger et al. 2016, with OpenCV's DIS presets): grey pyramids, a grid of patches \
     each found in the previous frame by inverse-compositional Lucas–Kanade from the coarser \
     level's motion, averaged per pixel weighted by how well each patch fits it, then refined \
     variationally. Visible where p − m(p) lies inside the previous frame.",
    &[
        PortDeclaration::required("image", IMAGE, "frame t"),
        PortDeclaration::required("previous", IMAGE, "frame t − 1, the same size"),
    ],
    &[PortDeclaration::required("motion", PortType::Motion, "the backward motion of frame t")],
    &[
        ParamDeclaration::choice(
            PRESET,
            PRESETS,
            "fast",
            "`ultrafast`: 8-px patches every 4 px down to a quarter of the size, 12 steps, no \
             refinement; `fast`: the same with 16 steps and 5 refinement iterations; `medium`: \
             12-px patches every 8 px down to half the size, 25 steps, 5 refinement iterations; \
             `custom`: the six parameters below",
        ),
        ParamDeclaration::int(
            FlowParams::PATCH_SIZE,
            FlowParams::DEFAULT.patch_size as f64,
            "with `preset = \"custom\"`: side of the square patches, pixels of their level",
        ),
        ParamDeclaration::int(
            FlowParams::PATCH_STRIDE,
            FlowParams::DEFAULT.patch_stride as f64,
            "with `preset = \"custom\"`: distance between neighbouring patches, pixels (at most \
             `patch_size`)",
        ),
        ParamDeclaration::int(
            FlowParams::ITERATIONS,
            FlowParams::DEFAULT.iterations as f64,
            "with `preset = \"custom\"`: Gauss–Newton steps per patch and level",
        ),
        ParamDeclaration::int(
            FlowParams::FINEST_LEVEL,
            FlowParams::DEFAULT.finest_level as f64,
            "with `preset = \"custom\"`: finest pyramid level searched (0: full size, 2: a quarter \
             of it), whose motion is scaled up to the frame",
        ),
        ParamDeclaration::int(
            FlowParams::LEVELS,
            FlowParams::DEFAULT.levels as f64,
            "with `preset = \"custom\"`: pyramid levels searched from the finest up (0: as many as \
             the frame allows)",
        ),
        ParamDeclaration::int(
            FlowParams::REFINEMENT,
            FlowParams::DEFAULT.refinement as f64,
            "with `preset = \"custom\"`: fixed-point iterations of the variational refinement of \
             each level's motion (brightness and gradient constancy, smoothness; 0: none)",
        ),
    ],
);

/// `flow`.
#[derive(Debug)]
pub struct Flow;

impl Flow {
    /// The node's flow parameters: the preset's, or with `custom` its own, checked.
    pub fn params(params: &Params) -> Result<FlowParams, ParamProblem> {
        let flow = match params.text(PRESET)? {
            CUSTOM => FlowParams {
                patch_size: params.count(FlowParams::PATCH_SIZE.name)?,
                patch_stride: params.count(FlowParams::PATCH_STRIDE.name)?,
                iterations: params.count(FlowParams::ITERATIONS.name)?,
                finest_level: params.count(FlowParams::FINEST_LEVEL.name)?,
                levels: params.count(FlowParams::LEVELS.name)?,
                refinement: params.count(FlowParams::REFINEMENT.name)?,
            },
            name => FlowPreset::from_name(name)?.params(),
        };
        flow.validate()?;
        Ok(flow)
    }
}

impl NodeKind for Flow {
    fn declaration(&self) -> &NodeDeclaration {
        &DECLARATION
    }

    fn check_params(&self, params: &Params) -> Result<(), ParamProblem> {
        Self::params(params).map(|_| ())
    }

    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        let params = Self::params(context.params)?;
        let motion = optical_flow(image(context, "image")?, image(context, "previous")?, &params)?;
        context.metrics.push(("visible_fraction".to_owned(), motion.visible_fraction()));
        context.set_output("motion", Value::Motion(Arc::new(motion)));
        Ok(())
    }
}
