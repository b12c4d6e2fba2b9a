//! Animated parameters through a graph node: keyframes given to an `ofx` node reach the
//! plugin, which reads them at any time (value, derivative and integral at time).

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use interaxial_core::Image;
use interaxial_graph::declaration::DefaultValue;
use interaxial_graph::node::{NodeContext, NodeKind};
use interaxial_graph::value::{Interpolation, Keys, ParamValue, Params, Value};
use interaxial_ofx_host::node::OfxNode;

use crate::load_one;

/// The node's defaults, with `keyed` animated.
fn params_with(node: &OfxNode, keyed: &[(&str, Keys)]) -> Params {
    let mut params = Params::default();
    for param in node.declaration().params.iter() {
        let value = match &param.default {
            DefaultValue::Number(value) => ParamValue::Number(*value),
            DefaultValue::Bool(value) => ParamValue::Bool(*value),
            DefaultValue::Text(value) => ParamValue::Text(value.to_string()),
            DefaultValue::Required => continue,
        };
        params.insert(param.name.to_string(), value);
    }
    for (name, keys) in keyed {
        params.insert(*name, ParamValue::Keyed(keys.clone()));
    }
    params
}

/// The values the params plugin writes on its bottom row at `frame`.
fn rendered_at(node: &OfxNode, params: &Params, frame: i64) -> Vec<f32> {
    let image = Value::Image(Arc::new(Image::zeros(40, 2, 4)));
    let inputs = BTreeMap::from([("Source".to_owned(), image)]);
    let demanded = [node.declaration().outputs[0].name.to_string()];
    let mut context = NodeContext::new("params", Some(frame), params, Path::new("."), &demanded, inputs);
    node.run(&mut context).unwrap_or_else(|err| panic!("frame {frame}: {err}"));
    let (_, output) = context.take_outputs().into_iter().next().expect("an output");
    let Value::Image(image) = output else { panic!("not an image") };
    image.plane(0).row(1).to_vec()
}

#[test]
fn keyframes_reach_the_plugin_through_its_value_at_time_calls() {
    let (_dir, plugin) = load_one("params", "org.interaxial.test.params");
    let node = OfxNode::new(&plugin, None).unwrap();
    assert!(node.takes_keys());
    let gain = Keys::new(vec![(3, 1.5), (1, 0.5)], Interpolation::Linear).unwrap();
    let offset_y = Keys::new(vec![(1, -2.5), (3, 1.5)], Interpolation::Linear).unwrap();
    let params = params_with(&node, &[("gain", gain), ("offset_y", offset_y)]);
    let (gains, offsets): (Vec<f32>, Vec<[f32; 2]>) = (1..=3)
        .map(|frame| {
            let values = rendered_at(&node, &params, frame);
            (values[1], [values[4], values[5]])
        })
        .unzip();
    assert_eq!(gains, [0.5, 1.0, 1.5]);
    // offset_x is not animated: it holds its default beside the animated offset_y.
    assert_eq!(offsets, [[1.5, -2.5], [1.5, -0.5], [1.5, 1.5]]);
    let values = rendered_at(&node, &params, 2);
    assert!((values[23] - 0.5).abs() < 1e-3, "derivative of gain at 2: {}", values[23]);
    assert_eq!(values[24], 1.25, "integral of gain over [0, 2]: 0.5 + 0.75");
}

#[test]
fn constant_keyframes_hold_until_the_next_key() {
    let (_dir, plugin) = load_one("params", "org.interaxial.test.params");
    let node = OfxNode::new(&plugin, None).unwrap();
    let gain = Keys::new(vec![(1, 0.5), (3, 1.5)], Interpolation::Constant).unwrap();
    let params = params_with(&node, &[("gain", gain)]);
    let gains: Vec<f32> = (1..=4).map(|frame| rendered_at(&node, &params, frame)[1]).collect();
    assert_eq!(gains, [0.5, 0.5, 1.5, 1.5]);
}
