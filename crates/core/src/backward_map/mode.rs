//! Stage 1's configuration: which method the pipeline runs ([`SynthesisMode`]: the paper's,
//! or enhanced), enhanced mode's improvements one switch each ([`Enhancements`]), and the
//! disagreement above which the backward maps keep only the nearer view ([`DISAGREEMENT_PX`]).
//! The maps carry their mode, so synthesis and confidence sample as they were built for.

use crate::error::{CoreError, Result};

/// Which synthesis method runs: the published one, or the measured improvements on it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SynthesisMode {
    /// Exactly the paper's method, for reproduction.
    Paper,
    /// The paper's method plus measured improvements: unknown disparities filled and the
    /// foreground of both disparity maps grown by one pixel before inversion (edge pixels,
    /// blends of foreground and background, stay with the foreground).
    Enhanced,
}

impl SynthesisMode {
    /// The default: `Enhanced`.
    pub const DEFAULT: Self = Self::Enhanced;
    /// Every mode, in declaration order.
    pub const ALL: [Self; 2] = [Self::Paper, Self::Enhanced];

    /// The name pipeline files and the CLI use (`paper`, `enhanced`).
    pub const fn name(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::Enhanced => "enhanced",
        }
    }

    /// The mode called `name`; errors (naming parameter `mode`) on anything else.
    pub fn from_name(name: &str) -> Result<Self> {
        crate::param::choice("mode", Self::ALL, Self::name, name)
    }
}

impl Default for SynthesisMode {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl SynthesisMode {
    /// The improvements this mode applies.
    pub const fn enhancements(self) -> Enhancements {
        match self {
            Self::Paper => Enhancements::NONE,
            Self::Enhanced => Enhancements::ENHANCED,
        }
    }
}

/// The improvements of enhanced mode, one switch each (so each can be measured alone).
/// Gains on the shared Middlebury scenes are listed in the README's quality section.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Enhancements {
    /// Fill unknown disparities and grow the foreground of both maps by one pixel (3×3
    /// maximum filter) before inversion: edge pixels, blends of foreground and background
    /// that ground truth and matchers put 1–2 px inside the foreground, stay with it instead
    /// of leaving ghost outlines.
    pub foreground_growth: bool,
    /// Where both views see a pixel but their disparities disagree by more than
    /// [`DISAGREEMENT_PX`], keep only the nearer one instead of blending the two surfaces.
    pub keep_nearer: bool,
    /// Sample with Keys' 4-tap cubic kernel ([`CUBIC_A`](crate::sampling::CUBIC_A)) instead of linear interpolation.
    pub cubic_sampling: bool,
    /// Fill holes from the background side: interpolate across a hole only when both sides
    /// lie at similar depth ([`SIMILAR_DEPTH_PX`](crate::synthesis::SIMILAR_DEPTH_PX)), otherwise extend the farther side.
    pub background_fill: bool,
    /// Beyond a camera (`alpha` outside `[0, 1]`), where extrapolation uncovers wide strips
    /// of background, fill holes from the background side (as `background_fill` does) and
    /// leave the farther view out: it would only show what the nearer view hides, which it
    /// sees even less (mostly matching errors). Measured +0.2 dB at alpha 2 with matched
    /// disparities.
    pub background_beyond: bool,
    /// Beyond a camera, fill holes with the background side's texture mirrored across the
    /// hole's border ([`BACKGROUND_RUN_PX`](crate::synthesis::BACKGROUND_RUN_PX)) instead of
    /// its one value: texture instead of a smear, but measured 0.7–0.9 dB lower PSNR, so off.
    pub texture_fill: bool,
    /// Beyond a camera, where the nearer view's disparity errors are amplified: its
    /// disparities through a 3×3 median and segments up to
    /// [`EXPANSION_BEYOND_PX`](crate::backward_map::EXPANSION_BEYOND_PX) kept as surfaces
    /// (`backward_map/beyond.rs`). Measured +0.3 dB at alpha 2 with matched disparities.
    pub median_beyond: bool,
    /// Beyond a camera, the hole fill (one value per row) averaged down each column over the
    /// hole pixels within [`HOLE_MEAN_ROWS`](crate::synthesis::HOLE_MEAN_ROWS): the wide
    /// disocclusions get the background's mean instead of streaks. Measured +0.3 dB at alpha 2
    /// with matched disparities.
    pub hole_mean_beyond: bool,
    /// A light 3×3 smoothing ([`EDGE_CENTRE_WEIGHT`](crate::synthesis::EDGE_CENTRE_WEIGHT)) restricted to the 2-px line along the
    /// new view's depth edges (jumps above [`EDGE_JUMP_PX`](crate::synthesis::EDGE_JUMP_PX)), one pixel on each side.
    pub edge_smoothing: bool,
}

impl Enhancements {
    /// None: the paper's method.
    pub const NONE: Self = Self {
        foreground_growth: false,
        keep_nearer: false,
        cubic_sampling: false,
        background_fill: false,
        background_beyond: false,
        texture_fill: false,
        median_beyond: false,
        hole_mean_beyond: false,
        edge_smoothing: false,
    };
    /// Enhanced mode: every improvement that measured a gain. Background-side hole filling
    /// (rows only) measured −0.01 dB on the shared scenes and stays off.
    pub const ENHANCED: Self = Self {
        foreground_growth: true,
        keep_nearer: true,
        cubic_sampling: true,
        background_fill: false,
        background_beyond: true,
        texture_fill: false,
        median_beyond: true,
        hole_mean_beyond: true,
        edge_smoothing: true,
    };
    /// The switch names, as [`Enhancements::set`] spells them.
    pub const NAMES: [&'static str; 9] = [
        "foreground_growth",
        "keep_nearer",
        "cubic_sampling",
        "background_fill",
        "background_beyond",
        "texture_fill",
        "median_beyond",
        "hole_mean_beyond",
        "edge_smoothing",
    ];

    /// Turns the improvement called `name` on or off; errors on an unknown name.
    pub fn set(&mut self, name: &str, on: bool) -> Result<()> {
        let switch = match name {
            "foreground_growth" => &mut self.foreground_growth,
            "keep_nearer" => &mut self.keep_nearer,
            "cubic_sampling" => &mut self.cubic_sampling,
            "background_fill" => &mut self.background_fill,
            "background_beyond" => &mut self.background_beyond,
            "texture_fill" => &mut self.texture_fill,
            "median_beyond" => &mut self.median_beyond,
            "hole_mean_beyond" => &mut self.hole_mean_beyond,
            "edge_smoothing" => &mut self.edge_smoothing,
            _ => {
                return Err(CoreError::InvalidParameter {
                    name: "enhancements",
                    value: name.to_owned(),
                    reason: format!("must be one of: {}", Self::NAMES.join(", ")),
                });
            }
        };
        *switch = on;
        Ok(())
    }
}

/// Disparity disagreement (pixels) above which [`Enhancements::keep_nearer`] keeps only the
/// nearer view.
pub const DISAGREEMENT_PX: f32 = 24.0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mode_names_round_trip() {
        for mode in SynthesisMode::ALL {
            assert_eq!(SynthesisMode::from_name(mode.name()).unwrap(), mode);
        }
        let err = SynthesisMode::from_name("fancy").unwrap_err().to_string();
        assert!(err.contains("`mode`") && err.contains("fancy"), "{err}");
    }
}
