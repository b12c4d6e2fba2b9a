//! `interaxial nodes [TYPE]`: every node type's ports and parameters, from the declarations.
//! `interaxial nodes ofx` explains how OpenFX plugins become `ofx` nodes and lists the plugins
//! found on the search path.

use std::process::ExitCode;
use std::sync::Arc;

use clap::Args;
use interaxial_graph::declaration::list_names;
use interaxial_graph::docs::{self, Style};
use interaxial_graph::node::{Catalog, NodeKind};
use interaxial_ofx_host::discovery::default_search_roots;
use interaxial_ofx_host::node::TYPE_NAME as OFX;

use super::UsageError;

/// Arguments of `interaxial nodes`.
#[derive(Debug, Args)]
pub struct NodesArgs {
    /// Show only this node type (`ofx`: how OpenFX plugins become nodes, and those found).
    #[arg(value_name = "TYPE")]
    node_type: Option<String>,
    /// Print Markdown (the README's node reference is this output).
    #[arg(long)]
    markdown: bool,
}

/// How a plugin becomes an `ofx` node (the head of `interaxial nodes ofx`).
const OFX_FAMILY: &str = "\
ofx — OpenFX plugins
  An OpenFX image-effect plugin as a node: `type = \"ofx\"`, `plugin = \"<identifier>\"`. Its clips are the node's image ports, named as the clips (`Source`, `Output`, `Left`…); its parameters are node parameters with their defaults and ranges (2D/3D and colour ones one per component: `offset_x`, `colour_r`…).
  parameters of every ofx node:
    plugin               the plugin identifier, e.g. \"net.sf.openfx.invertPlugin\"
    path                 a folder searched for the plugin first, relative to the pipeline file
    context              general or filter (default: general when the plugin offers it)
";

pub fn main(args: NodesArgs) -> anyhow::Result<ExitCode> {
    let style = if args.markdown { Style::Markdown } else { Style::Text };
    let catalog = Catalog::builtin();
    let text = match args.node_type.as_deref() {
        Some(OFX) => ofx_reference(&super::ofx_list::plugin_kinds(), style),
        Some(name) => {
            let kind = catalog.find(name).ok_or_else(|| {
                UsageError(format!(
                    "unknown node type `{name}` (known types: {})",
                    list_names(catalog.type_names())
                ))
            })?;
            docs::reference([kind.declaration()], style)
        }
        // The Markdown reference documents this build, not the plugins of this machine.
        None if args.markdown => {
            docs::reference(catalog.kinds().iter().map(|kind| kind.declaration()), style)
        }
        // OpenFX plugins on the search path are `ofx` nodes, listed after the built-in types.
        None => {
            let plugins = super::ofx_list::plugin_kinds();
            docs::reference(catalog.kinds().iter().chain(&plugins).map(|kind| kind.declaration()), style)
        }
    };
    print!("{text}");
    Ok(ExitCode::SUCCESS)
}

/// `interaxial nodes ofx`: how plugins become nodes, where they are searched, and the node type
/// of each plugin found (or how to install one when there is none).
fn ofx_reference(plugins: &[Arc<dyn NodeKind>], style: Style) -> String {
    let searched: Vec<String> =
        default_search_roots().iter().map(|root| root.display().to_string()).collect();
    let mut text =
        format!("{OFX_FAMILY}  searched (OFX_PLUGIN_PATH, then the system folder): {}\n", searched.join(":"));
    if plugins.is_empty() {
        text.push_str(
            "  no OpenFX plugin found: put a bundle (NAME.ofx.bundle) in one of these folders, e.g. \
             `interaxial ofx bundle --out DIR` and OFX_PLUGIN_PATH=DIR; `interaxial ofx list` names the \
             bundles that were skipped and why\n",
        );
    } else {
        text.push_str(&format!("  {} plugin node type(s) found:\n\n", plugins.len()));
        text.push_str(&docs::reference(plugins.iter().map(|kind| kind.declaration()), style));
    }
    text
}
