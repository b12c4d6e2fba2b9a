//! The built-in node types, derived from the one list of them ([`crate::nodes::BUILTIN`]):
//! their declarations in docs order, a look-up by type name, and the built-in [`Catalog`].

use crate::declaration::NodeDeclaration;
use crate::node::Catalog;
use crate::nodes::BUILTIN;

/// `write.template` (kept here for the commands that name it).
pub use crate::nodes::write::TEMPLATE as WRITE_TEMPLATE;

/// The declaration of every built-in node type, in the order the docs list them.
pub fn registry() -> impl ExactSizeIterator<Item = &'static NodeDeclaration> {
    BUILTIN.iter().map(|kind| kind.declaration())
}

/// The built-in node type called `type_name`.
pub fn find(type_name: &str) -> Option<&'static NodeDeclaration> {
    registry().find(|declaration| declaration.type_name == type_name)
}

impl Catalog {
    /// The built-in node types of [`BUILTIN`].
    pub fn builtin() -> Self {
        Self::of(BUILTIN)
    }
}

#[cfg(test)]
mod tests {
    use interaxial_core::backward_map::BackwardMapParams;
    use interaxial_core::diffusion::DiffusionParams;

    use super::*;
    use crate::declaration::DefaultValue;

    #[test]
    fn type_names_are_unique_and_findable() {
        for declaration in registry() {
            let found = find(&declaration.type_name).unwrap();
            assert!(std::ptr::eq(found, declaration), "{} listed twice", declaration.type_name);
        }
        assert!(find("no_such_node").is_none());
        assert_eq!(Catalog::builtin().kinds().len(), registry().len());
    }

    #[test]
    fn every_default_lies_in_its_range() {
        for declaration in registry() {
            for param in declaration.params.iter() {
                if let (Some(range), DefaultValue::Number(value)) = (param.range, &param.default) {
                    assert!(range.contains(*value), "{}.{}", declaration.type_name, param.name);
                }
            }
        }
    }

    #[test]
    fn defaults_are_the_core_defaults() {
        let alpha = find("backward_maps").unwrap().param("alpha").unwrap();
        assert_eq!(alpha.default, DefaultValue::Number(BackwardMapParams::default().alpha as f64));
        let iterations = find("diffuse").unwrap().param("iterations").unwrap();
        assert_eq!(iterations.default, DefaultValue::Number(DiffusionParams::default().iterations as f64));
    }
}
