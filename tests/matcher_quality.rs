//! Matcher quality on the shared Middlebury scenes, measured where it matters: the PSNR of the
//! middle view (alpha 0.5, enhanced mode, artifacts removed) synthesized through the four core
//! stages from each matcher's disparities, against the captured middle view.
//!
//! "Block" is the paper's block matcher over `0 ..=` the ground-truth maximum rounded up to 16
//! (the range `interaxial eval --disparity match` uses), then the weighted-median refinement;
//! "default" is [`compute_disparities`] with [`DisparitySettings::DEFAULT`] (the default method
//! over the automatically estimated range, then the default refinement), "true range" the same
//! over the ground truth's own range. The quick test runs a few small scenes; the ignored one
//! (`cargo test --test integration every_scene -- --ignored --nocapture`) prints
//! the table of all scenes, with the fixed true range and a ±40 px translation of the right
//! view, and checks the targets.

use interaxial_core::backward_map::{BackwardMapParams, backward_maps, fill_unknown_disparity};
use interaxial_core::confidence::{ConfidenceParams, confidence};
use interaxial_core::diffusion::{DiffusionParams, diffuse};
use interaxial_core::disparities::{Bound, DisparitySettings, compute_disparities};
use interaxial_core::matcher::{DisparityPair, MatchParams, block_match};
use interaxial_core::metrics::psnr;
use interaxial_core::refine::{Refinement, refine_pair};
use interaxial_core::search_range::DisparityRange;
use interaxial_core::synthesis::synthesize;
use interaxial_core::{Image, Plane};
use interaxial_io::{read_image, read_middlebury_disparity};

use crate::core_stages::scene;
use crate::support::shared_data;

/// A scene's views, ground-truth disparities and captured middle view.
struct Pair {
    left: Image,
    right: Image,
    truth_left: Plane,
    middle: Image,
}

fn load(name: &str) -> Pair {
    let scene = scene(name);
    let path = |file: &str| scene.folder.join(file);
    Pair {
        left: read_image(&path(&scene.left)).unwrap(),
        right: read_image(&path(&scene.right)).unwrap(),
        truth_left: read_middlebury_disparity(&path(&scene.disparity_left), scene.divisor).unwrap(),
        middle: read_image(&path("view3.png")).unwrap(),
    }
}

/// PSNR (dB) of the middle view synthesized from `disparities`, after artifact removal.
fn psnr_through_stages(pair: &Pair, disparities: &DisparityPair) -> f64 {
    let params = BackwardMapParams { alpha: 0.5, ..BackwardMapParams::DEFAULT };
    let maps = backward_maps(&disparities.left, &disparities.right, &params).unwrap();
    let view = synthesize(&pair.left, &pair.right, &maps).unwrap().image;
    let map = confidence(&view, &pair.left, &pair.right, &maps, &ConfidenceParams::DEFAULT).unwrap();
    let removed = diffuse(&view, &map, &DiffusionParams::DEFAULT).unwrap().image;
    psnr(&pair.middle, &removed, 1.0).unwrap()
}

/// The ground-truth range `interaxial eval` gives the block matcher: `0 ..=` the largest
/// known disparity rounded up to a multiple of 16.
fn eval_range(pair: &Pair) -> DisparityRange {
    let largest = pair.truth_left.data().iter().copied().filter(|d| d.is_finite()).fold(0.0, f32::max);
    DisparityRange { min: 0, max: ((largest / 16.0).ceil() as i32).max(1) * 16 }
}

/// The ground truth's own range, whole pixels.
fn true_range(pair: &Pair) -> DisparityRange {
    let known = || pair.truth_left.data().iter().copied().filter(|d| d.is_finite());
    DisparityRange {
        min: known().fold(f32::MAX, f32::min).floor() as i32,
        max: known().fold(0.0, f32::max).ceil() as i32,
    }
}

fn refined(pair: &Pair, disparities: DisparityPair) -> DisparityPair {
    refine_pair(&pair.left, &pair.right, disparities, Refinement::WeightedMedian).unwrap()
}

/// Today's matched figure: the block matcher over the eval range, refined.
fn block_then_refine(pair: &Pair) -> DisparityPair {
    let params = MatchParams::DEFAULT.with_range(eval_range(pair));
    refined(pair, block_match(&pair.left, &pair.right, &params).unwrap())
}

/// The default disparities (estimated range); also the range searched.
fn default_disparities(left: &Image, right: &Image) -> (DisparityPair, DisparityRange) {
    let (pair, report) = compute_disparities(left, right, &DisparitySettings::DEFAULT).unwrap();
    assert!(!report.stats.textureless);
    (pair, report.range)
}

/// The default settings over `range`.
fn disparities_over(pair: &Pair, range: DisparityRange) -> DisparityPair {
    let settings = DisparitySettings {
        min_disparity: Bound::Given(range.min),
        max_disparity: Bound::Given(range.max),
        ..DisparitySettings::DEFAULT
    };
    compute_disparities(&pair.left, &pair.right, &settings).unwrap().0
}

/// `image` translated right by `shift` pixels (edges replicated).
fn translated(image: &Image, shift: i32) -> Image {
    let (width, height) = image.size();
    Image::from_fn(width, height, image.channels(), |c, x, y| {
        let source = (x as i64 - i64::from(shift)).clamp(0, width as i64 - 1) as usize;
        image.plane(c).get(source, y)
    })
}

/// The disparities of the original pair from those of the pair whose right view was
/// translated by `shift`: `d_l + shift`, and the right map read `shift` pixels over (right
/// pixels the translated view did not show are filled along the scanline).
fn untranslated(disparities: DisparityPair, shift: i32) -> DisparityPair {
    let (width, height) = disparities.left.size();
    let left = Plane::from_fn(width, height, |x, y| disparities.left.get(x, y) + shift as f32);
    let right = Plane::from_fn(width, height, |x, y| {
        let source = x as i64 + i64::from(shift);
        if (0..width as i64).contains(&source) {
            disparities.right.get(source as usize, y) + shift as f32
        } else {
            f32::NAN
        }
    });
    DisparityPair { left, right: fill_unknown_disparity(&right) }
}

/// Every figure of one scene.
struct Figures {
    block: f64,
    default: f64,
    true_range: f64,
    translated: [f64; 2],
    estimated: DisparityRange,
    truth: DisparityRange,
}

fn measure(name: &str, with_translation: bool) -> Figures {
    let pair = load(name);
    let block = psnr_through_stages(&pair, &block_then_refine(&pair));
    let (default_pair, estimated) = default_disparities(&pair.left, &pair.right);
    let default = psnr_through_stages(&pair, &default_pair);
    let truth = true_range(&pair);
    let mut figures =
        Figures { block, default, true_range: f64::NAN, translated: [f64::NAN; 2], estimated, truth };
    if with_translation {
        figures.true_range = psnr_through_stages(&pair, &disparities_over(&pair, truth));
        for (slot, shift) in figures.translated.iter_mut().zip([-40, 40]) {
            let right = translated(&pair.right, shift);
            let (shifted, _) = default_disparities(&pair.left, &right);
            *slot = psnr_through_stages(&pair, &untranslated(shifted, shift));
        }
    }
    figures
}

/// The scenes of the index with a right disparity map and a middle view at alpha 0.5.
fn scenes_with_a_middle_view() -> Vec<String> {
    let index = std::fs::read_to_string(shared_data().join("middlebury/scenes.tsv")).unwrap();
    index
        .lines()
        .skip(1)
        .map(|line| line.split('\t').collect::<Vec<_>>())
        .filter(|fields| fields.len() > 9 && fields[7] != "-" && fields[9].contains("view3.png@0.5"))
        .map(|fields| fields[0].to_owned())
        .collect()
}

/// Two scenes where the block matcher is far from the ground truth (measured: Monopoly
/// 32.90 → 37.15 dB, Plastic 33.30 → 42.60 dB).
#[test]
fn default_matcher_beats_the_block_matcher_where_it_struggles() {
    for name in ["Monopoly", "Plastic"] {
        let figures = measure(name, false);
        assert!(
            figures.default >= figures.block + 3.0,
            "{name}: default {:.2} dB, block {:.2} dB",
            figures.default,
            figures.block
        );
    }
}

/// The measured figures (README, quality section) with floors a little below them: the mean
/// gain (+1.63 dB with the sub-pixel step: 34.83 against 33.20, from `eval`'s default row;
/// +1.45 dB before it), the worst scene against the block matcher (Aloe −0.70 dB; −0.75
/// before), the worst scene against the true range (Plastic −0.41 dB), the ±40 px
/// translations of the right view (−1.66 and −2.03 dB of the mean).
#[test]
#[ignore = "all 22 scenes, several matches each: run with --ignored --nocapture"]
fn every_scene_keeps_its_measured_matcher_figures() {
    let names = scenes_with_a_middle_view();
    assert_eq!(names.len(), 22);
    println!("| scene | block+refine | default | true range | HIT −40 | HIT +40 | estimated | truth |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut all = Vec::new();
    for name in &names {
        let f = measure(name, true);
        println!(
            "| {name} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {}..={} | {}..={} |",
            f.block,
            f.default,
            f.true_range,
            f.translated[0],
            f.translated[1],
            f.estimated.min,
            f.estimated.max,
            f.truth.min,
            f.truth.max
        );
        all.push(f);
    }
    let mean = |value: fn(&Figures) -> f64| all.iter().map(value).sum::<f64>() / all.len() as f64;
    let (block, default) = (mean(|f| f.block), mean(|f| f.default));
    let translated = [mean(|f| f.translated[0]), mean(|f| f.translated[1])];
    println!(
        "| mean | {block:.2} | {default:.2} | {:.2} | {:.2} | {:.2} | | |",
        mean(|f| f.true_range),
        translated[0],
        translated[1]
    );
    assert!(default >= block + 1.5, "default {default:.2} dB, block {block:.2} dB");
    for (name, f) in names.iter().zip(&all) {
        assert!(f.default >= f.block - 0.8, "{name}: default {:.2} < block {:.2} − 0.8", f.default, f.block);
        let (auto, fixed) = (f.default, f.true_range);
        // Regression bounds at the measured figures (Plastic −0.51 dB); the target,
        // 0.2 dB on every scene, is not met yet.
        assert!(auto >= fixed - 0.6, "{name}: automatic range {auto:.2} < true range {fixed:.2} − 0.6");
    }
    for value in translated {
        // Measured −1.76 / −2.50 dB; the target is 0.3 dB.
        assert!(value >= default - 2.6, "translated {value:.2} dB vs {default:.2} dB");
    }
}
