//! Every built-in node type, declared once, and the explicit list of them.
//!
//! Defaults and ranges are the core parameter structs' own constants (`DEFAULT`, and one
//! `ParamRange` per numeric field); this file only says which port and parameter names a
//! node has and what they mean.

use std::borrow::Cow;

use interaxial_core::backward_map::{BackwardMapParams, SynthesisMode};
use interaxial_core::confidence::{ConfidenceParams, Detection};
use interaxial_core::diffusion::{DiffusionParams, Scheme};
use interaxial_core::matcher::MatchParams;
use interaxial_core::refine::Refinement;
use interaxial_core::scene::{self, SyntheticScene};

use crate::declaration::{Channels, NodeDeclaration, ParamDeclaration, PortDeclaration, PortType};

const IMAGE: PortType = PortType::Image(Channels::Any);

/// A [`NodeDeclaration`] of `&'static` parts (a macro, so the port and parameter arrays are
/// extended to `'static` in the constant).
macro_rules! node {
    ($type_name:expr, $label:expr, $doc:expr, $inputs:expr, $outputs:expr, $params:expr $(,)?) => {
        NodeDeclaration {
            type_name: Cow::Borrowed($type_name),
            label: Cow::Borrowed($label),
            doc: Cow::Borrowed($doc),
            inputs: Cow::Borrowed($inputs),
            outputs: Cow::Borrowed($outputs),
            params: Cow::Borrowed($params),
        }
    };
}

/// The names of every value of a core choice enum (`ALL` and `name()`), as a `'static` slice.
macro_rules! choice_names {
    ($choice:ty) => {{
        const COUNT: usize = <$choice>::ALL.len();
        const NAMES: [&str; COUNT] = {
            let mut names = [""; COUNT];
            let mut index = 0;
            while index < COUNT {
                names[index] = <$choice>::ALL[index].name();
                index += 1;
            }
            names
        };
        &NAMES
    }};
}

/// The words of `backward_maps.mode`.
pub const SYNTHESIS_MODES: &[&str] = choice_names!(SynthesisMode);
/// The words of `confidence.detection`.
pub const DETECTIONS: &[&str] = choice_names!(Detection);
/// The words of `match.refine`.
pub const REFINEMENTS: &[&str] = choice_names!(Refinement);
/// The words of `diffuse.scheme`.
pub const SCHEMES: &[&str] = choice_names!(Scheme);

/// `read`: frames from EXR, PNG/JPEG/PNM or PFM files.
pub static READ: NodeDeclaration = node!(
    "read",
    "Read",
    "Reads a file or a frame sequence. A mono file gives `image`; a stereo EXR (or a `%V`/`%v` \
     pattern naming two files) gives `left` and `right`, plus `disparity_left`/`disparity_right` \
     when the file has Nuke disparity layers; a single-channel file read as a map gives `disparity`.",
    &[],
    &[
        PortDeclaration::required("image", IMAGE, "the picture of a mono file"),
        PortDeclaration::required("left", IMAGE, "the left view of a stereo file or pattern"),
        PortDeclaration::required("right", IMAGE, "the right view of a stereo file or pattern"),
        PortDeclaration::required(
            "disparity_left",
            PortType::Disparity,
            "d_l, from a stereo EXR's disparity layer",
        ),
        PortDeclaration::required(
            "disparity_right",
            PortType::Disparity,
            "d_r, from a stereo EXR's disparity layer",
        ),
        PortDeclaration::required(
            "disparity",
            PortType::Disparity,
            "a single-channel file read as a disparity map",
        ),
        PortDeclaration::required(
            "confidence",
            PortType::Confidence,
            "a single-channel file read as an artifact map",
        ),
        PortDeclaration::required("mask", PortType::Mask, "a single-channel file read as a mask"),
    ],
    &[
        ParamDeclaration::path(
            "path",
            "file or frame pattern (`####`, `%04d`, `%V` = left/right, `%v` = l/r), relative to the pipeline file",
        ),
        ParamDeclaration::float(
            READ_DISPARITY_SCALE,
            1.0,
            "`disparity` of an 8/16-bit file = value / scale, 0 = unknown (Middlebury convention)",
        ),
    ],
);

/// The range of `read.disparity_scale` (a graph-level parameter, not a core one).
pub const READ_DISPARITY_SCALE: interaxial_core::ParamRange =
    interaxial_core::ParamRange::new("disparity_scale", 1e-6, 1e6);

/// `scene`: the procedural stereo scene with exact ground truth.
pub static SCENE: NodeDeclaration = node!(
    "scene",
    "Synthetic scene",
    "Renders the procedural rectified stereo scene (slanted textured background, shapes at \
     several depths, a stripe pattern, a low-texture patch) with its exact disparities and the \
     exact view at `alpha`: the embedded default data and ground truth.",
    &[],
    &[
        PortDeclaration::required("left", IMAGE, "left view (RGB)"),
        PortDeclaration::required("right", IMAGE, "right view (RGB)"),
        PortDeclaration::required("disparity_left", PortType::Disparity, "exact d_l"),
        PortDeclaration::required("disparity_right", PortType::Disparity, "exact d_r"),
        PortDeclaration::required("view", IMAGE, "the exact view at `alpha` (ground truth)"),
    ],
    &[
        ParamDeclaration::int(SyntheticScene::WIDTH, scene::DEFAULT_WIDTH as f64, "width in pixels"),
        ParamDeclaration::int(SyntheticScene::HEIGHT, scene::DEFAULT_HEIGHT as f64, "height in pixels"),
        ParamDeclaration::float(
            SyntheticScene::ALPHA,
            BackwardMapParams::DEFAULT.alpha as f64,
            "position of the ground-truth `view`: 0 = left camera, 1 = right camera",
        ),
    ],
);

/// `write`: an image or map to a file, atomically.
pub static WRITE: NodeDeclaration = node!(
    "write",
    "Write",
    "Writes `image` (a view or any map) to an EXR, PNG or PFM file chosen by extension, or \
     `left` + `right` to a stereo EXR. With `template`, writes a copy of that stereo EXR whose \
     right view is `image` (or which gains `image` as view `add_view`), keeping every other \
     channel, part and attribute bit for bit. The file appears only once it is complete.",
    &[
        PortDeclaration::optional(
            "image",
            PortType::Raster,
            "the view or map to write (with `template`: the new view)",
        ),
        PortDeclaration::optional("left", IMAGE, "left view of a stereo EXR"),
        PortDeclaration::optional("right", IMAGE, "right view of a stereo EXR"),
    ],
    &[],
    &[
        ParamDeclaration::path(
            "path",
            "output file or frame pattern (`####`, `%04d`), relative to the pipeline file",
        ),
        ParamDeclaration::optional_path(
            WRITE_TEMPLATE,
            "stereo EXR (or frame pattern) copied into the output with its right view replaced by \
             `image`; every untouched channel is kept (empty: no template)",
        ),
        ParamDeclaration::text(
            WRITE_ADD_VIEW,
            "",
            "with `template`: add `image` as a view of this name and keep the right view (empty: replace the right view)",
        ),
    ],
);

/// `write.template`: the stereo EXR the new view is written into.
pub const WRITE_TEMPLATE: &str = "template";
/// `write.add_view`: the name of an added view, instead of replacing the right one.
pub const WRITE_ADD_VIEW: &str = "add_view";

/// `match`: the paper's block matcher, and its post-processing.
pub static MATCH: NodeDeclaration = node!(
    "match",
    "Block matcher",
    "Computes both disparity maps of a rectified pair: SAD window, winner-takes-all, left-right \
     cross-check, holes filled with the farthest neighbouring depth, 3×3 median (the paper's \
     matcher); then, unless `refine = \"none\"`, disparity edges moved onto image edges.",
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
            MATCH_REFINE,
            REFINEMENTS,
            Refinement::DEFAULT.name(),
            "`weighted_median`: disparity edges moved onto image edges (colour-weighted median at \
             depth edges, then a second cross-check); `none`: the paper's matcher output as it is",
        ),
    ],
);

/// `match.refine`: the post-processing of the matched disparities.
pub const MATCH_REFINE: &str = "refine";

/// `backward_maps`: stage 1.
pub static BACKWARD_MAPS: NodeDeclaration = node!(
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
            "mode",
            SYNTHESIS_MODES,
            BackwardMapParams::DEFAULT.mode.name(),
            "`paper`: the disparities as given; `enhanced`: unknowns filled, foreground grown by 1 px",
        ),
    ],
);

/// `synthesize`: stage 2.
pub static SYNTHESIZE: NodeDeclaration = node!(
    "synthesize",
    "Synthesize",
    "Samples both originals through the backward maps, blends them by alpha and fills holes \
     along the scanline.",
    &[
        PortDeclaration::required("left", IMAGE, "left view"),
        PortDeclaration::required("right", IMAGE, "right view"),
        PortDeclaration::required("maps", PortType::BackwardMaps, "backward maps of the new view"),
    ],
    &[
        PortDeclaration::required("image", IMAGE, "the new view"),
        PortDeclaration::required(
            "mask",
            PortType::Mask,
            "0 = hole, 1 = left only, 2 = right only, 3 = both",
        ),
    ],
    &[],
);

/// `confidence`: stage 3.
pub static CONFIDENCE: NodeDeclaration = node!(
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
            "detection",
            DETECTIONS,
            ConfidenceParams::DEFAULT.detection.name(),
            "how artifacts are picked from the evidence (`paper`: the top `max_fraction`)",
        )
    ],
);

/// `diffuse`: stage 4.
pub static DIFFUSE: NodeDeclaration = node!(
    "diffuse",
    "Remove artifacts",
    "Anisotropic diffusion driven by the artifact map: artifacts are smoothed, trusted pixels \
     are untouched. Skipped when the map is all zero.",
    &[
        PortDeclaration::required("image", IMAGE, "the view to clean"),
        PortDeclaration::required("confidence", PortType::Confidence, "the conductance (artifact map)"),
    ],
    &[PortDeclaration::required("image", IMAGE, "the cleaned view")],
    &[
        ParamDeclaration::choice(
            "scheme",
            SCHEMES,
            DiffusionParams::DEFAULT.scheme.name(),
            "`paper`: the paper's explicit steps; `stable`: its final time in stable steps; `exact`: exp(−T·L) to `tolerance`",
        ),
        ParamDeclaration::float(
            DiffusionParams::TIME_STEP,
            DiffusionParams::DEFAULT.time_step as f64,
            "time step of the paper's scheme",
        ),
        ParamDeclaration::int(
            DiffusionParams::ITERATIONS,
            DiffusionParams::DEFAULT.iterations as f64,
            "steps of the paper's scheme (final time = iterations × time_step)",
        ),
        ParamDeclaration::float(
            DiffusionParams::TOLERANCE,
            DiffusionParams::DEFAULT.tolerance as f64,
            "truncation error of the `exact` scheme",
        ),
    ],
);

/// `side_by_side`: a stereo preview.
pub static SIDE_BY_SIDE: NodeDeclaration = node!(
    "side_by_side",
    "Side by side",
    "Places `left` and `right` next to each other (a stereo preview); grey inputs are repeated \
     to match a colour one.",
    &[
        PortDeclaration::required("left", IMAGE, "shown on the left"),
        PortDeclaration::required("right", IMAGE, "shown on the right (same height)"),
    ],
    &[PortDeclaration::required("image", IMAGE, "both views, side by side")],
    &[],
);

/// `compare`: image quality, into the run report.
pub static COMPARE: NodeDeclaration = node!(
    "compare",
    "Compare",
    "PSNR, SSIM and largest absolute difference of `image` against `reference`, written to the \
     run report (every compare node is an output of the graph).",
    &[
        PortDeclaration::required("image", IMAGE, "the image under test"),
        PortDeclaration::required("reference", IMAGE, "the ground truth"),
    ],
    &[
        PortDeclaration::required("psnr", PortType::Scalar, "PSNR in dB, peak 1"),
        PortDeclaration::required("ssim", PortType::Scalar, "mean SSIM"),
        PortDeclaration::required("max_error", PortType::Scalar, "largest absolute difference"),
    ],
    &[],
);

static REGISTRY: [&NodeDeclaration; 10] = [
    &READ,
    &SCENE,
    &WRITE,
    &MATCH,
    &BACKWARD_MAPS,
    &SYNTHESIZE,
    &CONFIDENCE,
    &DIFFUSE,
    &COMPARE,
    &SIDE_BY_SIDE,
];

/// Every built-in node type, in the order the docs list them.
pub fn registry() -> &'static [&'static NodeDeclaration] {
    &REGISTRY
}

/// The built-in node type called `type_name`.
pub fn find(type_name: &str) -> Option<&'static NodeDeclaration> {
    registry().iter().copied().find(|declaration| declaration.type_name == type_name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::declaration::DefaultValue;

    #[test]
    fn type_names_are_unique_and_findable() {
        for declaration in registry() {
            let found = find(&declaration.type_name).unwrap();
            assert!(std::ptr::eq(found, *declaration), "{} listed twice", declaration.type_name);
        }
        assert!(find("no_such_node").is_none());
    }

    #[test]
    fn every_default_lies_in_its_range() {
        for declaration in registry() {
            for param in declaration.params.iter() {
                if let (Some(range), DefaultValue::Number(value)) = (param.range, &param.default) {
                    assert!(range.contains(*value), "{}.{}", declaration.type_name, param.name);
                }
            }
        }
    }

    #[test]
    fn defaults_are_the_core_defaults() {
        let alpha = BACKWARD_MAPS.param("alpha").unwrap();
        assert_eq!(alpha.default, DefaultValue::Number(BackwardMapParams::default().alpha as f64));
        let iterations = DIFFUSE.param("iterations").unwrap();
        assert_eq!(iterations.default, DefaultValue::Number(DiffusionParams::default().iterations as f64));
    }
}
