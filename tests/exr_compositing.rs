//! Stereo EXR for compositing on OpenEXR's real samples (`openexr/` in the shared data):
//! round trips, multi-part vs single-part, the Nuke disparity convention, data windows,
//! untouched channels, and interoperability with the official OpenEXR library.

use std::path::{Path, PathBuf};
use std::process::Command;

use interaxial_io::{
    Compression, ExrFile, ExrWriteOptions, Image, Layout, NukeDisparity, Plane, SampleType,
    StereoReadOptions, StereoWriteOptions, read_stereo_frame, write_stereo,
};

use crate::support::shared_data;

fn openexr() -> PathBuf {
    shared_data().join("openexr")
}

fn beachball(frame: u32) -> PathBuf {
    openexr().join(format!("Beachball/singlepart.{frame:04}.exr"))
}

/// Every valid sample of the collection.
fn valid_samples() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = (1..=8).map(beachball).collect();
    files.push(openexr().join("Beachball/multipart.0001.exr"));
    files.push(openexr().join("MultiView/Fog.exr"));
    files
}

/// Asserts that two files hold the same parts, views, windows and channels, bit for bit.
fn assert_same_contents(original: &ExrFile, copy: &ExrFile) {
    assert_eq!(original.display_window(), copy.display_window());
    assert_eq!(original.views(), copy.views());
    assert_eq!(original.part_count(), copy.part_count());
    assert_eq!(original.channels(), copy.channels(), "{}", original.path().display());
    for channel in original.channels() {
        assert!(
            original.sample_bits(channel) == copy.sample_bits(channel),
            "{}: channel {} of part {} changed",
            original.path().display(),
            channel.name,
            channel.part
        );
    }
}

#[test]
fn every_valid_sample_round_trips_bit_exactly() {
    let folder = tempfile::tempdir().unwrap();
    for path in valid_samples() {
        let original = ExrFile::read(&path).unwrap();
        let copy_path = folder.path().join(path.file_name().unwrap());
        // Frames 2-6 are written with RLE to keep the test fast (deflate dominates its time);
        // the others keep their own compression (ZIPS, PIZ), the default.
        let name = path.file_name().unwrap().to_str().unwrap();
        let fast = (2..=6).any(|frame| name == format!("singlepart.{frame:04}.exr"));
        let compression = if fast { Some(Compression::Rle) } else { None };
        original.write(&copy_path, &ExrWriteOptions { compression, sample_type: None }).unwrap();
        let copy = ExrFile::read(&copy_path).unwrap();
        let expected = compression.unwrap_or(original.compression());
        assert_eq!(copy.compression(), expected, "the default keeps the input's compression");
        assert_same_contents(&original, &copy);
    }
}

#[test]
fn the_views_of_the_samples_follow_the_multi_view_rules() {
    let single = ExrFile::read(&beachball(1)).unwrap();
    assert_eq!(single.views(), ["right", "left"]);
    let view_of = |name: &str| single.channels().iter().find(|c| c.name == name).unwrap().view.clone();
    assert_eq!(view_of("R").as_deref(), Some("right"), "no dot: the default view");
    assert_eq!(view_of("left.R").as_deref(), Some("left"));
    assert_eq!(view_of("forward.left.u").as_deref(), Some("left"));
    assert_eq!(view_of("disparityL.x"), None, "penultimate component is not a view");
    let fog = ExrFile::read(&openexr().join("MultiView/Fog.exr")).unwrap();
    assert_eq!(fog.views(), ["left", "right"]);
    assert_eq!(fog.colour(Some("right")).unwrap().channels(), 1, "luminance only");
}

#[test]
fn multi_part_and_single_part_frame_1_give_the_same_views_and_disparity() {
    let single = read_stereo_frame(&beachball(1), &StereoReadOptions::default()).unwrap();
    let multi =
        read_stereo_frame(&openexr().join("Beachball/multipart.0001.exr"), &StereoReadOptions::default())
            .unwrap();
    assert_eq!(multi.file.part_count(), 10);
    assert_eq!(single.file.part_count(), 1);
    assert_eq!(single.left, multi.left);
    assert_eq!(single.right, multi.right);
    let (a, b) = (single.disparity.unwrap(), multi.disparity.unwrap());
    for (what, p, q) in [("d_l", &a.d_l, &b.d_l), ("d_r", &a.d_r, &b.d_r), ("dy_l", &a.dy_l, &b.dy_l)] {
        let same = p.data().iter().zip(q.data()).all(|(u, v)| u.to_bits() == v.to_bits());
        assert!(same, "{what} differs");
    }
}

/// Mean absolute difference between `reference` and `image` sampled at `source_x(x, y)` on the
/// same row (linear interpolation), over pixels where `mask` holds and the source is inside.
fn warp_error(
    reference: &Image,
    image: &Image,
    source_x: impl Fn(usize, usize) -> f32,
    mask: impl Fn(usize, usize) -> bool,
) -> f64 {
    let (width, height) = reference.size();
    let (mut total, mut count) = (0.0f64, 0usize);
    for y in 0..height {
        for x in 0..width {
            let sx = source_x(x, y);
            if !mask(x, y) || !sx.is_finite() || sx < 0.0 || sx > (width - 1) as f32 {
                continue;
            }
            let x0 = sx.floor() as usize;
            let x1 = (x0 + 1).min(width - 1);
            let t = sx - x0 as f32;
            for c in 0..reference.channels() {
                let sampled = (1.0 - t) * image.plane(c).get(x0, y) + t * image.plane(c).get(x1, y);
                total += f64::from((sampled - reference.plane(c).get(x, y)).abs());
                count += 1;
            }
        }
    }
    assert!(count > 100_000, "only {count} samples compared");
    total / count as f64
}

/// `d_l = −disparityR.x`: the right view seen through `x − d_l` reproduces the left view (on
/// the ball, alpha > 0), and the opposite sign does not. Measured on frame 1: 0.00048 mean
/// absolute RGB error with the convention, 0.108 with the opposite reading (nearest-pixel
/// sampling gives 0.00059).
#[test]
fn the_nuke_disparity_convention_holds_on_beachball() {
    let frame = read_stereo_frame(&beachball(1), &StereoReadOptions::default()).unwrap();
    let disparity = frame.disparity.as_ref().unwrap();
    let alpha = |view| frame.file.plane(frame.file.find(Some(view), "A").unwrap(), 0.0).unwrap();
    let (left_alpha, right_alpha) = (alpha("left"), alpha("right"));
    let left_error = |sign: f32| {
        warp_error(
            &frame.left,
            &frame.right,
            |x, y| x as f32 - sign * disparity.d_l.get(x, y),
            |x, y| left_alpha.get(x, y) > 0.0,
        )
    };
    let right_error = |sign: f32| {
        warp_error(
            &frame.right,
            &frame.left,
            |x, y| x as f32 + sign * disparity.d_r.get(x, y),
            |x, y| right_alpha.get(x, y) > 0.0,
        )
    };
    let (convention, opposite) = (left_error(1.0), left_error(-1.0));
    assert!(convention < 0.001, "d_l: {convention}");
    assert!(opposite > 0.05, "opposite reading of d_l: {opposite}");
    let (convention, opposite) = (right_error(1.0), right_error(-1.0));
    assert!(convention < 0.001, "d_r: {convention}");
    assert!(opposite > 0.05, "opposite reading of d_r: {opposite}");
}

/// Frames 7 and 8 have data windows reaching past the display window's right edge: the planes
/// cover the display window, and writing a new view keeps the input's windows and the data
/// outside the display window of every untouched channel.
#[test]
fn data_windows_partly_outside_the_display_window_are_honoured() {
    let path = beachball(7);
    let frame = read_stereo_frame(&path, &StereoReadOptions::default()).unwrap();
    let display = frame.file.display_window();
    let data = frame.file.channels()[0].data_window;
    assert!(!display.contains(&data), "frame 7's data window {data} reaches outside {display}");
    assert_eq!(frame.left.size(), (display.width, display.height));
    // Pixels left of the data window are outside it: colour 0, disparity unknown.
    let outside_x = (data.x - 1) as usize;
    assert_eq!(frame.left.plane(0).get(outside_x, 500), 0.0);
    assert!(frame.disparity.as_ref().unwrap().d_l.get(outside_x, 500).is_nan());

    let folder = tempfile::tempdir().unwrap();
    let output = folder.path().join("synth.0007.exr");
    let new_right =
        Image::from_fn(display.width, display.height, 3, |c, x, y| ((x + y + c) % 64) as f32 / 64.0);
    frame.write_with_new_view(&output, &new_right, None, &ExrWriteOptions::default()).unwrap();
    let written = ExrFile::read(&output).unwrap();
    assert_eq!(written.display_window(), display);
    for channel in frame.file.channels() {
        let copy = written.channels().iter().find(|c| c.name == channel.name).unwrap();
        assert_eq!(copy.data_window, channel.data_window, "{}", channel.name);
        let replaced =
            channel.view.as_deref() == Some("right") && ["R", "G", "B"].contains(&&*channel.base_name);
        if !replaced {
            assert!(frame.file.sample_bits(channel) == written.sample_bits(copy), "{} changed", channel.name);
        }
    }
    // The new view, stored as f16 like the channels it replaced, is exact on these values.
    assert_eq!(
        written.colour(Some("right")).unwrap().plane(1).data(),
        new_right
            .plane(1)
            .data()
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let (x, y) = (i % display.width, i / display.width);
                let inside =
                    x as i32 >= data.x && y as i32 >= data.y && (y as i32) < data.y + data.height as i32;
                if inside { *v } else { 0.0 }
            })
            .collect::<Vec<_>>()
            .as_slice()
    );
    // Samples of the new view's data window beyond the display window are 0.
    let red = written.find(Some("right"), "R").unwrap();
    let bits = written.sample_bits(red);
    let last_column = data.width - 1;
    assert!((0..data.height).all(|y| bits[y * data.width + last_column] == 0));
}

#[test]
fn the_output_keeps_every_untouched_channel_and_can_change_compression_and_type() {
    let frame = read_stereo_frame(&beachball(1), &StereoReadOptions::default()).unwrap();
    let folder = tempfile::tempdir().unwrap();
    let output = folder.path().join("out.exr");
    let options = ExrWriteOptions { compression: Some(Compression::Piz), sample_type: Some(SampleType::F32) };
    frame.write_with_new_view(&output, &frame.left, None, &options).unwrap();
    let written = ExrFile::read(&output).unwrap();
    assert_eq!(written.compression(), Compression::Piz);
    assert_eq!(written.views(), ["right", "left"]);
    assert_eq!(written.channels().len(), frame.file.channels().len());
    for channel in frame.file.channels() {
        let copy = written.find(channel.view.as_deref(), &channel.base_name).unwrap();
        if channel.view.as_deref() == Some("right") && ["R", "G", "B"].contains(&&*channel.base_name) {
            assert_eq!(copy.sample_type, SampleType::F32);
        } else {
            assert_eq!(copy.sample_type, channel.sample_type);
            assert!(frame.file.sample_bits(channel) == written.sample_bits(copy), "{} changed", channel.name);
        }
    }
    assert_eq!(written.colour(Some("right")).unwrap(), frame.left, "f16 values are exact in f32");
}

#[test]
fn u32_and_f32_channels_round_trip() {
    let mut file = ExrFile::read(&openexr().join("MultiView/Fog.exr")).unwrap();
    let (width, height) = file.size();
    let ids = Plane::from_fn(width, height, |x, y| ((x * 7 + y * 13) % 5000) as f32);
    let depth = Plane::from_fn(width, height, |x, y| 1.0 / (1.0 + x as f32 + 0.5 * y as f32));
    file.set_channel(0, "id", &ids, Some(SampleType::U32)).unwrap();
    file.set_channel(0, "depth.Z", &depth, Some(SampleType::F32)).unwrap();
    let folder = tempfile::tempdir().unwrap();
    let path = folder.path().join("ids.exr");
    file.write(&path, &ExrWriteOptions { compression: Some(Compression::Zip), sample_type: None }).unwrap();
    let back = ExrFile::read(&path).unwrap();
    assert_same_contents(&file, &back);
    assert_eq!(back.find_by_name("id").unwrap().sample_type, SampleType::U32);
    assert_eq!(back.map("id").unwrap(), ids);
    assert_eq!(back.map("depth.Z").unwrap(), depth);
}

/// A small stereo pair with disparity cut from Beachball frame 1 (the ball's top left).
fn small_stereo() -> (Image, Image, NukeDisparity) {
    let frame = read_stereo_frame(&beachball(1), &StereoReadOptions::default()).unwrap();
    let (x0, y0, width, height) = (900, 500, 96, 64);
    let crop = |plane: &Plane| Plane::from_fn(width, height, |x, y| plane.get(x0 + x, y0 + y));
    let crop_image = |image: &Image| Image::from_planes(image.planes().iter().map(crop).collect()).unwrap();
    let d = frame.disparity.unwrap();
    let disparity =
        NukeDisparity { d_l: crop(&d.d_l), d_r: crop(&d.d_r), dy_l: crop(&d.dy_l), dy_r: crop(&d.dy_r) };
    assert!(disparity.d_l.data().iter().all(|v| v.is_finite()), "the crop lies on the ball");
    (crop_image(&frame.left), crop_image(&frame.right), disparity)
}

#[test]
fn stereo_files_written_in_both_layouts_read_back_the_same() {
    let (left, right, disparity) = small_stereo();
    let folder = tempfile::tempdir().unwrap();
    let layouts = [Layout::SinglePart, Layout::MultiPart];
    for (layout, left_is_default) in layouts.into_iter().flat_map(|layout| [(layout, true), (layout, false)])
    {
        let path = folder.path().join(format!("{layout:?}-{left_is_default}.exr"));
        let options = StereoWriteOptions { layout, left_is_default, ..StereoWriteOptions::default() };
        write_stereo(&path, &left, &right, Some(&disparity), &options).unwrap();
        let frame = read_stereo_frame(&path, &StereoReadOptions::default()).unwrap();
        assert_eq!(frame.file.part_count(), if layout == Layout::SinglePart { 1 } else { 4 });
        let views = if left_is_default { ["left", "right"] } else { ["right", "left"] };
        assert_eq!(frame.file.views(), views, "the default view comes first");
        if layout == Layout::SinglePart {
            let prefixed = if left_is_default { "right.R" } else { "left.R" };
            assert!(frame.file.channels().iter().any(|c| c.name == prefixed), "{prefixed}");
        }
        assert_eq!(frame.left, left, "{layout:?}: f16 colour is exact");
        assert_eq!(frame.right, right);
        assert_eq!(frame.disparity.as_ref(), Some(&disparity), "{layout:?}");
    }
}

/// Runs a Python script with the official OpenEXR bindings; a missing module is a failure
/// with the command that installs it (CI installs it in `.ci/run`).
pub(crate) fn python_openexr(script: &str, file: &Path) -> String {
    let output = Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(file)
        .output()
        .expect("python3 must be installed to check interoperability with the OpenEXR library");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        !stderr.contains("No module named 'OpenEXR'"),
        "the OpenEXR Python module is missing: run `pip install openexr` (CI installs it in .ci/run)"
    );
    assert!(output.status.success(), "python failed: {stderr}");
    String::from_utf8(output.stdout).unwrap()
}

/// Prints, for each part: its view (or `-`), the `multiView` list, then per channel its name,
/// dtype and the sum and first value of its pixels.
pub(crate) const DESCRIBE_WITH_OPENEXR: &str = r#"
import sys, OpenEXR
f = OpenEXR.File(sys.argv[1], separate_channels=True)
for part in f.parts:
    h = part.header
    print("part", h.get("view", "-"), ",".join(h.get("multiView", [])) or "-")
    for name in sorted(part.channels):
        p = part.channels[name].pixels
        print("channel", name, p.dtype, p.shape[1], p.shape[0], repr(float(p.astype("float64").sum())), repr(float(p.flat[0])))
"#;

#[test]
fn the_openexr_library_reads_our_stereo_files() {
    let (left, right, disparity) = small_stereo();
    let folder = tempfile::tempdir().unwrap();
    let sum = |plane: &Plane| plane.data().iter().map(|&v| f64::from(v)).sum::<f64>();
    for layout in [Layout::SinglePart, Layout::MultiPart] {
        let path = folder.path().join(format!("{layout:?}.exr"));
        let options = StereoWriteOptions { layout, ..StereoWriteOptions::default() };
        write_stereo(&path, &left, &right, Some(&disparity), &options).unwrap();
        let listing = python_openexr(DESCRIBE_WITH_OPENEXR, &path);
        let parts: Vec<&str> = listing.lines().filter(|l| l.starts_with("part")).collect();
        let channels: Vec<Vec<&str>> =
            listing.lines().filter(|l| l.starts_with("channel")).map(|l| l.split(' ').collect()).collect();
        let expected: Vec<(&str, &Plane)> = match layout {
            Layout::SinglePart => {
                assert_eq!(parts, ["part - left,right"]);
                vec![
                    ("B", left.plane(2)),
                    ("G", left.plane(1)),
                    ("R", left.plane(0)),
                    ("disparityL.x", &disparity.d_r),
                    ("disparityL.y", &disparity.dy_r),
                    ("disparityR.x", &disparity.d_l),
                    ("disparityR.y", &disparity.dy_l),
                    ("right.B", right.plane(2)),
                    ("right.G", right.plane(1)),
                    ("right.R", right.plane(0)),
                ]
            }
            Layout::MultiPart => {
                assert_eq!(parts, ["part left -", "part right -", "part - -", "part - -"]);
                vec![
                    ("B", left.plane(2)),
                    ("G", left.plane(1)),
                    ("R", left.plane(0)),
                    ("B", right.plane(2)),
                    ("G", right.plane(1)),
                    ("R", right.plane(0)),
                    ("disparityL.x", &disparity.d_r),
                    ("disparityL.y", &disparity.dy_r),
                    ("disparityR.x", &disparity.d_l),
                    ("disparityR.y", &disparity.dy_l),
                ]
            }
        };
        assert_eq!(channels.len(), expected.len(), "{listing}");
        for (fields, (name, plane)) in channels.iter().zip(&expected) {
            assert_eq!(fields[1], *name, "{listing}");
            let is_disparity = name.starts_with("disparity");
            assert_eq!(fields[2], if is_disparity { "float32" } else { "float16" });
            assert_eq!((fields[3], fields[4]), ("96", "64"));
            // Nuke's convention on disk: disparityR.x = −d_l, disparityL.x = d_r, .y up.
            let sign =
                if ["disparityR.x", "disparityL.y", "disparityR.y"].contains(name) { -1.0 } else { 1.0 };
            let python_sum: f64 = fields[5].parse().unwrap();
            let python_first: f32 = fields[6].parse().unwrap();
            assert!(
                (python_sum - sign * sum(plane)).abs() <= 1e-6 * sum(plane).abs().max(1.0),
                "{name}: {python_sum}"
            );
            assert_eq!(python_first, sign as f32 * plane.get(0, 0), "{name}");
        }
    }
}

#[test]
fn the_openexr_library_reads_our_output_with_every_channel() {
    let frame =
        read_stereo_frame(&openexr().join("Beachball/multipart.0001.exr"), &StereoReadOptions::default())
            .unwrap();
    let folder = tempfile::tempdir().unwrap();
    let output = folder.path().join("synth.exr");
    frame.write_with_new_view(&output, &frame.left, None, &ExrWriteOptions::default()).unwrap();
    let listing = python_openexr(DESCRIBE_WITH_OPENEXR, &output);
    let parts: Vec<&str> = listing.lines().filter(|l| l.starts_with("part")).collect();
    assert_eq!(parts.len(), 10, "{listing}");
    assert_eq!(parts[0], "part right -");
    assert_eq!(parts[4], "part left -");
    let channel_count = listing.lines().filter(|l| l.starts_with("channel")).count();
    assert_eq!(channel_count, frame.file.channels().len());
    // Part 0 (rgba_right) now holds the left view's colour on the right view's data window.
    let red = listing.lines().find(|l| l.starts_with("channel R ")).unwrap();
    let fields: Vec<&str> = red.split(' ').collect();
    let window = frame.file.find(Some("right"), "R").unwrap().data_window;
    let expected: f64 = (0..window.height)
        .flat_map(|y| (0..window.width).map(move |x| (x, y)))
        .map(|(x, y)| f64::from(frame.left.plane(0).get(window.x as usize + x, window.y as usize + y)))
        .sum();
    assert_eq!(
        (fields[3], fields[4]),
        (window.width.to_string().as_str(), window.height.to_string().as_str())
    );
    assert!((fields[5].parse::<f64>().unwrap() - expected).abs() < 1e-6 * expected, "{red} vs {expected}");
}

#[test]
fn a_synthesized_view_can_be_added_next_to_the_original_ones() {
    let folder = tempfile::tempdir().unwrap();
    for source in [openexr().join("MultiView/Fog.exr"), openexr().join("Beachball/multipart.0001.exr")] {
        let frame = read_stereo_frame(&source, &StereoReadOptions::default()).unwrap();
        let output = folder.path().join(source.file_name().unwrap());
        let (width, height) = frame.left.size();
        let synth = Image::from_fn(width, height, frame.left.channels(), |c, x, y| {
            ((x * 3 + y + c) % 256) as f32 / 256.0
        });
        frame.write_with_added_view(&output, "synth", &synth, &ExrWriteOptions::default()).unwrap();
        let written = ExrFile::read(&output).unwrap();
        let mut views = frame.file.views().to_vec();
        views.push("synth".into());
        assert_eq!(written.views(), views.as_slice());
        assert_eq!(written.colour(Some("synth")).unwrap(), synth, "{}", source.display());
        assert_eq!(written.colour(Some("right")).unwrap(), frame.right, "the original right view stays");
        let err =
            frame.write_with_added_view(&output, "left", &synth, &ExrWriteOptions::default()).unwrap_err();
        assert!(err.to_string().contains("cannot add view \"left\""), "{err}");
    }
    let single =
        read_stereo_frame(&openexr().join("MultiView/Fog.exr"), &StereoReadOptions::default()).unwrap();
    assert_eq!(single.new_view_data_window(), single.file.display_window());
}
