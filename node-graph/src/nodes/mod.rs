//! The built-in node types: each wraps one `interaxial-core` function (or the `interaxial-io`
//! readers and writers); no algorithm lives here.

use std::sync::Arc;

use crate::node::NodeKind;

pub mod compare;
pub mod files;
pub mod preview;
pub mod scene;
pub mod stages;

/// One instance of every built-in node type, in registry order.
pub fn builtin_kinds() -> Vec<Arc<dyn NodeKind>> {
    vec![
        Arc::new(files::Read),
        Arc::new(scene::Scene),
        Arc::new(files::Write),
        Arc::new(stages::Match),
        Arc::new(stages::BackwardMapsNode),
        Arc::new(stages::Synthesize),
        Arc::new(stages::Confidence),
        Arc::new(stages::Diffuse),
        Arc::new(compare::Compare),
        Arc::new(preview::SideBySide),
    ]
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_registered_declaration_has_an_implementation() {
        let kinds = super::builtin_kinds();
        let names: Vec<_> = kinds.iter().map(|kind| kind.declaration().type_name.clone()).collect();
        let declared: Vec<_> = crate::registry().iter().map(|d| d.type_name.clone()).collect();
        assert_eq!(names, declared);
    }
}
