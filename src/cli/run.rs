//! `interaxial run GRAPH.toml`, and the one path every subcommand runs a pipeline through:
//! check, plan, explain or run with progress, tell the nodes' warnings and notes, write the
//! report, map failures to exit codes.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::OnceLock;

use anyhow::Context;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use interaxial_graph::error::{GraphError, Origin};
use interaxial_graph::pipeline::{self, Graph, LoadOptions, Override};
use interaxial_graph::plan::{self, Plan};
use interaxial_graph::run::{self, FrameReport, MAX_THREADS, Progress, RunOptions, RunOutcome};

use super::UsageError;
use super::run_farm::{self, FarmArgs, TaskReport, report_json};

/// Arguments of `interaxial run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The pipeline file.
    #[arg(value_name = "GRAPH.toml")]
    graph: PathBuf,
    /// Frames to run, replacing the file's `frames` (`1001-1100`, `1-100x2`, `-5-5`, `1,3,7-9`).
    #[arg(long, value_name = "RANGE", allow_hyphen_values = true)]
    frames: Option<String>,
    /// Override a parameter: `node.param=value` (repeatable).
    #[arg(long = "set", value_name = "NODE.PARAM=VALUE")]
    set: Vec<String>,
    /// Run only what these outputs need, instead of the `write` and `compare` nodes (repeatable).
    #[arg(long = "output", value_name = "NODE.PORT")]
    outputs: Vec<String>,
    /// Print the execution plan of the first frame (what runs, what is skipped and why) and stop.
    #[arg(long)]
    explain: bool,
    /// Write the run report (per-node timings, compare results, failures) as JSON.
    #[arg(long, value_name = "REPORT.json")]
    report: Option<PathBuf>,
    /// Worker threads; replaces the file's `threads`. 0 = automatic: RAYON_NUM_THREADS, else
    /// CUE_THREADS (a farm's booking), else one per core. At most 1024, like the file's.
    #[arg(long, value_name = "N", allow_negative_numbers = true,
          value_parser = clap::value_parser!(i64).range(0..=MAX_THREADS as i64))]
    threads: Option<i64>,
    /// Record a failing frame in the report and go on with the others.
    #[arg(long)]
    keep_going: bool,
    #[command(flatten)]
    farm: FarmArgs,
}

pub fn main(args: RunArgs) -> anyhow::Result<ExitCode> {
    let overrides = parse_overrides(&args.set)?;
    let catalog = super::ofx_list::catalog();
    let options = LoadOptions { catalog: &catalog, overrides: &overrides, frames: args.frames.as_deref() };
    // A pipeline that cannot be read or checked is a usage error (2), like a bad option: a farm
    // retries a task that exits 1 (a failed frame), never one that exits 2.
    let mut graph = pipeline::load(&args.graph, options).map_err(|err| UsageError(err.to_string()))?;
    let threads = args.threads.map(|threads| threads as usize);
    let task = run_farm::prepare(&mut graph, &args.farm, threads, &args.outputs, args.explain)?;
    let job = Job {
        requested: args.outputs,
        with_sinks: false,
        explain: args.explain,
        report: args.report,
        run: RunOptions { threads: Some(task.threads), keep_going: args.keep_going },
        quiet: false,
        task: Some(task.report),
    };
    let Some(outcome) = execute(&graph, &job)? else { return Ok(ExitCode::SUCCESS) };
    finish(&outcome)
}

/// A pipeline error; one caused only by command-line options is a usage error.
pub fn graph_error(err: GraphError) -> anyhow::Error {
    let from_options = err.diagnostics.iter().all(|d| matches!(d.origin, Origin::CommandLine(_)));
    if from_options { UsageError(err.to_string()).into() } else { err.into() }
}

/// `--set` texts as overrides; a malformed one is a usage error.
pub fn parse_overrides(texts: &[String]) -> anyhow::Result<Vec<Override>> {
    texts
        .iter()
        .map(|text| Override::parse(text).map_err(|why| UsageError(format!("--set {why}")).into()))
        .collect()
}

/// What to do with a checked graph.
#[derive(Debug, Default)]
pub struct Job {
    /// `node.port` outputs to keep (and to run for).
    pub requested: Vec<String>,
    /// Run the sinks too when outputs are requested.
    pub with_sinks: bool,
    /// Print the plan instead of running.
    pub explain: bool,
    /// Where to write the JSON report.
    pub report: Option<PathBuf>,
    /// Threads and failure policy.
    pub run: RunOptions,
    /// No progress output.
    pub quiet: bool,
    /// A farm task's chunk and skipped frames, for the report.
    pub task: Option<TaskReport>,
}

/// Plans and runs (or explains) `graph`, and prints the nodes' warnings and notes on stderr
/// (once per node and message). `None` when it only explained.
pub fn execute(graph: &Graph, job: &Job) -> anyhow::Result<Option<RunOutcome>> {
    let plan: Plan = plan::plan(graph, &job.requested, job.with_sinks).map_err(graph_error)?;
    if job.explain {
        let frame = graph.frames.as_ref().and_then(|range| range.frames().first().copied());
        print!("{}", plan::explain(graph, &plan, frame));
        return Ok(None);
    }
    let progress = Reporter::new(job.quiet);
    let outcome = run::run(graph, &plan, &job.run, &progress)?;
    progress.finish();
    for line in outcome.report.remark_lines() {
        eprintln!("{line}");
    }
    if let Some(path) = &job.report {
        let json = report_json(&outcome.report, job.task.as_ref()).context("encoding the run report")?;
        write_atomically(path, json.as_bytes())?;
    }
    Ok(Some(outcome))
}

/// Exit code and stderr summary of a finished run.
pub fn finish(outcome: &RunOutcome) -> anyhow::Result<ExitCode> {
    let report = &outcome.report;
    match &outcome.first_error {
        None if report.frames_not_run == 0 => Ok(ExitCode::SUCCESS),
        first => {
            if let Some(first) = first {
                eprintln!("error: {first}");
            }
            eprintln!(
                "{} of {} frames failed{}",
                report.frames_failed,
                report.frames_total,
                if report.frames_not_run > 0 {
                    format!(", {} not run (use --keep-going to run the others)", report.frames_not_run)
                } else {
                    String::new()
                }
            );
            Ok(ExitCode::from(1))
        }
    }
}

/// Writes `bytes` to a temporary file beside `path` (creating its folder), then renames it
/// into place.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    if let Some(folder) = path.parent().filter(|folder| !folder.as_os_str().is_empty()) {
        std::fs::create_dir_all(folder).map_err(|err| anyhow::anyhow!("{}: {err}", folder.display()))?;
    }
    let name = path.file_name().and_then(|name| name.to_str()).unwrap_or("report");
    let staged = path.with_file_name(format!(".{name}.partial-{}", std::process::id()));
    let result = std::fs::write(&staged, bytes).and_then(|()| std::fs::rename(&staged, path));
    if let Err(err) = result {
        let _ = std::fs::remove_file(&staged);
        return Err(anyhow::anyhow!("{}: {err}", path.display()));
    }
    Ok(())
}

/// A progress bar over frames on a terminal, one line per frame otherwise.
struct Reporter {
    bar: OnceLock<ProgressBar>,
    quiet: bool,
}

impl Reporter {
    fn new(quiet: bool) -> Self {
        Self { bar: OnceLock::new(), quiet }
    }

    fn finish(&self) {
        if let Some(bar) = self.bar.get() {
            bar.finish_and_clear();
        }
    }
}

impl Progress for Reporter {
    fn start(&self, total: usize) {
        if let Some(bar) = progress_bar(total).filter(|_| !self.quiet) {
            let _ = self.bar.set(bar);
        }
    }

    fn frame_done(&self, report: &FrameReport) {
        if self.quiet {
            return;
        }
        let frame = report.frame.map_or_else(|| "frame".to_owned(), |frame| format!("frame {frame}"));
        let status = match &report.error {
            None => format!("ok ({:.0} ms)", report.ms),
            Some(failure) => format!("FAILED in `{}`: {}", failure.node, failure.message),
        };
        match self.bar.get() {
            Some(bar) => {
                bar.inc(1);
                if report.error.is_some() {
                    bar.println(format!("{frame}: {status}"));
                }
            }
            None => eprintln!("{frame}: {status}"),
        }
    }
}

/// A bar when stderr is a terminal and there is more than one frame.
fn progress_bar(total: usize) -> Option<ProgressBar> {
    if !std::io::stderr().is_terminal() || total < 2 {
        return None;
    }
    let bar = ProgressBar::new(total as u64);
    if let Ok(style) =
        ProgressStyle::with_template("{bar:40} {pos}/{len} frames, {elapsed} elapsed, {eta} left")
    {
        bar.set_style(style);
    }
    Some(bar)
}
