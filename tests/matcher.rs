//! The block matcher and the synthetic scene, end to end: accuracy against the scene's exact
//! disparities, the scene's own consistency, and the matcher's errors.

use interaxial_core::backward_map::{BackwardMapParams, backward_maps};
use interaxial_core::confidence::{ConfidenceParams, confidence};
use interaxial_core::diffusion::{DiffusionParams, diffuse};
use interaxial_core::disparities::{DisparitySettings, compute_disparities};
use interaxial_core::matcher::{DisparityPair, MatchParams, block_match};
use interaxial_core::scene::{self, SyntheticScene};
use interaxial_core::synthesis::synthesize;
use interaxial_core::{CoreError, Image, Plane};

/// Small enough for debug-build tests, large enough for 9×9 windows to see texture.
const WIDTH: usize = 480;
const HEIGHT: usize = 270;

fn scene() -> SyntheticScene {
    SyntheticScene::new(WIDTH, HEIGHT).unwrap()
}

fn params_for(scene: &SyntheticScene) -> MatchParams {
    MatchParams { max_disparity: scene.disparity_max().ceil() as usize + 2, ..MatchParams::DEFAULT }
}

/// Fraction of the pixels not marked in `occluded` where `estimate` is within 1 px of `exact`.
fn fraction_within_one_pixel(estimate: &Plane, exact: &Plane, occluded: &Plane) -> f64 {
    let (mut visible, mut good) = (0usize, 0usize);
    for ((e, x), o) in estimate.data().iter().zip(exact.data()).zip(occluded.data()) {
        if *o == 0.0 {
            visible += 1;
            if (e - x).abs() <= 1.0 {
                good += 1;
            }
        }
    }
    good as f64 / visible as f64
}

#[test]
fn matcher_is_within_one_pixel_on_nine_tenths_of_the_visible_scene() {
    // The default scene size: the acceptance figure of the matcher.
    let scene = SyntheticScene::new(scene::DEFAULT_WIDTH, scene::DEFAULT_HEIGHT).unwrap();
    let pair = block_match(&scene.left(), &scene.right(), &params_for(&scene)).unwrap();
    assert_within_one_pixel_on(&pair, &scene, 0.90);
}

/// Both maps of `pair` are within 1 px of `scene`'s on at least `fraction` of the unoccluded
/// pixels.
fn assert_within_one_pixel_on(pair: &DisparityPair, scene: &SyntheticScene, fraction: f64) {
    let left = fraction_within_one_pixel(&pair.left, &scene.disparity_left(), &scene.occlusion_left());
    let right = fraction_within_one_pixel(&pair.right, &scene.disparity_right(), &scene.occlusion_right());
    assert!(left >= fraction, "d_l within 1 px on {:.1}% of unoccluded pixels", 100.0 * left);
    assert!(right >= fraction, "d_r within 1 px on {:.1}% of unoccluded pixels", 100.0 * right);
}

#[test]
fn matcher_output_is_complete_and_in_range() {
    let scene = scene();
    let params = params_for(&scene);
    let pair = block_match(&scene.left(), &scene.right(), &params).unwrap();
    for map in [&pair.left, &pair.right] {
        assert_eq!(map.size(), (WIDTH, HEIGHT));
        assert!(map.data().iter().all(|d| d.is_finite() && *d >= 0.0 && *d <= params.max_disparity as f32));
    }
}

#[test]
fn matcher_works_on_single_channel_images() {
    let scene = scene();
    let luminance = |image: &Image| {
        let (w, h) = image.size();
        let planes = image.planes();
        let plane = Plane::from_fn(w, h, |x, y| {
            0.25 * planes[0].get(x, y) + 0.6 * planes[1].get(x, y) + 0.15 * planes[2].get(x, y)
        });
        Image::from_planes(vec![plane]).unwrap()
    };
    let pair =
        block_match(&luminance(&scene.left()), &luminance(&scene.right()), &params_for(&scene)).unwrap();
    let left = fraction_within_one_pixel(&pair.left, &scene.disparity_left(), &scene.occlusion_left());
    assert!(left >= 0.90, "grey d_l within 1 px on {:.1}% of unoccluded pixels", 100.0 * left);
}

#[test]
fn matcher_handles_hdr_frames() {
    // Scene-referred frames go above 1: samples are scaled by the peak before quantisation.
    let scene = scene();
    let brighten = |image: Image| {
        let planes = image.into_planes().into_iter().map(|plane| {
            let (w, h) = plane.size();
            Plane::from_vec(w, h, plane.into_vec().into_iter().map(|v| 6.0 * v * v).collect()).unwrap()
        });
        Image::from_planes(planes.collect()).unwrap()
    };
    let pair = block_match(&brighten(scene.left()), &brighten(scene.right()), &params_for(&scene)).unwrap();
    let left = fraction_within_one_pixel(&pair.left, &scene.disparity_left(), &scene.occlusion_left());
    assert!(left >= 0.90, "HDR d_l within 1 px on {:.1}% of unoccluded pixels", 100.0 * left);
}

/// Linear interpolation of `row` at `x` (inside the row).
fn sample(row: &[f32], x: f32) -> f32 {
    let x0 = (x.floor() as usize).min(row.len() - 1);
    let x1 = (x0 + 1).min(row.len() - 1);
    let t = x - x0 as f32;
    row[x0] * (1.0 - t) + row[x1] * t
}

#[test]
fn scene_left_view_warped_by_exact_disparity_is_the_right_view() {
    let scene = scene();
    let (left, right) = (scene.left(), scene.right());
    let (d_l, d_r, occluded) = (scene.disparity_left(), scene.disparity_right(), scene.occlusion_right());
    let (mut compared, mut total_error, mut large_errors) = (0usize, 0.0f64, 0usize);
    for y in 0..HEIGHT {
        for x in 0..WIDTH {
            let d = d_r.get(x, y);
            let x_left = x as f32 + d;
            if occluded.get(x, y) != 0.0 || x_left > (WIDTH - 2) as f32 {
                continue;
            }
            // The same scene point: d_l at the left position agrees with d_r (both interpolated
            // neighbours lie on the same surface away from depth edges; skip the edges).
            let (l0, l1) = (d_l.get(x_left as usize, y), d_l.get(x_left as usize + 1, y));
            if (l0 - d).abs() > 0.05 || (l1 - d).abs() > 0.05 {
                continue;
            }
            compared += 1;
            let error: f32 = (0..3)
                .map(|c| (sample(left.plane(c).row(y), x_left) - right.plane(c).get(x, y)).abs())
                .sum::<f32>()
                / 3.0;
            total_error += f64::from(error);
            if error > 0.05 {
                large_errors += 1;
            }
        }
    }
    assert!(compared > WIDTH * HEIGHT * 8 / 10, "only {compared} pixels compared");
    let mean = total_error / compared as f64;
    assert!(mean < 0.01, "mean warping error {mean}");
    assert!(large_errors * 100 < compared, "{large_errors} of {compared} pixels off by more than 0.05");
}

fn parameter_name(error: CoreError) -> &'static str {
    match error {
        CoreError::InvalidParameter { name, .. } => name,
        other => panic!("expected a parameter error, got: {other}"),
    }
}

#[test]
fn matcher_rejects_bad_input_with_clear_errors() {
    let image = Image::from_fn(32, 16, 3, |c, x, y| ((c + 3 * x + 7 * y) % 11) as f32 / 11.0);
    let ok = MatchParams { max_disparity: 8, ..MatchParams::DEFAULT };

    let other_size = Image::zeros(30, 16, 3);
    let err = block_match(&image, &other_size, &ok).unwrap_err();
    assert!(matches!(err, CoreError::SizeMismatch { found_width: 30, .. }), "{err}");
    assert!(err.to_string().contains("right image"), "{err}");

    let grey = Image::zeros(32, 16, 1);
    let err = block_match(&image, &grey, &ok).unwrap_err();
    assert!(matches!(err, CoreError::ChannelMismatch { expected: 3, found: 1, .. }), "{err}");

    let even = MatchParams { window: 8, ..ok };
    assert_eq!(parameter_name(block_match(&image, &image, &even).unwrap_err()), "window");

    let too_large = MatchParams { window: 17, ..ok };
    let err = block_match(&image, &image, &too_large).unwrap_err();
    assert!(err.to_string().contains("larger than the 32x16 image"), "{err}");
    assert_eq!(parameter_name(err), "window");

    let too_far = MatchParams { max_disparity: 32, ..ok };
    assert_eq!(parameter_name(block_match(&image, &image, &too_far).unwrap_err()), "max_disparity");

    let nan_tolerance = MatchParams { cross_check_tolerance: f32::NAN, ..ok };
    assert_eq!(
        parameter_name(block_match(&image, &image, &nan_tolerance).unwrap_err()),
        "cross_check_tolerance"
    );

    let mut damaged = image.clone();
    damaged.plane_mut(1).set(5, 3, f32::NAN);
    let err = block_match(&image, &damaged, &ok).unwrap_err().to_string();
    assert!(err.contains("right image") && err.contains("x=5, y=3") && err.contains("channel 1"), "{err}");
}

/// Wider than `sgm::FULL_RESOLUTION_WIDTH`: the default matcher works at half size there.
const WIDE: (usize, usize) = (1440, 180);

#[test]
fn default_disparities_of_a_wide_frame_are_within_one_pixel_on_most_of_the_visible_scene() {
    let scene = SyntheticScene::new(WIDE.0, WIDE.1).unwrap();
    let (pair, report) =
        compute_disparities(&scene.left(), &scene.right(), &DisparitySettings::DEFAULT).unwrap();
    assert!(report.range.max as f32 >= scene.disparity_max(), "{:?}", report.range);
    // Measured: 89.3% of d_l.
    assert_within_one_pixel_on(&pair, &scene, 0.87);
}

#[test]
fn a_pair_without_texture_is_flagged_with_finite_default_disparities() {
    let flat = Image::from_fn(WIDTH, HEIGHT, 3, |c, _, _| 0.3 + 0.05 * c as f32);
    let (pair, report) = compute_disparities(&flat, &flat, &DisparitySettings::DEFAULT).unwrap();
    assert!(report.stats.textureless, "{report:?}");
    assert!(pair.left.data().iter().chain(pair.right.data()).all(|d| d.is_finite()));
}

/// The child of [`an_hd_frame_is_matched_and_synthesized_in_less_than_a_gibibyte`]: the
/// default disparities of an HD frame, then the four stages on them.
#[test]
#[ignore = "the child process of the HD memory test"]
fn hd_frame_through_the_default_disparities_and_the_stages() {
    let scene = SyntheticScene::new(1920, 1080).unwrap();
    let (left, right) = (scene.left(), scene.right());
    let (pair, _) = compute_disparities(&left, &right, &DisparitySettings::DEFAULT).unwrap();
    let maps = backward_maps(&pair.left, &pair.right, &BackwardMapParams::DEFAULT).unwrap();
    let view = synthesize(&left, &right, &maps).unwrap().image;
    let map = confidence(&view, &left, &right, &maps, &ConfidenceParams::DEFAULT).unwrap();
    let removed = diffuse(&view, &map, &DiffusionParams::DEFAULT).unwrap().image;
    assert!(removed.planes().iter().all(|plane| plane.data().iter().all(|v| v.is_finite())));
}

/// An HD frame through the default disparities and the four stages, in a child process (this
/// test binary running the ignored test above) whose peak resident memory is read while it
/// runs (Linux; `--nocapture` prints the figure).
#[test]
#[cfg(target_os = "linux")]
fn an_hd_frame_is_matched_and_synthesized_in_less_than_a_gibibyte() {
    let mut child = std::process::Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "matcher::hd_frame_through_the_default_disparities_and_the_stages"])
        .args(["--ignored", "--test-threads=1"])
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let (status, peak) = crate::support::wait_with_peak_memory(&mut child);
    assert!(status.success(), "{status}");
    assert!(peak > 0, "no memory figure read");
    println!("HD frame: peak resident memory {} MiB", peak / 1024);
    assert!(peak < 1024 * 1024, "peak resident memory {} MiB", peak / 1024);
}
