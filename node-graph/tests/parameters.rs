//! The pipeline checker on parameter values: every numeric parameter of every built-in node
//! accepts both ends of its declared range (after the `f32` rounding of the core parameters)
//! and refuses the nearest values outside, and type mismatches read as English.

use std::path::Path;

use interaxial_graph::declaration::{DefaultValue, ParamDeclaration, ParamType, ValueRange};
use interaxial_graph::error::{ErrorKind, GraphError};
use interaxial_graph::node::Catalog;
use interaxial_graph::pipeline::{LoadOptions, Override, parse};
use interaxial_graph::registry;

/// A pipeline of one node `n` of type `type_name`, its required parameters set.
fn one_node(type_name: &str) -> String {
    let required =
        registry::find(type_name).unwrap().params.iter().filter(|p| p.default == DefaultValue::Required);
    let settings: String = required.map(|param| format!("{} = \"x.exr\"\n", param.name)).collect();
    format!("[nodes.n]\ntype = \"{type_name}\"\n{settings}")
}

/// The problems with parameter `param` when `--set n.param=value` is given.
fn value_problems(type_name: &str, param: &str, value: String) -> Vec<String> {
    let catalog = Catalog::builtin();
    let overrides = [Override { node: "n".into(), param: param.into(), value }];
    let options = LoadOptions { catalog: &catalog, overrides: &overrides, frames: None };
    let Err(GraphError { diagnostics, .. }) = parse(&one_node(type_name), "t.toml", Path::new("."), options)
    else {
        return Vec::new();
    };
    diagnostics
        .into_iter()
        .filter(|d| matches!(d.kind, ErrorKind::OutOfRange | ErrorKind::BadParameter))
        .map(|d| d.message)
        .collect()
}

/// The ends of `range` as written, and the nearest values outside it in the parameter's
/// precision (whole numbers for an int, the core's `f32` for a float).
fn ends_and_outside(param: &ParamDeclaration, range: ValueRange) -> ([String; 2], [String; 2]) {
    if matches!(param.param_type, ParamType::Int | ParamType::IntOrAuto) {
        let (min, max) = (range.min as i64, range.max as i64);
        return ([min, max].map(|v| v.to_string()), [min - 1, max + 1].map(|v| v.to_string()));
    }
    let below = f64::from((range.min as f32).next_down());
    let above = f64::from((range.max as f32).next_up());
    ([range.min, range.max].map(|v| format!("{v:e}")), [below, above].map(|v| format!("{v:e}")))
}

#[test]
fn both_ends_of_every_declared_range_are_valid_and_the_values_just_outside_are_not() {
    let mut checked = 0;
    for declaration in registry::registry() {
        for param in declaration.params.iter() {
            let Some(range) = param.range else { continue };
            let (ends, outside) = ends_and_outside(param, range);
            for value in ends {
                let problems = value_problems(&declaration.type_name, &param.name, value.clone());
                assert!(
                    problems.is_empty(),
                    "{}.{} = {value}: {problems:?}",
                    declaration.type_name,
                    param.name
                );
            }
            for value in outside {
                let problems = value_problems(&declaration.type_name, &param.name, value.clone());
                assert!(
                    problems.iter().any(|problem| problem.contains(param.name.as_ref())),
                    "{}.{} = {value} is accepted",
                    declaration.type_name,
                    param.name
                );
            }
            checked += 1;
        }
    }
    assert!(checked >= 13, "only {checked} numeric parameters");
}

#[test]
fn the_ends_a_new_user_hit_are_accepted() {
    assert_eq!(value_problems("diffuse", "tolerance", "1e-12".into()), Vec::<String>::new());
    assert_eq!(value_problems("diffuse", "tolerance", "0.1".into()), Vec::<String>::new());
    assert_eq!(value_problems("backward_maps", "expansion_threshold", "1.01".into()), Vec::<String>::new());
}

#[test]
fn a_value_of_the_wrong_type_is_named_with_its_article() {
    let catalog = Catalog::builtin();
    let options = LoadOptions { catalog: &catalog, overrides: &[], frames: None };
    let check = |text: &str| parse(text, "t.toml", Path::new("."), options).unwrap_err().to_string();
    let err = check("[nodes.n]\ntype = \"read\"\npath = 3\n");
    assert!(err.contains("t.toml:3:8: node `n`: parameter `path` must be a string, not an integer"), "{err}");
    let err = check("[nodes.n]\ntype = \"read\"\npath = [\"a.exr\"]\n");
    assert!(err.contains("parameter `path` must be a string, not an array"), "{err}");
    let err = check("[nodes.n]\ntype = \"scene\"\nwidth = \"wide\"\n");
    assert!(err.contains("parameter `width` must be a whole number, not a string"), "{err}");
}
