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
