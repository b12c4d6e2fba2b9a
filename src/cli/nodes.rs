//! `interaxial nodes [TYPE]`: every node type's ports and parameters, from the declarations.

use std::fmt::Write as _;
use std::process::ExitCode;

use clap::Args;
use interaxial_graph::declaration::{NodeDeclaration, list_names};
use interaxial_graph::node::Catalog;

use super::UsageError;

/// Arguments of `interaxial nodes`.
#[derive(Debug, Args)]
pub struct NodesArgs {
    /// Show only this node type.
    #[arg(value_name = "TYPE")]
    node_type: Option<String>,
    /// Print Markdown (the README's node reference is this output).
    #[arg(long)]
    markdown: bool,
}

pub fn main(args: NodesArgs) -> anyhow::Result<ExitCode> {
    let catalog = Catalog::builtin();
    // OpenFX plugins on the search path are `ofx` nodes, listed after the built-in types (not in
    // the Markdown reference, which documents this build, not this machine).
    let plugins = match args.node_type.as_deref() {
        None if args.markdown => Vec::new(),
        None | Some(interaxial_ofx_host::node::TYPE_NAME) => super::ofx_list::plugin_kinds(),
        Some(_) => Vec::new(),
    };
    let kinds: Vec<_> = match &args.node_type {
        Some(name) if name == interaxial_ofx_host::node::TYPE_NAME => plugins.iter().collect(),
        Some(name) => vec![catalog.find(name).ok_or_else(|| {
            UsageError(format!(
                "unknown node type `{name}` (known types: {})",
                list_names(catalog.type_names())
            ))
        })?],
        None => catalog.kinds().iter().chain(&plugins).collect(),
    };
    let mut out = String::new();
    for kind in kinds {
        if args.markdown {
            markdown(&mut out, kind.declaration());
        } else {
            text(&mut out, kind.declaration());
        }
    }
    print!("{out}");
    Ok(ExitCode::SUCCESS)
}

/// One node type as plain text.
pub(super) fn text(out: &mut String, declaration: &NodeDeclaration) {
    let _ = writeln!(out, "{} — {}", declaration.type_name, declaration.label);
    let _ = writeln!(out, "  {}", declaration.doc);
    let ports = |out: &mut String, title: &str, ports: &[interaxial_graph::PortDeclaration], inputs: bool| {
        if ports.is_empty() {
            return;
        }
        let _ = writeln!(out, "  {title}:");
        for port in ports {
            let need = if !inputs {
                ""
            } else if port.required {
                "required"
            } else {
                "optional"
            };
            let _ = writeln!(
                out,
                "    {:<16} {:<22} {need:<9} {}",
                port.name,
                port.port_type.to_string(),
                port.doc
            );
        }
    };
    ports(out, "inputs", &declaration.inputs, true);
    ports(out, "outputs", &declaration.outputs, false);
    if !declaration.params.is_empty() {
        let _ = writeln!(out, "  parameters:");
        for param in declaration.params.iter() {
            let range = param.range.map(|range| format!(" in {range}")).unwrap_or_default();
            let _ = writeln!(
                out,
                "    {:<20} {}{range}, default {}\n    {:<20} {}",
                param.name, param.param_type, param.default, "", param.doc
            );
        }
    }
    out.push('\n');
}

/// One node type as Markdown.
fn markdown(out: &mut String, declaration: &NodeDeclaration) {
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
            param.name, param.param_type, param.default, param.doc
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
