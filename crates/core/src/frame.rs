//! The four stages of one frame, with every plane kept for the next frame.
//!
//! A [`Frame`] holds the backward maps, the synthesized view and its mask, and the artifact
//! map. [`Frame::run`] computes them with the stages' `_into` functions
//! ([`backward_maps_into`], [`synthesize_into`], [`confidence_into`]) and then diffuses the
//! synthesized view in place ([`diffuse_in_place`]): from the second frame of one size on,
//! no plane is allocated and no fresh memory page is touched. Consistent detection lists the
//! few non-zero samples of the artifact map it writes, so the diffusion finds its active
//! pixels from that list instead of scanning the whole map. The results are those of the
//! allocating functions, bit for bit.
//!
//! [`confidence_into`]: crate::confidence::confidence_into
//! [`diffuse_in_place`]: crate::diffusion::diffuse_in_place

use crate::backward_map::{BackwardMapParams, BackwardMaps, backward_maps_into};
use crate::confidence::{ConfidenceParams, confidence_listed_into};
use crate::diffusion::{DiffusionParams, DiffusionStats, diffuse_listed_in_place};
use crate::error::Result;
use crate::image::{Image, Plane};
use crate::synthesis::{Synthesis, synthesize_into};

/// The parameters of the four stages.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrameParams {
    /// Backward maps (alpha, expansion threshold, synthesis mode).
    pub maps: BackwardMapParams,
    /// Artifact detection.
    pub confidence: ConfidenceParams,
    /// Artifact removal.
    pub diffusion: DiffusionParams,
}

/// The planes of one frame, reused by the next [`run`](Self::run).
#[derive(Debug, Clone, Default)]
pub struct Frame {
    /// The backward maps of the last frame.
    pub maps: BackwardMaps,
    /// The last frame's new view, after diffusion (its artifacts removed), and its
    /// visibility mask.
    pub synthesis: Synthesis,
    /// The last frame's artifact map (the diffusion's conductance).
    pub confidence: Plane,
}

impl Frame {
    /// An empty frame: the first [`run`](Self::run) allocates the planes.
    pub fn new() -> Self {
        Self::default()
    }

    /// Runs backward maps, synthesis, confidence and diffusion on one frame; the new view is
    /// then [`view`](Self::view). Errors as the stages do (the frame's contents are then
    /// unspecified).
    pub fn run(
        &mut self,
        left: &Image,
        right: &Image,
        disparity_left: &Plane,
        disparity_right: &Plane,
        params: &FrameParams,
    ) -> Result<DiffusionStats> {
        backward_maps_into(&mut self.maps, disparity_left, disparity_right, &params.maps)?;
        synthesize_into(&mut self.synthesis, left, right, &self.maps)?;
        let Synthesis { image, .. } = &mut self.synthesis;
        // The artifact map's few non-zero samples, when the detection lists them.
        let mut nonzero = Vec::new();
        let map = &mut self.confidence;
        let listed =
            confidence_listed_into(map, image, left, right, &self.maps, &params.confidence, &mut nonzero)?;
        diffuse_listed_in_place(image, map, listed.then_some(nonzero.as_slice()), &params.diffusion)
    }

    /// The last frame's new view, its artifacts removed.
    pub fn view(&self) -> &Image {
        &self.synthesis.image
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backward_map::{SynthesisMode, backward_maps};
    use crate::confidence::{Detection, confidence};
    use crate::diffusion::diffuse;
    use crate::scene::SyntheticScene;
    use crate::synthesis::synthesize;

    fn bits(plane: &Plane) -> Vec<u32> {
        plane.data().iter().map(|value| value.to_bits()).collect()
    }

    fn assert_identical(what: &str, reused: &Plane, fresh: &Plane) {
        assert_eq!(reused.size(), fresh.size(), "{what}");
        assert!(bits(reused) == bits(fresh), "{what}: reused buffers differ from fresh ones");
    }

    /// A sequence of frames through one [`Frame`] (sizes, alphas, modes and detections
    /// changing between them, so every buffer holds another frame's values) equals the
    /// allocating stages frame by frame.
    #[test]
    fn reused_frames_equal_fresh_stages() {
        let frames = [
            (96, 40, 0.3, SynthesisMode::Enhanced, Detection::Consistent),
            (96, 40, 0.7, SynthesisMode::Paper, Detection::Paper),
            (64, 60, 0.5, SynthesisMode::Enhanced, Detection::Paper),
            (64, 60, 0.0, SynthesisMode::Enhanced, Detection::Consistent),
            (64, 60, 1.0, SynthesisMode::Paper, Detection::Consistent),
            (64, 60, 0.5, SynthesisMode::Enhanced, Detection::Consistent),
        ];
        let mut frame = Frame::new();
        for (width, height, alpha, mode, detection) in frames {
            let what = format!("{width}x{height} alpha {alpha} {} {}", mode.name(), detection.name());
            let scene = SyntheticScene::new(width, height).unwrap();
            let (left, mut right) = (scene.left(), scene.right());
            // A bright blotch in the right view only: the views disagree there.
            for plane in right.planes_mut() {
                for (x, y) in (40..48).flat_map(|x| (20..27).map(move |y| (x, y))) {
                    plane.set(x, y, plane.get(x, y) + 0.8);
                }
            }
            // Unknown disparities (hole filling and growth have work to do) and a patch shifted
            // by 5 px (an artifact consistent detection finds).
            let damage = |plane: Plane| {
                Plane::from_fn(width, height, |x, y| match (x * 7 + y * 3) % 29 {
                    0 => f32::NAN,
                    _ if (20..34).contains(&x) && (10..22).contains(&y) => plane.get(x, y) + 5.0,
                    _ => plane.get(x, y),
                })
            };
            let (disparity_left, disparity_right) = (damage(scene.disparity_left()), scene.disparity_right());
            let params = FrameParams {
                maps: BackwardMapParams { alpha, mode, ..BackwardMapParams::DEFAULT },
                confidence: ConfidenceParams { detection, ..ConfidenceParams::DEFAULT },
                diffusion: DiffusionParams::DEFAULT,
            };
            let stats = frame.run(&left, &right, &disparity_left, &disparity_right, &params).unwrap();

            let maps = backward_maps(&disparity_left, &disparity_right, &params.maps).unwrap();
            for (side, reused, fresh) in
                [("left", &frame.maps.left, &maps.left), ("right", &frame.maps.right, &maps.right)]
            {
                assert_eq!(reused.is_some(), fresh.is_some(), "{what}: {side} map");
                if let (Some(reused), Some(fresh)) = (reused, fresh) {
                    assert_identical(&format!("{what}: {side} map"), reused, fresh);
                }
            }
            let synthesis = synthesize(&left, &right, &maps).unwrap();
            assert_identical(&format!("{what}: mask"), &frame.synthesis.mask, &synthesis.mask);
            let map = confidence(&synthesis.image, &left, &right, &maps, &params.confidence).unwrap();
            assert_identical(&format!("{what}: confidence"), &frame.confidence, &map);
            let diffused = diffuse(&synthesis.image, &map, &params.diffusion).unwrap();
            assert_eq!(stats, diffused.stats, "{what}");
            assert_eq!(frame.view().channels(), diffused.image.channels(), "{what}");
            for (c, (reused, fresh)) in frame.view().planes().iter().zip(diffused.image.planes()).enumerate()
            {
                assert_identical(&format!("{what}: channel {c}"), reused, fresh);
            }
            if alpha == 0.5 && detection == Detection::Consistent {
                assert!(stats.active_pixels > 0, "{what}: the comparison includes diffusion");
            }
        }
    }

    #[test]
    fn a_bad_frame_is_an_error() {
        let mut frame = Frame::new();
        let scene = SyntheticScene::new(16, 8).unwrap();
        let small = Plane::zeros(8, 8);
        let result = frame.run(
            &scene.left(),
            &scene.right(),
            &scene.disparity_left(),
            &small,
            &FrameParams::default(),
        );
        assert!(result.unwrap_err().to_string().contains("right disparity map"));
    }
}
