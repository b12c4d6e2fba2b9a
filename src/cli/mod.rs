//! The subcommands. Exit codes: 0 success, 2 usage error, 1 any other failure.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod ofx;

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
    /// OpenFX plugin packaging.
    #[command(subcommand)]
    Ofx(ofx::OfxCommand),
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Ofx(command) => ofx::run(command),
    }
}
