//! The paper's stages and its matcher as nodes: each reads its inputs, builds the core
//! parameter struct from its parameters and calls the core function.

use std::sync::Arc;

use interaxial_core::backward_map::{BackwardMapParams, BackwardMaps, SynthesisMode, backward_maps};
use interaxial_core::confidence::{ConfidenceParams, Detection, confidence};
use interaxial_core::diffusion::{DiffusionParams, Scheme, diffuse_in_place};
use interaxial_core::matcher::{MatchParams, block_match};
use interaxial_core::refine::{Refinement, refine_pair};
use interaxial_core::synthesis::{Visibility, synthesize};
use interaxial_core::{Image, Plane};

use crate::declaration::NodeDeclaration;
use crate::error::NodeError;
use crate::node::{Decision, Fact, NodeContext, NodeKind, ParamProblem, PlanInput, Shortcut};
use crate::registry;
use crate::value::{Params, Value};

pub(crate) fn image<'v>(context: &'v NodeContext<'_>, port: &str) -> Result<&'v Arc<Image>, NodeError> {
    match context.required(port)? {
        Value::Image(image) => Ok(image),
        other => Err(NodeError::new(format!("input `{port}` is {}, not an image", other.port_type()))),
    }
}

pub(crate) fn plane<'v>(context: &'v NodeContext<'_>, port: &str) -> Result<&'v Arc<Plane>, NodeError> {
    match context.required(port)? {
        Value::Disparity(plane) | Value::Confidence(plane) | Value::Mask(plane) => Ok(plane),
        other => Err(NodeError::new(format!("input `{port}` is {}, not a map", other.port_type()))),
    }
}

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

/// `match`.
#[derive(Debug)]
pub struct Match;

impl Match {
    /// The core parameters of a node (validated by the core).
    pub fn core_params(params: &Params) -> Result<MatchParams, ParamProblem> {
        let core = MatchParams {
            window: params.count("window")?,
            max_disparity: params.count("max_disparity")?,
            cross_check_tolerance: params.float("cross_check_tolerance")?,
            ..MatchParams::DEFAULT
        };
        core.validate()?;
        Ok(core)
    }

    /// The node's post-processing of the matched disparities.
    pub fn refinement(params: &Params) -> Result<Refinement, ParamProblem> {
        Ok(Refinement::from_name(params.text(registry::MATCH_REFINE)?)?)
    }
}

impl NodeKind for Match {
    fn declaration(&self) -> &NodeDeclaration {
        &registry::MATCH
    }

    fn check_params(&self, params: &Params) -> Result<(), ParamProblem> {
        Self::core_params(params)?;
        Self::refinement(params).map(|_| ())
    }

    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        let params = Self::core_params(context.params).map_err(|p| NodeError::new(p.message))?;
        let refinement = Self::refinement(context.params).map_err(|p| NodeError::new(p.message))?;
        let (left, right) = (image(context, "left")?, image(context, "right")?);
        let pair = refine_pair(left, right, block_match(left, right, &params)?, refinement)?;
        context.set_output("disparity_left", Value::Disparity(Arc::new(pair.left)));
        context.set_output("disparity_right", Value::Disparity(Arc::new(pair.right)));
        Ok(())
    }
}

/// `backward_maps`.
#[derive(Debug)]
pub struct BackwardMapsNode;

impl BackwardMapsNode {
    /// The core parameters of a node (validated by the core).
    pub fn core_params(params: &Params) -> Result<BackwardMapParams, ParamProblem> {
        let core = BackwardMapParams {
            alpha: params.float("alpha")?,
            expansion_threshold: params.float("expansion_threshold")?,
            mode: SynthesisMode::from_name(params.text("mode")?)?,
        };
        core.validate()?;
        Ok(core)
    }
}

impl NodeKind for BackwardMapsNode {
    fn declaration(&self) -> &NodeDeclaration {
        &registry::BACKWARD_MAPS
    }

    fn check_params(&self, params: &Params) -> Result<(), ParamProblem> {
        Self::core_params(params).map(|_| ())
    }

    fn facts(&self, input: &PlanInput<'_>) -> Vec<(&'static str, Fact)> {
        let alpha = input.params.number("alpha").ok();
        vec![("maps", Fact { alpha, all_zero: false })]
    }

    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        let params = Self::core_params(context.params).map_err(|p| NodeError::new(p.message))?;
        let maps =
            backward_maps(plane(context, "disparity_left")?, plane(context, "disparity_right")?, &params)?;
        context.set_output("maps", Value::BackwardMaps(Arc::new(maps)));
        Ok(())
    }
}

/// `synthesize`.
#[derive(Debug)]
pub struct Synthesize;

impl NodeKind for Synthesize {
    fn declaration(&self) -> &NodeDeclaration {
        &registry::SYNTHESIZE
    }

    fn decide(&self, input: &PlanInput<'_>) -> Decision {
        let Some((alpha, view)) = original_view(input) else { return Decision::Run };
        let code = if view == "left" { Visibility::LeftOnly } else { Visibility::RightOnly };
        Decision::Shortcut {
            needs: vec![view],
            outputs: vec![
                Shortcut::PassThrough { output: "image", input: view },
                Shortcut::Constant { output: "mask", like: view, value: code.code() },
            ],
            reason: format!("alpha = {alpha}: the new view is the {view} image (no maps needed)"),
        }
    }

    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        let result = synthesize(image(context, "left")?, image(context, "right")?, maps(context, "maps")?)?;
        context.set_output("image", Value::Image(Arc::new(result.image)));
        context.set_output("mask", Value::Mask(Arc::new(result.mask)));
        Ok(())
    }
}

/// `confidence`.
#[derive(Debug)]
pub struct Confidence;

impl Confidence {
    /// The core parameters of a node (validated by the core).
    pub fn core_params(params: &Params) -> Result<ConfidenceParams, ParamProblem> {
        let core = ConfidenceParams {
            max_fraction: params.float("max_fraction")?,
            detection: Detection::from_name(params.text("detection")?)?,
        };
        core.validate()?;
        Ok(core)
    }
}

impl NodeKind for Confidence {
    fn declaration(&self) -> &NodeDeclaration {
        &registry::CONFIDENCE
    }

    fn check_params(&self, params: &Params) -> Result<(), ParamProblem> {
        Self::core_params(params).map(|_| ())
    }

    fn facts(&self, input: &PlanInput<'_>) -> Vec<(&'static str, Fact)> {
        let all_zero = original_view(input).is_some()
            || input.params.number("max_fraction").is_ok_and(|fraction| fraction == 0.0);
        vec![("confidence", Fact { alpha: None, all_zero })]
    }

    fn decide(&self, input: &PlanInput<'_>) -> Decision {
        let reason = match original_view(input) {
            Some((alpha, view)) => {
                format!("alpha = {alpha}: the new view is the {view} image, nothing to detect")
            }
            None if input.params.number("max_fraction").is_ok_and(|f| f == 0.0) => {
                "max_fraction = 0: the map is all zero".to_owned()
            }
            None => return Decision::Run,
        };
        Decision::Shortcut {
            needs: vec!["image"],
            outputs: vec![Shortcut::Constant { output: "confidence", like: "image", value: 0.0 }],
            reason,
        }
    }

    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        let params = Self::core_params(context.params).map_err(|p| NodeError::new(p.message))?;
        let map = confidence(
            image(context, "image")?,
            image(context, "left")?,
            image(context, "right")?,
            maps(context, "maps")?,
            &params,
        )?;
        context.set_output("confidence", Value::Confidence(Arc::new(map)));
        Ok(())
    }
}

/// `diffuse`.
#[derive(Debug)]
pub struct Diffuse;

impl Diffuse {
    /// The core parameters of a node (validated by the core).
    pub fn core_params(params: &Params) -> Result<DiffusionParams, ParamProblem> {
        let scheme: Scheme = params.text("scheme")?.parse()?;
        let core = DiffusionParams {
            scheme,
            time_step: params.float("time_step")?,
            iterations: params.count("iterations")? as u32,
            tolerance: params.float("tolerance")?,
        };
        core.validate()?;
        Ok(core)
    }
}

impl NodeKind for Diffuse {
    fn declaration(&self) -> &NodeDeclaration {
        &registry::DIFFUSE
    }

    fn check_params(&self, params: &Params) -> Result<(), ParamProblem> {
        Self::core_params(params).map(|_| ())
    }

    fn decide(&self, input: &PlanInput<'_>) -> Decision {
        let reason = if input.fact("confidence").all_zero {
            "the confidence map is all zero: nothing to smooth".to_owned()
        } else if input.params.number("iterations").is_ok_and(|n| n == 0.0) {
            "iterations = 0".to_owned()
        } else {
            return Decision::Run;
        };
        Decision::Shortcut {
            needs: vec!["image"],
            outputs: vec![Shortcut::PassThrough { output: "image", input: "image" }],
            reason,
        }
    }

    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        let params = Self::core_params(context.params).map_err(|p| NodeError::new(p.message))?;
        let view = image(context, "image")?.clone();
        // The runner hands over the view when this node is its last reader: drop the
        // context's reference too, so that the diffusion runs in place without a copy.
        context.take_input("image");
        let conductance = plane(context, "confidence")?;
        if conductance.data().iter().all(|&c| c == 0.0) {
            context.notes.push("skipped: the confidence map is all zero".into());
            context.set_output("image", Value::Image(view));
            return Ok(());
        }
        let mut image = Arc::try_unwrap(view).unwrap_or_else(|shared| (*shared).clone());
        let stats = diffuse_in_place(&mut image, conductance, &params)?;
        context.notes.extend(stats.warnings);
        context.set_output("image", Value::Image(Arc::new(image)));
        Ok(())
    }
}
