//! Animated parameters in pipeline files: an inline table of frame = value keys on a float
//! parameter, checked at its line and column, evaluated per frame.

use std::path::Path;

use interaxial_graph::node::Catalog;
use interaxial_graph::pipeline::{Graph, LoadOptions, parse};
use interaxial_graph::value::{Interpolation, ParamValue};

/// A `backward_maps` node `maps` whose line 3 is `line`.
fn pipeline(line: &str) -> String {
    format!("[nodes.maps]\ntype = \"backward_maps\"\n{line}\n")
}

fn check(line: &str) -> Result<Graph, String> {
    check_text(&pipeline(line))
}

fn check_text(text: &str) -> Result<Graph, String> {
    let catalog = Catalog::builtin();
    let options = LoadOptions { catalog: &catalog, overrides: &[], frames: None };
    parse(text, "t.toml", Path::new("."), options).map_err(|err| err.to_string())
}

/// A checked `scene` node whose line 3 is `line`.
fn scene(line: &str) -> Graph {
    check_text(&format!("[nodes.scene]\ntype = \"scene\"\n{line}\n")).unwrap_or_else(|err| panic!("{err}"))
}

#[test]
fn a_table_of_frames_is_an_animated_number() {
    let graph = scene("alpha = { 1010 = 0.5, 1001 = 0.2 }");
    let params = &graph.nodes[0].params;
    let keys = params.keys("alpha").expect("animated");
    assert_eq!(keys.keys(), [(1001, 0.2), (1010, 0.5)]);
    assert_eq!(keys.interpolation(), Interpolation::Linear);
    assert!(params.is_animated());
    let at = |frame| params.at_frame(Some(frame)).number("alpha").unwrap();
    assert_eq!([at(1000), at(1001), at(1004), at(1010), at(1100)], [0.2, 0.2, 0.3, 0.5, 0.5]);
    // A graph without frames runs at frame 0: before the first key.
    assert_eq!(params.at_frame(None).get("alpha"), Some(&ParamValue::Number(0.2)));
    assert_eq!(params.get("alpha").unwrap().to_string(), "{ 1001 = 0.2, 1010 = 0.5 }", "shown as written");

    let graph = scene("alpha = { 1 = 0, 5 = 1, interpolation = \"constant\" }");
    let params = &graph.nodes[0].params;
    assert_eq!(params.keys("alpha").unwrap().interpolation(), Interpolation::Constant);
    assert_eq!(params.at_frame(Some(4)).number("alpha").unwrap(), 0.0);
    assert_eq!(params.at_frame(Some(5)).number("alpha").unwrap(), 1.0);
    assert_eq!(params.get("alpha").unwrap().to_string(), "{ 1 = 0, 5 = 1, interpolation = \"constant\" }");
}

#[test]
fn bad_keyframes_are_located_errors_naming_node_and_parameter() {
    let cases = [
        (
            "alpha = { 1001 = 0.2, frame = 0.5 }",
            "3:23: node `maps`: parameter `alpha`: key `frame` is not a frame number",
        ),
        (
            "alpha = { 1001 = \"half\" }",
            "3:18: node `maps`: parameter `alpha` must be a number, not a string (key 1001)",
        ),
        (
            "alpha = { 1001 = 0.2, 1010 = 2.5 }",
            "3:30: node `maps`: parameter `alpha` = 2.5 is out of range [-1, 2] (key 1010)",
        ),
        (
            "alpha = { 99999999999999999999 = 0.2 }",
            "3:11: node `maps`: parameter `alpha`: key frame 99999999999999999999 is too large",
        ),
        (
            "alpha = { 1 = 0.2, interpolation = \"cubic\" }",
            "3:36: node `maps`: parameter `alpha`: interpolation \"cubic\" is not one of",
        ),
        ("alpha = {}", "3:9: node `maps`: parameter `alpha`: no keyframes"),
    ];
    for (line, expected) in cases {
        let err = check(line).unwrap_err();
        assert!(err.contains(&format!("t.toml:{expected}")), "{line}: {err}");
    }
    // Every problem at once.
    let err = check("alpha = { a = 0.2, 1010 = 9 }").unwrap_err();
    assert!(err.contains("key `a`") && err.contains("= 9 is out of range"), "{err}");
}

#[test]
fn only_float_parameters_take_keyframes() {
    let err = check("mode = { 1 = 0.5 }").unwrap_err();
    assert!(err.contains("t.toml:3:8: node `maps`: parameter `mode` must be one of"), "{err}");
    assert!(err.contains("not a table"), "{err}");
    let err = check_text("[nodes.scene]\ntype = \"scene\"\nwidth = { 1 = 64, 2 = 128 }\n").unwrap_err();
    assert!(
        err.contains("t.toml:3:9: node `scene`: parameter `width` must be a whole number, not a table"),
        "{err}"
    );
}

#[test]
fn keys_given_in_code_are_checked_key_by_key() {
    use interaxial_graph::check::check_param_value;
    use interaxial_graph::registry;
    use interaxial_graph::value::Keys;
    let scene = registry::find("scene").unwrap();
    let param = |name: &str| scene.params.iter().find(|p| p.name == name).unwrap();
    let keys = |values: Vec<(i64, f64)>| ParamValue::Keyed(Keys::new(values, Interpolation::Linear).unwrap());
    assert_eq!(check_param_value(param("alpha"), &keys(vec![(1, 0.0), (2, 3.0)])), Ok(()));
    let err = check_param_value(param("alpha"), &keys(vec![(1, 0.0), (2, 9.0)])).unwrap_err();
    assert_eq!(err, "parameter `alpha` = 9 is out of range [-2, 3] (key 2)");
    let err = check_param_value(param("width"), &keys(vec![(1, 64.0)])).unwrap_err();
    assert!(err.contains("`width` cannot animate"), "{err}");
    assert_eq!(
        Keys::new(vec![(1, 0.0), (1, 1.0)], Interpolation::Linear).unwrap_err(),
        "two keys at frame 1"
    );
}
