//! `interaxial synth --input shot.exr`: a Nuke stereo EXR as the whole input, and a copy of it
//! with the new right view as the output, every untouched channel kept bit for bit.

use std::path::Path;
use std::process::{Command, Output};

use interaxial_io::{ExrFile, Image, StereoReadOptions, StereoWriteOptions, read_stereo_frame, write_stereo};

use crate::exr_compositing::{DESCRIBE_WITH_OPENEXR, python_openexr};
use crate::support::shared_data;

fn interaxial(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_interaxial")).args(args).current_dir(dir).output().unwrap()
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// Whether `channel` is a colour channel of the right view (the ones `synth` replaces).
fn is_right_colour(channel: &interaxial_io::ChannelInfo) -> bool {
    channel.view.as_deref() == Some("right") && ["R", "G", "B"].contains(&channel.base_name.as_str())
}

/// Every channel `synth --input` would re-synthesize on Beachball, as a `--keep` list.
pub(crate) const KEEP_ALL: &str = "A,Z,forward,whitebarmask,disparityL,disparityR";

#[test]
fn synth_input_keeps_every_channel_named_by_keep() {
    let plate = shared_data().join("openexr/Beachball/singlepart.0001.exr");
    let dir = tempfile::tempdir().unwrap();
    let plate_text = plate.display().to_string();
    let args = ["synth", "--input", &plate_text, "--alpha", "0.5", "--out", "out.exr", "--keep", KEEP_ALL];
    let output = interaxial(&args, dir.path());
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let out = dir.path().join("out.exr");
    let (original, written) = (ExrFile::read(&plate).unwrap(), ExrFile::read(&out).unwrap());

    assert_eq!(written.display_window(), original.display_window(), "the display window is kept");
    assert_eq!(written.views(), original.views());
    assert_eq!(written.channels().len(), original.channels().len());
    let mut replaced = 0;
    for channel in original.channels() {
        let copy = written.find_by_name(&channel.name).unwrap_or_else(|| panic!("{} is lost", channel.name));
        assert_eq!((copy.sample_type, copy.data_window), (channel.sample_type, channel.data_window));
        if is_right_colour(channel) {
            replaced += 1;
        } else {
            // The left view, and alpha, Z, disparity, motion vectors and masks as kept.
            assert_eq!(written.sample_bits(copy), original.sample_bits(channel), "{}", channel.name);
        }
    }
    assert_eq!(replaced, 3, "R, G and B of the right view are the synthesized ones");

    let (before, after) = (original.colour(Some("right")).unwrap(), written.colour(Some("right")).unwrap());
    assert!(after.planes().iter().all(|plane| plane.data().iter().all(|v| v.is_finite())));
    let changed = before.plane(0).data().iter().zip(after.plane(0).data()).filter(|(a, b)| a != b).count();
    assert!(
        changed > before.width() * before.height() / 100,
        "the right view moved: {changed} pixels changed"
    );

    // The OpenEXR library reads the output, and every channel but the new view's colour
    // reads exactly as in the plate (type, size, sum and first value).
    let listing = |path: &Path| -> Vec<String> {
        python_openexr(DESCRIBE_WITH_OPENEXR, path).lines().map(str::to_owned).collect()
    };
    let (plate_listing, out_listing) = (listing(&plate), listing(&out));
    assert_eq!(out_listing.len(), plate_listing.len(), "{out_listing:?}");
    for (was, is) in plate_listing.iter().zip(&out_listing) {
        let name = is.split(' ').nth(1).unwrap_or("");
        if is.starts_with("channel ") && ["R", "G", "B"].contains(&name) {
            assert_ne!(was, is, "{name} is the new view");
        } else {
            assert_eq!(was, is);
        }
    }
}

/// A small stereo EXR with no disparity layers.
fn plain_stereo(path: &Path) -> (Image, Image) {
    let scene = interaxial_core::scene::SyntheticScene::new(48, 32).unwrap();
    let (left, right) = (scene.left(), scene.right());
    write_stereo(path, &left, &right, None, &StereoWriteOptions::default()).unwrap();
    (left, right)
}

#[test]
fn synth_input_without_disparity_layers_needs_match() {
    let dir = tempfile::tempdir().unwrap();
    plain_stereo(&dir.path().join("plain.exr"));
    let args = ["synth", "--input", "plain.exr", "--alpha", "0.5", "--out", "out.exr"];
    let output = interaxial(&args, dir.path());
    assert_eq!(output.status.code(), Some(1), "{}", stderr(&output));
    let message = stderr(&output);
    for needed in ["plain.exr", "disparityL.x", "disparityR.x", "--match"] {
        assert!(message.contains(needed), "the error names {needed}: {message}");
    }
    assert!(!dir.path().join("out.exr").exists(), "no output on failure");

    let matched = interaxial(&[&args[..], &["--match", "--max-disp", "8"]].concat(), dir.path());
    assert_eq!(matched.status.code(), Some(0), "{}", stderr(&matched));
    let plate = read_stereo_frame(&dir.path().join("plain.exr"), &StereoReadOptions::default()).unwrap();
    let frame = read_stereo_frame(&dir.path().join("out.exr"), &StereoReadOptions::default()).unwrap();
    assert_eq!(frame.left, plate.left, "the left view is kept");
    assert_ne!(frame.right, plate.right, "the right view is the new one");
    assert!(frame.disparity.is_none(), "no disparity layer appears");

    let add = ["--match", "--max-disp", "8", "--set", "write_out.add_view=synth"];
    let added = interaxial(&[&args[..], &add].concat(), dir.path());
    assert_eq!(added.status.code(), Some(0), "{}", stderr(&added));
    let file = ExrFile::read(&dir.path().join("out.exr")).unwrap();
    assert_eq!(file.views(), ["left", "right", "synth"]);
    assert_eq!(file.colour(Some("right")).unwrap(), plate.right, "the right view stays");
    assert_eq!(file.colour(Some("synth")).unwrap(), frame.right, "the new view is added");
}

#[test]
fn synth_input_refuses_other_inputs_and_non_exr_outputs() {
    let dir = tempfile::tempdir().unwrap();
    plain_stereo(&dir.path().join("plain.exr"));
    let both = ["synth", "--input", "plain.exr", "--left", "l.png", "--alpha", "0.5", "--out", "o.exr"];
    assert_eq!(interaxial(&both, dir.path()).status.code(), Some(2), "--input and --left conflict");
    let png = ["synth", "--input", "plain.exr", "--match", "--alpha", "0.5", "--out", "o.png"];
    let output = interaxial(&png, dir.path());
    assert_ne!(output.status.code(), Some(0));
    assert!(stderr(&output).contains(".exr"), "{}", stderr(&output));
    assert!(!dir.path().join("o.png").exists());
}
