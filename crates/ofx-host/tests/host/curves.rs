//! The parametric parameter suite: a colour lookup with three curves, defaults from the
//! plugin, curves set by the program and through the node's text parameters.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use interaxial_core::Image;
use interaxial_graph::declaration::DefaultValue;
use interaxial_graph::node::{NodeContext, NodeKind};
use interaxial_graph::value::{ParamValue, Params, Value};
use interaxial_ofx_host::node::OfxNode;
use interaxial_ofx_host::{Curve, Instance, RenderRequest};

use crate::load_one;

fn ramp() -> Image {
    Image::from_fn(8, 2, 4, |c, x, y| (c + 2 * x + y) as f32 / 32.0)
}

#[test]
fn a_curve_plugin_gets_its_default_curves_and_the_ones_set() {
    let (_dir, plugin) = load_one("curves", "org.interaxial.test.curves");
    let instance = Instance::new(&plugin, None).unwrap();
    let identity = Curve::parse("0 0, 1 1").unwrap();
    assert_eq!(instance.curves("lookup"), Some(vec![identity.clone(), identity.clone(), identity]));
    let image = ramp();
    let views = [image.clone()];
    let inputs = [("Source", &views[..])];
    let out = instance.render(&RenderRequest { time: 1.0, inputs: &inputs }).unwrap();
    assert_eq!(out[0], image, "identity curves");
    instance.set_curve("lookup", 0, Curve::parse("0 1, 1 0").unwrap()).unwrap();
    let out = instance.render(&RenderRequest { time: 1.0, inputs: &inputs }).unwrap();
    for (o, i) in out[0].plane(0).data().iter().zip(image.plane(0).data()) {
        assert!((o - (1.0 - i)).abs() < 1e-6, "{o} vs 1 - {i}");
    }
    assert_eq!(out[0].plane(1), image.plane(1));
    let err = instance.set_curve("lookup", 3, Curve::default()).unwrap_err().to_string();
    assert!(err.contains("lookup") && err.contains("no curve 3"), "{err}");
}

#[test]
fn curves_are_node_parameters_written_as_text() {
    let (_dir, plugin) = load_one("curves", "org.interaxial.test.curves");
    let node = OfxNode::new(&plugin, None).unwrap();
    let mut params = Params::default();
    for param in node.declaration().params.iter() {
        if let DefaultValue::Text(text) = &param.default {
            params.insert(param.name.to_string(), ParamValue::Text(text.to_string()));
        }
    }
    assert_eq!(params.get("lookup_red"), Some(&ParamValue::Text("0 0, 1 1".into())));
    params.insert("lookup_green", ParamValue::Text("0 0.5, 1 0.5".into()));
    let image = ramp();
    let inputs = BTreeMap::from([("Source".to_owned(), Value::Image(Arc::new(image.clone())))]);
    let demanded = ["Output".to_owned()];
    let mut context = NodeContext::new("lut", None, &params, Path::new("."), &demanded, inputs);
    node.run(&mut context).unwrap_or_else(|err| panic!("{err}"));
    match context.take_outputs().first() {
        Some((_, Value::Image(out))) => {
            assert_eq!(out.plane(0), image.plane(0));
            assert!(out.plane(1).data().iter().all(|v| *v == 0.5));
        }
        other => panic!("{other:?}"),
    }
    params.insert("lookup_blue", ParamValue::Text("0 0, 1".into()));
    let problem = node.check_params(&params).unwrap_err();
    assert_eq!(problem.param.as_deref(), Some("lookup_blue"));
    assert!(
        problem.message.contains("lookup_blue") && problem.message.contains("`1`"),
        "{}",
        problem.message
    );
}
