//! `interaxial stage TYPE --in PORT=FILE… --set PARAM=VALUE… --out PORT=FILE…`: one node on
//! files, as a three-layer pipeline (read nodes → the node → write nodes).

use std::path::Path;
use std::process::ExitCode;

use clap::Args;
use interaxial_graph::declaration::{PortType, list_names};
use interaxial_graph::node::Catalog;
use interaxial_graph::pipeline::{Graph, Override};

use super::UsageError;
use super::run::{Job, execute, finish, graph_error, parse_overrides};
use super::synth::add_write;

/// Arguments of `interaxial stage`.
#[derive(Debug, Args)]
pub struct StageArgs {
    /// The node type (see `interaxial nodes`).
    #[arg(value_name = "TYPE")]
    node_type: String,
    /// An input from a file: `PORT=FILE` (repeatable).
    #[arg(long = "in", value_name = "PORT=FILE")]
    inputs: Vec<String>,
    /// A parameter: `PARAM=VALUE` (repeatable).
    #[arg(long = "set", value_name = "PARAM=VALUE")]
    set: Vec<String>,
    /// An output to a file: `PORT=FILE` (repeatable).
    #[arg(long = "out", value_name = "PORT=FILE")]
    outputs: Vec<String>,
    /// Print the plan and stop.
    #[arg(long)]
    explain: bool,
}

/// The name of the stage's node in its pipeline.
const NODE: &str = "stage";

fn port_file<'a>(option: &str, text: &'a str) -> anyhow::Result<(&'a str, &'a str)> {
    text.split_once('=')
        .filter(|(port, file)| !port.is_empty() && !file.is_empty())
        .ok_or_else(|| UsageError(format!("{option} `{text}`: expected PORT=FILE")).into())
}

/// The `read` output that gives a value of `port_type`.
fn read_port(port_type: PortType) -> Option<&'static str> {
    match port_type {
        PortType::Image(_) | PortType::Raster => Some("image"),
        PortType::Disparity => Some("disparity"),
        PortType::Confidence => Some("confidence"),
        PortType::Mask => Some("mask"),
        PortType::BackwardMaps | PortType::Scalar | PortType::Motion => None,
    }
}

pub fn main(args: StageArgs) -> anyhow::Result<ExitCode> {
    let catalog = Catalog::builtin();
    let kind = catalog.find(&args.node_type).ok_or_else(|| {
        UsageError(format!(
            "unknown node type `{}` (known types: {})",
            args.node_type,
            list_names(catalog.type_names())
        ))
    })?;
    let declaration = kind.declaration();
    let mut builder = Graph::builder(&format!("interaxial stage {}", declaration.type_name));
    let mut connections = Vec::new();
    for item in &args.inputs {
        let (port, file) = port_file("--in", item)?;
        let input = declaration.input(port).ok_or_else(|| {
            UsageError(format!(
                "--in {item}: `{}` has no input `{port}` (inputs: {})",
                declaration.type_name,
                list_names(declaration.inputs.iter().map(|p| p.name.as_ref()))
            ))
        })?;
        let from = read_port(input.port_type).ok_or_else(|| {
            UsageError(format!(
                "--in {item}: input `{port}` ({}) cannot be read from a file",
                input.port_type
            ))
        })?;
        let reader = format!("in_{port}");
        builder.node(&reader, "read").param("path", file).from_option(&format!("--in {item}"));
        connections.push((port.to_owned(), format!("{reader}.{from}")));
    }
    for port in declaration.inputs.iter().filter(|port| port.required) {
        if !connections.iter().any(|(connected, _)| *connected == port.name) {
            return Err(UsageError(format!(
                "`{}` needs input `{}` ({}): add --in {}=FILE",
                declaration.type_name, port.name, port.port_type, port.name
            ))
            .into());
        }
    }
    builder.node(NODE, &declaration.type_name);
    for (port, source) in &connections {
        builder.connect(port, source);
    }
    if args.outputs.is_empty() && !kind.is_sink() {
        return Err(UsageError("nothing to do: give at least one --out PORT=FILE".into()).into());
    }
    for item in &args.outputs {
        let (port, file) = port_file("--out", item)?;
        let output = declaration.output(port).ok_or_else(|| {
            UsageError(format!(
                "--out {item}: `{}` has no output `{port}` (outputs: {})",
                declaration.type_name,
                list_names(declaration.outputs.iter().map(|p| p.name.as_ref()))
            ))
        })?;
        if read_port(output.port_type).is_none() {
            return Err(UsageError(format!(
                "--out {item}: output `{port}` ({}) cannot be written to a file",
                output.port_type
            ))
            .into());
        }
        let (name, image) = (format!("out_{port}"), format!("{NODE}.{port}"));
        add_write(&mut builder, &name, &image, Path::new(file), &format!("--out {item}"));
    }
    let overrides: Vec<Override> =
        parse_overrides(&args.set.iter().map(|item| format!("{NODE}.{item}")).collect::<Vec<_>>())?;
    let cwd = std::env::current_dir()?;
    let graph = builder.base_dir(&cwd).overrides(&overrides).build(&catalog).map_err(graph_error)?;
    let job = Job { explain: args.explain, quiet: true, ..Job::default() };
    let Some(outcome) = execute(&graph, &job)? else { return Ok(ExitCode::SUCCESS) };
    for frame in &outcome.report.frames {
        for (node, metrics) in &frame.metrics {
            for (metric, value) in metrics {
                println!(
                    "{node}.{metric} = {}",
                    value.map_or_else(|| "inf".to_owned(), |v| format!("{v:.6}"))
                );
            }
        }
    }
    finish(&outcome)
}
