//! The fast confidence stage against the direct [`reference`](super::reference), and the
//! details of its selection and normalisation.

use super::*;
use crate::backward_map::{BackwardMapParams, SynthesisMode, backward_maps};
use crate::scene::SyntheticScene;
use crate::synthesis::synthesize;

/// Asserts two maps equal up to float rounding (1e-5 relative) with the same non-zero set.
fn assert_same(fast: &Plane, reference: &Plane, what: &str) {
    assert_eq!(fast.size(), reference.size(), "{what}");
    let width = fast.width();
    for (index, (&a, &b)) in fast.data().iter().zip(reference.data()).enumerate() {
        let (x, y) = (index % width, index / width);
        assert_eq!(a.is_nan(), b.is_nan(), "{what} at ({x}, {y}): {a} vs {b}");
        assert_eq!(a == 0.0, b == 0.0, "{what} at ({x}, {y}): {a} vs {b}");
        if a.is_finite() || b.is_finite() {
            assert!((a - b).abs() <= 1e-5 * b.abs(), "{what} at ({x}, {y}): {a} vs {b}");
        } else if !a.is_nan() {
            assert_eq!(a, b, "{what} at ({x}, {y})");
        }
    }
}

/// The inputs of one comparison: originals, maps and the synthesized view.
struct Case {
    name: String,
    left: Image,
    right: Image,
    maps: BackwardMaps,
    synthesized: Image,
}

/// Disparities with faults: a patch shifted by 5 px (synthesis artifacts the views disagree
/// on) and a few unknown (NaN) pixels, so the maps have holes beyond the occlusions.
fn damaged(disparity: &Plane) -> Plane {
    let (width, height) = disparity.size();
    Plane::from_fn(width, height, |x, y| {
        let d = disparity.get(x, y);
        if (width / 3..width / 3 + 12).contains(&x) && (height / 3..height / 3 + 10).contains(&y) {
            d + 5.0
        } else if (x * 7 + y * 13) % 61 == 0 {
            f32::NAN
        } else {
            d
        }
    })
}

fn cases() -> Vec<Case> {
    let scene = SyntheticScene::new(160, 90).unwrap();
    let (left, right) = (scene.left(), scene.right());
    let exact = (scene.disparity_left(), scene.disparity_right());
    let faulty = (damaged(&exact.0), damaged(&exact.1));
    // Bright blotches in the right view only: the views disagree there.
    let mut blotched = right.clone();
    for plane in blotched.planes_mut() {
        for (x0, y0) in [(40, 20), (100, 50), (130, 70)] {
            for y in y0..y0 + 6 {
                for x in x0..x0 + 7 {
                    plane.set(x, y, 3.0);
                }
            }
        }
    }
    let mut cases = Vec::new();
    for mode in SynthesisMode::ALL {
        for alpha in [0.0, 0.3, 0.5, 1.0] {
            for (kind, (d_left, d_right), right) in
                [("exact", &exact, &right), ("damaged", &faulty, &right), ("blotched", &exact, &blotched)]
            {
                let params = BackwardMapParams { alpha, mode, ..BackwardMapParams::DEFAULT };
                let maps = backward_maps(d_left, d_right, &params).unwrap();
                let synthesized = synthesize(&left, right, &maps).unwrap().image;
                let name = format!("{} alpha {alpha} {kind}", mode.name());
                cases.push(Case { name, left: left.clone(), right: right.clone(), maps, synthesized });
            }
        }
    }
    cases
}

fn compare(case: &Case, params: &ConfidenceParams) -> Plane {
    let fast = confidence(&case.synthesized, &case.left, &case.right, &case.maps, params).unwrap();
    let slow = reference::confidence(&case.synthesized, &case.left, &case.right, &case.maps, params).unwrap();
    let what = format!("{} {} {}", case.name, params.detection.name(), params.max_fraction);
    assert_same(&fast, &slow, &what);
    fast
}

#[test]
fn maps_equal_the_reference_on_the_synthetic_scene() {
    let mut marked = [0usize; 2];
    for case in cases() {
        for (detection_index, detection) in Detection::ALL.into_iter().enumerate() {
            for max_fraction in [0.05, 0.002, 0.0, 1.0] {
                let map = compare(&case, &ConfidenceParams { max_fraction, detection });
                marked[detection_index] += map.data().iter().filter(|&&v| v != 0.0).count();
            }
        }
    }
    // Both detections mark pixels somewhere, so the comparison is not of empty maps.
    assert!(marked.iter().all(|&count| count > 100), "{marked:?}");
}

#[test]
fn exact_noise_levels_give_the_same_consistent_map() {
    // The bounds of the medians' histogram bins decide the marks; looking the exact medians
    // up (the second pass, needed when a pixel lies within the bounds) must agree.
    let mut marked = 0;
    for case in cases() {
        let sources = sources(&case.synthesized, &case.left, &case.right, &case.maps).unwrap();
        let params = ConfidenceParams { detection: Detection::Consistent, ..ConfidenceParams::DEFAULT };
        let slow =
            reference::confidence(&case.synthesized, &case.left, &case.right, &case.maps, &params).unwrap();
        // A map full of another frame's values: every sample must be written.
        let mut exact = Plane::filled(slow.width(), slow.height(), 0.75);
        let mut nonzero = vec![7];
        assert!(
            consistent_map(&sources, params.max_fraction, true, &mut exact, &mut nonzero),
            "{}",
            case.name
        );
        assert_same(&exact, &slow, &case.name);
        // The listed non-zero samples are those a scan of the map finds.
        let scanned = slow.data().iter().enumerate().filter(|&(_, &v)| v != 0.0).map(|(i, _)| i as u32);
        assert_eq!(nonzero, [7].into_iter().chain(scanned).collect::<Vec<_>>(), "{}", case.name);
        marked += slow.data().iter().filter(|&&v| v != 0.0).count();
    }
    assert!(marked > 100, "{marked}");
}

#[test]
fn terms_equal_the_reference() {
    for case in cases().into_iter().step_by(3) {
        let fast = confidence_terms(&case.synthesized, &case.left, &case.right, &case.maps).unwrap();
        let slow =
            reference::confidence_terms(&case.synthesized, &case.left, &case.right, &case.maps).unwrap();
        assert_same(&fast.intensity, &slow.intensity, &format!("{} intensity", case.name));
        assert_same(&fast.gradient, &slow.gradient, &format!("{} gradient", case.name));
        assert_same(&fast.laplacian, &slow.laplacian, &format!("{} laplacian", case.name));
    }
}

#[test]
fn constant_image_and_non_finite_samples_equal_the_reference() {
    let mut cases = cases();
    cases.retain(|case| case.name.contains("alpha 0.5"));
    for case in &mut cases {
        // A constant image: all-zero maps.
        let constant = Image::from_fn(case.left.width(), case.left.height(), 3, |_, _, _| 0.25);
        for detection in Detection::ALL {
            let params = ConfidenceParams { detection, ..ConfidenceParams::DEFAULT };
            let map = confidence(&constant, &constant, &constant, &case.maps, &params).unwrap();
            assert!(map.data().iter().all(|&v| v == 0.0), "{}: constant image", case.name);
        }
        // A NaN and an infinity in the synthesized view: the worst evidence, never NaN out.
        case.synthesized.planes_mut()[1].set(40, 30, f32::NAN);
        case.synthesized.planes_mut()[0].set(100, 60, f32::INFINITY);
        for detection in Detection::ALL {
            let map = compare(case, &ConfidenceParams { detection, ..ConfidenceParams::DEFAULT });
            assert!(map.data().iter().all(|v| (0.0..=1.0).contains(v)), "{}", case.name);
        }
    }
}

#[test]
fn one_pixel_wide_and_tall_images_equal_the_reference() {
    for (width, height) in [(1, 7), (9, 1), (1, 1), (2, 3)] {
        let image = Image::from_fn(width, height, 2, |c, x, y| ((x * 3 + y * 5 + c) % 7) as f32 / 7.0);
        let other = Image::from_fn(width, height, 2, |c, x, y| ((x * 5 + y * 3 + c) % 5) as f32 / 5.0);
        let disparity = Plane::filled(width, height, 0.5);
        for mode in SynthesisMode::ALL {
            let params = BackwardMapParams { alpha: 0.5, mode, ..BackwardMapParams::DEFAULT };
            let maps = backward_maps(&disparity, &disparity, &params).unwrap();
            let synthesized = synthesize(&image, &other, &maps).unwrap().image;
            let case = Case {
                name: format!("{width}x{height}"),
                left: image.clone(),
                right: other.clone(),
                maps,
                synthesized,
            };
            for detection in Detection::ALL {
                compare(&case, &ConfidenceParams { max_fraction: 0.5, detection });
            }
        }
    }
}

#[test]
fn detection_names_round_trip() {
    for detection in Detection::ALL {
        assert_eq!(Detection::from_name(detection.name()).unwrap(), detection);
    }
    assert!(Detection::from_name("x").unwrap_err().to_string().contains("`detection`"));
    let bad = ConfidenceParams { max_fraction: 1.5, ..ConfidenceParams::DEFAULT };
    assert!(bad.validate().unwrap_err().to_string().contains("`max_fraction`"));
}

#[test]
fn ties_at_the_threshold_are_all_dropped_and_small_maps_are_unchanged() {
    // Period-2 texture against period 3: many equal scores.
    let (width, height) = (40, 40);
    let left = Image::from_fn(width, height, 1, |_, x, y| ((x + y) % 2) as f32);
    let right = Image::from_fn(width, height, 1, |_, x, _| (x % 3) as f32);
    let disparity = Plane::filled(width, height, 2.0);
    let params = BackwardMapParams { alpha: 0.5, mode: SynthesisMode::Paper, ..BackwardMapParams::DEFAULT };
    let maps = backward_maps(&disparity, &disparity, &params).unwrap();
    let synthesized = synthesize(&left, &right, &maps).unwrap().image;
    let case = Case { name: "ties".into(), left, right, maps, synthesized };
    for max_fraction in [0.05, 0.01, 0.3, 1.0] {
        let map = compare(&case, &ConfidenceParams { max_fraction, detection: Detection::Paper });
        let nonzero = map.data().iter().filter(|&&v| v != 0.0).count();
        assert!(nonzero as f32 <= max_fraction * (width * height) as f32, "{max_fraction}: {nonzero}");
    }
}
