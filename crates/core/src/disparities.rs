//! The one way a pair's disparities are computed, whoever asks (the `match` node, the CLI,
//! the OpenFX effects, `eval`): the views made comparable ([`perceptual_pair`]), a search
//! range given or estimated bound by bound ([`Bound`]), a matcher ([`MatchMethod`]) and its
//! refinement ([`Refinement`]); for the semi-global matcher, the frame-border strips filled by
//! colour ([`fill_border_strips`]).

use crate::border_fill::fill_border_strips;
use crate::colour::perceptual_pair;
use crate::error::{CoreError, Result};
use crate::image::Image;
use crate::matcher::{DisparityPair, MatchMethod, MatchParams, MatchStats, match_pair};
use crate::refine::{Refinement, refine_pair};
use crate::search_range::{DisparityRange, RangeEstimate, estimate_range};
use crate::subpixel::subpixel_pair;

/// One limit of the search range: estimated from the pair, or given.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bound {
    /// Estimated ([`estimate_range`]).
    Auto,
    /// Given, in pixels.
    Given(i32),
}

impl Bound {
    /// The word pipeline files and the CLI use for [`Bound::Auto`].
    pub const AUTO: &'static str = "auto";
}

/// How [`compute_disparities`] matches a pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisparitySettings {
    /// The matcher.
    pub method: MatchMethod,
    /// The smallest disparity searched (the block method searches from 0 whatever it is).
    pub min_disparity: Bound,
    /// The largest disparity searched.
    pub max_disparity: Bound,
    /// The matcher's other parameters (their range fields are replaced by the bounds).
    pub params: MatchParams,
    /// The post-processing of the matched maps.
    pub refinement: Refinement,
}

impl DisparitySettings {
    /// The default: the default method over an estimated range, with the default refinement.
    pub const DEFAULT: Self = Self {
        method: MatchMethod::DEFAULT,
        min_disparity: Bound::Auto,
        max_disparity: Bound::Auto,
        params: MatchParams::DEFAULT,
        refinement: Refinement::DEFAULT,
    };
    /// The paper's matcher as the paper ran it: blocks over `0 ..= 64`, no refinement.
    pub const PAPER: Self = Self {
        method: MatchMethod::Block,
        min_disparity: Bound::Given(0),
        max_disparity: Bound::Given(MatchParams::DEFAULT.max_disparity as i32),
        params: MatchParams::DEFAULT,
        refinement: Refinement::None,
    };

    /// Whether either bound is estimated.
    pub fn estimates_range(&self) -> bool {
        self.min_disparity == Bound::Auto || self.max_disparity == Bound::Auto
    }
}

impl Default for DisparitySettings {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// What [`compute_disparities`] did: the range it searched and how the match went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisparityReport {
    /// The matcher that ran.
    pub method: MatchMethod,
    /// The range searched.
    pub range: DisparityRange,
    /// The estimate, when a bound was estimated.
    pub estimate: Option<RangeEstimate>,
    /// Warnings for the caller (range limits, no texture).
    pub stats: MatchStats,
}

/// Both disparity maps of a rectified pair (`left` and `right` as given, any exposure), and
/// what was done to get them.
pub fn compute_disparities(
    left: &Image,
    right: &Image,
    settings: &DisparitySettings,
) -> Result<(DisparityPair, DisparityReport)> {
    let (seen_left, seen_right) = perceptual_pair(left, right);
    let estimate = match settings.estimates_range() {
        true => Some(estimate_range(&seen_left, &seen_right)?),
        false => None,
    };
    let range = searched_range(settings, estimate.as_ref())?;
    let matched = match_pair(&seen_left, &seen_right, settings.method, &settings.params.with_range(range))?;
    // The border strips are filled between the median and the sub-pixel step: the median of
    // whole-pixel disparities is a histogram's, and the step leaves strip pixels alone.
    let whole_pixel = match settings.refinement {
        Refinement::Subpixel => Refinement::WeightedMedian,
        other => other,
    };
    let pair = refine_pair(&seen_left, &seen_right, matched.pair, whole_pixel)?;
    let pair = match settings.method {
        MatchMethod::SemiGlobal => fill_border_strips(&seen_left, &seen_right, pair)?,
        MatchMethod::Block => pair,
    };
    let pair = match settings.refinement {
        Refinement::Subpixel => subpixel_pair(&seen_left, &seen_right, pair)?,
        _ => pair,
    };
    let mut stats = matched.stats;
    stats.textureless |= estimate.is_some_and(|estimate| estimate.textureless);
    Ok((pair, DisparityReport { method: settings.method, range: matched.range, estimate, stats }))
}

/// The range to search: the given bounds, the estimate's for the others (the block method
/// searches from 0).
fn searched_range(settings: &DisparitySettings, estimate: Option<&RangeEstimate>) -> Result<DisparityRange> {
    let bound = |bound: Bound, estimated: fn(&RangeEstimate) -> i32| match (bound, estimate) {
        (Bound::Given(value), _) => Ok(value),
        (Bound::Auto, Some(estimate)) => Ok(estimated(estimate)),
        (Bound::Auto, None) => Err(CoreError::InvalidParameter {
            name: "min_disparity",
            value: Bound::AUTO.into(),
            reason: "no range estimate to take it from".into(),
        }),
    };
    let min = bound(settings.min_disparity, |estimate| estimate.range.min)?;
    let max = bound(settings.max_disparity, |estimate| estimate.range.max)?;
    let range = match settings.method {
        MatchMethod::Block => DisparityRange { min: 0, max: max.max(0) },
        MatchMethod::SemiGlobal => DisparityRange { min, max },
    };
    if range.min > range.max {
        return Err(CoreError::InvalidParameter {
            name: "min_disparity",
            value: range.min.to_string(),
            reason: format!("must not exceed max_disparity ({})", range.max),
        });
    }
    Ok(range)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::SyntheticScene;

    #[test]
    fn the_paper_settings_equal_the_block_matcher_on_perceptual_views() {
        let scene = SyntheticScene::new(96, 48).unwrap();
        let (left, right) = (scene.left(), scene.right());
        let (pair, report) = compute_disparities(&left, &right, &DisparitySettings::PAPER).unwrap();
        let (seen_left, seen_right) = perceptual_pair(&left, &right);
        let direct = crate::matcher::block_match(&seen_left, &seen_right, &MatchParams::DEFAULT).unwrap();
        assert_eq!(pair, direct);
        assert_eq!(report.range, DisparityRange { min: 0, max: 64 });
        assert!(report.estimate.is_none());
    }

    #[test]
    fn a_given_bound_overrides_the_estimate_and_an_inverted_range_names_min_disparity() {
        let scene = SyntheticScene::new(96, 48).unwrap();
        let (left, right) = (scene.left(), scene.right());
        let settings = DisparitySettings { max_disparity: Bound::Given(30), ..DisparitySettings::DEFAULT };
        let (_, report) = compute_disparities(&left, &right, &settings).unwrap();
        assert_eq!(report.range.max, 30);
        assert!(report.estimate.is_some());
        let inverted = DisparitySettings {
            min_disparity: Bound::Given(10),
            max_disparity: Bound::Given(5),
            ..DisparitySettings::DEFAULT
        };
        let error = compute_disparities(&left, &right, &inverted).unwrap_err();
        assert!(matches!(error, CoreError::InvalidParameter { name: "min_disparity", .. }), "{error}");
    }
}
