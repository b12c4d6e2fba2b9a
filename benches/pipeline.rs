//! Benchmarks of each stage and the whole pipeline on the synthetic HD scene: 1920×1080,
//! a new view at alpha = 0.5 from the exact disparities, the block matcher searching
//! disparities 0..=144.
//!
//! Run with `cargo bench --bench pipeline`; the README's performance section lists the
//! figures and the machine they came from.

use std::sync::LazyLock;

use divan::{Bencher, black_box};
use interaxial_core::backward_map::{BackwardMapParams, BackwardMaps, backward_maps};
use interaxial_core::confidence::{ConfidenceParams, confidence};
use interaxial_core::diffusion::{DiffusionParams, Scheme, diffuse};
use interaxial_core::matcher::{MatchParams, block_match};
use interaxial_core::scene::SyntheticScene;
use interaxial_core::synthesis::{Synthesis, synthesize};
use interaxial_core::{Image, Plane};

const WIDTH: usize = 1920;
const HEIGHT: usize = 1080;
const ALPHA: f32 = 0.5;
/// The matcher setting for HD frames.
const MAX_DISPARITY: usize = 144;

/// The scene and every stage's input, computed once.
struct Fixture {
    left: Image,
    right: Image,
    disparity_left: Plane,
    disparity_right: Plane,
    maps: BackwardMaps,
    synthesis: Synthesis,
    confidence: Plane,
}

static HD: LazyLock<Fixture> = LazyLock::new(|| {
    let scene = SyntheticScene::new(WIDTH, HEIGHT).expect("HD scene");
    let (left, right) = (scene.left(), scene.right());
    let (disparity_left, disparity_right) = (scene.disparity_left(), scene.disparity_right());
    let maps = backward_maps(&disparity_left, &disparity_right, &map_params()).expect("backward maps");
    let synthesis = synthesize(&left, &right, &maps).expect("synthesis");
    let confidence =
        confidence(&synthesis.image, &left, &right, &maps, &ConfidenceParams::DEFAULT).expect("confidence");
    Fixture { left, right, disparity_left, disparity_right, maps, synthesis, confidence }
});

fn map_params() -> BackwardMapParams {
    BackwardMapParams { alpha: ALPHA, ..BackwardMapParams::DEFAULT }
}

fn match_params() -> MatchParams {
    MatchParams { max_disparity: MAX_DISPARITY, ..MatchParams::DEFAULT }
}

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 20)]
fn backward_maps_hd(bencher: Bencher) {
    let f = &*HD;
    bencher.bench(|| backward_maps(black_box(&f.disparity_left), &f.disparity_right, &map_params()).unwrap());
}

#[divan::bench(sample_count = 20)]
fn synthesize_hd(bencher: Bencher) {
    let f = &*HD;
    bencher.bench(|| synthesize(black_box(&f.left), &f.right, &f.maps).unwrap());
}

#[divan::bench(sample_count = 20)]
fn confidence_hd(bencher: Bencher) {
    let f = &*HD;
    bencher.bench(|| {
        confidence(black_box(&f.synthesis.image), &f.left, &f.right, &f.maps, &ConfidenceParams::DEFAULT)
            .unwrap()
    });
}

#[divan::bench(sample_count = 20, args = [Scheme::Paper, Scheme::Stable])]
fn diffuse_hd(bencher: Bencher, scheme: Scheme) {
    let f = &*HD;
    let params = DiffusionParams { scheme, ..DiffusionParams::DEFAULT };
    bencher.bench(|| diffuse(black_box(&f.synthesis.image), &f.confidence, &params).unwrap());
}

/// Backward maps, synthesis, confidence and diffusion from given disparities (target: 40 ms).
fn four_stages(f: &Fixture, disparity_left: &Plane, disparity_right: &Plane) -> Image {
    let maps = backward_maps(disparity_left, disparity_right, &map_params()).unwrap();
    let synthesis = synthesize(&f.left, &f.right, &maps).unwrap();
    let artifacts =
        confidence(&synthesis.image, &f.left, &f.right, &maps, &ConfidenceParams::DEFAULT).unwrap();
    diffuse(&synthesis.image, &artifacts, &DiffusionParams::DEFAULT).unwrap().image
}

#[divan::bench(sample_count = 20)]
fn four_stages_hd(bencher: Bencher) {
    let f = &*HD;
    bencher.bench(|| four_stages(f, black_box(&f.disparity_left), &f.disparity_right));
}

/// The block matcher at max disparity 144 (target: 250 ms).
#[divan::bench(sample_count = 10)]
fn block_match_hd(bencher: Bencher) {
    let f = &*HD;
    bencher.bench(|| block_match(black_box(&f.left), &f.right, &match_params()).unwrap());
}

/// Matcher, then the four stages on its disparities: the `--match` pipeline.
#[divan::bench(sample_count = 10)]
fn pipeline_with_matcher_hd(bencher: Bencher) {
    let f = &*HD;
    bencher.bench(|| {
        let pair = block_match(black_box(&f.left), &f.right, &match_params()).unwrap();
        four_stages(f, &pair.left, &pair.right)
    });
}
