//! The node reference, from the declarations: plain text (`interaxial nodes`) or Markdown
//! (`interaxial nodes --markdown`, the README's node reference).

use std::fmt::Write as _;

use crate::declaration::{NodeDeclaration, PortDeclaration};

/// How a reference is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Aligned plain text, for a terminal.
    Text,
    /// A Markdown section per node type, with a table of its ports and parameters.
    Markdown,
}

/// The reference of `declarations`, in their order.
pub fn reference<'a>(declarations: impl IntoIterator<Item = &'a NodeDeclaration>, style: Style) -> String {
    let mut out = String::new();
    for declaration in declarations {
        match style {
            Style::Text => write_text(&mut out, declaration),
            Style::Markdown => write_markdown(&mut out, declaration),
        }
    }
    out
}

/// One node type as plain text.
pub fn write_text(out: &mut String, declaration: &NodeDeclaration) {
    let _ = writeln!(out, "{} — {}", declaration.type_name, declaration.label);
    let _ = writeln!(out, "  {}", declaration.doc);
    write_ports(out, "inputs", &declaration.inputs, true);
    write_ports(out, "outputs", &declaration.outputs, false);
    if !declaration.params.is_empty() {
        let _ = writeln!(out, "  parameters:");
        for param in declaration.params.iter() {
            let range = param.range.map(|range| format!(" in {range}")).unwrap_or_default();
            let _ = writeln!(
                out,
                "    {:<20} {}{range}, default {}\n    {:<20} {}",
                param.name,
                param.param_type,
                param.default,
                "",
                // A multi-line doc (a plugin's help) keeps its lines under the first.
                param.doc.replace('\n', &format!("\n{:25}", ""))
            );
        }
    }
    out.push('\n');
}

/// The inputs or outputs of a node type as aligned plain text (nothing when there are none).
fn write_ports(out: &mut String, title: &str, ports: &[PortDeclaration], inputs: bool) {
    if ports.is_empty() {
        return;
    }
    let _ = writeln!(out, "  {title}:");
    for port in ports {
        let need = match (inputs, port.required) {
            (false, _) => "",
            (true, true) => "required",
            (true, false) => "optional",
        };
        let _ =
            writeln!(out, "    {:<16} {:<22} {need:<9} {}", port.name, port.port_type.to_string(), port.doc);
    }
}

/// One node type as Markdown.
fn write_markdown(out: &mut String, declaration: &NodeDeclaration) {
    let _ = writeln!(out, "### `{}` — {}\n\n{}\n", declaration.type_name, declaration.label, declaration.doc);
    let mut rows = Vec::new();
    for port in declaration.inputs.iter() {
        let need = if port.required { "input" } else { "input (optional)" };
        rows.push(format!("| `{}` | {need} | {} | | {} |", port.name, port.port_type, port.doc));
    }
    for port in declaration.outputs.iter() {
        rows.push(format!("| `{}` | output | {} | | {} |", port.name, port.port_type, port.doc));
    }
    for param in declaration.params.iter() {
        let range = param.range.map(|range| format!(" in {range}")).unwrap_or_default();
        rows.push(format!(
            "| `{}` | parameter | {}{range} | {} | {} |",
            param.name,
            param.param_type,
            param.default,
            param.doc.replace('\n', "<br>")
        ));
    }
    if !rows.is_empty() {
        let _ = writeln!(out, "| name | kind | type | default | description |\n|---|---|---|---|---|");
        for row in rows {
            let _ = writeln!(out, "{row}");
        }
        out.push('\n');
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::registry;

    #[test]
    fn text_lists_ports_with_their_need_and_parameters_with_range_and_default() {
        let text = reference(registry::find("write"), Style::Text);
        assert!(text.starts_with("write — Write\n"), "{text}");
        assert!(text.contains("  inputs:\n    image            Raster (image or map)  optional "), "{text}");
        assert!(!text.contains("outputs:"), "{text}");
        let text = reference(registry::find("backward_maps"), Style::Text);
        assert!(text.contains("    alpha                float in [-1, 2], default 0.5\n"), "{text}");
    }

    #[test]
    fn markdown_has_a_section_and_a_table_row_per_port_and_parameter() {
        let markdown = reference(registry::find("diffuse"), Style::Markdown);
        assert!(markdown.starts_with("### `diffuse` — Remove artifacts\n\n"), "{markdown}");
        assert!(markdown.contains("| `confidence` | input | Confidence | | "), "{markdown}");
        assert!(
            markdown.contains("| `tolerance` | parameter | float in [1e-12, 0.1] | 1e-6 | "),
            "{markdown}"
        );
        let sections = reference(registry::registry(), Style::Markdown).matches("\n### `").count() + 1;
        assert_eq!(sections, registry::registry().len());
    }
}
