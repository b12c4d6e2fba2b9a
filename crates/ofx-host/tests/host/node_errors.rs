//! A plugin's failure, seen through its graph node: the node's error reads as the host's and
//! keeps the host's error as its source.

use std::collections::BTreeMap;
use std::error::Error as _;
use std::path::Path;
use std::sync::Arc;

use interaxial_core::Image;
use interaxial_graph::declaration::DefaultValue;
use interaxial_graph::node::{NodeContext, NodeKind};
use interaxial_graph::value::{ParamValue, Params, Value};
use interaxial_ofx_host::HostError;
use interaxial_ofx_host::node::OfxNode;

use super::load_one;

#[test]
fn a_failing_render_is_the_source_of_the_node_error() {
    // The views plugin fails its render when asked for the right view of a mono input.
    let (_dir, plugin) = load_one("views", "org.interaxial.test.views");
    let node = OfxNode::new(&plugin, None).unwrap();
    let mut params = Params::default();
    for param in node.declaration().params.iter() {
        if let DefaultValue::Text(text) = &param.default {
            params.insert(param.name.to_string(), ParamValue::Text(text.to_string()));
        }
    }
    params.insert("view", ParamValue::Text("Right".into()));
    let image = Value::Image(Arc::new(Image::zeros(4, 2, 4)));
    let inputs = BTreeMap::from([("Source".to_owned(), image)]);
    let demanded = [node.declaration().outputs[0].name.to_string()];
    let mut context = NodeContext::new("views", None, &params, Path::new("."), &demanded, inputs);
    let err = node.run(&mut context).unwrap_err();
    let source =
        err.source().and_then(|source| source.downcast_ref::<HostError>()).expect("the host's error");
    assert!(matches!(source, HostError::Action { .. }), "{source:?}");
    assert_eq!(err.to_string(), source.to_string());
    assert!(err.to_string().contains("OfxImageEffectActionRender returned kOfxStatFailed"), "{err}");
}

#[test]
fn a_right_view_output_of_mono_inputs_is_refused_before_any_frame_runs() {
    let (_dir, plugin) = load_one("invert", "org.interaxial.test.invert");
    let node = OfxNode::new(&plugin, None).unwrap();
    let ports: Vec<&str> = node.declaration().inputs.iter().map(|p| p.name.as_ref()).collect();
    assert_eq!(
        ports,
        ["Source", "Source_right"],
        "a plugin that is not view-aware still takes a stereo input"
    );
    let err = node.check_outputs(&["Source"], &["Output", "Output_right"]).unwrap_err();
    assert!(err.contains("`Output_right`") && err.contains("`Source_right`"), "{err}");
    assert_eq!(node.check_outputs(&["Source", "Source_right"], &["Output_right"]), Ok(()));
    assert_eq!(node.check_outputs(&["Source"], &["Output"]), Ok(()));
}

#[test]
fn a_view_aware_joiner_node_makes_a_right_view_of_mono_inputs() {
    let (_dir, plugin) = load_one("joiner", "org.interaxial.test.joiner");
    let node = OfxNode::new(&plugin, None).unwrap();
    assert_eq!(node.check_outputs(&["Left", "Right"], &["Output_right"]), Ok(()));
    let params = Params::default();
    let left = Image::from_fn(3, 2, 4, |c, x, y| (c + x + y) as f32 / 8.0);
    let right = Image::from_fn(3, 2, 4, |c, x, y| 0.5 + (c * x + y) as f32 / 16.0);
    let inputs = BTreeMap::from([
        ("Left".to_owned(), Value::Image(Arc::new(left.clone()))),
        ("Right".to_owned(), Value::Image(Arc::new(right.clone()))),
    ]);
    let demanded = ["Output".to_owned(), "Output_right".to_owned()];
    let mut context = NodeContext::new("join", Some(1), &params, Path::new("."), &demanded, inputs);
    node.run(&mut context).unwrap_or_else(|err| panic!("{err}"));
    let outputs = context.take_outputs();
    let image = |port: &str| match outputs.iter().find(|(name, _)| name == port) {
        Some((_, Value::Image(image))) => Image::clone(image),
        other => panic!("{port}: {other:?}"),
    };
    assert_eq!((image("Output"), image("Output_right")), (left, right));
}

#[test]
fn a_temporal_plugin_node_reads_the_frame_it_ran_before() {
    let (_dir, plugin) = load_one("previous", "org.interaxial.test.previous");
    let node = OfxNode::new(&plugin, None).unwrap();
    let mut params = Params::default();
    params.insert("gain", ParamValue::Number(1.0));
    let frame = |value: f32| Image::from_fn(3, 2, 4, move |c, x, y| value + (c + x + y) as f32 / 16.0);
    let demanded = ["Output".to_owned()];
    let run = |number: i64| {
        let inputs =
            BTreeMap::from([("Source".to_owned(), Value::Image(Arc::new(frame(number as f32 / 8.0))))]);
        let mut context =
            NodeContext::new("previous", Some(number), &params, Path::new("."), &demanded, inputs);
        node.run(&mut context).map(|()| context.take_outputs())
    };
    // Frame 0 lies before the clip's first frame: the host serves frame 1, as a hold does.
    for (number, previous) in [(1, 1.0), (2, 1.0), (3, 2.0)] {
        let outputs = run(number).unwrap_or_else(|err| panic!("{err}"));
        match outputs.first() {
            Some((port, Value::Image(image))) if port == "Output" => {
                assert_eq!(**image, frame(previous / 8.0), "frame {number}")
            }
            other => panic!("{other:?}"),
        }
    }
    // A frame inside the range that the node never ran is an error with the advice to run in order.
    let err = run(6).unwrap_err().to_string();
    assert!(err.contains("frame 5 of clip Source is not available") && err.contains("threads = 1"), "{err}");
}
