//! `retarget`: the vergence of a new pair, a horizontal image translation that sets the
//! zero-parallax plane, with clean frame edges; frame-edge violations are warned about.

use std::sync::Arc;

use interaxial_core::retarget::{Convergence, Curve, Edges, Hero, edge_violations, translate};

use super::backward_maps::{HERO, HEROES};
use super::{IMAGE, image};
use crate::declaration::{NodeDeclaration, ParamDeclaration, PortDeclaration, PortType};
use crate::error::NodeError;
use crate::node::{NodeContext, NodeKind, ParamProblem};
use crate::value::{Params, Value};
use interaxial_core::ParamRange;

/// `convergence`: the disparity that goes onto the screen plane.
pub const CONVERGENCE: &str = "convergence";
/// `edges`: what fills the strips the translation uncovers.
pub const EDGES: &str = "edges";
/// `disparity_scale`: from the `disparity` input to the new pair's disparity.
pub const DISPARITY_SCALE: ParamRange = ParamRange::new("disparity_scale", -1.0, 2.0);
/// `curve`: a non-linear mapping from the `disparity` input to the new pair's disparity.
pub const CURVE: &str = "curve";
/// The words of `edges`.
pub const EDGE_CHOICES: &[&str] = choice_names!(Edges);

/// The declaration of `retarget`.
pub static DECLARATION: NodeDeclaration = node!(
    "retarget",
    "Retarget",
    "Translates the views of a new pair horizontally so the disparity `convergence` lies on the \
     screen plane (the new disparity is d − convergence): the synthesized view moves, the hero \
     stays; `edges` keeps the frame edges clean. Warns when the frame edges cut something in \
     front of the screen.",
    &[
        PortDeclaration::required("left", IMAGE, "left view of the new pair"),
        PortDeclaration::required("right", IMAGE, "right view of the new pair"),
        PortDeclaration::optional(
            "disparity",
            PortType::Disparity,
            "disparity on left pixels, times `disparity_scale` the new pair's (for `at:x,y` and the \
             edge report)",
        ),
    ],
    &[
        PortDeclaration::required("left", IMAGE, "the left view, translated"),
        PortDeclaration::required("right", IMAGE, "the right view, translated"),
    ],
    &[
        ParamDeclaration::text(
            CONVERGENCE,
            "0px",
            "the disparity put on the screen: pixels (`12px`), percent of the width (`1.5%`) or \
             the surface at a left-view pixel (`at:x,y`, needs `disparity`)",
        ),
        ParamDeclaration::choice(
            HERO,
            HEROES,
            Hero::DEFAULT.name(),
            "the view that stays in place (`none`: both move by half)",
        ),
        ParamDeclaration::float(
            DISPARITY_SCALE,
            1.0,
            "the new pair's disparity over the `disparity` input's (the baseline scale when the \
             input is the original pair's)",
        ),
        ParamDeclaration::text(
            CURVE,
            "",
            "empty: `disparity_scale` maps the `disparity` input; else the knots `d:r,…` of the \
             non-linear mapping in its place (as on `backward_maps`), for `at:x,y` and the edge report",
        ),
        ParamDeclaration::choice(
            EDGES,
            EDGE_CHOICES,
            Edges::DEFAULT.name(),
            "the strips a translation uncovers: `extend` the edge column, `crop` both views to black \
             there, or `scale` both views up until none shows",
        ),
    ],
);

/// `retarget`.
#[derive(Debug)]
pub struct Retarget;

/// Rows cut by a frame edge in front of the screen above this fraction are warned about.
const VIOLATION_WARNING: f64 = 0.01;

impl Retarget {
    /// The mapping from the `disparity` input to the new pair's: `curve`, else the scale.
    fn mapping(params: &Params) -> Result<Option<Curve>, ParamProblem> {
        let text = params.text(CURVE)?.trim();
        Ok(if text.is_empty() { None } else { Some(Curve::parse(text)?) })
    }

    fn choices(params: &Params) -> Result<(Convergence, Hero, Edges), ParamProblem> {
        Ok((
            Convergence::parse(params.text(CONVERGENCE)?)?,
            Hero::from_name(params.text(HERO)?)?,
            Edges::from_name(params.text(EDGES)?)?,
        ))
    }
}

impl NodeKind for Retarget {
    fn declaration(&self) -> &NodeDeclaration {
        &DECLARATION
    }

    fn check_params(&self, params: &Params) -> Result<(), ParamProblem> {
        Self::mapping(params)?;
        Self::choices(params).map(|_| ())
    }

    fn vertical_reach(&self) -> Option<usize> {
        Some(0)
    }

    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        let (convergence, hero, edges) = Self::choices(context.params)?;
        let (left, right) = (image(context, "left")?.clone(), image(context, "right")?.clone());
        let disparity = match context.input("disparity") {
            Some(Value::Disparity(plane)) => Some(plane.clone()),
            _ => None,
        };
        let scale = context.params.float(DISPARITY_SCALE.name)?;
        let curve = Self::mapping(context.params)?;
        // The new pair's disparity of the input's: the curve's where one is given (for the
        // point of `at:x,y` as for the edge report), else the scale's.
        let mapped = |d: f32| curve.map_or(scale * d, |curve| curve.apply(d));
        let pixels = convergence.pixels(left.width(), disparity.as_deref(), mapped)?;
        let [new_left, new_right] = translate([&left, &right], hero.shifts(pixels), edges)?;
        if let Some(disparity) = disparity {
            let mut moved = (*disparity).clone();
            moved.data_mut().iter_mut().for_each(|d| *d = mapped(*d) - pixels);
            let cut = edge_violations(&moved, 0.5);
            for (edge, fraction) in [("left", cut.left), ("right", cut.right)] {
                if fraction > VIOLATION_WARNING {
                    context.warnings.push(format!(
                        "frame-edge violation: {:.1}% of the rows at the {edge} edge show a surface in \
                         front of the screen (converge nearer, or float the window)",
                        fraction * 100.0
                    ));
                }
            }
        }
        context.set_output("left", Value::Image(Arc::new(new_left)));
        context.set_output("right", Value::Image(Arc::new(new_right)));
        Ok(())
    }
}
