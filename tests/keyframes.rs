//! Animated parameters in a pipeline file: a built-in node's keyframed parameter takes its
//! value at each frame, exactly as a run with that value written as a number; a plugin's, read
//! through the parameter suite, too.

use std::path::Path;

use interaxial_core::Image;
use interaxial_graph::node::Catalog;
use interaxial_graph::pipeline::{self, LoadOptions, Override};
use interaxial_graph::plan;
use interaxial_graph::run::{self, RunOptions, Silent};
use interaxial_io::read_image;

/// A synthetic scene's new view at `alpha` (a value or a keyframe table), one file per frame.
fn pipeline(alpha: &str) -> String {
    format!(
        r#"
[nodes.scene]
type = "scene"
width = 64
height = 32

[nodes.maps]
type = "backward_maps"
disparity_left = "scene.disparity_left"
disparity_right = "scene.disparity_right"
alpha = {alpha}

[nodes.synth]
type = "synthesize"
left = "scene.left"
right = "scene.right"
maps = "maps.maps"

[nodes.out]
type = "write"
image = "synth.image"
path = "view.%04d.exr"
"#
    )
}

/// Runs `text` in `dir` over `frames`, with `overrides`; the view written at each frame.
fn run_in(dir: &Path, text: &str, frames: &str, overrides: &[Override]) -> Vec<Image> {
    let catalog = Catalog::builtin();
    let options = LoadOptions { catalog: &catalog, overrides, frames: Some(frames) };
    let graph = pipeline::parse(text, "keys.toml", dir, options).unwrap_or_else(|err| panic!("{err}"));
    let plan = plan::plan(&graph, &[], false).unwrap();
    run::run(&graph, &plan, &RunOptions { threads: Some(1), keep_going: false }, &Silent).unwrap();
    let range = graph.frames.expect("frames");
    range
        .frames()
        .iter()
        .map(|frame| read_image(&dir.join(format!("view.{frame:04}.exr"))).unwrap())
        .collect()
}

#[test]
fn an_animated_alpha_gives_each_frame_the_view_at_its_value() {
    let dir = tempfile::tempdir().unwrap();
    let animated = run_in(dir.path(), &pipeline("{ 1 = 0.2, 3 = 0.8 }"), "1-3", &[]);
    assert_eq!(animated.len(), 3);
    assert!(animated[0] != animated[1] && animated[1] != animated[2], "each frame has its own view");
    for (frame, alpha) in [(1, "0.2"), (2, "0.5"), (3, "0.8")] {
        // `--set` replaces the keys with one number.
        let set = [Override { node: "maps".into(), param: "alpha".into(), value: alpha.into() }];
        let scalar = run_in(dir.path(), &pipeline("0.0"), &frame.to_string(), &set);
        assert!(animated[frame - 1] == scalar[0], "frame {frame}: not the view at alpha {alpha}");
    }
}

/// The test plugin `params` on a 40×2 input over frames 1-3, its `gain` set to `gain`: the
/// file `params.toml` in `dir`.
fn plugin_pipeline(dir: &Path, gain: &str) -> std::process::Output {
    let text = format!(
        r#"
frames = "1-3"

[nodes.scene]
type = "scene"
width = 40
height = 2

[nodes.fx]
type = "ofx"
plugin = "org.interaxial.test.params"
path = "plugins"
Source = "scene.left"
gain = {gain}

[nodes.out]
type = "write"
image = "fx.Output"
path = "values.%04d.exr"
"#
    );
    std::fs::write(dir.join("params.toml"), text).unwrap();
    std::process::Command::new(env!("CARGO_BIN_EXE_interaxial"))
        .args(["run", "params.toml"])
        .current_dir(dir)
        .env_remove("OFX_PLUGIN_PATH")
        .output()
        .expect("runs interaxial")
}

#[test]
fn a_plugin_reads_keyframes_from_a_pipeline_file_at_each_frame() {
    let dir = tempfile::tempdir().unwrap();
    let plugins = dir.path().join("plugins");
    interaxial_ofx_host::testing::build_plugin("params", "params", &[], &plugins)
        .unwrap_or_else(|err| panic!("{err}"));
    let output = plugin_pipeline(dir.path(), "{ 1 = 0.5, 3 = 1.5 }");
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let gains: Vec<f32> = (1..=3)
        .map(|frame| {
            let image = read_image(&dir.path().join(format!("values.{frame:04}.exr"))).unwrap();
            // The plugin writes its values on the bottom row, gain second.
            image.plane(0).row(1)[1]
        })
        .collect();
    assert_eq!(gains, [0.5, 1.0, 1.5]);

    // Keys are checked against the plugin's declared range before any frame runs.
    let output = plugin_pipeline(dir.path(), "{ 1 = 0.5, 3 = 2.5 }");
    assert!(!output.status.success());
    let text = String::from_utf8_lossy(&output.stderr);
    assert!(
        text.contains("params.toml:14:23: node `fx`: parameter `gain` = 2.5 is out of range [0, 2] (key 3)"),
        "{text}"
    );
}
