//! `interaxial ofx list [--path P]`: the OpenFX plugins found on the search path, as `ofx` graph
//! nodes (ports and parameters, in the format of `interaxial nodes`), and the bundles that were
//! skipped with the reason.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

use clap::Args;
use interaxial_graph::node::{Catalog, NodeKind};
use interaxial_ofx_host::discovery::default_search_roots;
use interaxial_ofx_host::node::{OfxFamily, OfxNode};

/// Arguments of `interaxial ofx list`.
#[derive(Debug, Args)]
pub struct ListArgs {
    /// A folder searched (recursively) before the default search path (repeatable).
    #[arg(long = "path", value_name = "DIR")]
    paths: Vec<PathBuf>,
    /// Also print what the plugins did that the OpenFX API does not allow (unknown properties,
    /// bad handles…), as the host recorded it, and, apart, what it allows but this host lacks
    /// (optional suites).
    #[arg(long)]
    verbose: bool,
}

/// Runs `interaxial ofx list`.
pub fn list(args: ListArgs) -> anyhow::Result<ExitCode> {
    let mut roots = args.paths;
    roots.extend(default_search_roots());
    let scan = interaxial_ofx_host::scan(&roots);
    let mut out = String::new();
    let searched: Vec<String> = roots.iter().map(|r| r.display().to_string()).collect();
    let _ = writeln!(out, "searched: {}", searched.join(":"));
    let _ = writeln!(out, "{} plugin(s), {} skipped\n", scan.plugins.len(), scan.problems.len());
    for plugin in &scan.plugins {
        let _ = writeln!(out, "plugin = \"{}\"  ({})", plugin.info.identifier, plugin.info.binary.display());
        for context in &plugin.info.contexts {
            match OfxNode::new(plugin, Some(context.context)) {
                Ok(node) => interaxial_graph::docs::write_text(&mut out, node.declaration()),
                Err(why) => {
                    let _ = writeln!(out, "  {}: {why}\n", context.context.short_name());
                }
            }
        }
    }
    if !scan.problems.is_empty() {
        let _ = writeln!(out, "skipped:");
        for problem in &scan.problems {
            let _ = writeln!(out, "  {problem}");
        }
    }
    if args.verbose {
        let notes = interaxial_ofx_host::take_diagnostics_by_kind();
        let sections = [
            ("plugin API misuse recorded by the host", notes.misuse),
            ("allowed by the API, for information (e.g. optional suites this host lacks)", notes.allowed),
        ];
        for (title, notes) in sections.into_iter().filter(|(_, notes)| !notes.is_empty()) {
            let _ = writeln!(out, "\n{title}:");
            for note in notes {
                let _ = writeln!(out, "  {note}");
            }
        }
    }
    print!("{out}");
    Ok(ExitCode::SUCCESS)
}

/// The node type of every plugin on the default search path, in each context it offers (for
/// `interaxial nodes`).
pub fn plugin_kinds() -> Vec<Arc<dyn NodeKind>> {
    let scan = interaxial_ofx_host::scan(&default_search_roots());
    let mut kinds: Vec<Arc<dyn NodeKind>> = Vec::new();
    for plugin in &scan.plugins {
        for context in &plugin.info.contexts {
            if let Ok(node) = OfxNode::new(plugin, Some(context.context)) {
                kinds.push(Arc::new(node));
            }
        }
    }
    kinds
}

/// The built-in node types plus the `ofx` family (plugins are scanned only when a pipeline
/// uses an `ofx` node).
pub fn catalog() -> Catalog {
    let mut catalog = Catalog::builtin();
    catalog.add_family(Arc::new(OfxFamily::with_default_path()));
    catalog
}
