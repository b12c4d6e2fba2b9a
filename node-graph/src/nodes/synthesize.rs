//! `synthesize`: stage 2, the new view sampled from both originals.

use std::sync::Arc;

use interaxial_core::synthesis::{Synthesis, Visibility, synthesize_into};

use super::{IMAGE, image, maps, original_view};
use crate::declaration::{NodeDeclaration, PortDeclaration, PortType};
use crate::error::NodeError;
use crate::node::{Decision, NodeContext, NodeKind, PlanInput, Shortcut};
use crate::value::Value;

/// The declaration of `synthesize`.
pub static DECLARATION: NodeDeclaration = node!(
    "synthesize",
    "Synthesize",
    "Samples both originals through the backward maps, blends them by alpha and fills holes \
     along the scanline.",
    &[
        PortDeclaration::required("left", IMAGE, "left view"),
        PortDeclaration::required("right", IMAGE, "right view"),
        PortDeclaration::required("maps", PortType::BackwardMaps, "backward maps of the new view"),
    ],
    &[
        PortDeclaration::required("image", IMAGE, "the new view"),
        PortDeclaration::required(
            "mask",
            PortType::Mask,
            "0 = hole, 1 = left only, 2 = right only, 3 = both",
        ),
    ],
    &[],
);

/// `synthesize`.
#[derive(Debug)]
pub struct Synthesize;

impl NodeKind for Synthesize {
    fn declaration(&self) -> &NodeDeclaration {
        &DECLARATION
    }

    fn decide(&self, input: &PlanInput<'_>) -> Decision {
        let Some((alpha, view)) = original_view(input) else { return Decision::Run };
        let code = if view == "left" { Visibility::LeftOnly } else { Visibility::RightOnly };
        Decision::Shortcut {
            needs: vec![view],
            outputs: vec![
                Shortcut::PassThrough { output: "image", input: view },
                Shortcut::Constant { output: "mask", like: view, value: code.code() },
            ],
            reason: format!("alpha = {alpha}: the new view is the {view} image (no maps needed)"),
        }
    }

    fn keeps_size(&self) -> bool {
        true
    }

    fn vertical_reach(&self) -> Option<usize> {
        // Synthesis works one scanline at a time (Devernay & Ramos Peon, section 3).
        Some(0)
    }

    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        let (left, right) = (image(context, "left")?, image(context, "right")?);
        let (width, height) = left.size();
        let mut result = Synthesis {
            image: context.reused_image(width, height, left.channels()),
            mask: context.reused_plane(width, height),
        };
        synthesize_into(&mut result, left, right, maps(context, "maps")?)?;
        context.set_output("image", Value::Image(Arc::new(result.image)));
        context.set_output("mask", Value::Mask(Arc::new(result.mask)));
        Ok(())
    }
}
