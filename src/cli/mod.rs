//! The subcommands, one module each. Exit codes: 0 success, 2 usage error (a bad option, or a
//! pipeline file that cannot be read or checked), 1 any other failure (an unreadable input, a
//! failed frame).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod demo;
mod eval;
mod nodes;
mod ofx;
mod ofx_list;
mod report;
mod retarget;
mod run;
mod run_farm;
mod shot;
mod stage;
mod synth;
mod synth_shot;

/// Change a stereo shot's camera baseline: synthesize a new right view, find its artifacts,
/// smooth them away.
#[derive(Debug, Parser)]
#[command(name = "interaxial", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run the whole pipeline on the built-in synthetic scene and print its quality and timings.
    Demo(demo::DemoArgs),
    /// Synthesize the new right view of one stereo pair.
    Synth(synth::SynthArgs),
    /// Run a pipeline file over a frame range.
    Run(run::RunArgs),
    /// List the node types, their typed ports and parameters.
    Nodes(nodes::NodesArgs),
    /// Run one node on files.
    Stage(stage::StageArgs),
    /// Fit a shot's depth into a target screen's budget: print the plan and apply it.
    Retarget(retarget::RetargetArgs),
    /// Measure the pipeline against real captured views (PSNR/SSIM tables).
    Eval(eval::EvalArgs),
    /// Error against run time of each diffusion scheme, and the stiff cases; CSV and SVG.
    Report(report::ReportArgs),
    /// OpenFX: build the plugin bundle, list installed plugins as graph nodes.
    #[command(subcommand)]
    Ofx(ofx::OfxCommand),
}

/// A mistake on the command line (exit code 2), as opposed to a failure while working.
#[derive(Debug)]
pub struct UsageError(pub String);

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UsageError {}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Demo(args) => demo::main(args),
        Command::Synth(args) => synth::main(args),
        Command::Run(args) => run::main(args),
        Command::Nodes(args) => nodes::main(args),
        Command::Stage(args) => stage::main(args),
        Command::Retarget(args) => retarget::main(args),
        Command::Eval(args) => eval::run(args),
        Command::Report(args) => report::run(args),
        Command::Ofx(command) => ofx::run(command),
    }
}
