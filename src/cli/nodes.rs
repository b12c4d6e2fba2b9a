//! `interaxial nodes [TYPE]`: every node type's ports and parameters, from the declarations.

use std::process::ExitCode;

use clap::Args;
use interaxial_graph::declaration::list_names;
use interaxial_graph::docs::{self, Style};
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
    let style = if args.markdown { Style::Markdown } else { Style::Text };
    print!("{}", docs::reference(kinds.iter().map(|kind| kind.declaration()), style));
    Ok(ExitCode::SUCCESS)
}
