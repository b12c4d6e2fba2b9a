//! OpenEXR's "Storing Multi-View Images" rules, which the `exr` crate parses but does not apply.
//!
//! - **Single-part** files list their views in a `multiView` attribute; the first is the
//!   default (hero) view. A channel's view is the *penultimate* dot-separated component of its
//!   name (`left.R`, `forward.left.u`); a name without a dot belongs to the default view
//!   (`R`, `Z`); a dotted name whose penultimate component is not a view belongs to no view
//!   (`disparityL.x`). Writing, default-view channels get no prefix and other views get
//!   `view.` inserted before the last component.
//! - **Multi-part** files carry a `view` attribute per part, whose channels have plain names;
//!   the first part's view is the default view; parts without `view` hold channels of no view.

use std::path::Path;

use exr::meta::attribute::Text;
use exr::meta::header::LayerAttributes;

use crate::error::{IoError, Result};

/// The view a channel belongs to and its name without the view component.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ViewOf {
    /// The view, or `None` for a channel of no view.
    pub view: Option<String>,
    /// The name with the view component removed.
    pub base_name: String,
}

/// Applies the single-part rule to channel `name` given the file's views (default first).
/// A file without views has no channel in any view.
pub fn view_of_channel(name: &str, views: &[String]) -> ViewOf {
    let no_view = || ViewOf { view: None, base_name: name.to_owned() };
    let Some(default_view) = views.first() else { return no_view() };
    let components: Vec<&str> = name.split('.').collect();
    if components.len() == 1 {
        return ViewOf { view: Some(default_view.clone()), base_name: name.to_owned() };
    }
    let penultimate = components[components.len() - 2];
    match views.iter().find(|view| view.as_str() == penultimate) {
        Some(view) => {
            let mut base = components.clone();
            base.remove(components.len() - 2);
            ViewOf { view: Some(view.clone()), base_name: base.join(".") }
        }
        None => no_view(),
    }
}

/// The full channel name of `base_name` in `view` of a single-part file whose default view is
/// `default_view` (the inverse of [`view_of_channel`]).
pub fn channel_name_in_view(base_name: &str, view: &str, default_view: &str) -> String {
    if view == default_view {
        return base_name.to_owned();
    }
    match base_name.rsplit_once('.') {
        Some((layer, channel)) => format!("{layer}.{view}.{channel}"),
        None => format!("{view}.{base_name}"),
    }
}

/// The views of a file from its parts' attributes: `multiView` lists, then `view` attributes,
/// in part order, without repeats.
pub(crate) fn views_of<'a>(parts: impl Iterator<Item = &'a LayerAttributes>) -> Vec<String> {
    let mut views: Vec<String> = Vec::new();
    for attributes in parts {
        let listed = attributes.multi_view_names.iter().flatten();
        for view in listed.chain(attributes.view_name.iter()) {
            let view = view.to_string();
            if !views.contains(&view) {
                views.push(view);
            }
        }
    }
    views
}

/// Errors unless `name` can be an EXR channel name (non-empty, Latin-1, at most 255 bytes,
/// no empty dot component).
pub(crate) fn check_channel_name(path: &Path, name: &str) -> Result<()> {
    let valid = !name.is_empty()
        && name.len() <= 255
        && Text::new_or_none(name).is_some()
        && name.split('.').all(|component| !component.is_empty());
    if valid {
        Ok(())
    } else {
        Err(IoError::unsupported(path, format!("{name:?} is not a valid EXR channel name")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn views() -> Vec<String> {
        vec!["right".into(), "left".into()]
    }

    #[test]
    fn the_penultimate_component_names_the_view() {
        let of = |name| view_of_channel(name, &views());
        assert_eq!(of("R"), ViewOf { view: Some("right".into()), base_name: "R".into() });
        assert_eq!(of("left.R"), ViewOf { view: Some("left".into()), base_name: "R".into() });
        assert_eq!(of("forward.left.u"), ViewOf { view: Some("left".into()), base_name: "forward.u".into() });
        assert_eq!(
            of("forward.right.u"),
            ViewOf { view: Some("right".into()), base_name: "forward.u".into() }
        );
        assert_eq!(of("disparityL.x"), ViewOf { view: None, base_name: "disparityL.x".into() });
        assert_eq!(of("left.disparity.x").view, None, "penultimate is not a view");
    }

    #[test]
    fn a_file_without_views_puts_no_channel_in_a_view() {
        assert_eq!(view_of_channel("R", &[]).view, None);
    }

    #[test]
    fn naming_inverts_the_rule() {
        for (base, view) in [("R", "left"), ("R", "right"), ("forward.u", "left"), ("Z", "right")] {
            let name = channel_name_in_view(base, view, "right");
            assert_eq!(
                view_of_channel(&name, &views()),
                ViewOf { view: Some(view.into()), base_name: base.into() }
            );
        }
        assert_eq!(channel_name_in_view("forward.u", "left", "right"), "forward.left.u");
    }
}
