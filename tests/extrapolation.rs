//! Extrapolation and symmetric synthesis against captured views: the 2005/2006 Middlebury
//! scenes with views 1–5 a quarter baseline apart. From the pair (view1, view3), view4 is
//! alpha 1.5 and view5 alpha 2; from (view1, view5), views 2 and 4 are alpha 0.25 and 0.75.
//!
//! The extrapolated views are scored next to a plain forward warp of the nearer view with the
//! holes interpolated along the row, with matched disparities and with the ground truth's
//! (`disp1`/`disp5` are for the (1, 5) pair: halved for (1, 3), the view3 map warped from
//! both). Slow (matching eleven scenes): `cargo test --test integration extrapolation --
//! --ignored --nocapture` prints the tables the README quotes.

use interaxial_core::backward_map::{
    BackwardMapParams, Enhancements, backward_maps_with, fill_unknown_disparity,
};
use interaxial_core::confidence::{ConfidenceParams, confidence};
use interaxial_core::diffusion::{DiffusionParams, diffuse};
use interaxial_core::disparities::{DisparitySettings, compute_disparities};
use interaxial_core::metrics::psnr;
use interaxial_core::retarget::Hero;
use interaxial_core::scene::SyntheticScene;
use interaxial_core::synthesis::synthesize_with;
use interaxial_core::{Image, Plane};
use interaxial_io::{read_image, read_middlebury_disparity};

use crate::support::shared_data;

/// The 2005/2006 scenes with all five views.
const SCENES: [&str; 11] = [
    "Art",
    "Books",
    "Dolls",
    "Laundry",
    "Moebius",
    "Reindeer",
    "Aloe",
    "Bowling1",
    "Lampshade1",
    "Monopoly",
    "Rocks1",
];

fn folder(scene: &str) -> std::path::PathBuf {
    shared_data().join("middlebury").join(scene)
}

fn view(scene: &str, number: usize) -> Image {
    read_image(&folder(scene).join(format!("view{number}.png"))).expect("view")
}

/// `disp1`/`disp5` in pixels of the (1, 5) pair, unknown as NaN.
fn truth(scene: &str, number: usize) -> Plane {
    read_middlebury_disparity(&folder(scene).join(format!("disp{number}.png")), 2.0).expect("disparity")
}

/// The four stages at `alpha`, enhanced mode and default detection.
fn novel_view(left: &Image, right: &Image, disparity: &(Plane, Plane), alpha: f32) -> Image {
    novel_view_with(left, right, disparity, alpha, Enhancements::ENHANCED)
}

/// [`novel_view`] with the improvements `enhancements`.
fn novel_view_with(
    left: &Image,
    right: &Image,
    disparity: &(Plane, Plane),
    alpha: f32,
    enhancements: Enhancements,
) -> Image {
    let params = BackwardMapParams { alpha, ..BackwardMapParams::DEFAULT };
    let maps = backward_maps_with(&disparity.0, &disparity.1, &params, enhancements).expect("maps");
    let synthesis = synthesize_with(left, right, &maps, enhancements).expect("synthesis");
    let map =
        confidence(&synthesis.image, left, right, &maps, &ConfidenceParams::DEFAULT).expect("confidence");
    diffuse(&synthesis.image, &map, &DiffusionParams::DEFAULT).expect("diffusion").image
}

/// The baseline: the nearer original forward-warped to `alpha` (each pixel to its rounded
/// target, the nearer surface winning), its holes interpolated along the row.
fn forward_warp(left: &Image, right: &Image, disparity: &(Plane, Plane), alpha: f32) -> Image {
    let (source, map, scale) =
        if alpha <= 0.5 { (left, &disparity.0, -alpha) } else { (right, &disparity.1, 1.0 - alpha) };
    let (width, height) = source.size();
    let mut planes = vec![Plane::zeros(width, height); source.channels()];
    for y in 0..height {
        let mut depth = vec![f32::NEG_INFINITY; width];
        let mut from = vec![None; width];
        for x in 0..width {
            let d = map.get(x, y);
            let target = (x as f32 + scale * d).round();
            if d.is_finite() && (0.0..width as f32).contains(&target) && d > depth[target as usize] {
                depth[target as usize] = d;
                from[target as usize] = Some(x);
            }
        }
        let seen: Vec<usize> = (0..width).filter(|&x| from[x].is_some()).collect();
        for (plane, original) in planes.iter_mut().zip(source.planes()) {
            for x in 0..width {
                let value = match from[x] {
                    Some(s) => original.get(s, y),
                    None => interpolated(&seen, x, |t| original.get(from[t].unwrap_or(t), y)),
                };
                plane.set(x, y, value);
            }
        }
    }
    Image::from_planes(planes).expect("image")
}

/// The value at `x` interpolated between the nearest `seen` columns on either side (the
/// nearest one at the row ends; 0 on a row with none).
fn interpolated(seen: &[usize], x: usize, value: impl Fn(usize) -> f32) -> f32 {
    let after = seen.partition_point(|&s| s < x);
    match (after.checked_sub(1).map(|i| seen[i]), seen.get(after).copied()) {
        (Some(a), Some(b)) => value(a) + (value(b) - value(a)) * (x - a) as f32 / (b - a) as f32,
        (Some(a), None) | (None, Some(a)) => value(a),
        (None, None) => 0.0,
    }
}

/// The ground truth's disparities of the pair (view1, view3): `disp1` halved, and view3's
/// map forward-warped from both `disp1` and `disp5` (halved; the nearer wins), unknowns filled.
fn truth_one_three(scene: &str) -> (Plane, Plane) {
    let (one, five) = (truth(scene, 1), truth(scene, 5));
    let (width, height) = one.size();
    let mut three = Plane::filled(width, height, f32::NAN);
    for y in 0..height {
        for (map, sign) in [(&one, -0.5), (&five, 0.5)] {
            for x in 0..width {
                let d = map.get(x, y);
                let target = (x as f32 + sign * d).round();
                if d.is_finite() && (0.0..width as f32).contains(&target) {
                    let old = three.get(target as usize, y);
                    if old.is_nan() || old < d / 2.0 {
                        three.set(target as usize, y, d / 2.0);
                    }
                }
            }
        }
    }
    let mut half = one;
    half.data_mut().iter_mut().for_each(|d| *d /= 2.0);
    (fill_unknown_disparity(&half), fill_unknown_disparity(&three))
}

fn matched(left: &Image, right: &Image) -> (Plane, Plane) {
    let (pair, _) = compute_disparities(left, right, &DisparitySettings::DEFAULT).expect("matching");
    (pair.left, pair.right)
}

fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

/// The PSNR of ours and of the forward warp at alpha 1.5 (view4) and 2 (view5) on one scene.
fn extrapolation_scores(scene: &str, disparity: &(Plane, Plane)) -> [(f64, f64); 2] {
    let (left, right) = (view(scene, 1), view(scene, 3));
    [(1.5, 4), (2.0, 5)].map(|(alpha, target)| {
        let truth = view(scene, target);
        let ours = psnr(&truth, &novel_view(&left, &right, disparity, alpha), 1.0).expect("psnr");
        let warp = psnr(&truth, &forward_warp(&left, &right, disparity, alpha), 1.0).expect("psnr");
        (ours, warp)
    })
}

#[test]
#[ignore = "slow: matches eleven real scenes"]
fn extrapolation_beats_a_forward_warp_by_a_decibel() {
    println!("| scene | disparities | 1.5 ours | 1.5 warp | 2 ours | 2 warp |");
    let mut gains = Vec::new();
    for source in ["matched", "truth"] {
        let mut columns: [Vec<f64>; 4] = Default::default();
        for scene in SCENES {
            let disparity = if source == "matched" {
                matched(&view(scene, 1), &view(scene, 3))
            } else {
                truth_one_three(scene)
            };
            let [(a, b), (c, d)] = extrapolation_scores(scene, &disparity);
            println!("| {scene} | {source} | {a:.2} | {b:.2} | {c:.2} | {d:.2} |");
            for (column, value) in columns.iter_mut().zip([a, b, c, d]) {
                column.push(value);
            }
        }
        let [a, b, c, d] = columns.map(|column| mean(&column));
        println!("| mean | {source} | {a:.2} | {b:.2} | {c:.2} | {d:.2} |");
        gains.push((source, a - b, c - d));
    }
    // At least 1 dB at alpha 1.5 and 2, with matched disparities as with the ground truth's
    // (the README's extrapolation table: matched +1.97 and +1.06 dB).
    for (source, at_one_and_a_half, at_two) in gains {
        assert!(
            at_one_and_a_half >= 1.0 && at_two >= 1.0,
            "{source}: gains {at_one_and_a_half}, {at_two} dB"
        );
    }
}

/// Each of enhanced mode's extrapolation steps adds to the other: the mean PSNR at alpha 1.5
/// and 2 with matched disparities, without either, without one, and with both (the default).
#[test]
#[ignore = "slow: matches eleven real scenes"]
fn each_extrapolation_step_adds_to_the_gain() {
    let without = |median_beyond: bool, hole_mean_beyond: bool| Enhancements {
        median_beyond,
        hole_mean_beyond,
        ..Enhancements::ENHANCED
    };
    let variants = [
        ("neither step", without(false, false)),
        ("median_beyond only", without(true, false)),
        ("hole_mean_beyond only", without(false, true)),
        ("both (enhanced)", Enhancements::ENHANCED),
    ];
    let mut sums = [[0.0; 2]; 4];
    for scene in SCENES {
        let (left, right) = (view(scene, 1), view(scene, 3));
        let disparity = matched(&left, &right);
        for (sum, (_, enhancements)) in sums.iter_mut().zip(variants) {
            for (value, (alpha, target)) in sum.iter_mut().zip([(1.5, 4), (2.0, 5)]) {
                let image = novel_view_with(&left, &right, &disparity, alpha, enhancements);
                *value += psnr(&view(scene, target), &image, 1.0).expect("psnr") / SCENES.len() as f64;
            }
        }
    }
    println!("| matched | alpha 1.5 | alpha 2 |");
    for ((name, _), [a, b]) in variants.iter().zip(sums) {
        println!("| {name} | {a:.2} | {b:.2} |");
    }
    let both = sums[3];
    for (variant, sum) in variants.iter().zip(sums).take(3) {
        assert!(both[0] > sum[0] && both[1] > sum[1], "{}: {sum:?} against {both:?}", variant.0);
    }
}

#[test]
#[ignore = "slow: eleven real scenes at two views each way"]
fn symmetric_synthesis_scores_as_the_asymmetric_at_each_view() {
    println!("| scene | view2 hero none | view2 alpha 0.25 | view4 hero none | view4 alpha 0.75 |");
    for scene in SCENES {
        let (left, right) = (view(scene, 1), view(scene, 5));
        let disparity = (fill_unknown_disparity(&truth(scene, 1)), fill_unknown_disparity(&truth(scene, 5)));
        let [new_left, new_right] = Hero::None.positions(0.5).expect("positions");
        let (left_position, right_position) = (new_left.expect("new left"), new_right.expect("new right"));
        let score = |position: f32, target: usize| {
            psnr(&view(scene, target), &novel_view(&left, &right, &disparity, position), 1.0).expect("psnr")
        };
        let (symmetric, asymmetric) =
            ([score(left_position, 2), score(right_position, 4)], [score(0.25, 2), score(0.75, 4)]);
        println!(
            "| {scene} | {:.2} | {:.2} | {:.2} | {:.2} |",
            symmetric[0], asymmetric[0], symmetric[1], asymmetric[1]
        );
        // The same positions through the same stages: equal up to the last bits of the
        // parallel diffusion's sums.
        let tolerance = 0.01;
        assert!(
            symmetric[0] >= asymmetric[0] - tolerance && symmetric[1] >= asymmetric[1] - tolerance,
            "{scene}"
        );
    }
}

/// Enhanced mode's extrapolation steps act beyond the cameras only: between them (alpha 0 to
/// 1) the maps and the synthesis are those without the steps, bit for bit.
#[test]
fn the_extrapolation_steps_leave_the_interpolation_range_unchanged() {
    let scene = SyntheticScene::new(96, 48).expect("scene");
    let (left, right) = (scene.left(), scene.right());
    let (disparity_left, disparity_right) = (scene.disparity_left(), scene.disparity_right());
    let without = Enhancements { median_beyond: false, hole_mean_beyond: false, ..Enhancements::ENHANCED };
    for alpha in [0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0] {
        let params = BackwardMapParams { alpha, ..BackwardMapParams::DEFAULT };
        let image = |enhancements: Enhancements| {
            let maps =
                backward_maps_with(&disparity_left, &disparity_right, &params, enhancements).expect("maps");
            synthesize_with(&left, &right, &maps, enhancements).expect("synthesis").image
        };
        let unchanged = image(Enhancements::ENHANCED) == image(without);
        assert_eq!(unchanged, (0.0..=1.0).contains(&alpha), "alpha {alpha}");
    }
}

/// The forward-warp baseline is what it claims: exact on a constant disparity.
#[test]
fn the_forward_warp_baseline_shifts_a_constant_disparity() {
    let image = Image::from_fn(8, 1, 1, |_, x, _| x as f32);
    let disparity = (Plane::filled(8, 1, 2.0), Plane::filled(8, 1, 2.0));
    let warped = forward_warp(&image, &image, &disparity, 1.5);
    // x + (1 − 1.5)·2 = x − 1: column x shows source x + 1; the last column is a row-end hole.
    assert_eq!(warped.plane(0).row(0), &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 7.0]);
}
