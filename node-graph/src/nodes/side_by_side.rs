//! `side_by_side`: two views next to each other, for a quick stereo preview.

use std::sync::Arc;

use interaxial_core::{Image, Plane};

use super::{IMAGE, image};
use crate::declaration::{NodeDeclaration, PortDeclaration};
use crate::error::NodeError;
use crate::node::{NodeContext, NodeKind};
use crate::value::Value;

/// The declaration of `side_by_side`.
pub static DECLARATION: NodeDeclaration = node!(
    "side_by_side",
    "Side by side",
    "Places `left` and `right` next to each other (a stereo preview); grey inputs are repeated \
     to match a colour one.",
    &[
        PortDeclaration::required("left", IMAGE, "shown on the left"),
        PortDeclaration::required("right", IMAGE, "shown on the right (same height)"),
    ],
    &[PortDeclaration::required("image", IMAGE, "both views, side by side")],
    &[],
);

/// `side_by_side`.
#[derive(Debug)]
pub struct SideBySide;

impl NodeKind for SideBySide {
    fn declaration(&self) -> &NodeDeclaration {
        &DECLARATION
    }

    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        let left = image(context, "left")?.clone();
        let right = image(context, "right")?.clone();
        if left.height() != right.height() {
            return Err(NodeError::new(format!(
                "`left` is {} rows high, `right` {}: a side-by-side needs one height",
                left.height(),
                right.height()
            )));
        }
        let channels = left.channels().max(right.channels());
        let (left_width, width, height) = (left.width(), left.width() + right.width(), left.height());
        let pick = |view: &Image, c: usize| view.plane(c.min(view.channels() - 1)).clone();
        let planes = (0..channels)
            .map(|c| {
                let (l, r) = (pick(&left, c), pick(&right, c));
                Plane::from_fn(width, height, |x, y| {
                    if x < left_width { l.get(x, y) } else { r.get(x - left_width, y) }
                })
            })
            .collect();
        context.set_output("image", Value::Image(Arc::new(Image::from_planes(planes)?)));
        Ok(())
    }
}
