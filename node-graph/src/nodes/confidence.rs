//! `confidence`: stage 3, the artifact map of a synthesized view.

use std::sync::Arc;

use interaxial_core::confidence::{ConfidenceParams, Detection, confidence_into};

use super::{IMAGE, image, maps, original_view};
use crate::declaration::{NodeDeclaration, ParamDeclaration, PortDeclaration, PortType};
use crate::error::NodeError;
use crate::node::{Decision, Fact, NodeContext, NodeKind, ParamProblem, PlanInput, Shortcut};
use crate::value::{Params, Value};

/// `detection`: how artifacts are picked from the evidence.
pub const DETECTION: &str = "detection";

/// The words of `detection`.
pub const DETECTIONS: &[&str] = choice_names!(Detection);

/// `max_fraction`: the share of pixels that may stay non-zero.
const MAX_FRACTION: &str = ConfidenceParams::MAX_FRACTION.name;

/// The declaration of `confidence`.
pub static DECLARATION: NodeDeclaration = node!(
    "confidence",
    "Artifact map",
    "Compares intensity, gradient and Laplacian of the new view with the originals seen \
     through the same maps; keeps the largest values, normalised to [0, 1].",
    &[
        PortDeclaration::required("image", IMAGE, "the synthesized view"),
        PortDeclaration::required("left", IMAGE, "left view"),
        PortDeclaration::required("right", IMAGE, "right view"),
        PortDeclaration::required("maps", PortType::BackwardMaps, "the maps it was made with"),
    ],
    &[PortDeclaration::required("confidence", PortType::Confidence, "artifact map in [0, 1]")],
    &[
        ParamDeclaration::float(
            ConfidenceParams::MAX_FRACTION,
            ConfidenceParams::DEFAULT.max_fraction as f64,
            "at most this fraction of pixels stays non-zero",
        ),
        ParamDeclaration::choice(
            DETECTION,
            DETECTIONS,
            ConfidenceParams::DEFAULT.detection.name(),
            "how artifacts are picked from the evidence (`paper`: the top `max_fraction`)",
        )
    ],
);

/// `confidence`.
#[derive(Debug)]
pub struct Confidence;

impl Confidence {
    /// The core parameters of a node (validated by the core).
    pub fn core_params(params: &Params) -> Result<ConfidenceParams, ParamProblem> {
        let core = ConfidenceParams {
            max_fraction: params.float(MAX_FRACTION)?,
            detection: Detection::from_name(params.text(DETECTION)?)?,
        };
        core.validate()?;
        Ok(core)
    }

    /// Whether `max_fraction` is 0: the map is then all zero.
    fn keeps_nothing(params: &Params) -> bool {
        params.number(MAX_FRACTION).is_ok_and(|fraction| fraction == 0.0)
    }
}

impl NodeKind for Confidence {
    fn declaration(&self) -> &NodeDeclaration {
        &DECLARATION
    }

    fn check_params(&self, params: &Params) -> Result<(), ParamProblem> {
        Self::core_params(params).map(|_| ())
    }

    fn facts(&self, input: &PlanInput<'_>) -> Vec<(&'static str, Fact)> {
        let all_zero = original_view(input).is_some() || Self::keeps_nothing(input.params);
        vec![("confidence", Fact { alpha: None, all_zero })]
    }

    fn decide(&self, input: &PlanInput<'_>) -> Decision {
        let reason = match original_view(input) {
            Some((alpha, view)) => {
                format!("alpha = {alpha}: the new view is the {view} image, nothing to detect")
            }
            None if Self::keeps_nothing(input.params) => format!("{MAX_FRACTION} = 0: the map is all zero"),
            None => return Decision::Run,
        };
        Decision::Shortcut {
            needs: vec!["image"],
            outputs: vec![Shortcut::Constant { output: "confidence", like: "image", value: 0.0 }],
            reason,
        }
    }

    fn keeps_size(&self) -> bool {
        true
    }

    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        let params = Self::core_params(context.params)?;
        let left = image(context, "left")?;
        let (width, height) = left.size();
        let mut map = context.reused_plane(width, height);
        confidence_into(
            &mut map,
            image(context, "image")?,
            left,
            image(context, "right")?,
            maps(context, "maps")?,
            &params,
        )?;
        context.set_output("confidence", Value::Confidence(Arc::new(map)));
        Ok(())
    }
}
