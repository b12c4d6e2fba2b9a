//! The new right view of `synth --input` on Beachball frame 1: its alpha, depth, masks and
//! motion re-synthesized through the backward maps, the disparity layers those of the new
//! pair, the left view untouched; new files written as increasing-Y scanlines.

use std::collections::HashSet;
use std::path::Path;
use std::process::Command;

use interaxial_core::backward_map::{BackwardMapParams, backward_maps};
use interaxial_core::synthesis::synthesize;
use interaxial_io::{ChannelInfo, ExrFile, Image, Plane, StereoReadOptions, read_stereo_frame};

use crate::exr_compositing::python_openexr;
use crate::support::shared_data;

const ALPHA: f32 = 0.5;

fn plate() -> std::path::PathBuf {
    shared_data().join("openexr/Beachball/singlepart.0001.exr")
}

/// Runs `synth --input` on the plate (with `extra` arguments) into `out.exr` of `dir`.
fn synthesized(dir: &Path, extra: &[&str]) -> (ExrFile, ExrFile) {
    let plate_text = plate().display().to_string();
    let mut args = vec!["synth", "--input", &plate_text, "--alpha", "0.5", "--out", "out.exr"];
    args.extend_from_slice(extra);
    let output =
        Command::new(env!("CARGO_BIN_EXE_interaxial")).args(&args).current_dir(dir).output().unwrap();
    assert_eq!(output.status.code(), Some(0), "{}", String::from_utf8_lossy(&output.stderr));
    (ExrFile::read(&plate()).unwrap(), ExrFile::read(&dir.join("out.exr")).unwrap())
}

fn right<'f>(file: &'f ExrFile, base_name: &str) -> &'f ChannelInfo {
    file.find(Some("right"), base_name).unwrap_or_else(|| panic!("right {base_name}"))
}

/// The display-grid pixels inside `channel`'s data window.
fn data_pixels(channel: &ChannelInfo) -> impl Iterator<Item = (usize, usize)> {
    let window = channel.data_window;
    let (x0, y0) = (window.x as usize, window.y as usize);
    (y0..y0 + window.height).flat_map(move |y| (x0..x0 + window.width).map(move |x| (x, y)))
}

/// Whether `stored` is `exact` stored as a half float (within half a unit in the last place).
fn is_half_of(stored: f32, exact: f32) -> bool {
    stored == exact || (stored - exact).abs() <= exact.abs() * 2f32.powi(-11) + 1e-7
}

#[test]
fn alpha_is_synthesized_exactly_like_colour() {
    let dir = tempfile::tempdir().unwrap();
    let (original, written) = synthesized(dir.path(), &[]);
    let frame = read_stereo_frame(&plate(), &StereoReadOptions::default()).unwrap();
    let disparity = frame.disparity.as_ref().unwrap();
    let params = BackwardMapParams { alpha: ALPHA, ..BackwardMapParams::DEFAULT };
    let maps = backward_maps(&disparity.d_l, &disparity.d_r, &params).unwrap();
    let rgba = |colour: &Image, view: &str| {
        let mut planes = colour.planes().to_vec();
        planes.push(original.plane(original.find(Some(view), "A").unwrap(), 0.0).unwrap());
        Image::from_planes(planes).unwrap()
    };
    let expected = synthesize(&rgba(&frame.left, "left"), &rgba(&frame.right, "right"), &maps).unwrap();
    let (alpha, before) = (right(&written, "A"), right(&original, "A"));
    let (new, old) = (written.plane(alpha, 0.0).unwrap(), original.plane(before, 0.0).unwrap());
    let mut moved = 0;
    for (x, y) in data_pixels(alpha) {
        let exact = expected.image.plane(3).get(x, y);
        assert!(is_half_of(new.get(x, y), exact), "alpha at ({x}, {y}): {} for {exact}", new.get(x, y));
        moved += usize::from(new.get(x, y) != old.get(x, y));
    }
    assert!(moved > 10_000, "the alpha edge moved with the ball's rim: {moved} pixels");
}

#[test]
fn depth_is_one_surface_never_a_blend() {
    let dir = tempfile::tempdir().unwrap();
    let (original, written) = synthesized(dir.path(), &[]);
    let z = right(&written, "Z");
    let new = written.plane(z, 0.0).unwrap();
    let sources = [right(&original, "Z"), original.find(Some("left"), "Z").unwrap()]
        .map(|c| original.plane(c, 0.0).unwrap());
    let old = &sources[0];
    let mut moved = 0;
    for y in z.data_window.y as usize..(z.data_window.y as usize + z.data_window.height) {
        let row: HashSet<u32> =
            sources.iter().flat_map(|plane| plane.row(y).iter().map(|v| v.to_bits())).chain([0]).collect();
        for x in z.data_window.x as usize..(z.data_window.x as usize + z.data_window.width) {
            assert!(row.contains(&new.get(x, y).to_bits()), "Z at ({x}, {y}) = {} is a blend", new.get(x, y));
            moved += usize::from(new.get(x, y) != old.get(x, y));
        }
    }
    assert!(moved > 10_000, "Z follows the new view: {moved} pixels changed");
}

#[test]
fn the_disparity_layers_describe_the_new_pair() {
    let dir = tempfile::tempdir().unwrap();
    let (original, written) = synthesized(dir.path(), &[]);
    let plane = |file: &ExrFile, name: &str| file.map(name).unwrap();
    let (old_r, new_r, new_l) =
        (plane(&original, "disparityR.x"), plane(&written, "disparityR.x"), plane(&written, "disparityL.x"));
    let channel = original.find(None, "disparityR.x").unwrap();
    let (mut checked, mut consistent) = (0, 0);
    for (x, y) in data_pixels(channel) {
        let (old, new) = (old_r.get(x, y), new_r.get(x, y));
        assert!(is_half_of(new, ALPHA * old) || (new.is_nan() && old.is_nan()), "disparityR.x at ({x}, {y})");
        // A left pixel goes to x + disparityR.x in the new view, which comes back by disparityL.x.
        let target = (x as f32 + new).round();
        if !new.is_finite() || target < 0.0 || target >= new_l.width() as f32 {
            continue;
        }
        checked += 1;
        let back = target + new_l.get(target as usize, y);
        consistent += usize::from((back - x as f32).abs() <= 1.5);
    }
    assert!(checked > 100_000, "{checked} left pixels with a disparity");
    assert!(consistent * 100 > checked * 90, "left-right consistent: {consistent} of {checked}");
}

#[test]
fn the_left_view_and_kept_channels_stay_bit_identical() {
    let dir = tempfile::tempdir().unwrap();
    let (original, written) = synthesized(dir.path(), &["--keep", "Z,whitebarmask"]);
    let same = |name: &str| {
        let (was, is) = (original.find_by_name(name).unwrap(), written.find_by_name(name).unwrap());
        original.sample_bits(was) == written.sample_bits(is)
    };
    for channel in original.channels() {
        let kept = ["Z", "whitebarmask.right.mask"].contains(&channel.name.as_str());
        if channel.view.as_deref() == Some("left") || kept {
            assert!(same(&channel.name), "{} is unchanged", channel.name);
        } else {
            assert!(!same(&channel.name), "{} is re-synthesized", channel.name);
        }
    }
}

/// Prints each part's block type and line order, then each channel's name and dtype.
const HEADER_WITH_OPENEXR: &str = r#"
import sys, OpenEXR
f = OpenEXR.File(sys.argv[1], separate_channels=True)
for part in f.parts:
    print(part.header["type"], part.header["lineOrder"])
    for name in sorted(part.channels):
        print(name, part.channels[name].pixels.dtype)
"#;

#[test]
fn new_files_are_increasing_y_scanlines_with_the_artifact_map_in_a_layer() {
    let dir = tempfile::tempdir().unwrap();
    let (_, written) = synthesized(dir.path(), &["--raw", "raw.exr", "--confidence", "conf.exr"]);
    let header = |name: &str| python_openexr(HEADER_WITH_OPENEXR, &dir.path().join(name));
    let scanlines = "Storage.scanlineimage LineOrder.INCREASING_Y";
    assert_eq!(header("conf.exr"), format!("{scanlines}\nconfidence.R float32\n"));
    assert_eq!(header("raw.exr"), format!("{scanlines}\nB float16\nG float16\nR float16\n"));
    let out = header("out.exr");
    assert!(out.starts_with(scanlines), "{out}");
    assert!(written.find(Some("right"), "A").is_some());
}

#[test]
fn rgba_png_inputs_keep_their_alpha() {
    let dir = tempfile::tempdir().unwrap();
    let scene = interaxial_core::scene::SyntheticScene::new(48, 32).unwrap();
    let with_alpha = |view: Image| {
        let mut planes = view.planes().to_vec();
        planes.push(Plane::from_fn(48, 32, |x, _| x as f32 / 47.0));
        Image::from_planes(planes).unwrap()
    };
    let files = [
        ("l.png", with_alpha(scene.left())),
        ("r.png", with_alpha(scene.right())),
        ("dl.pfm", Image::from_planes(vec![scene.disparity_left()]).unwrap()),
        ("dr.pfm", Image::from_planes(vec![scene.disparity_right()]).unwrap()),
    ];
    for (name, image) in &files {
        let path = dir.path().join(name);
        match name.ends_with(".png") {
            true => interaxial_io::write_png(&path, image, interaxial_io::PngDepth::Sixteen).unwrap(),
            false => interaxial_io::write_pfm(&path, image).unwrap(),
        }
    }
    let args = ["synth", "--left", "l.png", "--right", "r.png", "--disp-left", "dl.pfm"];
    let args = [&args[..], &["--disp-right", "dr.pfm", "--alpha", "0.5", "--out", "out.exr"]].concat();
    let output =
        Command::new(env!("CARGO_BIN_EXE_interaxial")).args(&args).current_dir(dir.path()).output().unwrap();
    assert_eq!(output.status.code(), Some(0), "{}", String::from_utf8_lossy(&output.stderr));
    let out = ExrFile::read(&dir.path().join("out.exr")).unwrap();
    let alpha = out.map("A").unwrap();
    // The alpha ramp, re-synthesized: still a ramp across the frame, between 0 and 1.
    assert!(alpha.get(2, 16) < 0.2 && alpha.get(45, 16) > 0.8, "{:?}", alpha.row(16));
}
