//! `backward_maps`: stage 1, the backward maps of the new view.

use std::sync::Arc;

use interaxial_core::backward_map::{BackwardMapParams, SynthesisMode, backward_maps};

use super::plane;
use crate::declaration::{NodeDeclaration, ParamDeclaration, PortDeclaration, PortType};
use crate::error::NodeError;
use crate::node::{Fact, NodeContext, NodeKind, ParamProblem, PlanInput};
use crate::value::{Params, Value};

/// `mode`: how the disparities are prepared.
pub const MODE: &str = "mode";

/// The words of `mode`.
pub const SYNTHESIS_MODES: &[&str] = choice_names!(SynthesisMode);

/// The declaration of `backward_maps`.
pub static DECLARATION: NodeDeclaration = node!(
    "backward_maps",
    "Backward maps",
    "Inverts the forward maps x − α·d_l and x + (1−α)·d_r per scanline (expansion threshold, \
     painter's algorithm): for each pixel of the new view, where it comes from in each original.",
    &[
        PortDeclaration::required("disparity_left", PortType::Disparity, "d_l on left pixels"),
        PortDeclaration::required("disparity_right", PortType::Disparity, "d_r on right pixels"),
    ],
    &[PortDeclaration::required("maps", PortType::BackwardMaps, "both backward maps")],
    &[
        ParamDeclaration::float(
            BackwardMapParams::ALPHA,
            BackwardMapParams::DEFAULT.alpha as f64,
            "position of the new view: 0 = left camera, 1 = right camera",
        ),
        ParamDeclaration::float(
            BackwardMapParams::EXPANSION_THRESHOLD,
            BackwardMapParams::DEFAULT.expansion_threshold as f64,
            "forward-map segments longer than this (pixels) are depth discontinuities",
        ),
        ParamDeclaration::choice(
            MODE,
            SYNTHESIS_MODES,
            BackwardMapParams::DEFAULT.mode.name(),
            "`paper`: the disparities as given; `enhanced`: unknowns filled, foreground grown by 1 px",
        ),
    ],
);

/// `backward_maps`.
#[derive(Debug)]
pub struct BackwardMapsNode;

impl BackwardMapsNode {
    /// The core parameters of a node (validated by the core).
    pub fn core_params(params: &Params) -> Result<BackwardMapParams, ParamProblem> {
        let core = BackwardMapParams {
            alpha: params.float(BackwardMapParams::ALPHA.name)?,
            expansion_threshold: params.float(BackwardMapParams::EXPANSION_THRESHOLD.name)?,
            mode: SynthesisMode::from_name(params.text(MODE)?)?,
        };
        core.validate()?;
        Ok(core)
    }
}

impl NodeKind for BackwardMapsNode {
    fn declaration(&self) -> &NodeDeclaration {
        &DECLARATION
    }

    fn check_params(&self, params: &Params) -> Result<(), ParamProblem> {
        Self::core_params(params).map(|_| ())
    }

    fn facts(&self, input: &PlanInput<'_>) -> Vec<(&'static str, Fact)> {
        let alpha = input.params.number(BackwardMapParams::ALPHA.name).ok();
        vec![("maps", Fact { alpha, all_zero: false })]
    }

    fn keeps_size(&self) -> bool {
        true
    }

    fn vertical_reach(&self) -> Option<usize> {
        // Per scanline, after the enhanced mode's 3×3 foreground growth of the disparities.
        Some(1)
    }

    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        let params = Self::core_params(context.params)?;
        let maps =
            backward_maps(plane(context, "disparity_left")?, plane(context, "disparity_right")?, &params)?;
        context.set_output("maps", Value::BackwardMaps(Arc::new(maps)));
        Ok(())
    }
}
