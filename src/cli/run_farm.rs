//! The render-farm options of `interaxial run`: `--chunk` (a task's sub-range),
//! `--skip-existing` (finish what an earlier attempt left), the thread count a farm booked,
//! and what the task's report says about them.

use clap::Args;
use interaxial_graph::farm;
use interaxial_graph::frames::{FrameRange, compact};
use interaxial_graph::pipeline::Graph;
use interaxial_graph::plan;
use interaxial_graph::run::RunReport;
use serde::Serialize;

use super::UsageError;

/// `interaxial run`'s farm options.
#[derive(Debug, Args)]
pub struct FarmArgs {
    /// Run only the frames of the range (`--frames`, else the file's `frames`) that lie in
    /// RANGE: a farm task's share (`1001-1010`, `7`, or any range the engine passes, e.g. `1-9:2`).
    #[arg(long, value_name = "START-END", allow_hyphen_values = true)]
    chunk: Option<String>,
    /// Leave out every frame whose output files all exist (an earlier attempt finished it).
    #[arg(long)]
    skip_existing: bool,
}

/// What a task runs, for its report.
#[derive(Debug, Clone, Serialize)]
pub struct TaskReport {
    /// `--chunk` as given.
    pub chunk: Option<String>,
    /// Frames of the task, skipped ones included.
    pub frames_in_task: usize,
    /// Frames left out because their outputs exist.
    pub frames_skipped: usize,
    /// Those frames (`null` for a run without frame numbers).
    pub skipped_frames: Vec<Option<i64>>,
    /// Where the thread count came from: `--threads`, `pipeline file`, a variable, `cores`.
    pub threads_from: String,
    /// Temporary files of killed earlier runs that this one removed.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub leftovers_removed: Vec<String>,
}

/// A task ready to run: its thread count (0 = one per core) and its report.
#[derive(Debug)]
pub struct Task {
    pub threads: usize,
    pub report: TaskReport,
}

/// Narrows `graph.frames` to the task's frames (the chunk, less the finished frames), clears
/// what killed runs left staged for them (unless it only `explains`), and picks the thread
/// count. `requested` are the `--output` ports (the plan decides which files a frame writes).
pub fn prepare(
    graph: &mut Graph,
    args: &FarmArgs,
    threads: Option<usize>,
    requested: &[String],
    explain: bool,
) -> anyhow::Result<Task> {
    let (threads, threads_from) =
        farm::resolve_threads(threads, graph.threads, |name| std::env::var(name).ok()).map_err(UsageError)?;
    if let Some(text) = &args.chunk {
        let chunk = FrameRange::parse(text).map_err(|why| UsageError(format!("--chunk: {why}")))?;
        let frames = farm::chunk_frames(graph.frames.as_ref(), &chunk)
            .map_err(|why| UsageError(format!("--chunk: {why}")))?;
        graph.frames = Some(frames);
    }
    let plan = plan::plan(graph, requested, false).map_err(|err| UsageError(err.to_string()))?;
    let frames: Vec<Option<i64>> = match &graph.frames {
        Some(range) => range.frames().iter().copied().map(Some).collect(),
        None => vec![None],
    };
    let leftovers = if explain { Vec::new() } else { farm::remove_leftovers(graph, &plan, &frames) };
    let skipped: Vec<Option<i64>> = if args.skip_existing {
        if farm::frame_outputs(graph, &plan, frames[0]).is_empty() {
            eprintln!("--skip-existing: this run writes no file, so every frame runs");
        }
        frames.iter().copied().filter(|&frame| farm::is_finished(graph, &plan, frame)).collect()
    } else {
        Vec::new()
    };
    if !skipped.is_empty() {
        graph.frames = Some(match &graph.frames {
            Some(range) => range.filtered(|frame| !skipped.contains(&Some(frame))),
            // A run without frame numbers whose outputs exist: nothing is left to do.
            None => FrameRange::single(0).filtered(|_| false),
        });
        let numbered: Vec<i64> = skipped.iter().flatten().copied().collect();
        eprintln!(
            "skipping {} of {} frames whose outputs exist{}",
            skipped.len(),
            frames.len(),
            if numbered.is_empty() { String::new() } else { format!(": {}", compact(&numbered)) }
        );
    }
    let report = TaskReport {
        chunk: args.chunk.clone(),
        frames_in_task: frames.len(),
        frames_skipped: skipped.len(),
        skipped_frames: skipped,
        threads_from: threads_from.to_string(),
        leftovers_removed: leftovers.iter().map(|path| path.display().to_string()).collect(),
    };
    Ok(Task { threads, report })
}

/// The run report with the task's fields beside the runner's.
pub fn report_json(run: &RunReport, task: Option<&TaskReport>) -> serde_json::Result<String> {
    #[derive(Serialize)]
    struct Combined<'a> {
        #[serde(flatten)]
        run: &'a RunReport,
        #[serde(flatten)]
        task: Option<&'a TaskReport>,
    }
    serde_json::to_string_pretty(&Combined { run, task })
}
