//! The paper's stages 1–3 on real data: Middlebury scenes with ground-truth disparities and a
//! captured middle view.

use interaxial_core::backward_map::{
    BackwardMapParams, SynthesisMode, backward_maps, fill_unknown_disparity,
};
use interaxial_core::confidence::{ConfidenceParams, Detection, confidence};
use interaxial_core::metrics::psnr;
use interaxial_core::synthesis::{Visibility, synthesize};
use interaxial_core::{Image, Plane};
use interaxial_io::{read_image, read_middlebury_disparity};

use crate::support::shared_data;

/// One scene of `middlebury/scenes.tsv`: folder, file names and the disparity divisor.
pub(crate) struct Scene {
    pub(crate) folder: std::path::PathBuf,
    pub(crate) left: String,
    pub(crate) right: String,
    pub(crate) disparity_left: String,
    pub(crate) disparity_right: String,
    pub(crate) divisor: f32,
}

pub(crate) fn scene(name: &str) -> Scene {
    let root = shared_data().join("middlebury");
    let index = std::fs::read_to_string(root.join("scenes.tsv")).expect("scenes.tsv");
    let fields: Vec<&str> = index
        .lines()
        .map(|line| line.split('\t').collect::<Vec<_>>())
        .find(|fields| fields[0] == name)
        .unwrap_or_else(|| panic!("scene {name} not in scenes.tsv"));
    Scene {
        folder: root.join(name),
        left: fields[4].into(),
        right: fields[5].into(),
        disparity_left: fields[6].into(),
        disparity_right: fields[7].into(),
        divisor: fields[8].parse().expect("divisor"),
    }
}

fn synthesize_scene(name: &str, alpha: f32, mode: SynthesisMode) -> (f64, f32) {
    let scene = scene(name);
    let path = |file: &str| -> std::path::PathBuf { scene.folder.join(file) };
    let left = read_image(&path(&scene.left)).unwrap();
    let right = read_image(&path(&scene.right)).unwrap();
    let disparity =
        |file: &str| fill_unknown_disparity(&read_middlebury_disparity(&path(file), scene.divisor).unwrap());
    let (d_left, d_right) = (disparity(&scene.disparity_left), disparity(&scene.disparity_right));
    let params = BackwardMapParams { alpha, mode, ..BackwardMapParams::DEFAULT };
    let maps = backward_maps(&d_left, &d_right, &params).unwrap();
    let view = synthesize(&left, &right, &maps).unwrap();
    let truth = read_image(&scene.folder.join("view3.png")).unwrap();
    let score = psnr(&truth, &view.image, 1.0).unwrap();
    let map = confidence(&view.image, &left, &right, &maps, &PAPER_DETECTION).unwrap();
    let nonzero = map.data().iter().filter(|&&v| v != 0.0).count() as f32 / map.data().len() as f32;
    assert!(map.data().iter().all(|v| (0.0..=1.0).contains(v)), "{name}: confidence outside [0, 1]");
    let holes = view.mask.data().iter().filter(|&&c| c == Visibility::Hole.code()).count();
    assert!(holes < view.mask.data().len() / 10, "{name}: {holes} holes");
    (score, nonzero)
}

/// Paper mode with ground-truth disparities at alpha 0.5 reproduces the published method:
/// RGB PSNR against the captured middle view (all pixels, peak 1). Measured: see README.
#[test]
fn paper_synthesis_on_middlebury_meets_its_floors() {
    for (name, floor) in [("Art", 29.8), ("Teddy", 29.3), ("Aloe", 32.7), ("Moebius", 34.8)] {
        let (score, nonzero) = synthesize_scene(name, 0.5, SynthesisMode::Paper);
        eprintln!("{name}: {score:.2} dB, confidence non-zero {:.2}%", nonzero * 100.0);
        assert!(score >= floor, "{name}: {score:.2} dB < {floor}");
        assert!(nonzero <= 0.05, "{name}: {nonzero}");
    }
}

/// The paper's detection: the top 5% of the artifact map.
const PAPER_DETECTION: ConfidenceParams =
    ConfidenceParams { detection: Detection::Paper, ..ConfidenceParams::DEFAULT };

fn run(
    left: &Image,
    right: &Image,
    d_left: &Plane,
    d_right: &Plane,
    params: &BackwardMapParams,
) -> (Image, Plane) {
    run_with(left, right, d_left, d_right, params, &PAPER_DETECTION)
}

/// A textured row pattern with no two equal neighbours, `[0, 1)`, per channel.
fn texture(x: f32, y: usize, c: usize) -> f32 {
    let v = (x * 0.37 + y as f32 * 0.11 + c as f32).sin() * 0.5 + 0.5;
    v * 0.9 + 0.05
}

/// A stereo pair with constant disparity `d`: `R(x) = L(x + d)`.
fn shifted_pair(width: usize, height: usize, d: f32) -> (Image, Image, Plane) {
    let left = Image::from_fn(width, height, 3, |c, x, y| texture(x as f32, y, c));
    let right = Image::from_fn(width, height, 3, |c, x, y| texture(x as f32 + d, y, c));
    (left, right, Plane::filled(width, height, d))
}

fn paper(alpha: f32) -> BackwardMapParams {
    BackwardMapParams { alpha, mode: SynthesisMode::Paper, ..BackwardMapParams::DEFAULT }
}

fn run_with(
    left: &Image,
    right: &Image,
    d_left: &Plane,
    d_right: &Plane,
    params: &BackwardMapParams,
    confidence_params: &ConfidenceParams,
) -> (Image, Plane) {
    let maps = backward_maps(d_left, d_right, params).unwrap();
    let view = synthesize(left, right, &maps).unwrap();
    let map = confidence(&view.image, left, right, &maps, confidence_params).unwrap();
    (view.image, map)
}

#[test]
fn alpha_zero_and_one_reproduce_the_originals_exactly() {
    // Disparities with a foreground block and unknown pixels: irrelevant at the cameras.
    let (width, height) = (40, 6);
    let left = Image::from_fn(width, height, 3, |c, x, y| texture(x as f32, y, c));
    let right = Image::from_fn(width, height, 3, |c, x, y| texture(x as f32 * 1.3, y, c + 1));
    let d = Plane::from_fn(width, height, |x, _| match x {
        10..=15 => 9.0,
        20 => f32::NAN,
        _ => 2.0,
    });
    for mode in SynthesisMode::ALL {
        let params = BackwardMapParams { alpha: 0.0, mode, ..BackwardMapParams::DEFAULT };
        assert_eq!(run(&left, &right, &d, &d, &params).0, left, "{mode:?}");
        let params = BackwardMapParams { alpha: 1.0, mode, ..BackwardMapParams::DEFAULT };
        assert_eq!(run(&left, &right, &d, &d, &params).0, right, "{mode:?}");
    }
}

#[test]
fn constant_disparity_is_a_pure_shift() {
    let (width, height, d) = (50, 4, 6.0);
    let (left, right, disparity) = shifted_pair(width, height, d);
    for alpha in [0.25_f32, 0.5, 0.75] {
        let (view, map) = run(&left, &right, &disparity, &disparity, &paper(alpha));
        // The view at alpha sees the left pixel x_l at x_l − α·d: V(x) = L(x + α·d).
        let shift = alpha * d;
        for y in 0..height {
            for x in 8..width - 8 {
                for c in 0..3 {
                    let expected = texture(x as f32 + shift, y, c);
                    let got = view.plane(c).get(x, y);
                    // Linear interpolation of a smooth texture: close, exact at integer shifts.
                    assert!((got - expected).abs() < 0.01, "alpha {alpha} ({x},{y}): {got} vs {expected}");
                }
            }
        }
        assert!(map.data().iter().all(|v| (0.0..=1.0).contains(v)));
    }
    // An integer shift is exact away from the borders.
    let (view, _) = run(&left, &right, &disparity, &disparity, &paper(0.5));
    for x in 8..width - 8 {
        assert_eq!(view.plane(1).get(x, 2), left.plane(1).get(x + 3, 2));
    }
}

#[test]
fn confidence_is_bounded_sparse_and_zero_on_a_constant_image() {
    let (width, height) = (64, 48);
    let constant = Image::from_fn(width, height, 3, |_, _, _| 0.4);
    let d = Plane::from_fn(width, height, |x, y| if (20..40).contains(&x) && y > 10 { 8.0 } else { 1.0 });
    let (view, map) = run(&constant, &constant, &d, &d, &paper(0.5));
    assert!(view.planes().iter().all(|p| p.data().iter().all(|&v| (v - 0.4).abs() < 1e-6)));
    assert!(map.data().iter().all(|&v| v == 0.0), "constant image must give an all-zero map");

    // Inconsistent views (the right one is not the left shifted): many candidates.
    let left = Image::from_fn(width, height, 3, |c, x, y| texture(x as f32, y, c));
    let right = Image::from_fn(width, height, 3, |c, x, y| texture(x as f32 * 2.1, y * 3, c));
    let (_, map) = run(&left, &right, &d, &d, &paper(0.5));
    let nonzero = map.data().iter().filter(|&&v| v != 0.0).count();
    assert!(nonzero > 0 && nonzero <= width * height / 20, "{nonzero} non-zero");
    assert!(map.data().iter().all(|v| (0.0..=1.0).contains(v)));
    assert_eq!(map.data().iter().copied().fold(0.0, f32::max), 1.0);
}

#[test]
fn ties_at_the_threshold_are_all_dropped() {
    // A periodic texture with period 2 gives many exactly equal scores; at most 5% survive.
    let (width, height) = (40, 40);
    let left = Image::from_fn(width, height, 1, |_, x, y| ((x + y) % 2) as f32);
    let right = Image::from_fn(width, height, 1, |_, x, _| (x % 3) as f32);
    let d = Plane::filled(width, height, 2.0);
    for fraction in [0.05, 0.0, 0.5, 1.0] {
        let maps = backward_maps(&d, &d, &paper(0.5)).unwrap();
        let view = synthesize(&left, &right, &maps).unwrap();
        let params = ConfidenceParams { max_fraction: fraction, ..PAPER_DETECTION };
        let map = confidence(&view.image, &left, &right, &maps, &params).unwrap();
        let nonzero = map.data().iter().filter(|&&v| v != 0.0).count();
        assert!(nonzero as f32 <= fraction * (width * height) as f32, "{fraction}: {nonzero}");
    }
}

/// Runs every stage and checks outputs are finite (when the inputs are) and maps bounded.
fn survives(left: &Image, right: &Image, d_left: &Plane, d_right: &Plane, finite_input: bool) {
    for (mode, detection) in SynthesisMode::ALL.into_iter().zip(Detection::ALL) {
        for alpha in [0.0, 0.3, 0.5, 1.0] {
            let params = BackwardMapParams { alpha, mode, ..BackwardMapParams::DEFAULT };
            let confidence_params = ConfidenceParams { detection, ..ConfidenceParams::DEFAULT };
            let (view, map) = run_with(left, right, d_left, d_right, &params, &confidence_params);
            assert!(map.data().iter().all(|v| (0.0..=1.0).contains(v)), "{mode:?} {alpha}: map {map:?}");
            if finite_input {
                assert!(
                    view.planes().iter().all(|p| p.data().iter().all(|v| v.is_finite())),
                    "{mode:?} {alpha}: non-finite view"
                );
            }
        }
    }
}

#[test]
fn extreme_inputs_give_finite_outputs_and_never_panic() {
    let (width, height) = (24, 5);
    let (left, right, _) = shifted_pair(width, height, 3.0);
    let wild = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1e6, -1e6, 1e30, -3.0, 200.0];
    for &value in &wild {
        let d = Plane::from_fn(width, height, |x, y| if (x + y) % 3 == 0 { value } else { 3.0 });
        survives(&left, &right, &d, &d, true);
        survives(&left, &right, &Plane::filled(width, height, value), &d, true);
    }
    // An all-unknown row.
    let d = Plane::from_fn(width, height, |_, y| if y == 2 { f32::NAN } else { 3.0 });
    survives(&left, &right, &d, &d, true);
    // Tiny and degenerate sizes.
    for (w, h) in [(1, 1), (1, 7), (7, 1), (2, 2)] {
        let (l, r, d) = shifted_pair(w, h, 1.0);
        survives(&l, &r, &d, &d, true);
    }
    // HDR and negative values: finite, and the map stays in [0, 1].
    let hdr = Image::from_fn(width, height, 3, |c, x, y| (texture(x as f32, y, c) - 0.3) * 1e4);
    let hdr_right = Image::from_fn(width, height, 3, |c, x, y| (texture(x as f32 * 1.7, y, c) - 0.3) * 1e4);
    let d = Plane::from_fn(width, height, |x, _| if x > 12 { 6.0 } else { 2.0 });
    survives(&hdr, &hdr_right, &d, &d, true);
    let huge = Image::from_fn(width, height, 3, |c, x, y| texture(x as f32, y, c) * 1e30);
    survives(&huge, &hdr_right, &d, &d, true);
    // Non-finite image samples: no panic, the map stays in [0, 1].
    let broken = Image::from_fn(width, height, 3, |c, x, y| match (x + y + c) % 7 {
        0 => f32::NAN,
        1 => f32::INFINITY,
        _ => texture(x as f32, y, c),
    });
    survives(&broken, &right, &d, &d, false);
}

#[test]
fn mismatched_inputs_are_clear_errors() {
    let (left, right, d) = shifted_pair(10, 4, 1.0);
    let maps = backward_maps(&d, &d, &paper(0.5)).unwrap();
    let small = Image::zeros(9, 4, 3);
    let err = synthesize(&left, &small, &maps).unwrap_err().to_string();
    assert!(err.contains("right image") && err.contains("9x4"), "{err}");
    let grey = Image::zeros(10, 4, 1);
    assert!(synthesize(&left, &grey, &maps).unwrap_err().to_string().contains("channels"));
    let no_left = interaxial_core::backward_map::BackwardMaps { left: None, ..maps.clone() };
    let err = synthesize(&left, &right, &no_left).unwrap_err().to_string();
    assert!(err.contains("left backward map is missing"), "{err}");
    let err = confidence(&small, &left, &right, &maps, &ConfidenceParams::DEFAULT).unwrap_err();
    assert!(err.to_string().contains("synthesized image"), "{err}");
    let bad = ConfidenceParams { max_fraction: f32::NAN, ..ConfidenceParams::DEFAULT };
    let err = confidence(&left, &left, &right, &maps, &bad).unwrap_err().to_string();
    assert!(err.contains("`max_fraction`"), "{err}");
}

#[test]
fn consistent_detection_is_silent_on_a_clean_view_and_marks_a_planted_artifact() {
    let (width, height, d) = (64, 40, 4.0);
    let (left, right, disparity) = shifted_pair(width, height, d);
    let consistent = ConfidenceParams { detection: Detection::Consistent, ..ConfidenceParams::DEFAULT };
    let (_, map) = run_with(&left, &right, &disparity, &disparity, &paper(0.5), &consistent);
    assert!(map.data().iter().all(|&v| v == 0.0), "a consistent pair must give an all-zero map");

    // A bright 4x4 blotch in the right view only: the views disagree there.
    let mut damaged = right.clone();
    for plane in damaged.planes_mut() {
        for y in 18..22 {
            for x in 30..34 {
                plane.set(x, y, 5.0);
            }
        }
    }
    let (_, map) = run_with(&left, &damaged, &disparity, &disparity, &paper(0.5), &consistent);
    let marked: Vec<(usize, usize)> =
        (0..width * height).filter(|&i| map.data()[i] > 0.0).map(|i| (i % width, i / width)).collect();
    assert!(!marked.is_empty(), "the planted artifact must be marked");
    // The view at alpha 0.5 sees right pixel x at x + 2: the blotch lands at x 32..36.
    assert!(marked.iter().all(|&(x, y)| (30..38).contains(&x) && (16..24).contains(&y)), "{marked:?}");
}
