//! Warnings and notes reach the user: once per node and message on stderr, in the run report
//! and in `synth --json`. The disparity check warns on Middlebury codes read as pixels, and
//! not on real float disparities.

use std::path::Path;

use interaxial_core::disparity_check::check_disparity;
use interaxial_core::scene::SyntheticScene;
use interaxial_core::{Image, Plane};
use interaxial_io::{StereoReadOptions, WriteOptions, read_middlebury_disparity, read_stereo_frame};

use crate::cli::{interaxial, stderr};
use crate::support::shared_data;

/// The paper scheme's warning on a stiff input.
const UNSTABLE: &str = "unstable time step";

/// A one-channel checkerboard (`image.exr`) and a conductance of 1 everywhere (`ones.exr`):
/// the paper scheme's default time step is then above its stability bound.
fn stiff_input(dir: &Path) {
    let checker = Plane::from_fn(16, 12, |x, y| ((x + y) % 2) as f32);
    let options = WriteOptions::default();
    interaxial_io::write_image(&dir.join("image.exr"), &Image::from_planes(vec![checker]).unwrap(), &options)
        .unwrap();
    let ones = Image::from_planes(vec![Plane::filled(16, 12, 1.0)]).unwrap();
    interaxial_io::write_image(&dir.join("ones.exr"), &ones, &options).unwrap();
}

/// The lines of `text` that are warnings about an unstable time step.
fn unstable_lines(text: &str) -> Vec<&str> {
    text.lines().filter(|line| line.starts_with("warning:") && line.contains(UNSTABLE)).collect()
}

#[test]
fn the_stability_warning_is_told_once_over_a_multi_frame_run_and_reported() {
    let dir = tempfile::tempdir().unwrap();
    stiff_input(dir.path());
    let pipeline = "frames = \"1-3\"\n\
                    [nodes.plate]\ntype = \"read\"\npath = \"image.exr\"\n\
                    [nodes.conductance]\ntype = \"read\"\npath = \"ones.exr\"\n\
                    [nodes.clean]\ntype = \"diffuse\"\nimage = \"plate.image\"\n\
                    confidence = \"conductance.confidence\"\nscheme = \"paper\"\n\
                    [nodes.out]\ntype = \"write\"\nimage = \"clean.image\"\npath = \"out.####.exr\"\n";
    std::fs::write(dir.path().join("g.toml"), pipeline).unwrap();
    let run = interaxial(&["run", "g.toml", "--report", "run.json", "--threads", "2"], dir.path());
    let text = stderr(&run);
    assert_eq!(run.status.code(), Some(0), "{text}");
    let lines = unstable_lines(&text);
    assert_eq!(lines.len(), 1, "once, not once per frame: {text}");
    assert!(lines[0].contains("node `clean`") && lines[0].ends_with("(on 3 frames)"), "{text}");

    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("run.json")).unwrap()).unwrap();
    let warnings = report["warnings"].as_array().unwrap();
    assert_eq!(warnings.len(), 1, "{report}");
    assert_eq!((&warnings[0]["node"], &warnings[0]["frames"]), (&"clean".into(), &3.into()));
    assert!(warnings[0]["message"].as_str().unwrap().contains(UNSTABLE), "{report}");
    assert_eq!(report["notes"], serde_json::json!([]), "a warning is no note");
}

#[test]
fn a_stage_tells_the_stability_warning_and_the_stable_scheme_none() {
    let dir = tempfile::tempdir().unwrap();
    stiff_input(dir.path());
    let stage = |scheme: &str| {
        let set = format!("scheme={scheme}");
        let args = ["stage", "diffuse", "--in", "image=image.exr", "--in", "confidence=ones.exr"];
        let args = [&args[..], &["--set", &set, "--out", "image=out.exr"]].concat();
        let output = interaxial(&args, dir.path());
        assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
        stderr(&output)
    };
    let paper = stage("paper");
    assert_eq!(unstable_lines(&paper).len(), 1, "{paper}");
    assert!(!paper.contains("frames)"), "a single frame has no count: {paper}");
    let stable = stage("stable");
    assert!(!stable.contains("warning:"), "{stable}");
}

/// The Middlebury scenes of `scenes.tsv` with 8-bit disparity codes: folder, files, divisor.
fn middlebury_codes() -> Vec<(String, [String; 2], f32)> {
    let index = std::fs::read_to_string(shared_data().join("middlebury/scenes.tsv")).unwrap();
    index
        .lines()
        .skip(1)
        .map(|line| line.split('\t').collect::<Vec<_>>())
        .filter(|fields| !fields[6].ends_with(".pfm"))
        .map(|fields| {
            (fields[0].to_owned(), [fields[6].to_owned(), fields[7].to_owned()], fields[8].parse().unwrap())
        })
        .collect()
}

#[test]
fn middlebury_codes_are_implausible_as_pixels_and_plausible_divided() {
    let root = shared_data().join("middlebury");
    let scenes = middlebury_codes();
    assert!(scenes.len() >= 20, "{scenes:?}");
    for (scene, files, divisor) in &scenes {
        for file in files {
            let path = root.join(scene).join(file);
            let as_pixels = read_middlebury_disparity(&path, 1.0).unwrap();
            assert!(check_disparity(&as_pixels).is_some(), "{scene}/{file} read as pixels");
            let divided = read_middlebury_disparity(&path, *divisor).unwrap();
            assert_eq!(check_disparity(&divided), None, "{scene}/{file} divided by {divisor}");
        }
    }
    let float = interaxial_io::read_map(&root.join("Motorcycle_skimage/disp0.pfm"), "").unwrap();
    assert_eq!(check_disparity(&float), None, "a float disparity in pixels");
}

#[test]
fn the_beachball_disparity_layers_are_plausible() {
    for frame in 1..=8 {
        let plate = shared_data().join(format!("openexr/Beachball/singlepart.{frame:04}.exr"));
        let disparity = read_stereo_frame(&plate, &StereoReadOptions::default()).unwrap().disparity.unwrap();
        assert_eq!(check_disparity(&disparity.d_l), None, "frame {frame}");
        assert_eq!(check_disparity(&disparity.d_r), None, "frame {frame}");
    }
}

/// `synth` on Middlebury Art with the ground-truth disparity PNGs and `extra` options: its
/// stderr and its `--json` report.
fn synth_art(extra: &[&str]) -> (String, serde_json::Value) {
    let art = shared_data().join("middlebury/Art");
    let file = |name: &str| art.join(name).display().to_string();
    let dir = tempfile::tempdir().unwrap();
    let (left, right, disp_left, disp_right) =
        (file("view1.png"), file("view5.png"), file("disp1.png"), file("disp5.png"));
    let args = [
        "synth",
        "--left",
        &left,
        "--right",
        &right,
        "--disp-left",
        &disp_left,
        "--disp-right",
        &disp_right,
        "--alpha",
        "0.5",
        "--out",
        "out.png",
        "--json",
        "report.json",
    ];
    let output = interaxial(&[&args[..], extra].concat(), dir.path());
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let report = std::fs::read_to_string(dir.path().join("report.json")).unwrap();
    (stderr(&output), serde_json::from_str(&report).unwrap())
}

#[test]
fn middlebury_disparity_pngs_read_without_their_scale_warn() {
    let (text, report) = synth_art(&[]);
    let warnings: Vec<&str> = text.lines().filter(|line| line.starts_with("warning:")).collect();
    assert_eq!(warnings.len(), 2, "one per disparity file: {text}");
    for (line, file) in warnings.iter().zip(["disp1.png", "disp5.png"]) {
        assert!(line.contains(file) && line.contains("--disp-scale"), "{line}");
    }
    assert_eq!(report["warnings"].as_array().unwrap().len(), 2, "{report}");
    assert_eq!(report["warnings"][0]["node"], "read_disparity_left", "{report}");

    let (text, report) = synth_art(&["--disp-scale", "2"]);
    assert!(!text.contains("warning:"), "{text}");
    assert_eq!(report["warnings"], serde_json::json!([]), "{report}");
}

#[test]
fn the_synthetic_scenes_disparity_files_do_not_warn() {
    let dir = tempfile::tempdir().unwrap();
    let scene = SyntheticScene::new(96, 64).unwrap();
    let options = WriteOptions::default();
    let write =
        |name: &str, image: &Image| interaxial_io::write_image(&dir.path().join(name), image, &options);
    write("l.png", &scene.left()).unwrap();
    write("r.png", &scene.right()).unwrap();
    write("dl.pfm", &Image::from_planes(vec![scene.disparity_left()]).unwrap()).unwrap();
    write("dr.pfm", &Image::from_planes(vec![scene.disparity_right()]).unwrap()).unwrap();
    let args =
        ["synth", "--left", "l.png", "--right", "r.png", "--disp-left", "dl.pfm", "--disp-right", "dr.pfm"];
    let output = interaxial(&[&args[..], &["--alpha", "0.5", "--out", "out.png"]].concat(), dir.path());
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(!stderr(&output).contains("warning:"), "{}", stderr(&output));
}

/// `synth --match` on the views `left` and `right` (written as PNGs) with `extra` options:
/// its stderr, its `--json` report and the new view.
fn synth_matched(left: &Image, right: &Image, extra: &[&str]) -> (String, serde_json::Value, Image) {
    let dir = tempfile::tempdir().unwrap();
    let options = WriteOptions::default();
    interaxial_io::write_image(&dir.path().join("l.png"), left, &options).unwrap();
    interaxial_io::write_image(&dir.path().join("r.png"), right, &options).unwrap();
    let args = ["synth", "--left", "l.png", "--right", "r.png", "--match", "--alpha", "0.5"];
    let tail = ["--out", "out.exr", "--json", "report.json"];
    let output = interaxial(&[&args[..], extra, &tail].concat(), dir.path());
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let report = std::fs::read_to_string(dir.path().join("report.json")).unwrap();
    let view = interaxial_io::read_image(&dir.path().join("out.exr")).unwrap();
    (stderr(&output), serde_json::from_str(&report).unwrap(), view)
}

#[test]
fn a_search_range_too_narrow_for_the_scene_warns_naming_the_node_range_and_parameters() {
    let scene = SyntheticScene::new(320, 180).unwrap();
    assert!(scene.disparity_max() > 12.0, "the scene's disparities reach beyond the range below");
    let (text, report, _) =
        synth_matched(&scene.left(), &scene.right(), &["--min-disp", "0", "--max-disp", "6"]);
    let line = text.lines().find(|line| line.contains("sit on a limit")).unwrap_or_else(|| panic!("{text}"));
    assert!(line.starts_with("warning: node `match`: "), "{line}");
    assert!(line.contains("given disparity range 0..=6 px") && line.contains("`max_disparity`"), "{line}");
    assert!(line.contains("--max-disp"), "{line}");
    let warnings = report["warnings"].as_array().unwrap();
    assert!(warnings.iter().any(|warning| warning["node"] == "match"), "{report}");

    let (text, _, _) = synth_matched(&scene.left(), &scene.right(), &[]);
    assert!(!text.contains("sit on a limit"), "the estimated range holds the scene: {text}");
}

#[test]
fn a_pair_without_texture_warns_and_still_gets_a_finite_view() {
    let flat = Image::from_fn(64, 48, 3, |_, _, _| 0.4);
    let (text, report, view) = synth_matched(&flat, &flat, &[]);
    assert!(text.contains("warning: node `match`: the views have (almost) no texture"), "{text}");
    assert!(report["warnings"].as_array().unwrap().iter().any(|w| w["node"] == "match"), "{report}");
    assert!(view.planes().iter().all(|plane| plane.data().iter().all(|v| v.is_finite())));
    assert_eq!(view.size(), (64, 48));
}
