//! A node type added to the list is everywhere the built-in ones are: in the catalog, the
//! pipeline checker, the node listing and the Markdown reference.

use std::path::Path;
use std::sync::Arc;

use interaxial_core::{Image, ParamRange, Plane};

use super::{BUILTIN, IMAGE, image};
use crate::declaration::{NodeDeclaration, ParamDeclaration, PortDeclaration};
use crate::docs::{self, Style};
use crate::error::NodeError;
use crate::node::{Catalog, NodeContext, NodeKind};
use crate::pipeline::{LoadOptions, parse};
use crate::value::Value;

/// `gain`: the factor of the test node.
const GAIN: ParamRange = ParamRange::new("gain", 0.0, 4.0);

static DECLARATION: NodeDeclaration = node!(
    "gain",
    "Gain",
    "Multiplies every sample of `image` by `gain` (a node type of the tests only).",
    &[PortDeclaration::required("image", IMAGE, "the view to scale")],
    &[PortDeclaration::required("image", IMAGE, "the scaled view")],
    &[ParamDeclaration::float(GAIN, 1.0, "the factor")],
);

/// A node type that only the tests know.
#[derive(Debug)]
struct Gain;

impl NodeKind for Gain {
    fn declaration(&self) -> &NodeDeclaration {
        &DECLARATION
    }

    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        let gain = context.params.float(GAIN.name)?;
        let view = image(context, "image")?;
        let scaled = |c: usize| {
            let plane = view.plane(c);
            Plane::from_fn(plane.width(), plane.height(), |x, y| plane.get(x, y) * gain)
        };
        let planes = (0..view.channels()).map(scaled).collect();
        context.set_output("image", Value::Image(Arc::new(Image::from_planes(planes)?)));
        Ok(())
    }
}

/// The built-in list and the test node after it.
fn with_gain() -> Vec<&'static dyn NodeKind> {
    BUILTIN.iter().copied().chain([&Gain as &'static dyn NodeKind]).collect()
}

#[test]
fn an_added_node_is_in_the_catalog_after_the_built_in_ones() {
    let catalog = Catalog::of(&with_gain());
    let names: Vec<&str> = catalog.type_names().collect();
    assert_eq!(names.len(), BUILTIN.len() + 1);
    assert_eq!(names.last(), Some(&"gain"));
    assert!(Catalog::builtin().find("gain").is_none());
}

#[test]
fn an_added_node_is_listed_and_documented() {
    let kinds = with_gain();
    let declarations = || kinds.iter().map(|kind| kind.declaration());
    let text = docs::reference(declarations(), Style::Text);
    assert!(text.contains("gain — Gain\n"), "{text}");
    assert!(text.contains("    gain                 float in [0, 4], default 1\n"), "{text}");
    let markdown = docs::reference(declarations(), Style::Markdown);
    assert!(markdown.contains("### `gain` — Gain\n"), "{markdown}");
    assert!(markdown.contains("| `gain` | parameter | float in [0, 4] | 1 | the factor |"), "{markdown}");
    let builtin = docs::reference(crate::registry(), Style::Markdown);
    assert!(markdown.starts_with(&builtin) && !builtin.contains("`gain`"));
}

#[test]
fn a_pipeline_using_an_added_node_checks_and_its_parameters_are_checked() {
    let catalog = Catalog::of(&with_gain());
    let options = LoadOptions { catalog: &catalog, overrides: &[], frames: None };
    let pipeline = |gain: &str| {
        format!(
            "[nodes.scene]\ntype = \"scene\"\nwidth = 8\nheight = 4\n\n\
             [nodes.brighter]\ntype = \"gain\"\nimage = \"scene.left\"\ngain = {gain}\n"
        )
    };
    let graph = parse(&pipeline("2.0"), "gain.toml", Path::new("."), options).expect("checks");
    assert_eq!(graph.nodes[1].declaration().type_name, "gain");
    let err = parse(&pipeline("5.0"), "gain.toml", Path::new("."), options).unwrap_err().to_string();
    assert!(
        err.contains("gain.toml:9:8: node `brighter`: parameter `gain` = 5 is out of range [0, 4]"),
        "{err}"
    );
    let builtin = LoadOptions { catalog: &Catalog::builtin(), ..options };
    let err = parse(&pipeline("2.0"), "gain.toml", Path::new("."), builtin).unwrap_err().to_string();
    assert!(err.contains("unknown node type `gain`"), "{err}");
}
