//! The per-node effects and the packed-stereo variant, against the core functions.

use std::sync::Arc;

use interaxial_core::backward_map::{BackwardMapParams, SynthesisMode, backward_maps};
use interaxial_core::matcher::{MatchParams, block_match};
use interaxial_core::refine::{Refinement, refine_pair};
use interaxial_core::synthesis::synthesize;
use interaxial_core::{Image, Plane};
use interaxial_ofx_abi::*;

use crate::host::{self, Pixels, Prop, PropSet, ViewSuite};
use crate::load_sequence::{
    HEIGHT, Session, WIDTH, core_novel_view, from_host, plane_to_host, rect, rgba, scene, to_host,
};

/// Equal, counting NaN as equal to NaN (unknown map entries).
fn same(a: f32, b: f32) -> bool {
    a == b || (a.is_nan() && b.is_nan())
}

#[test]
fn backward_maps_effect_equals_the_core_and_reads_only_the_rows_it_needs() {
    let _lock = host::lock();
    let session =
        Session::start_effect("org.interaxial.backward_maps", kOfxImageEffectContextGeneral, ViewSuite::None);
    let scene = scene(WIDTH, HEIGHT);
    let (dl, dr) = (scene.disparity_left(), scene.disparity_right());
    session.instance.connect("DisparityLeft", vec![(0, plane_to_host(&dl, false))]);
    session.instance.connect("DisparityRight", vec![(0, plane_to_host(&dr, true))]);
    assert_eq!(
        session.descriptor.props.ints("OfxImageEffectPropSupportsTiles"),
        [1],
        "per-scanline: tiles welcome"
    );

    // Full rows, the window's rows plus the one-row stencil of the enhanced mode.
    let roi_in = PropSet::default();
    roi_in.set(kOfxPropTime, Prop::Double(vec![1.0]));
    roi_in.set(kOfxImageEffectPropRegionOfInterest, Prop::Double(vec![10.0, 5.0, 20.0, 9.0]));
    roi_in.set(kOfxImageEffectPropRenderScale, Prop::Double(vec![1.0, 1.0]));
    let roi_out = PropSet::default();
    assert_eq!(
        session.action(kOfxImageEffectActionGetRegionsOfInterest, Some(&roi_in), Some(&roi_out)),
        kOfxStatOK
    );
    assert_eq!(roi_out.doubles("OfxImageClipPropRoI_DisparityLeft"), [0.0, 4.0, WIDTH as f64, 10.0]);

    let (status, full) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), None);
    assert_eq!(status, kOfxStatOK, "{:?}", host::MESSAGES.lock().unwrap());
    let maps = backward_maps(&dl, &dr, &BackwardMapParams::DEFAULT).unwrap();
    let full_image = from_host(&full, WIDTH, HEIGHT);
    for y in 0..HEIGHT {
        for x in 0..WIDTH {
            let want = |map: &Option<Plane>| map.as_ref().map_or(f32::NAN, |map| map.get(x, y));
            assert!(same(full_image.plane(0).get(x, y), want(&maps.left)), "left map at {x},{y}");
            assert!(same(full_image.plane(1).get(x, y), want(&maps.right)), "right map at {x},{y}");
            assert_eq!(full_image.plane(2).get(x, y), maps.alpha);
        }
    }

    // A window of rows, computed from those rows (± the stencil) only, matches the full frame.
    let window = OfxRectI { x1: 0, y1: 5, x2: WIDTH as i32, y2: 9 };
    let (status, part) = session.render(window, 1.0, (WIDTH, HEIGHT), None);
    assert_eq!(status, kOfxStatOK);
    for y in 5..9 {
        for x in 0..WIDTH as i32 {
            for c in 0..4 {
                assert!(same(part.get(x, y, c), full.get(x, y, c)), "pixel {x},{y} channel {c}");
            }
        }
    }
    session.finish();
}

#[test]
fn synthesize_effect_reads_maps_from_a_clip_and_offers_both_outputs() {
    let _lock = host::lock();
    let scene = scene(WIDTH, HEIGHT);
    let (left, right) = (rgba(scene.left()), rgba(scene.right()));
    let maps = backward_maps(&scene.disparity_left(), &scene.disparity_right(), &BackwardMapParams::DEFAULT)
        .unwrap();
    // The maps as a backward_maps effect would write them: R left, G right, B alpha, A mode.
    let nan_free =
        |map: &Option<Plane>| map.clone().unwrap_or_else(|| Plane::filled(WIDTH, HEIGHT, f32::NAN));
    let mode = SynthesisMode::ALL.iter().position(|m| *m == maps.mode).unwrap() as f32;
    let maps_image = Image::from_planes(vec![
        nan_free(&maps.left),
        nan_free(&maps.right),
        Plane::filled(WIDTH, HEIGHT, maps.alpha),
        Plane::filled(WIDTH, HEIGHT, mode),
    ])
    .unwrap();

    let session =
        Session::start_effect("org.interaxial.synthesize", kOfxImageEffectContextGeneral, ViewSuite::None);
    session.instance.connect("Left", vec![(0, to_host(&left, kOfxBitDepthFloat, false))]);
    session.instance.connect("Right", vec![(0, to_host(&right, kOfxBitDepthFloat, false))]);
    session.instance.connect("Maps", vec![(0, to_host(&maps_image, kOfxBitDepthFloat, false))]);
    let expected = synthesize(&left, &right, &maps).unwrap();

    let (status, output) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), None);
    assert_eq!(status, kOfxStatOK, "{:?}", host::MESSAGES.lock().unwrap());
    assert_eq!(from_host(&output, WIDTH, HEIGHT), expected.image);

    session.instance.set_param("output", 1.0);
    let (status, output) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), None);
    assert_eq!(status, kOfxStatOK);
    assert_eq!(from_host(&output, WIDTH, HEIGHT).plane(0), &expected.mask);
    session.finish();
}

#[test]
fn packed_stereo_keeps_the_packing_and_renders_the_novel_view_in_the_right_half() {
    let _lock = host::lock();
    let scene = scene(WIDTH, HEIGHT);
    let (left, right) = (rgba(scene.left()), rgba(scene.right()));
    let max_disparity = scene.disparity_max().ceil() as usize + 2;
    // The match node matches the views' perceptual encoding.
    let (seen_left, seen_right) = interaxial_core::colour::perceptual_pair(&left, &right);
    let params = MatchParams { max_disparity, ..MatchParams::DEFAULT };
    let pair = block_match(&seen_left, &seen_right, &params).unwrap();
    let pair = refine_pair(&seen_left, &seen_right, pair, Refinement::DEFAULT).unwrap();
    let new_view = core_novel_view(&left, &right, &pair.left, &pair.right);

    let session = Session::start_effect(
        "org.interaxial.NovelViewPacked",
        kOfxImageEffectContextFilter,
        ViewSuite::None,
    );
    session.instance.set_param("max_disparity", max_disparity as f64);
    for (packing, side_by_side) in [(0.0, true), (1.0, false)] {
        session.instance.set_param("packing", packing);
        let (width, height) = if side_by_side { (2 * WIDTH, HEIGHT) } else { (WIDTH, 2 * HEIGHT) };
        let pack = |first: &Image, second: &Image| {
            Image::from_fn(width, height, 4, |c, x, y| match (side_by_side, x < WIDTH, y < HEIGHT) {
                (true, true, _) | (false, _, true) => first.plane(c).get(x, y),
                (true, false, _) => second.plane(c).get(x - WIDTH, y),
                (false, _, false) => second.plane(c).get(x, y - HEIGHT),
            })
        };
        session
            .instance
            .connect("Source", vec![(0, to_host(&pack(&left, &right), kOfxBitDepthFloat, false))]);
        let (status, output) = session.render(rect((width, height)), 1.0, (width, height), None);
        assert_eq!(status, kOfxStatOK, "{:?}", host::MESSAGES.lock().unwrap());
        assert_eq!(from_host(&output, width, height), pack(&left, &new_view), "side by side: {side_by_side}");
    }

    // An odd width cannot be split in two views.
    session.instance.set_param("packing", 0.0);
    let odd = Arc::new(Pixels::new(rect((2 * WIDTH + 1, HEIGHT)), kOfxBitDepthFloat, 4, false));
    session.instance.connect("Source", vec![(0, odd)]);
    host::MESSAGES.lock().unwrap().clear();
    let (status, _) = session.render(rect((2 * WIDTH + 1, HEIGHT)), 1.0, (2 * WIDTH + 1, HEIGHT), None);
    assert_eq!(status, kOfxStatFailed);
    assert!(host::MESSAGES.lock().unwrap().iter().any(|m| m.contains("even")));
    session.finish();
}
