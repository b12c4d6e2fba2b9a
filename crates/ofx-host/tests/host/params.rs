//! Every parameter type through the variadic suite entries (the C shim).

use interaxial_core::Image;
use interaxial_ofx_host::{Instance, ParamValue, RenderRequest, ValueShape};

use crate::load_one;

fn rendered_values(instance: &Instance) -> Vec<f32> {
    let image = Image::zeros(40, 2, 4);
    let views = [image];
    let inputs = [("Source", &views[..])];
    let out =
        instance.render(&RenderRequest { time: 3.0, inputs: &inputs }).unwrap_or_else(|err| panic!("{err}"));
    // The plugin writes the bottom row (OFX y = 0), which is the last row top-down.
    out[0].plane(0).row(1).to_vec()
}

#[test]
fn defaults_reach_the_plugin_through_every_value_kind() {
    let (_dir, plugin) = load_one("params", "org.interaxial.test.params");
    let instance = Instance::new(&plugin, None).unwrap();
    let values = rendered_values(&instance);
    #[rustfmt::skip]
    let expected = [
        3.0, 0.5, 1.0, 2.0,            // count, gain, flip, mode
        1.5, -2.5, 4.0, 5.0,           // offset, size
        0.125, 0.25, 0.375, 7.0, 8.0, 9.0,
        0.25, 0.5, 0.75,               // tint
        0.1, 0.2, 0.3, 0.4,            // colour
        5.0, f32::from(b'h'),          // label "hello"
        0.0, 1.0,                      // derivative of gain, integral over [0, 2]
        0.0,                           // a group has no value
    ];
    assert_eq!(&values[..expected.len()], expected.as_slice());
    let messages = instance.messages();
    assert!(messages.iter().any(|(_, text)| text == "rendered 26 values, label=hello"), "{messages:?}");
}

#[test]
fn set_values_reach_the_plugin_and_the_plugin_can_set_values() {
    let (_dir, plugin) = load_one("params", "org.interaxial.test.params");
    let instance = Instance::new(&plugin, None).unwrap();
    instance.set_param("label", ParamValue::String(c"xyz".to_owned())).unwrap();
    instance.set_param("colour", ParamValue::Double(vec![1.0, 0.0, 0.5, 0.25])).unwrap();
    instance.set_param("ijk", ParamValue::Int(vec![-1, 0, 1])).unwrap();
    // The plugin answers a change of gain by setting count through paramSetValue.
    instance.set_param("gain", ParamValue::Double(vec![1.5])).unwrap();
    assert_eq!(instance.param("count"), Some(ParamValue::Int(vec![6])));
    let values = rendered_values(&instance);
    assert_eq!(values[0], 6.0);
    assert_eq!(values[1], 1.5);
    assert_eq!(&values[11..14], &[-1.0, 0.0, 1.0]);
    assert_eq!(&values[17..21], &[1.0, 0.0, 0.5, 0.25]);
    assert_eq!(values[21], 3.0);
    assert_eq!(values[22], f32::from(b'x'));
    assert_eq!(values[24], 3.0, "integral of 1.5 over two frames");
}

#[test]
fn values_are_checked_against_shape_and_declared_range() {
    let (_dir, plugin) = load_one("params", "org.interaxial.test.params");
    let instance = Instance::new(&plugin, None).unwrap();
    let err = |name: &str, value: ParamValue| instance.set_param(name, value).unwrap_err().to_string();
    assert!(err("gain", ParamValue::Double(vec![2.5])).contains("outside the declared range [0, 2]"));
    assert!(err("gain", ParamValue::Double(vec![f64::NAN])).contains("not a finite number"));
    assert!(err("count", ParamValue::Double(vec![1.0])).contains("expects one integer"));
    assert!(err("mode", ParamValue::Int(vec![3])).contains("choice index 3 outside 0..3"));
    assert!(err("flip", ParamValue::Int(vec![2])).contains("not a boolean"));
    assert!(err("offset", ParamValue::Double(vec![1.0])).contains("expects 2 numbers"));
    assert!(err("reset", ParamValue::Int(vec![1])).contains("has no value"));
    assert!(err("nope", ParamValue::Int(vec![1])).contains("no such parameter"));
}

#[test]
fn describe_records_every_parameter_with_default_and_range() {
    let (_dir, plugin) = load_one("params", "org.interaxial.test.params");
    let context = plugin.info.context(None).unwrap();
    let names: Vec<&str> = context.params.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "count", "gain", "flip", "mode", "offset", "size", "xyz", "ijk", "tint", "colour", "label",
            "advanced", "reset"
        ]
    );
    let gain = &context.params[1];
    assert_eq!(gain.short_type(), "Double");
    assert_eq!(gain.default, ParamValue::Double(vec![0.5]));
    assert_eq!((gain.min.as_slice(), gain.max.as_slice()), (&[0.0][..], &[2.0][..]));
    assert_eq!(gain.hint, "Multiplies everything");
    let mode = &context.params[3];
    assert_eq!(mode.choices, ["first", "second", "third"]);
    assert_eq!(context.params[9].shape, ValueShape::Double(4));
    assert!(!context.params[11].has_value());
}
