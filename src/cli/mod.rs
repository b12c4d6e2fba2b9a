//! The subcommands. Exit codes: 0 success, 2 usage error, 1 any other failure.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod report;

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
    /// Error against run time of each diffusion scheme, and the stiff cases; CSV and SVG.
    Report(report::ReportArgs),
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Report(args) => report::run(args),
    }
}
