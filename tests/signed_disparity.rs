//! Signed disparities end to end: a horizontal image translation (HIT) of the right view by
//! `s` pixels, as editorial re-converges a stereo shot, changes every disparity by `−s`; the
//! new view at `alpha` must then be the unshifted one moved by `alpha · s`, away from the
//! borders. With ground-truth disparities (shifted by `−s`) this holds to float rounding; with
//! matched disparities (an explicit signed range, the range shifted by `−s`) to a small PSNR
//! difference. On the synthetic scene and on the shared Middlebury scene Art.

use interaxial_core::backward_map::{BackwardMapParams, backward_maps, fill_unknown_disparity};
use interaxial_core::disparities::{Bound, DisparitySettings, compute_disparities};
use interaxial_core::frame::{Frame, FrameParams};
use interaxial_core::metrics::psnr;
use interaxial_core::scene::SyntheticScene;
use interaxial_core::synthesis::synthesize;
use interaxial_core::{Image, Plane};

use crate::support::shared_data;

/// The alpha of every test: the HIT moves the new view by `alpha · s` (whole pixels here).
const ALPHA: f32 = 0.5;

/// A stereo pair with its disparities and the true view at [`ALPHA`].
struct Pair {
    left: Image,
    right: Image,
    disparity_left: Plane,
    disparity_right: Plane,
    truth: Image,
}

impl Pair {
    /// The pair after moving the right view `shift` px to the right (uncovered columns repeat
    /// the edge), its disparities changed accordingly: `d_l − s` and `d_r(x − s) − s`.
    fn translated(&self, shift: i32) -> Self {
        let (width, _) = self.left.size();
        let source = |x: usize| (x as i64 - i64::from(shift)).clamp(0, width as i64 - 1) as usize;
        let right = Image::from_fn(width, self.right.height(), self.right.channels(), |c, x, y| {
            self.right.plane(c).get(source(x), y)
        });
        let moved = |map: &Plane, at: &dyn Fn(usize) -> usize| {
            Plane::from_fn(width, map.height(), |x, y| map.get(at(x), y) - shift as f32)
        };
        Self {
            left: self.left.clone(),
            right,
            disparity_left: moved(&self.disparity_left, &|x| x),
            disparity_right: moved(&self.disparity_right, &source),
            truth: self.truth.clone(),
        }
    }
}

fn synthetic() -> Pair {
    let scene = SyntheticScene::new(320, 180).unwrap();
    Pair {
        left: scene.left(),
        right: scene.right(),
        disparity_left: scene.disparity_left(),
        disparity_right: scene.disparity_right(),
        truth: scene.view(ALPHA).unwrap(),
    }
}

fn art() -> Pair {
    let folder = shared_data().join("middlebury/Art");
    let image = |name: &str| interaxial_io::read_image(&folder.join(name)).unwrap();
    let map = |name: &str| {
        fill_unknown_disparity(&interaxial_io::read_middlebury_disparity(&folder.join(name), 2.0).unwrap())
    };
    Pair {
        left: image("view1.png"),
        right: image("view5.png"),
        disparity_left: map("disp1.png"),
        disparity_right: map("disp5.png"),
        truth: image("view3.png"),
    }
}

/// The raw synthesized view (backward maps and synthesis) of `pair` with its own disparities.
fn raw_view(pair: &Pair, left: &Plane, right: &Plane) -> Image {
    let params = BackwardMapParams { alpha: ALPHA, ..BackwardMapParams::DEFAULT };
    synthesize(&pair.left, &pair.right, &backward_maps(left, right, &params).unwrap()).unwrap().image
}

/// The new view after artifact removal, from the disparities matched over `min..=max`.
fn matched_view(pair: &Pair, min: i32, max: i32) -> Image {
    let settings = DisparitySettings {
        min_disparity: Bound::Given(min),
        max_disparity: Bound::Given(max),
        ..DisparitySettings::DEFAULT
    };
    let (disparities, report) = compute_disparities(&pair.left, &pair.right, &settings).unwrap();
    // The core's matcher parameters hold the largest disparity unsigned: an all-negative
    // range is searched up to 0.
    assert_eq!((report.range.min, report.range.max), (min, max.max(0)), "the signed range is searched");
    let mut params = FrameParams::default();
    params.maps.alpha = ALPHA;
    let mut frame = Frame::new();
    frame.run(&pair.left, &pair.right, &disparities.left, &disparities.right, &params).unwrap();
    frame.view().clone()
}

/// Columns `margin .. width − margin` of `image`, read `offset` px to the right.
fn interior(image: &Image, margin: usize, offset: i32) -> Image {
    let width = image.width() - 2 * margin;
    Image::from_fn(width, image.height(), image.channels(), |c, x, y| {
        image.plane(c).get((x + margin).wrapping_add_signed(offset as isize), y)
    })
}

/// The largest |disparity| of the pair (the reach of its border effects).
fn reach(pair: &Pair) -> usize {
    let maps = [&pair.disparity_left, &pair.disparity_right];
    maps.iter().flat_map(|map| map.data()).fold(0.0f32, |reach, d| reach.max(d.abs())).ceil() as usize
}

/// The largest sample difference between two images of one shape.
fn max_difference(a: &Image, b: &Image) -> f32 {
    let samples = a.planes().iter().zip(b.planes()).flat_map(|(a, b)| a.data().iter().zip(b.data()));
    samples.fold(0.0, |worst, (a, b)| worst.max((a - b).abs()))
}

/// With ground-truth disparities, the translated pair's view is the original view moved by
/// `alpha · s`, sample for sample away from the borders.
fn ground_truth_views_follow_the_translation(pair: &Pair, shifts: [i32; 2]) {
    let original = raw_view(pair, &pair.disparity_left, &pair.disparity_right);
    for shift in shifts {
        let moved = pair.translated(shift);
        let view = raw_view(&moved, &moved.disparity_left, &moved.disparity_right);
        let offset = (ALPHA * shift as f32) as i32;
        let margin = reach(pair) + shift.unsigned_abs() as usize + 8;
        let difference = max_difference(&interior(&view, margin, offset), &interior(&original, margin, 0));
        assert!(difference < 1e-4, "shift {shift}: the view differs by {difference} away from the borders");
    }
}

/// With matched disparities over the shifted signed range, the translated pair's view scores
/// (against the true view, moved alike) within `tolerance_db` of the original's, away from
/// the borders.
fn matched_views_follow_the_translation(pair: &Pair, range: (i32, i32), shifts: [i32; 2], tolerance_db: f64) {
    let original = matched_view(pair, range.0, range.1);
    let margin = reach(pair) + 48;
    let score = |view: &Image, offset: i32| {
        psnr(&interior(&pair.truth, margin, 0), &interior(view, margin, offset), 1.0).unwrap()
    };
    let before = score(&original, 0);
    for shift in shifts {
        let moved = pair.translated(shift);
        let view = matched_view(&moved, range.0 - shift, range.1 - shift);
        let after = score(&view, (ALPHA * shift as f32) as i32);
        eprintln!("shift {shift}: {after:.3} dB, unshifted {before:.3} dB (interior)");
        assert!(
            (before - after).abs() <= tolerance_db,
            "shift {shift}: {after:.2} dB against {before:.2} dB unshifted (interior)"
        );
    }
}

#[test]
fn a_translation_of_the_right_view_moves_the_ground_truth_view_on_the_synthetic_scene() {
    ground_truth_views_follow_the_translation(&synthetic(), [40, -40]);
}

#[test]
fn a_translation_of_the_right_view_moves_the_ground_truth_view_on_art() {
    ground_truth_views_follow_the_translation(&art(), [40, -40]);
}

#[test]
fn a_translation_of_the_right_view_moves_the_matched_view_on_the_synthetic_scene() {
    let pair = synthetic();
    let range = (0, reach(&pair) as i32 + 4);
    matched_views_follow_the_translation(&pair, range, [40, -40], 0.3);
}

#[test]
fn a_translation_of_the_right_view_moves_the_matched_view_on_art() {
    matched_views_follow_the_translation(&art(), (0, 96), [40, -40], 0.3);
}
