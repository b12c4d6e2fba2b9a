//! Colour spaces of `read` and `write`: sRGB files decoded to scene-linear values and encoded
//! back, linear files untouched, defaults by file type, `--set` overrides, and the whole
//! pipeline scoring the same on a Middlebury pair at any exposure.

use std::path::Path;
use std::process::Command;

use interaxial_core::colour::{map_samples, srgb_decode, srgb_encode};
use interaxial_core::metrics::psnr;
use interaxial_graph::node::Catalog;
use interaxial_graph::pipeline::{self, LoadOptions, Override};
use interaxial_graph::plan;
use interaxial_graph::run::{self, RunOptions, Silent};
use interaxial_io::{
    ExrWriteOptions, Image, PngDepth, SampleType, WriteOptions, read_image, write_image, write_png,
};

use crate::support::shared_data;

/// Runs the pipeline file `text` in `dir`, with `overrides` (`node.param=value`).
fn run_in(dir: &Path, text: &str, overrides: &[&str]) {
    let catalog = Catalog::builtin();
    let overrides: Vec<Override> = overrides.iter().map(|o| Override::parse(o).unwrap()).collect();
    let options = LoadOptions { catalog: &catalog, overrides: &overrides, frames: None };
    let graph = pipeline::parse(text, "colour.toml", dir, options).unwrap_or_else(|err| panic!("{err}"));
    let plan = plan::plan(&graph, &[], false).unwrap();
    let outcome =
        run::run(&graph, &plan, &RunOptions { threads: Some(1), keep_going: false }, &Silent).unwrap();
    assert!(outcome.ok(), "{:?}", outcome.first_error);
}

/// A pipeline that reads `input` and writes it to `output` unchanged.
fn copy_graph(input: &str, output: &str) -> String {
    format!(
        "[nodes.plate]\ntype = \"read\"\npath = \"{input}\"\n\n[nodes.out]\ntype = \"write\"\nimage = \"plate.image\"\npath = \"{output}\"\n"
    )
}

/// Every sample of `image`, in channel order.
fn samples(image: &Image) -> Vec<f32> {
    image.planes().iter().flat_map(|plane| plane.data().iter().copied()).collect()
}

/// A grey ramp over all 256 8-bit codes.
fn every_code() -> Image {
    Image::from_fn(256, 2, 3, |c, x, y| ((x + 85 * c + y) % 256) as f32 / 255.0)
}

#[test]
fn an_srgb_png_written_to_exr_holds_linear_values() {
    let dir = tempfile::tempdir().unwrap();
    let half = Image::from_fn(2, 2, 3, |_, _, _| 0.5);
    write_png(&dir.path().join("half.png"), &half, PngDepth::Sixteen).unwrap();
    run_in(dir.path(), &copy_graph("half.png", "half.exr"), &[]);
    let linear = read_image(&dir.path().join("half.exr")).unwrap();
    // Code 32768/65535 is 0.214053 linear; f16 holds it to 1e-4.
    assert!(samples(&linear).iter().all(|v| (v - 0.21405).abs() < 2e-4), "{:?}", samples(&linear));
}

#[test]
fn png_to_linear_exr_to_png_keeps_every_8_bit_code() {
    let dir = tempfile::tempdir().unwrap();
    let codes = every_code();
    write_png(&dir.path().join("codes.png"), &codes, PngDepth::Eight).unwrap();
    run_in(dir.path(), &copy_graph("codes.png", "linear.exr"), &[]);
    run_in(dir.path(), &copy_graph("linear.exr", "back.png"), &[]);
    let linear = read_image(&dir.path().join("linear.exr")).unwrap();
    assert!(samples(&linear).iter().zip(samples(&codes)).any(|(l, c)| (l - c).abs() > 0.1), "decoded");
    // The written PNG is 16-bit; f16 keeps each code to within a fraction of an 8-bit step.
    let back = read_image(&dir.path().join("back.png")).unwrap();
    let eight_bit =
        |image: &Image| samples(image).iter().map(|v| (v * 255.0).round() as u8).collect::<Vec<_>>();
    assert_eq!(eight_bit(&back), eight_bit(&codes));
}

#[test]
fn linear_files_pass_bit_for_bit_and_overrides_pick_the_space() {
    let dir = tempfile::tempdir().unwrap();
    // Scene-linear values outside [0, 1] and a very dark one, all exact in f16.
    let hdr = Image::from_fn(4, 3, 3, |c, x, y| [-0.25, 6.103_515_6e-5, 0.5, 3.75, 40.0][(c + x + y) % 5]);
    let f32_exr = WriteOptions {
        exr: ExrWriteOptions { sample_type: Some(SampleType::F32), ..ExrWriteOptions::default() },
        ..WriteOptions::default()
    };
    write_image(&dir.path().join("hdr.exr"), &hdr, &f32_exr).unwrap();
    run_in(dir.path(), &copy_graph("hdr.exr", "copy.exr"), &[]);
    let bits = |image: &Image| samples(image).iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&read_image(&dir.path().join("copy.exr")).unwrap()), bits(&hdr), "EXR → EXR: identity");

    // Written as sRGB: the extended curve (mirrored below 0, the power curve above 1).
    run_in(dir.path(), &copy_graph("hdr.exr", "encoded.pfm"), &["out.colour_space=srgb"]);
    let encoded = read_image(&dir.path().join("encoded.pfm")).unwrap();
    assert_eq!(bits(&encoded), bits(&map_samples(&hdr, srgb_encode)));

    // A PNG read as `srgb` is what `auto` gives it: decoded.
    let codes = every_code();
    write_png(&dir.path().join("codes.png"), &codes, PngDepth::Eight).unwrap();
    run_in(dir.path(), &copy_graph("codes.png", "codes.pfm"), &["plate.colour_space=srgb"]);
    let decoded = read_image(&dir.path().join("codes.pfm")).unwrap();
    assert_eq!(bits(&decoded), bits(&map_samples(&codes, srgb_decode)));
}

#[test]
fn the_command_line_sets_the_colour_space_and_refuses_unknown_ones() {
    let dir = tempfile::tempdir().unwrap();
    let codes = every_code();
    write_png(&dir.path().join("codes.png"), &codes, PngDepth::Eight).unwrap();
    let graph = dir.path().join("copy.toml");
    std::fs::write(&graph, copy_graph("codes.png", "codes.pfm")).unwrap();
    let run = |set: &str| {
        Command::new(env!("CARGO_BIN_EXE_interaxial"))
            .arg("run")
            .arg(&graph)
            .args(["--set", set])
            .output()
            .unwrap()
    };
    let output = run("plate.colour_space=linear");
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    assert_eq!(samples(&read_image(&dir.path().join("codes.pfm")).unwrap()), samples(&codes));
    let output = run("plate.colour_space=rec709");
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("rec709") && stderr.contains("srgb"), "{stderr}");
}

/// Runs `examples/stereo_pair.toml` (the full method with matched disparities) in `dir` on
/// the views `left` and `right`; the cleaned view goes to `out/right_new.exr`.
fn run_stereo_pair(dir: &Path, left: &str, right: &str) {
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/stereo_pair.toml");
    let text = std::fs::read_to_string(example).unwrap();
    let (left, right) = (format!("left.path={left}"), format!("right.path={right}"));
    run_in(dir, &text, &[&left, &right, "disp.max_disparity=64"]);
}

/// PSNR of the cleaned view in `dir`, made from plates of `exposure` × scene-linear light,
/// against the sRGB ground truth, compared in sRGB.
fn score(dir: &Path, truth: &Image, exposure: f32) -> f64 {
    let view = read_image(&dir.join("out/right_new.exr")).unwrap();
    psnr(truth, &map_samples(&view, |v| srgb_encode(v / exposure)), 1.0).unwrap()
}

#[test]
fn the_pipeline_scores_the_same_on_an_srgb_pair_and_on_dark_and_bright_linear_plates() {
    // Aloe: matching its linear values loses 0.65 dB at 0.05× (README, colour spaces).
    let aloe = shared_data().join("middlebury/Aloe");
    let truth = read_image(&aloe.join("view3.png")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (left, right) = (aloe.join("view1.png"), aloe.join("view5.png"));
    run_stereo_pair(dir.path(), left.to_str().unwrap(), right.to_str().unwrap());
    let reference = score(dir.path(), &truth, 1.0);
    assert!(reference > 28.0, "{reference}");
    let f32_exr = WriteOptions {
        exr: ExrWriteOptions { sample_type: Some(SampleType::F32), ..ExrWriteOptions::default() },
        ..WriteOptions::default()
    };
    for exposure in [0.05f32, 8.0] {
        for (name, codes) in [("left.exr", &left), ("right.exr", &right)] {
            let linear = map_samples(&read_image(codes).unwrap(), |v| srgb_decode(v) * exposure);
            write_image(&dir.path().join(name), &linear, &f32_exr).unwrap();
        }
        run_stereo_pair(dir.path(), "left.exr", "right.exr");
        let exposed = score(dir.path(), &truth, exposure);
        assert!(
            (exposed - reference).abs() < 0.3,
            "exposure {exposure}: {exposed:.3} dB vs {reference:.3} dB"
        );
    }
}
