//! `match`: a pair's disparities through the core's one entry point
//! ([`compute_disparities`]): a matcher over a signed range, given or estimated bound by
//! bound, and its post-processing (`match` is a Rust keyword, hence the file's name).

use std::sync::Arc;

use interaxial_core::ParamRange;
use interaxial_core::disparities::{Bound, DisparityReport, DisparitySettings, compute_disparities};
use interaxial_core::matcher::{MatchMethod, MatchParams};
use interaxial_core::refine::Refinement;

use super::{IMAGE, image};
use crate::declaration::{NodeDeclaration, ParamDeclaration, PortDeclaration, PortType};
use crate::error::NodeError;
use crate::node::{NodeContext, NodeKind, ParamProblem};
use crate::value::{Params, Value};

/// `refine`: the post-processing of the matched disparities.
pub const REFINE: &str = "refine";

/// `method`: the matcher.
pub const METHOD: &str = "method";

/// The words of `refine`.
pub const REFINEMENTS: &[&str] = choice_names!(Refinement);

/// The words of `method`.
pub const METHODS: &[&str] = choice_names!(MatchMethod);

/// Valid given values of `max_disparity`: signed, like `min_disparity` (a plate converged
/// in front of everything has only negative disparities).
pub const MAX_DISPARITY: ParamRange =
    ParamRange::new("max_disparity", MatchParams::MIN_DISPARITY.min, MatchParams::MIN_DISPARITY.max);

/// The declaration of `match`.
pub static DECLARATION: NodeDeclaration = node!(
    "match",
    "Disparity matcher",
    "Computes both disparity maps of a rectified pair. `method = \"sgm\"`: census costs \
     aggregated semi-globally over a signed range; `\"block\"`: the paper's matcher (SAD window, \
     winner-takes-all, left-right cross-check, holes filled with the farthest neighbouring depth, \
     3×3 median) from 0. Each bound of the range is given or `\"auto\"`: estimated from a coarse \
     level of the pair (the run reports the range searched, and warns when more than 1% of the \
     matches sit on one of its limits, or when the pair has no texture). Then, unless \
     `refine = \"none\"`, disparity edges moved onto image edges (and, by default, \
     disparities to sub-pixel positions). The views are compared divided \
     by their common peak and sRGB-encoded, so any exposure of a scene-linear plate matches alike.",
    &[
        PortDeclaration::required("left", IMAGE, "left view"),
        PortDeclaration::required("right", IMAGE, "right view"),
    ],
    &[
        PortDeclaration::required("disparity_left", PortType::Disparity, "d_l on left pixels"),
        PortDeclaration::required("disparity_right", PortType::Disparity, "d_r on right pixels"),
    ],
    &[
        ParamDeclaration::choice(
            METHOD,
            METHODS,
            MatchMethod::DEFAULT.name(),
            "`sgm`: semi-global matching of census costs over the signed range; `block`: the \
             paper's SAD block matcher, which searches from 0 (`min_disparity` unused)",
        ),
        ParamDeclaration::int_or_auto(
            MatchParams::MIN_DISPARITY,
            "smallest disparity searched, pixels (negative: behind the screen plane of a \
             converged plate), or `auto`: estimated from the pair",
        ),
        ParamDeclaration::int_or_auto(
            MAX_DISPARITY,
            "largest disparity searched, pixels, or `auto`: estimated from the pair",
        ),
        ParamDeclaration::int(
            MatchParams::WINDOW,
            MatchParams::DEFAULT.window as f64,
            "side of the square SAD window of the block method, pixels (odd)",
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
            "`subpixel`: `weighted_median`, then each disparity moved (at most half a pixel) to \
             where a 5×5 window of the two views agrees best; `weighted_median`: disparity edges \
             moved onto image edges (colour-weighted median at depth edges, then a second \
             cross-check), whole pixels; `none`: the matcher's output as it is",
        ),
    ],
);

/// `match`.
#[derive(Debug)]
pub struct Match;

impl Match {
    /// The settings of a node for [`compute_disparities`], checked as far as they can be
    /// without the images (each field in its range, a given `min_disparity` at most a given
    /// `max_disparity`).
    pub fn settings(params: &Params) -> Result<DisparitySettings, ParamProblem> {
        let core = MatchParams {
            window: params.count(MatchParams::WINDOW.name)?,
            cross_check_tolerance: params.float(MatchParams::CROSS_CHECK_TOLERANCE.name)?,
            ..MatchParams::DEFAULT
        };
        core.validate()?;
        let min_disparity = bound(params, MatchParams::MIN_DISPARITY.name)?;
        let max_disparity = bound(params, MAX_DISPARITY.name)?;
        if let (Bound::Given(min), Bound::Given(max)) = (min_disparity, max_disparity)
            && min > max
        {
            return Err(ParamProblem {
                param: Some(MatchParams::MIN_DISPARITY.name.to_owned()),
                message: format!(
                    "`min_disparity` = {min} exceeds `max_disparity` = {max}: the range is empty \
                     (lower `min_disparity`, raise `max_disparity`, or set either to \"auto\")"
                ),
            });
        }
        Ok(DisparitySettings {
            method: MatchMethod::from_name(params.text(METHOD)?)?,
            min_disparity,
            max_disparity,
            params: core,
            refinement: Self::refinement(params)?,
        })
    }

    /// The node's post-processing of the matched disparities.
    pub fn refinement(params: &Params) -> Result<Refinement, ParamProblem> {
        Ok(Refinement::from_name(params.text(REFINE)?)?)
    }
}

/// The bound parameter `name` holds.
fn bound(params: &Params, name: &str) -> Result<Bound, ParamProblem> {
    Ok(match params.whole_or_auto(name)? {
        None => Bound::Auto,
        Some(value) => Bound::Given(value.clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32),
    })
}

/// `auto` or the given value of a bound, for `--explain`.
fn bound_text(bound: Bound) -> String {
    match bound {
        Bound::Auto => Bound::AUTO.to_owned(),
        Bound::Given(value) => value.to_string(),
    }
}

/// The range a match searched, how it was chosen and the method: the run's note.
pub fn range_note(settings: &DisparitySettings, report: &DisparityReport) -> String {
    let how = match (settings.min_disparity, settings.max_disparity) {
        (Bound::Given(_), Bound::Given(_)) => "as given",
        (Bound::Auto, Bound::Auto) => "estimated from the pair",
        (Bound::Auto, Bound::Given(_)) => "min_disparity estimated from the pair",
        (Bound::Given(_), Bound::Auto) => "max_disparity estimated from the pair",
    };
    format!(
        "searched disparities {}..={} px ({how}) with method `{}`",
        report.range.min,
        report.range.max,
        report.method.name()
    )
}

/// The warnings of a match: a range whose limits hold more than 1% of the winners, a pair
/// without texture, and a given negative bound the block method cannot search.
pub fn match_warnings(settings: &DisparitySettings, report: &DisparityReport) -> Vec<String> {
    let mut warnings = Vec::new();
    let range = report.range;
    if report.stats.range_too_narrow() {
        let chosen = match (settings.min_disparity, settings.max_disparity) {
            (Bound::Given(_), Bound::Given(_)) => "given",
            (Bound::Auto, Bound::Auto) => "estimated",
            _ => "partly estimated",
        };
        warnings.push(format!(
            "{:.1}% of the matches sit on a limit of the {chosen} disparity range {}..={} px: the \
             scene's disparities probably reach beyond it; widen the range (`min_disparity`, \
             `max_disparity`; `--min-disp`, `--max-disp`)",
            100.0 * report.stats.at_range_limit,
            range.min,
            range.max
        ));
    }
    if report.stats.textureless {
        warnings.push(
            "the views have (almost) no texture: there is nothing to match, the disparities are a \
             flat guess"
                .to_owned(),
        );
    }
    // An estimated bound carries a safety margin: only a given one says the scene has them.
    if let (MatchMethod::Block, Bound::Given(lowest)) = (report.method, settings.min_disparity)
        && lowest < 0
    {
        warnings.push(format!(
            "the block method searches from 0 px, not from `min_disparity` = {lowest}: negative \
             disparities are mismatched; use `method = \"sgm\"`"
        ));
    }
    warnings
}

impl NodeKind for Match {
    fn declaration(&self) -> &NodeDeclaration {
        &DECLARATION
    }

    fn check_params(&self, params: &Params) -> Result<(), ParamProblem> {
        Self::settings(params).map(|_| ())
    }

    fn keeps_size(&self) -> bool {
        true
    }

    fn describe(&self, params: &Params, _frame: Option<i64>, _base_dir: &std::path::Path) -> Option<String> {
        let settings = Self::settings(params).ok()?;
        let estimated = if settings.estimates_range() { " (auto: estimated at run time)" } else { "" };
        Some(format!(
            "searches disparities {}..={}{estimated}, method `{}`",
            bound_text(settings.min_disparity),
            bound_text(settings.max_disparity),
            settings.method.name()
        ))
    }

    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        let settings = Self::settings(context.params)?;
        let (left, right) = (image(context, "left")?, image(context, "right")?);
        let (pair, report) = compute_disparities(left, right, &settings)?;
        context.notes.push(range_note(&settings, &report));
        context.warnings.extend(match_warnings(&settings, &report));
        context.metrics.push((MatchParams::MIN_DISPARITY.name.to_owned(), f64::from(report.range.min)));
        context.metrics.push((MAX_DISPARITY.name.to_owned(), f64::from(report.range.max)));
        context.set_output("disparity_left", Value::Disparity(Arc::new(pair.left)));
        context.set_output("disparity_right", Value::Disparity(Arc::new(pair.right)));
        Ok(())
    }
}
