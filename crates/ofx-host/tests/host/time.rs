//! Time: a plugin reading the previous frame through temporal clip access, with an animated
//! parameter.

use std::sync::Arc;

use interaxial_core::Image;
use interaxial_ofx_host::time::{FrameCache, Interpolation, Keyframes};
use interaxial_ofx_host::{Instance, RenderRequest};

use crate::load_one;

fn frame(value: f32) -> Image {
    Image::from_fn(4, 3, 4, |c, x, y| value + (c + x + 4 * y) as f32 / 64.0)
}

#[test]
fn a_temporal_plugin_reads_the_previous_frame_at_its_animated_gain() {
    let (_dir, plugin) = load_one("previous", "org.interaxial.test.previous");
    let instance = Instance::new(&plugin, None).unwrap();
    let cache = Arc::new(FrameCache::new(8));
    cache.insert("Source", 4, Arc::from(vec![frame(0.25)]));
    let current = [frame(0.5)];
    let request = RenderRequest { time: 5.0, inputs: &[("Source", &current[..])] };
    let keys = Keyframes::new(vec![(4.0, vec![0.5]), (6.0, vec![1.5])], Interpolation::Linear).unwrap();
    instance.set_param_keys("gain", keys).unwrap();
    let out = instance.render_with(&request, 1, Some(cache.clone())).unwrap_or_else(|e| panic!("{e}"));
    // gain(5) = 1 between the keys 0.5 and 1.5: the output is frame 4 itself.
    assert_eq!(out[0], frame(0.25));

    // A frame the source does not have is an error naming it.
    let request = RenderRequest { time: 7.0, inputs: &[("Source", &current[..])] };
    let err = instance.render_with(&request, 1, Some(cache)).unwrap_err().to_string();
    assert!(
        err.contains("frame 6 of clip Source is not available") && err.contains("frames kept: 4"),
        "{err}"
    );
    // Without a source only the current frame exists.
    assert!(instance.render(&request).is_err());

    // Keys outside the declared range are refused, naming the key.
    let keys = Keyframes::new(vec![(1.0, vec![0.5]), (2.0, vec![9.0])], Interpolation::Linear).unwrap();
    let err = instance.set_param_keys("gain", keys).unwrap_err().to_string();
    assert!(err.contains("gain") && err.contains("key at 2"), "{err}");
}

/// The moving scene's left view, fed to the t − 1 plugin in a graph run.
const PREVIOUS_IN_A_GRAPH: &str = r#"frames = "5-9"

[nodes.scene]
type = "scene"
width = 24
height = 16
motion = "moving"

[nodes.previous]
type = "ofx"
plugin = "org.interaxial.test.previous"
Source = "scene.left"
"#;

/// `previous.Output` of a run over `frame` alone (two workers), the graph's shot being 5-9.
fn previous_output(dir: &std::path::Path, frame: i64) -> Image {
    use interaxial_graph::frames::FrameRange;
    use interaxial_graph::pipeline::{self, Graph, LoadOptions};
    use interaxial_graph::run::{self, RunOptions, Silent};
    use interaxial_graph::value::Value;
    use interaxial_graph::{Catalog, plan};
    use interaxial_ofx_host::node::OfxFamily;

    let mut catalog = Catalog::builtin();
    catalog.add_family(Arc::new(OfxFamily::new(vec![dir.to_path_buf()])));
    let options = LoadOptions { catalog: &catalog, overrides: &[], frames: None };
    let graph =
        pipeline::parse(PREVIOUS_IN_A_GRAPH, "previous.toml", dir, options).unwrap_or_else(|e| panic!("{e}"));
    let one = Graph { frames: Some(FrameRange::single(frame)), ..graph };
    let plan = plan::plan(&one, &["previous.Output".to_owned()], false).unwrap();
    let outcome =
        run::run(&one, &plan, &RunOptions { threads: Some(2), keep_going: false }, &Silent).unwrap();
    assert!(outcome.ok(), "frame {frame}: {:?}", outcome.first_error);
    match &outcome.outputs["previous.Output"] {
        Value::Image(image) => Image::clone(image),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_temporal_plugin_in_a_run_reads_a_frame_never_rendered_before() {
    use interaxial_core::scene::SyntheticScene;
    use interaxial_core::scene::sequence::SceneSequence;

    let (dir, scan) = crate::scan_built(&[("previous", "previous", &[])]);
    assert!(scan.problems.is_empty(), "{:?}", scan.problems);
    let sequence = SceneSequence::from_still(SyntheticScene::new(24, 16).unwrap());
    // Frame 8 alone: frame 7 never ran, and is computed for the plugin; frame 5 is the shot's
    // head, whose previous frame is held.
    for (frame, previous) in [(8, 7), (5, 5)] {
        let output = previous_output(dir.path(), frame);
        let expected = sequence.frame(previous).unwrap().left();
        assert_ne!(expected, sequence.frame(frame + 1).unwrap().left());
        for channel in 0..3 {
            assert_eq!(output.plane(channel), expected.plane(channel), "frame {frame}, channel {channel}");
        }
    }
}
