//! `match`: the paper's block matcher, and its post-processing (`match` is a Rust keyword,
//! hence the file's name).

use std::sync::Arc;

use interaxial_core::colour::perceptual_pair;
use interaxial_core::matcher::{MatchParams, block_match};
use interaxial_core::refine::{Refinement, refine_pair};

use super::{IMAGE, image};
use crate::declaration::{NodeDeclaration, ParamDeclaration, PortDeclaration, PortType};
use crate::error::NodeError;
use crate::node::{NodeContext, NodeKind, ParamProblem};
use crate::value::{Params, Value};

/// `refine`: the post-processing of the matched disparities.
pub const REFINE: &str = "refine";

/// The words of `refine`.
pub const REFINEMENTS: &[&str] = choice_names!(Refinement);

/// The declaration of `match`.
pub static DECLARATION: NodeDeclaration = node!(
    "match",
    "Block matcher",
    "Computes both disparity maps of a rectified pair: SAD window, winner-takes-all, left-right \
     cross-check, holes filled with the farthest neighbouring depth, 3×3 median (the paper's \
     matcher); then, unless `refine = \"none\"`, disparity edges moved onto image edges. Both \
     compare the views divided by their common peak and sRGB-encoded, so any exposure of a \
     scene-linear plate matches alike.",
    &[
        PortDeclaration::required("left", IMAGE, "left view"),
        PortDeclaration::required("right", IMAGE, "right view"),
    ],
    &[
        PortDeclaration::required("disparity_left", PortType::Disparity, "d_l on left pixels"),
        PortDeclaration::required("disparity_right", PortType::Disparity, "d_r on right pixels"),
    ],
    &[
        ParamDeclaration::int(
            MatchParams::WINDOW,
            MatchParams::DEFAULT.window as f64,
            "side of the square SAD window, pixels (odd)",
        ),
        ParamDeclaration::int(
            MatchParams::MAX_DISPARITY,
            MatchParams::DEFAULT.max_disparity as f64,
            "largest disparity searched, pixels",
        ),
        ParamDeclaration::float(
            MatchParams::CROSS_CHECK_TOLERANCE,
            MatchParams::DEFAULT.cross_check_tolerance as f64,
            "left-right consistency tolerance, pixels",
        ),
        ParamDeclaration::choice(
            REFINE,
            REFINEMENTS,
            Refinement::DEFAULT.name(),
            "`weighted_median`: disparity edges moved onto image edges (colour-weighted median at \
             depth edges, then a second cross-check); `none`: the paper's matcher output as it is",
        ),
    ],
);

/// `match`.
#[derive(Debug)]
pub struct Match;

impl Match {
    /// The core parameters of a node (validated by the core).
    pub fn core_params(params: &Params) -> Result<MatchParams, ParamProblem> {
        let core = MatchParams {
            window: params.count(MatchParams::WINDOW.name)?,
            max_disparity: params.count(MatchParams::MAX_DISPARITY.name)?,
            cross_check_tolerance: params.float(MatchParams::CROSS_CHECK_TOLERANCE.name)?,
            ..MatchParams::DEFAULT
        };
        core.validate()?;
        Ok(core)
    }

    /// The node's post-processing of the matched disparities.
    pub fn refinement(params: &Params) -> Result<Refinement, ParamProblem> {
        Ok(Refinement::from_name(params.text(REFINE)?)?)
    }
}

impl NodeKind for Match {
    fn declaration(&self) -> &NodeDeclaration {
        &DECLARATION
    }

    fn check_params(&self, params: &Params) -> Result<(), ParamProblem> {
        Self::core_params(params)?;
        Self::refinement(params).map(|_| ())
    }

    fn keeps_size(&self) -> bool {
        true
    }

    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        let params = Self::core_params(context.params)?;
        let refinement = Self::refinement(context.params)?;
        let (left, right) = (image(context, "left")?, image(context, "right")?);
        // The matcher and the refinement compare absolute colour differences: they get
        // exposure-normalised, sRGB-encoded views (see `interaxial_core::colour`).
        let (left, right) = perceptual_pair(left, right);
        let (left, right) = (&left, &right);
        let pair = refine_pair(left, right, block_match(left, right, &params)?, refinement)?;
        context.set_output("disparity_left", Value::Disparity(Arc::new(pair.left)));
        context.set_output("disparity_right", Value::Disparity(Arc::new(pair.right)));
        Ok(())
    }
}
