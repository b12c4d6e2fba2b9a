//! The per-node effects and the packed-stereo variant, against the core functions.

use interaxial_core::backward_map::{BackwardMapParams, SynthesisMode, backward_maps};
use interaxial_core::diffusion::Scheme;
use interaxial_core::disparities::{Bound, DisparitySettings, compute_disparities};
use interaxial_core::matcher::DisparityPair;
use interaxial_core::nuke::Eye;
use interaxial_core::synthesis::synthesize;
use interaxial_core::{Image, Plane};
use interaxial_ofx_abi::pixels::BitDepth;
use interaxial_ofx_abi::*;
use interaxial_ofx_host::Context;
use interaxial_ofx_host::testing::Args;

use crate::load_sequence::{
    HEIGHT, MONO, Session, WIDTH, core_novel_view, doubles, grey, in_nuke_convention, rect, rgba, scene,
};

/// Equal, counting NaN as equal to NaN (unknown map entries).
fn same(a: f32, b: f32) -> bool {
    a == b || (a.is_nan() && b.is_nan())
}

#[test]
fn backward_maps_effect_equals_the_core_and_reads_only_the_rows_it_needs() {
    let _lock = crate::lock();
    let session = Session::start_effect("org.interaxial.backward_maps", Context::General, MONO);
    let scene = scene(WIDTH, HEIGHT);
    let (dl, dr) = (scene.disparity_left(), scene.disparity_right());
    session.connect("DisparityLeft", &grey(&in_nuke_convention(Eye::Left, &dl)), BitDepth::Float, false);
    session.connect("DisparityRight", &grey(&in_nuke_convention(Eye::Right, &dr)), BitDepth::Float, true);
    assert_eq!(
        session.plugin.describe_props().ints("OfxImageEffectPropSupportsTiles"),
        [1],
        "per-scanline: tiles welcome"
    );

    // Full rows, the window's rows plus the one-row stencil of the enhanced mode.
    let roi_in = Args::new()
        .with(kOfxPropTime, doubles(&[1.0]))
        .with(kOfxImageEffectPropRegionOfInterest, doubles(&[10.0, 5.0, 20.0, 9.0]))
        .with(kOfxImageEffectPropRenderScale, doubles(&[1.0, 1.0]));
    let roi_out = Args::new();
    assert_eq!(
        session.action(kOfxImageEffectActionGetRegionsOfInterest, Some(&roi_in), Some(&roi_out)),
        kOfxStatOK
    );
    assert_eq!(roi_out.doubles("OfxImageClipPropRoI_DisparityLeft"), [0.0, 4.0, WIDTH as f64, 10.0]);

    let (status, full) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), None);
    assert_eq!(status, kOfxStatOK, "{:?}", session.messages());
    let maps = backward_maps(&dl, &dr, &BackwardMapParams::DEFAULT).unwrap();
    let full_image = full.unwrap();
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
    let part = part.unwrap();
    for host_y in 5..9 {
        let y = HEIGHT - 1 - host_y;
        for x in 0..WIDTH {
            for c in 0..4 {
                let (got, want) = (part.plane(c).get(x, y), full_image.plane(c).get(x, y));
                assert!(same(got, want), "pixel {x},{host_y} channel {c}");
            }
        }
    }
    session.finish();
}

#[test]
fn synthesize_effect_reads_maps_from_a_clip_and_offers_both_outputs() {
    let _lock = crate::lock();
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

    let session = Session::start_effect("org.interaxial.synthesize", Context::General, MONO);
    session.connect("Left", std::slice::from_ref(&left), BitDepth::Float, false);
    session.connect("Right", std::slice::from_ref(&right), BitDepth::Float, false);
    session.connect("Maps", &[maps_image], BitDepth::Float, false);
    let expected = synthesize(&left, &right, &maps).unwrap();

    let (status, output) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), None);
    assert_eq!(status, kOfxStatOK, "{:?}", session.messages());
    assert_eq!(output.unwrap(), expected.image);

    session.set_param("output", 1.0);
    let (status, output) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), None);
    assert_eq!(status, kOfxStatOK);
    assert_eq!(output.unwrap().plane(0), &expected.mask);
    session.finish();
}

/// The pair's disparities as the `match` node computes them with its defaults and
/// `max_disparity` given.
pub fn matched(left: &Image, right: &Image, max_disparity: i32) -> DisparityPair {
    let settings =
        DisparitySettings { max_disparity: Bound::Given(max_disparity), ..DisparitySettings::DEFAULT };
    compute_disparities(left, right, &settings).unwrap().0
}

/// The scene's RGBA pair, the matcher's largest disparity for it and the matched pair.
fn matched_scene() -> (Image, Image, usize, DisparityPair) {
    let scene = scene(WIDTH, HEIGHT);
    let (left, right) = (rgba(scene.left()), rgba(scene.right()));
    let max_disparity = scene.disparity_max().ceil() as usize + 2;
    let pair = matched(&left, &right, max_disparity as i32);
    (left, right, max_disparity, pair)
}

#[test]
fn packed_stereo_keeps_the_packing_and_renders_the_novel_view_in_the_right_half() {
    let _lock = crate::lock();
    let (left, right, max_disparity, pair) = matched_scene();
    let new_view = core_novel_view(&left, &right, &pair.left, &pair.right);

    let session = Session::start_effect("org.interaxial.NovelViewPacked", Context::Filter, MONO);
    session.set_param("max_disparity", max_disparity as f64);
    for (packing, side_by_side) in [(0.0, true), (1.0, false)] {
        session.set_param("packing", packing);
        let (width, height) = if side_by_side { (2 * WIDTH, HEIGHT) } else { (WIDTH, 2 * HEIGHT) };
        let pack = |first: &Image, second: &Image| {
            Image::from_fn(width, height, 4, |c, x, y| match (side_by_side, x < WIDTH, y < HEIGHT) {
                (true, true, _) | (false, _, true) => first.plane(c).get(x, y),
                (true, false, _) => second.plane(c).get(x - WIDTH, y),
                (false, _, false) => second.plane(c).get(x, y - HEIGHT),
            })
        };
        session.connect("Source", &[pack(&left, &right)], BitDepth::Float, false);
        let (status, output) = session.render(rect((width, height)), 1.0, (width, height), None);
        assert_eq!(status, kOfxStatOK, "{:?}", session.messages());
        assert_eq!(output.unwrap(), pack(&left, &new_view), "side by side: {side_by_side}");
    }

    // An odd width cannot be split in two views.
    session.set_param("packing", 0.0);
    session.connect("Source", &[Image::zeros(2 * WIDTH + 1, HEIGHT, 4)], BitDepth::Float, false);
    session.instance.clear_messages();
    let (status, _) = session.render(rect((2 * WIDTH + 1, HEIGHT)), 1.0, (2 * WIDTH + 1, HEIGHT), None);
    assert_eq!(status, kOfxStatFailed);
    assert!(session.messages().iter().any(|m| m.contains("even")), "{:?}", session.messages());
    session.finish();
}

/// `image` with `curve` applied to its colour channels (alpha stays).
fn colour_mapped(image: &Image, curve: fn(f32) -> f32) -> Image {
    Image::from_fn(image.size().0, image.size().1, image.channels(), |c, x, y| {
        let value = image.plane(c).get(x, y);
        if c < 3 { curve(value) } else { value }
    })
}

/// A host whose frames are display-encoded (MLT): with `colour_space = srgb` the effect decodes
/// them, renders what it renders on the decoded frame, and encodes the new view again; the
/// left half stays the host's pixels bit for bit. `auto` in a compositing host is `linear`.
#[test]
fn packed_stereo_decodes_display_encoded_frames_and_encodes_the_new_view() {
    use interaxial_core::colour::{srgb_decode, srgb_encode};
    let _lock = crate::lock();
    let (left, right, max_disparity, _) = matched_scene();
    let pack = |first: &Image, second: &Image| {
        Image::from_fn(2 * WIDTH, HEIGHT, 4, |c, x, y| match x < WIDTH {
            true => first.plane(c).get(x, y),
            false => second.plane(c).get(x - WIDTH, y),
        })
    };
    let encoded = pack(&colour_mapped(&left, srgb_encode), &colour_mapped(&right, srgb_encode));
    let render = |colour_space: f64, frame: &Image| {
        let session = Session::start_effect("org.interaxial.NovelViewPacked", Context::Filter, MONO);
        session.set_param("max_disparity", max_disparity as f64);
        session.set_param("colour_space", colour_space);
        session.connect("Source", std::slice::from_ref(frame), BitDepth::Float, false);
        let (status, output) = session.render(rect((2 * WIDTH, HEIGHT)), 1.0, (2 * WIDTH, HEIGHT), None);
        assert_eq!(status, kOfxStatOK, "{:?}", session.messages());
        session.finish();
        output.unwrap()
    };
    let (auto, linear, srgb) = (0.0, 1.0, 2.0);
    let from_linear = render(linear, &colour_mapped(&encoded, srgb_decode));
    let new_view = Image::from_fn(WIDTH, HEIGHT, 4, |c, x, y| from_linear.plane(c).get(x + WIDTH, y));
    let left_half = Image::from_fn(WIDTH, HEIGHT, 4, |c, x, y| encoded.plane(c).get(x, y));
    assert_eq!(render(srgb, &encoded), pack(&left_half, &colour_mapped(&new_view, srgb_encode)));
    assert_eq!(render(auto, &encoded), render(linear, &encoded), "the test host is no video host");
    assert_ne!(render(srgb, &encoded), render(linear, &encoded), "the encoding matters");
}

#[test]
fn a_nodes_warning_is_posted_once_per_instance_and_message() {
    let _lock = crate::lock();
    let session = Session::start_effect("org.interaxial.diffuse", Context::General, MONO);
    // A stiff input: a checkerboard with conductance 1, above the paper scheme's time-step bound.
    let checker = Plane::from_fn(WIDTH, HEIGHT, |x, y| ((x + y) % 2) as f32);
    session.connect("Image", &[rgba(Image::from_planes(vec![checker]).unwrap())], BitDepth::Float, false);
    session.connect("Confidence", &grey(&Plane::filled(WIDTH, HEIGHT, 1.0)), BitDepth::Float, false);
    let warnings = || {
        let messages = session.instance.messages().into_iter();
        messages.filter(|(kind, _)| kind == kOfxMessageWarning.to_str().unwrap()).collect::<Vec<_>>()
    };
    let render = || {
        let (status, _) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), None);
        assert_eq!(status, kOfxStatOK, "{:?}", session.messages());
    };
    render();
    assert_eq!(warnings(), [], "the stable scheme (the default) warns of nothing");
    let paper = Scheme::ALL.iter().position(|scheme| *scheme == Scheme::Paper).unwrap();
    session.set_param("scheme", paper as f64);
    render();
    render();
    let posted = warnings();
    assert_eq!(posted.len(), 1, "once, not once per render: {posted:?}");
    assert!(posted[0].1.contains("unstable time step"), "{posted:?}");
    session.finish();
}

/// The match effect writes its disparity in the clips' convention: Nuke's `disparityR.x` =
/// `−d_l` by default, the core's `d_l` with `interaxial`.
#[test]
fn match_effect_writes_disparity_in_the_clips_convention() {
    let _lock = crate::lock();
    let (left, right, max_disparity, pair) = matched_scene();
    let session = Session::start_effect("org.interaxial.match", Context::General, MONO);
    session.set_param("max_disparity", max_disparity as f64);
    session.connect("Left", std::slice::from_ref(&left), BitDepth::Float, false);
    session.connect("Right", std::slice::from_ref(&right), BitDepth::Float, false);
    for (convention, expected) in [(0.0, in_nuke_convention(Eye::Left, &pair.left)), (1.0, pair.left.clone())]
    {
        session.set_param("disparity_convention", convention);
        let (status, output) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), None);
        assert_eq!(status, kOfxStatOK, "{:?}", session.messages());
        let output = output.unwrap();
        let differing = (0..WIDTH * HEIGHT)
            .filter(|index| !same(output.plane(0).data()[*index], expected.data()[*index]))
            .count();
        assert_eq!(differing, 0, "convention {convention}");
    }
    session.finish();
}

/// The match effect with its defaults estimates the range and tells the host which one it
/// searched, as a log message (once per instance and range); a bound that is neither a whole
/// number nor `auto` fails the render naming the parameter.
#[test]
fn the_searched_range_is_logged_and_a_bad_bound_is_a_value_error() {
    let _lock = crate::lock();
    let (left, right, _, _) = matched_scene();
    let session = Session::start_effect("org.interaxial.match", Context::General, MONO);
    session.connect("Left", std::slice::from_ref(&left), BitDepth::Float, false);
    session.connect("Right", std::slice::from_ref(&right), BitDepth::Float, false);
    let logged = || {
        let messages = session.instance.messages().into_iter();
        messages
            .filter(|(kind, _)| kind == kOfxMessageLog.to_str().unwrap())
            .map(|(_, text)| text)
            .collect::<Vec<_>>()
    };
    for _ in 0..2 {
        let (status, _) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), None);
        assert_eq!(status, kOfxStatOK, "{:?}", session.messages());
    }
    let posted = logged();
    assert_eq!(posted.len(), 1, "once, not once per render: {posted:?}");
    assert!(posted[0].starts_with("match: searched disparities "), "{posted:?}");
    assert!(posted[0].contains("(estimated from the pair) with method `sgm`"), "{posted:?}");

    let bad = interaxial_ofx_host::ParamValue::String(c"lots".into());
    session.instance.set_param("max_disparity", bad).unwrap();
    session.instance.clear_messages();
    let (status, _) = session.render(rect((WIDTH, HEIGHT)), 1.0, (WIDTH, HEIGHT), None);
    assert_eq!(status, kOfxStatErrValue);
    assert!(session.messages().iter().any(|m| m.contains("max_disparity")), "{:?}", session.messages());
    session.finish();
}

/// A view of the shared Middlebury scene Art, as a host gives it: scene-linear RGBA.
fn art_view(name: &str) -> Image {
    let data = std::env::var_os("INTERAXIAL_SHARED_DATA")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data"));
    let image = interaxial_io::read_image(&data.join("middlebury/Art").join(name)).unwrap();
    rgba(interaxial_io::ColourSpace::Srgb.to_linear(image))
}

/// The packed-stereo effect with its defaults on Art (disparities up to about 75 px, beyond
/// the fixed 0..=64 its matcher once searched): the automatic range covers the scene, and the
/// new view scores as `synth --match` does with the scene's range given.
#[test]
#[ignore = "real data, slow in a debug build: cargo test -p interaxial-ofx --release -- --ignored art"]
fn packed_stereo_with_its_defaults_covers_arts_disparities() {
    let _lock = crate::lock();
    let (left, right, truth) = (art_view("view1.png"), art_view("view5.png"), art_view("view3.png"));
    let (width, height) = left.size();
    let packed = Image::from_fn(2 * width, height, 4, |c, x, y| match x < width {
        true => left.plane(c).get(x, y),
        false => right.plane(c).get(x - width, y),
    });
    let session = Session::start_effect("org.interaxial.NovelViewPacked", Context::Filter, MONO);
    session.connect("Source", &[packed], BitDepth::Float, false);
    let (status, output) = session.render(rect((2 * width, height)), 1.0, (2 * width, height), None);
    assert_eq!(status, kOfxStatOK, "{:?}", session.messages());
    let output = output.unwrap();
    let new_view = Image::from_fn(width, height, 3, |c, x, y| output.plane(c).get(x + width, y));
    let truth = Image::from_planes(truth.planes()[..3].to_vec()).unwrap();
    let psnr = interaxial_core::metrics::psnr(&truth, &new_view, 1.0).unwrap();
    let messages = session.messages();
    eprintln!("Art through the packed-stereo effect: {psnr:.2} dB; {messages:?}");
    assert!(psnr > 28.0, "{psnr:.2} dB: {messages:?}");
    assert!(messages.iter().any(|m| m.contains("searched disparities")), "{messages:?}");
    assert!(!messages.iter().any(|m| m.contains("sit on a limit")), "{messages:?}");
    session.finish();
}
