//! The `read` node's look at the disparities it read: a warning naming the file when their
//! values are implausible for the image ([`interaxial_core::disparity_check`]), most often
//! 8/16-bit codes read without their divisor.

use std::path::Path;

use interaxial_core::disparity_check::check_disparity;
use interaxial_io::Format;

use super::DISPARITY_SCALE;
use crate::node::NodeContext;
use crate::nodes::file;
use crate::value::Value;

/// Adds a warning for each disparity output set so far whose values look wrong.
pub(super) fn warn_about_disparities(context: &mut NodeContext<'_>) {
    let found: Vec<(String, String)> = context
        .outputs()
        .iter()
        .filter_map(|(port, value)| match value {
            Value::Disparity(plane) => Some((port.clone(), check_disparity(plane)?.to_string())),
            _ => None,
        })
        .collect();
    if found.is_empty() {
        return;
    }
    let Ok(path) = file(context, None) else { return };
    for (port, why) in found {
        context.warnings.push(format!("{} ({port}): {why}; {}", path.display(), advice(&path)));
    }
}

/// What to do about it: give the divisor of a file of codes, or check how a float file was made.
fn advice(path: &Path) -> String {
    match Format::of(path) {
        Ok(Format::Png | Format::Pnm) => format!(
            "if the file holds scaled codes, give their divisor (`--disp-scale`, or the read node's \
             `{}`; Middlebury: 2 at half size, 4 at quarter size)",
            DISPARITY_SCALE.name
        ),
        _ => "check that the file holds disparities in pixels of this image".to_owned(),
    }
}
