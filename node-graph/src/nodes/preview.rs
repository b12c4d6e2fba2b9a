//! `side_by_side`: two views next to each other, for a quick stereo preview.

use std::sync::Arc;

use interaxial_core::{Image, Plane};

use crate::declaration::NodeDeclaration;
use crate::error::NodeError;
use crate::node::{NodeContext, NodeKind};
use crate::nodes::stages::image;
use crate::registry;
use crate::value::Value;

/// `side_by_side`.
#[derive(Debug)]
pub struct SideBySide;

impl NodeKind for SideBySide {
    fn declaration(&self) -> &NodeDeclaration {
        &registry::SIDE_BY_SIDE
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
