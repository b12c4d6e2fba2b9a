//! `interaxial`: the command-line tool. Each subcommand lives in its own module of `cli`.

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    // Without it, a run stopped by Ctrl-C or SIGTERM leaves its temporary files for the next
    // run to clear; failing to install it changes nothing else.
    let _ = interaxial_io::remove_temporary_files_on_termination();
    let command = match cli::Cli::try_parse() {
        Ok(command) => command,
        Err(err) => {
            let code = if err.use_stderr() { 2 } else { 0 };
            let _ = err.print();
            return ExitCode::from(code);
        }
    };
    match cli::run(command) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {}", error_chain(&err));
            let usage = err.downcast_ref::<cli::UsageError>().is_some();
            ExitCode::from(if usage { 2 } else { 1 })
        }
    }
}

/// The error and its causes, outermost first, joined by ": ", leaving out a cause whose text
/// the message already holds (an I/O error names its file and quotes the system's reason,
/// which is also its source).
fn error_chain(err: &anyhow::Error) -> String {
    let mut message = String::new();
    for cause in err.chain() {
        let text = cause.to_string();
        if message.contains(&text) {
            continue;
        }
        if !message.is_empty() {
            message.push_str(": ");
        }
        message.push_str(&text);
    }
    message
}
