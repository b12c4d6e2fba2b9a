//! `interaxial retarget --save-pipeline`: the pipeline that applies a plan, as a pipeline file
//! (TOML) that `interaxial run` renders in chunks on a farm. The plan is computed once over
//! the shot; every chunk applies the same numbers.

use std::fmt::Write as _;
use std::path::Path;

use interaxial_graph::builder::{GraphDescription, NodeType, Written};

/// The pipeline file of `description`, its relative `path`s made absolute against `cwd`
/// (the file may be saved anywhere: a pipeline file's relative paths are relative to its own
/// folder). Errors on a value a pipeline file cannot hold.
pub fn pipeline_file(description: &GraphDescription, cwd: &Path, plan: &str) -> anyhow::Result<String> {
    let mut text = String::from(
        "# Written by `interaxial retarget --save-pipeline`: the plan below, applied to each frame.\n",
    );
    for line in plan.lines() {
        let _ = writeln!(text, "# {line}");
    }
    if let Some((range, _)) = description.frames.last() {
        let _ = writeln!(text, "frames = {}", value(range, None)?);
    }
    for node in &description.nodes {
        let NodeType::Named(type_name, _) = &node.node_type else {
            anyhow::bail!("node `{}` has no type", node.name);
        };
        let _ = writeln!(text, "\n[nodes.{}]\ntype = {}", node.name, quoted(type_name));
        for entry in &node.entries {
            let base = (entry.key == "path").then_some(cwd);
            let written = value(&entry.value, base)
                .map_err(|err| anyhow::anyhow!("node `{}`, `{}`: {err}", node.name, entry.key))?;
            let _ = writeln!(text, "{} = {written}", entry.key);
        }
    }
    Ok(text)
}

/// A TOML basic string (JSON's escapes are a subset of TOML's).
fn quoted(text: &str) -> String {
    serde_json::Value::String(text.to_owned()).to_string()
}

/// `written` as a TOML value; a relative path joined to `base` when given.
fn value(written: &Written, base: Option<&Path>) -> anyhow::Result<String> {
    Ok(match written {
        Written::Text(text) => match base {
            Some(base) if Path::new(text).is_relative() => quoted(&base.join(text).display().to_string()),
            _ => quoted(text),
        },
        Written::Bool(value) => value.to_string(),
        Written::Integer(Some(value)) => value.to_string(),
        Written::Float { value: Some(value), .. } if value.is_finite() => format!("{value:?}"),
        // Command-line text: a number or boolean as such, anything else as a string.
        Written::Untyped(text)
            if text.parse::<f64>().is_ok_and(f64::is_finite) || text == "true" || text == "false" =>
        {
            text.clone()
        }
        Written::Untyped(text) => quoted(text),
        other => anyhow::bail!("a {} cannot be written to a pipeline file", other.type_name()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use interaxial_graph::pipeline::Graph;

    #[test]
    fn the_file_holds_every_node_with_absolute_paths_and_typed_values() {
        let mut builder = Graph::builder("test");
        builder.frames("1001-1003");
        builder.node("read_left", "read").param("path", "plates/left.####.exr");
        builder.node("maps", "backward_maps").connect("disparity_left", "d.disparity").param("alpha", 1.25);
        builder.param("keep", true).param("window", 9_i64).param("range", Written::Untyped("auto".into()));
        builder.param("count", Written::Untyped("12".into()));
        let text = pipeline_file(builder.description(), Path::new("/shots/a"), "plan: x1.25").unwrap();
        let expected = "frames = \"1001-1003\"\n\n[nodes.read_left]\ntype = \"read\"\n\
                        path = \"/shots/a/plates/left.####.exr\"\n\n[nodes.maps]\ntype = \"backward_maps\"\n\
                        disparity_left = \"d.disparity\"\nalpha = 1.25\nkeep = true\nwindow = 9\n\
                        range = \"auto\"\ncount = 12\n";
        assert!(text.ends_with(expected), "{text}");
        assert!(text.contains("# plan: x1.25\n"), "{text}");
        builder.param("nan", f64::NAN);
        let err = pipeline_file(builder.description(), Path::new("/"), "").unwrap_err().to_string();
        assert!(err.contains("`maps`, `nan`"), "{err}");
    }
}
