//! Every pipeline file of `examples/` runs on a fresh clone: `interaxial demo --plates` writes
//! the inputs they read, and `interaxial run` on each one (in a temporary copy of `examples/`)
//! exits 0 and writes every file its plan names, each finite, of the plates' size and not blank.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use interaxial_graph::farm::frame_outputs;
use interaxial_graph::node::Catalog;
use interaxial_graph::pipeline::{LoadOptions, load};
use interaxial_graph::plan::plan;
use interaxial_io::ExrFile;

/// Size of the plates `demo --plates` writes by default.
const PLATE_SIZE: (usize, usize) = (320, 180);

/// `synthetic.toml` renders the scene at 1920×1080 (half a minute in a debug build): the test
/// runs it at the plates' size, with a matcher range that covers that size's disparities.
const SYNTHETIC_AT_PLATE_SIZE: [&str; 6] =
    ["--set", "scene.width=320", "--set", "scene.height=180", "--set", "disp.max_disparity=24"];

fn interaxial(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_interaxial")).args(args).current_dir(dir).output().unwrap()
}

fn assert_success(output: &Output, what: &str) {
    assert!(
        output.status.success(),
        "{what}: {}\n{}{}",
        output.status,
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
}

/// Copies the pipeline files of `examples/` (not the farm folder, nor earlier plates or outputs).
fn copy_examples(to: &Path) -> Vec<PathBuf> {
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&examples)
        .unwrap()
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.extension().is_some_and(|ext| ext == "toml"))
        .map(|path| {
            let copy = to.join(path.file_name().unwrap());
            std::fs::copy(&path, &copy).unwrap();
            copy
        })
        .collect();
    files.sort();
    files
}

/// The files `pipeline`'s plan writes over its frame range.
fn planned_outputs(pipeline: &Path, overrides: &[&str]) -> Vec<PathBuf> {
    let overrides: Vec<_> = overrides
        .chunks(2)
        .map(|pair| interaxial_graph::pipeline::Override::parse(pair[1]).unwrap())
        .collect();
    let catalog = Catalog::builtin();
    let options = LoadOptions { catalog: &catalog, overrides: &overrides, frames: None };
    let graph = load(pipeline, options).unwrap();
    let plan = plan(&graph, &[], false).unwrap();
    let frames: Vec<Option<i64>> = match &graph.frames {
        Some(range) => range.frames().iter().copied().map(Some).collect(),
        None => vec![None],
    };
    frames.into_iter().flat_map(|frame| frame_outputs(&graph, &plan, frame)).collect()
}

/// Checks that the EXR at `path` is of the plates' size, every sample finite, an artifact map
/// within [0, 1] and a view within [−0.5, 1.5] and not blank (disparity layers kept from a
/// template are only checked finite).
fn assert_plausible(path: &Path) {
    let file = ExrFile::read(path).unwrap_or_else(|err| panic!("{}: {err}", path.display()));
    assert_eq!(file.size(), PLATE_SIZE, "{}", path.display());
    for info in file.channels() {
        let plane = file.plane(info, 0.0).unwrap();
        let data = plane.data();
        assert!(data.iter().all(|v| v.is_finite()), "{}: {} is not finite", path.display(), info.name);
        let (lo, hi) = data.iter().fold((f32::MAX, f32::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        let what = format!("{}: {} spans [{lo}, {hi}]", path.display(), info.name);
        // The artifact map: `confidence.R` (or a bare `confidence` channel, as older files have).
        let artifact_map = info.base_name == "confidence" || info.base_name.starts_with("confidence.");
        match info.base_name.as_str() {
            _ if artifact_map => assert!(lo >= 0.0 && hi <= 1.0, "{what}"),
            name if name.starts_with("disparity") => {}
            _ => assert!(lo >= -0.5 && hi <= 1.5 && hi - lo > 0.1, "{what}"),
        }
    }
}

#[test]
fn every_example_runs_on_generated_plates() {
    let dir = tempfile::tempdir().unwrap();
    let pipelines = copy_examples(dir.path());
    assert_eq!(pipelines.len(), 6, "{pipelines:?}");
    assert_success(&interaxial(&["demo", "--plates", "plates"], dir.path()), "demo --plates");
    for pipeline in &pipelines {
        let name = pipeline.file_name().unwrap().to_str().unwrap();
        let overrides: &[&str] = if name == "synthetic.toml" { &SYNTHETIC_AT_PLATE_SIZE } else { &[] };
        let outputs = planned_outputs(pipeline, overrides);
        assert!(!outputs.is_empty(), "{name} writes nothing");
        let mut args = vec!["run", name];
        args.extend_from_slice(overrides);
        assert_success(&interaxial(&args, dir.path()), name);
        for output in &outputs {
            assert!(output.starts_with(dir.path().join("out")), "{name} writes {}", output.display());
            assert_plausible(output);
        }
    }
}

#[test]
fn plates_can_be_larger() {
    let dir = tempfile::tempdir().unwrap();
    let output = interaxial(&["demo", "--plates", "plates", "--size", "480x64"], dir.path());
    assert_success(&output, "demo --plates --size 480x64");
    let left = interaxial_io::read_image(&dir.path().join("plates/left.png")).unwrap();
    assert_eq!(left.size(), (480, 64));
    let stereo = ExrFile::read(&dir.path().join("plates/shot010.0008.exr")).unwrap();
    assert_eq!(stereo.size(), (480, 64));
    assert!(stereo.find_by_name("disparityL.x").is_some() && stereo.find_by_name("disparityR.x").is_some());
    // 7% of 480 px is beyond the examples' matcher range: the command says how to raise it.
    assert!(String::from_utf8_lossy(&output.stderr).contains("max_disparity"));
}

#[test]
fn a_file_in_place_of_an_output_folder_is_named() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("out"), "not a folder").unwrap();
    for option in ["--out", "--plates"] {
        for path in ["out", "out/shot"] {
            let output = interaxial(&["demo", option, path, "--size", "32x24"], dir.path());
            assert_eq!(output.status.code(), Some(2), "{option} {path}");
            let stderr = String::from_utf8_lossy(&output.stderr);
            assert!(stderr.contains(&format!("{option} {path}: out is a file, not a folder")), "{stderr}");
        }
    }
}
