//! The OpenFX host adapter inside graphs: a pipeline mixing built-in nodes and an `ofx` plugin
//! node over a frame sequence, run through the `interaxial` command line.

use std::path::Path;
use std::process::Command;

use interaxial_core::scene::SyntheticScene;
use interaxial_io::{WriteOptions, read_image, write_image};
use interaxial_ofx_host::testing::build_plugin;

const PIPELINE: &str = r#"
frames = "1-3"

[nodes.left]
type = "read"
path = "left.%04d.exr"

[nodes.right]
type = "read"
path = "right.%04d.exr"

[nodes.disp]
type = "match"
left = "left.image"
right = "right.image"
max_disparity = 16

[nodes.maps]
type = "backward_maps"
disparity_left = "disp.disparity_left"
disparity_right = "disp.disparity_right"

[nodes.synth]
type = "synthesize"
left = "left.image"
right = "right.image"
maps = "maps.maps"

[nodes.inv]
type = "ofx"
plugin = "org.interaxial.test.invert"
path = "plugins"
Source = "synth.image"

[nodes.plugin_out]
type = "write"
image = "inv.Output"
path = "inverted.%04d.exr"

[nodes.builtin_out]
type = "write"
image = "synth.image"
path = "synth.%04d.exr"
"#;

/// Twice the largest rounding error of a half float in [0, 1].
const HALF_ROUNDING: f32 = 1.0 / 2048.0;

fn write_frames(dir: &Path) {
    for frame in 1..=3u64 {
        let scene = SyntheticScene::with_seed(48, 24, 7 + frame).expect("scene");
        let options = WriteOptions::default();
        write_image(&dir.join(format!("left.{frame:04}.exr")), &scene.left(), &options).expect("left frame");
        write_image(&dir.join(format!("right.{frame:04}.exr")), &scene.right(), &options)
            .expect("right frame");
    }
}

fn interaxial(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_interaxial"))
        .args(args)
        .current_dir(dir)
        .env_remove("OFX_PLUGIN_PATH")
        .output()
        .expect("runs interaxial")
}

#[test]
fn a_pipeline_mixes_built_in_nodes_and_a_plugin_over_frames() {
    let dir = tempfile::tempdir().unwrap();
    build_plugin("invert", "Invert", &[], &dir.path().join("plugins")).unwrap_or_else(|err| panic!("{err}"));
    write_frames(dir.path());
    std::fs::write(dir.path().join("mixed.toml"), PIPELINE).unwrap();

    let output = interaxial(dir.path(), &["run", "mixed.toml"]);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let mut frames_differ = false;
    let mut previous: Option<interaxial_core::Image> = None;
    for frame in 1..=3 {
        let synth = read_image(&dir.path().join(format!("synth.{frame:04}.exr"))).unwrap();
        let inverted = read_image(&dir.path().join(format!("inverted.{frame:04}.exr"))).unwrap();
        assert_eq!(inverted.size(), synth.size());
        assert_eq!(inverted.channels(), synth.channels());
        for (a, b) in inverted.planes().iter().zip(synth.planes()) {
            for (x, y) in a.data().iter().zip(b.data()) {
                // Both files store half floats: each side is rounded once, by at most 2^-12
                // for values in [0, 1] (in float the plugin's result is exact: see the
                // host crate's tests).
                assert!((x - (1.0 - y)).abs() <= HALF_ROUNDING, "frame {frame}: {x} vs 1 - {y}");
            }
        }
        frames_differ |= previous.as_ref().is_some_and(|p| *p != synth);
        previous = Some(synth);
    }
    assert!(frames_differ, "each frame has its own content");
}

#[test]
fn ofx_list_shows_plugins_as_nodes_and_skipped_bundles() {
    let dir = tempfile::tempdir().unwrap();
    build_plugin("params", "Params", &[], dir.path()).unwrap_or_else(|err| panic!("{err}"));
    build_plugin("missing_symbol", "Broken", &[], dir.path()).unwrap_or_else(|err| panic!("{err}"));
    let path = dir.path().to_str().unwrap();
    let output = interaxial(dir.path(), &["ofx", "list", "--path", path]);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let text = String::from_utf8_lossy(&output.stdout);
    assert!(text.contains("plugin = \"org.interaxial.test.params\""), "{text}");
    assert!(text.contains("gain                 float in [0, 2], default 0.5"), "{text}");
    assert!(text.contains("colour_a             float, default 0.4"), "{text}");
    assert!(text.contains("mode                 one of: first, second, third, default \"third\""), "{text}");
    // A plugin's multi-line help stays in the description column.
    let indent = " ".repeat(25);
    assert!(text.contains(&format!("How to count.\n{indent}first: once\n{indent}second: twice\n")), "{text}");
    assert!(text.contains("Broken.ofx: cannot load") && text.contains("undefined symbol"), "{text}");
}

#[test]
fn an_unknown_plugin_is_a_located_pipeline_error() {
    let dir = tempfile::tempdir().unwrap();
    let pipeline = "[nodes.inv]\ntype = \"ofx\"\nplugin = \"org.example.nothing\"\npath = \".\"\n";
    std::fs::write(dir.path().join("bad.toml"), pipeline).unwrap();
    let output = interaxial(dir.path(), &["run", "bad.toml"]);
    assert!(!output.status.success());
    let text = String::from_utf8_lossy(&output.stderr);
    assert!(text.contains("2:8") && text.contains("no OpenFX plugin org.example.nothing found"), "{text}");
}

#[test]
fn a_right_view_output_of_a_mono_input_is_refused_when_the_graph_is_checked() {
    let dir = tempfile::tempdir().unwrap();
    build_plugin("invert", "Invert", &[], &dir.path().join("plugins")).unwrap_or_else(|err| panic!("{err}"));
    let pipeline = r#"
[nodes.src]
type = "read"
path = "missing.exr"

[nodes.inv]
type = "ofx"
plugin = "org.interaxial.test.invert"
path = "plugins"
Source = "src.image"

[nodes.out]
type = "write"
image = "inv.Output_right"
path = "right.exr"
"#;
    std::fs::write(dir.path().join("mono.toml"), pipeline).unwrap();
    // The input file does not exist: the refusal comes from the check, before any frame is read.
    let output = interaxial(dir.path(), &["run", "mono.toml"]);
    assert!(!output.status.success());
    let text = String::from_utf8_lossy(&output.stderr);
    assert!(
        text.contains("node `inv`") && text.contains("`Output_right` is used but every input is mono"),
        "{text}"
    );
    assert!(!text.contains("missing.exr"), "{text}");
}

#[test]
fn ofx_list_verbose_tells_misuse_from_a_missing_optional_suite() {
    let dir = tempfile::tempdir().unwrap();
    build_plugin("garbage", "Garbage", &[], dir.path()).unwrap_or_else(|err| panic!("{err}"));
    let path = dir.path().to_str().unwrap();
    let output = interaxial(dir.path(), &["ofx", "list", "--verbose", "--path", path]);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let text = String::from_utf8_lossy(&output.stdout);
    let (misuse, allowed) = text.split_once("allowed by the API").expect("both sections");
    assert!(misuse.contains("plugin API misuse") && misuse.contains("not a property set handle"), "{text}");
    assert!(!misuse.contains("NoSuchSuite"), "{text}");
    assert!(allowed.contains("fetchSuite: no suite NoSuchSuite version 1"), "{text}");
}
