//! `backward_maps`: stage 1, the backward maps of the new view.

use std::sync::Arc;

use interaxial_core::backward_map::{BackwardMapParams, BackwardMaps, SynthesisMode, backward_maps_into};
use interaxial_core::retarget::{Curve, Hero, Remap};

use super::plane;
use crate::declaration::{NodeDeclaration, ParamDeclaration, PortDeclaration, PortType};
use crate::error::NodeError;
use crate::node::{Fact, NodeContext, NodeKind, ParamProblem, PlanInput};
use crate::value::{Params, Value};

/// `mode`: how the disparities are prepared.
pub const MODE: &str = "mode";

/// The words of `mode`.
pub const SYNTHESIS_MODES: &[&str] = choice_names!(SynthesisMode);

/// `hero`: which view of the new pair is an original.
pub const HERO: &str = "hero";
/// The words of `hero`.
pub const HEROES: &[&str] = choice_names!(Hero);
/// `eye`: which view of the new pair these maps build.
pub const EYE: &str = "eye";
/// The words of `eye`.
pub const EYES: &[&str] = &["left", "right"];
/// `curve`: a non-linear disparity mapping in place of the baseline's `alpha·d`.
pub const CURVE: &str = "curve";

/// The declaration of `backward_maps`.
pub static DECLARATION: NodeDeclaration = node!(
    "backward_maps",
    "Backward maps",
    "Inverts the forward maps x − α·d_l and x + (1−α)·d_r per scanline (expansion threshold, \
     painter's algorithm): for each pixel of the new view, where it comes from in each original. \
     `hero` and `eye` place the view: hero left, the right view at alpha; hero right, the left \
     view at 1 − alpha; hero none, both views at (1 ∓ alpha)/2 (one node per eye).",
    &[
        PortDeclaration::required("disparity_left", PortType::Disparity, "d_l on left pixels"),
        PortDeclaration::required("disparity_right", PortType::Disparity, "d_r on right pixels"),
    ],
    &[PortDeclaration::required("maps", PortType::BackwardMaps, "both backward maps")],
    &[
        ParamDeclaration::float(
            BackwardMapParams::ALPHA,
            BackwardMapParams::DEFAULT.alpha as f64,
            "the new baseline over the original (with hero left: the new right view's position, \
             0 = left camera, 1 = right camera); beyond [0, 1] the view is extrapolated",
        ),
        ParamDeclaration::choice(
            HERO,
            HEROES,
            Hero::DEFAULT.name(),
            "the view kept as it is: `left`, `right`, or `none` (both synthesized symmetrically)",
        ),
        ParamDeclaration::choice(
            EYE,
            EYES,
            "right",
            "the view of the new pair these maps build (not the hero's)",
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
        ParamDeclaration::text(
            CURVE,
            "",
            "empty: the new pair's disparity is alpha·d; else knots `d:r,d:r,…` (2 to 4, pixels, \
             increasing) of a monotone r(d) in its place (Lang et al. 2010; `interaxial retarget \
             --mapping nonlinear` plans one), alpha staying the nominal baseline",
        ),
    ],
);

/// `backward_maps`.
#[derive(Debug)]
pub struct BackwardMapsNode;

impl BackwardMapsNode {
    /// The position of the view the node builds: its `eye` of the pair that `hero` and the
    /// baseline `alpha` give; errors when that eye is the hero's.
    pub fn position(params: &Params) -> Result<f32, ParamProblem> {
        let hero = Hero::from_name(params.text(HERO)?)?;
        let eye = params.text(EYE)?;
        let [left, right] = hero.positions(params.float(BackwardMapParams::ALPHA.name)?)?;
        let position = if eye == "left" { left } else { right };
        position.ok_or_else(|| {
            ParamProblem::from(interaxial_core::CoreError::InvalidParameter {
                name: "eye",
                value: eye.to_owned(),
                reason: format!("is the hero's view with hero {}: the other eye is synthesized", hero.name()),
            })
        })
    }

    /// The non-linear mapping of the view the node builds, if `curve` holds one.
    fn remap(params: &Params) -> Result<Option<Remap>, ParamProblem> {
        let text = params.text(CURVE)?.trim();
        if text.is_empty() {
            return Ok(None);
        }
        let hero = Hero::from_name(params.text(HERO)?)?;
        let weights = hero.remap_weights(params.text(EYE)? == "right")?;
        Ok(Some(Remap { curve: Curve::parse(text)?, weights }))
    }

    /// The core parameters of a node (validated by the core).
    pub fn core_params(params: &Params) -> Result<BackwardMapParams, ParamProblem> {
        let core = BackwardMapParams {
            alpha: Self::position(params)?,
            expansion_threshold: params.float(BackwardMapParams::EXPANSION_THRESHOLD.name)?,
            mode: SynthesisMode::from_name(params.text(MODE)?)?,
            remap: Self::remap(params)?,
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
        let alpha = Self::position(input.params).ok().map(f64::from);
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
        let (disparity_left, disparity_right) =
            (plane(context, "disparity_left")?, plane(context, "disparity_right")?);
        let (width, height) = disparity_left.size();
        let mut maps = BackwardMaps {
            left: Some(context.reused_plane(width, height)),
            right: Some(context.reused_plane(width, height)),
            ..BackwardMaps::default()
        };
        backward_maps_into(&mut maps, disparity_left, disparity_right, &params)?;
        context.set_output("maps", Value::BackwardMaps(Arc::new(maps)));
        Ok(())
    }
}
