//! The runner: executes a [`Plan`] over frames on rayon's pool.
//!
//! Frames run one after the other, and within a frame the nodes of one wave (independent of
//! each other) run concurrently. A value is given up as soon as its last reader ran, so a frame
//! holds only what is still needed, and its planes go to the run's pool, from which the next
//! stage (of this frame or the next) takes the planes it writes ([`crate::pool`]). A frame's
//! `write` nodes stage complete temporary files; they are renamed into place only when the
//! whole frame succeeded, and removed otherwise.

use std::collections::{BTreeMap, HashSet};
use std::sync::Arc;
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use interaxial_core::{Image, Plane};

use crate::declaration::NodeDeclaration;
use crate::error::{FrameError, NodeError};
use crate::node::{NodeContext, Shortcut, StagedFile};
use crate::other_frames::{OtherFrames, Shared};
use crate::pipeline::Graph;
use crate::plan::{Action, Plan};
use crate::pool::PlanePool;
use crate::value::Value;

/// The most worker threads a run may ask for (a pipeline file's `threads`, `--threads`).
pub const MAX_THREADS: usize = 1024;

/// How to run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Worker threads; `None` or `Some(0)` = one per core.
    pub threads: Option<usize>,
    /// Record a failing frame and go on, instead of stopping the run.
    pub keep_going: bool,
}

/// Told about every finished frame (a progress bar, log lines).
pub trait Progress: Sync {
    /// The run is about to start `total` frames.
    fn start(&self, total: usize) {
        let _ = total;
    }
    /// A frame finished.
    fn frame_done(&self, report: &FrameReport);
}

/// Ignores progress.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Progress for Silent {
    fn frame_done(&self, _report: &FrameReport) {}
}

/// What one node did on one frame.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct NodeReport {
    /// The node's name.
    pub node: String,
    /// Its type.
    #[serde(rename = "type")]
    pub type_name: String,
    /// `ran`, `shortcut` or `failed`.
    pub status: &'static str,
    /// Wall time in milliseconds.
    pub ms: f64,
    /// Short-cuts it took at run time.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
    /// Signs that its result may be wrong.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

/// What one frame did.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FrameReport {
    /// The frame number (`null` for a run without frame numbers).
    pub frame: Option<i64>,
    /// Whether every node succeeded and every output was written.
    pub ok: bool,
    /// Why it failed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<FrameFailure>,
    /// Wall time in milliseconds.
    pub ms: f64,
    /// The nodes that ran, in execution order.
    pub nodes: Vec<NodeReport>,
    /// `compare` results: node → metric → value (PSNR of identical images is `null`).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub metrics: BTreeMap<String, BTreeMap<String, Option<f64>>>,
    /// The files this frame wrote.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub written: Vec<String>,
}

impl FrameReport {
    /// The report of a frame nothing has run on yet.
    pub(crate) fn empty(frame: Option<i64>) -> Self {
        Self {
            frame,
            ok: true,
            error: None,
            ms: 0.0,
            nodes: Vec::new(),
            metrics: BTreeMap::new(),
            written: Vec::new(),
        }
    }
}

/// A failure, for the report.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FrameFailure {
    /// The node that failed.
    pub node: String,
    /// Why.
    pub message: String,
}

/// Per node type and node: total time over all frames.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct NodeTotal {
    /// The node's type.
    #[serde(rename = "type")]
    pub type_name: String,
    /// Frames it ran on.
    pub frames: usize,
    /// Total milliseconds.
    pub total_ms: f64,
    /// Mean milliseconds per frame.
    pub mean_ms: f64,
}

/// A warning or a note of a run, once per node and message.
#[derive(Debug, Clone, Serialize, PartialEq, Eq)]
pub struct Remark {
    /// The node that made it.
    pub node: String,
    /// What it says.
    pub message: String,
    /// On how many frames the node made it.
    pub frames: usize,
}

impl Remark {
    /// The line for the user: `warning: node `diffuse`: … (on 3 frames)`; `kind` is
    /// `warning` or `note`.
    pub fn line(&self, kind: &str) -> String {
        let count = if self.frames > 1 { format!(" (on {} frames)", self.frames) } else { String::new() };
        format!("{kind}: node `{}`: {}{count}", self.node, self.message)
    }
}

/// The remarks `of` each node report of `frames`, once per node and message, in the order
/// they were first made, each with the number of frames that made it.
fn remarks<'r>(frames: &'r [FrameReport], of: impl Fn(&'r NodeReport) -> &'r [String]) -> Vec<Remark> {
    let mut remarks: Vec<Remark> = Vec::new();
    for frame in frames {
        let mut in_frame: HashSet<(&str, &str)> = HashSet::new();
        for node in &frame.nodes {
            for message in of(node) {
                if !in_frame.insert((&node.node, message)) {
                    continue;
                }
                match remarks.iter_mut().find(|remark| remark.node == node.node && remark.message == *message)
                {
                    Some(remark) => remark.frames += 1,
                    None => {
                        remarks.push(Remark { node: node.node.clone(), message: message.clone(), frames: 1 })
                    }
                }
            }
        }
    }
    remarks
}

/// The run report (`--report run.json`).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct RunReport {
    /// The pipeline file.
    pub pipeline: String,
    /// Worker threads used.
    pub threads: usize,
    /// Frames attempted.
    pub frames_total: usize,
    /// Frames that failed.
    pub frames_failed: usize,
    /// Frames not started because an earlier frame failed (without `--keep-going`).
    pub frames_not_run: usize,
    /// Wall time of the whole run.
    pub ms: f64,
    /// Per node: totals over the frames.
    pub nodes: BTreeMap<String, NodeTotal>,
    /// The nodes the plan left out or replaced by short-cuts, and why (as `--explain` says).
    pub planned: BTreeMap<String, String>,
    /// Every warning of the nodes (their result may be wrong), once per node and message.
    pub warnings: Vec<Remark>,
    /// Every note of the nodes (a short-cut taken at run time), once per node and message.
    pub notes: Vec<Remark>,
    /// Every frame, in frame-range order.
    pub frames: Vec<FrameReport>,
}

impl RunReport {
    /// One line per warning, then per note, for the user (stderr).
    pub fn remark_lines(&self) -> impl Iterator<Item = String> + '_ {
        let warnings = self.warnings.iter().map(|remark| remark.line("warning"));
        warnings.chain(self.notes.iter().map(|remark| remark.line("note")))
    }
}

/// The result of a run.
#[derive(Debug)]
pub struct RunOutcome {
    /// The report.
    pub report: RunReport,
    /// The first failure, when a frame failed.
    pub first_error: Option<FrameError>,
    /// The requested outputs of the last frame that succeeded (`node.port` → value).
    pub outputs: BTreeMap<String, Value>,
}

impl RunOutcome {
    /// Whether every frame succeeded.
    pub fn ok(&self) -> bool {
        self.first_error.is_none() && self.report.frames_not_run == 0
    }
}

/// Why a run could not start.
#[derive(Debug, thiserror::Error)]
#[error("cannot start {threads} worker threads: {reason}")]
pub struct StartError {
    threads: usize,
    reason: String,
}

/// Runs `plan` over the graph's frames (or once, without frame numbers).
pub fn run(
    graph: &Graph,
    plan: &Plan,
    options: &RunOptions,
    progress: &dyn Progress,
) -> Result<RunOutcome, StartError> {
    let threads = options.threads.or(graph.threads).unwrap_or(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|err| StartError { threads, reason: err.to_string() })?;
    let frames: Vec<Option<i64>> = match &graph.frames {
        Some(range) => range.frames().iter().copied().map(Some).collect(),
        None => vec![None],
    };
    progress.start(frames.len());
    let started = Instant::now();
    let shared = crate::other_frames::Shared::new(graph, plan);
    let keep_going = options.keep_going;
    let job = Job { graph, plan, frames: &frames, pool: Some(&pool), keep_going, progress, shared: &shared };
    let results = match crate::window::reads_other_frames(graph, plan) {
        true => crate::window::run(&job),
        false => frames_apart(&job),
    };
    let frames_not_run = results.iter().filter(|result| result.is_none()).count();
    let mut outputs = BTreeMap::new();
    let mut reports = Vec::new();
    for (report, frame_outputs) in results.into_iter().flatten() {
        if report.ok {
            outputs = frame_outputs;
        }
        reports.push(report);
    }
    let first_error = reports.iter().find_map(|report| {
        report.error.as_ref().map(|failure| FrameError {
            frame: report.frame,
            node: failure.node.clone(),
            message: failure.message.clone(),
        })
    });
    let mut totals: BTreeMap<String, NodeTotal> = BTreeMap::new();
    for node_report in reports.iter().flat_map(|report| &report.nodes) {
        let total = totals.entry(node_report.node.clone()).or_insert_with(|| NodeTotal {
            type_name: node_report.type_name.clone(),
            frames: 0,
            total_ms: 0.0,
            mean_ms: 0.0,
        });
        total.frames += 1;
        total.total_ms += node_report.ms;
        total.mean_ms = total.total_ms / total.frames as f64;
    }
    let report = RunReport {
        pipeline: graph.file.clone(),
        threads: pool.current_num_threads(),
        frames_total: frames.len(),
        frames_failed: reports.iter().filter(|report| !report.ok).count(),
        frames_not_run,
        ms: millis(started),
        nodes: totals,
        planned: planned(graph, plan),
        warnings: remarks(&reports, |node| &node.warnings),
        notes: remarks(&reports, |node| &node.notes),
        frames: reports,
    };
    Ok(RunOutcome { report, first_error, outputs })
}

/// What each frame gave (`None`: not run, the run stopped), in the order of `frames`.
pub(crate) type FrameResults = Vec<Option<(FrameReport, BTreeMap<String, Value>)>>;

/// The frames of a run and how to run them.
pub(crate) struct Job<'a> {
    pub graph: &'a Graph,
    pub plan: &'a Plan,
    pub frames: &'a [Option<i64>],
    /// The pool to run on; `None`: the pool this runs in (a node asking for another frame).
    pub pool: Option<&'a rayon::ThreadPool>,
    /// Whether a failed frame leaves the others to run.
    pub keep_going: bool,
    pub progress: &'a dyn Progress,
    /// What nodes reading other frames on demand share.
    pub shared: &'a Arc<Shared>,
}

impl Job<'_> {
    /// Runs `work` on the job's pool.
    pub(crate) fn install<R: Send>(&self, work: impl FnOnce() -> R + Send) -> R {
        match self.pool {
            Some(pool) => pool.install(work),
            None => work(),
        }
    }

    /// The number of workers.
    pub(crate) fn workers(&self) -> usize {
        self.pool.map_or_else(rayon::current_num_threads, rayon::ThreadPool::current_num_threads).max(1)
    }
}

/// Runs frames that read no other frame, one at a time. Within a frame the nodes of a wave run
/// in parallel and the stages are parallel inside, so a second frame in flight would add its
/// working set to the peak memory for little speed; and one frame at a time hands each
/// frame's dead planes to the next one's stages through the run's pool ([`crate::pool`]).
fn frames_apart(job: &Job<'_>) -> FrameResults {
    let Job { graph, plan, frames, keep_going, progress, shared, .. } = *job;
    let mut results: FrameResults = Vec::with_capacity(frames.len());
    let mut stopped = false;
    for &frame in frames {
        if stopped {
            results.push(None);
            continue;
        }
        let (report, outputs) = job.install(|| run_frame(graph, plan, frame, shared));
        shared.planes.frame_done();
        stopped = !report.ok && !keep_going;
        progress.frame_done(&report);
        results.push(Some((report, outputs)));
    }
    results
}

fn planned(graph: &Graph, plan: &Plan) -> BTreeMap<String, String> {
    let mut planned = BTreeMap::new();
    for (node, step) in graph.nodes.iter().zip(&plan.steps) {
        match &step.action {
            Action::Run => {}
            Action::Skip { reason } => {
                planned.insert(node.name.clone(), format!("skipped: {reason}"));
            }
            Action::Shortcut { reason, .. } => {
                planned.insert(node.name.clone(), format!("short-cut: {reason}"));
            }
        }
    }
    planned
}

fn millis(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1000.0
}

/// The values of one frame, keyed by `(node, output)`, with how many reads each has left.
struct FrameValues {
    values: BTreeMap<(usize, String), Value>,
    readers: BTreeMap<(usize, String), usize>,
}

impl FrameValues {
    /// The value for one reader: moved out when this is its last read (so a node that owns
    /// the only reference may reuse its buffers, e.g. diffusion in place), shared otherwise.
    fn for_reader(&mut self, key: &(usize, String)) -> Option<Value> {
        if self.readers.get(key) == Some(&1) {
            self.values.remove(key)
        } else {
            self.values.get(key).cloned()
        }
    }

    /// A value was read once; after its last read, its planes go to `pool`.
    fn read(&mut self, key: &(usize, String), pool: &PlanePool) {
        if let Some(count) = self.readers.get_mut(key) {
            *count = count.saturating_sub(1);
            if *count == 0
                && let Some(value) = self.values.remove(key)
            {
                pool.recycle(value);
            }
        }
    }
}

/// What a node produced on a frame.
pub(crate) struct NodeResult {
    index: usize,
    outputs: Vec<(String, Value)>,
    report: NodeReport,
    metrics: Vec<(String, f64)>,
    staged: Vec<StagedFile>,
    error: Option<NodeError>,
}

pub(crate) fn run_frame(
    graph: &Graph,
    plan: &Plan,
    frame: Option<i64>,
    shared: &Arc<Shared>,
) -> (FrameReport, BTreeMap<String, Value>) {
    let started = Instant::now();
    let mut values = FrameValues { values: BTreeMap::new(), readers: plan.readers.clone() };
    let mut report = FrameReport::empty(frame);
    let mut staged: Vec<StagedFile> = Vec::new();
    let mut requested = BTreeMap::new();
    'waves: for wave in &plan.waves {
        let jobs: Vec<(usize, BTreeMap<String, Value>)> = wave
            .iter()
            .map(|&index| {
                let inputs = plan.steps[index]
                    .needed_inputs
                    .iter()
                    .filter_map(|port| {
                        let source = plan.inputs[index].get(port)?;
                        let value = values.for_reader(&(source.node, source.port.clone()))?;
                        Some((port.clone(), value))
                    })
                    .collect();
                (index, inputs)
            })
            .collect();
        let results: Vec<NodeResult> = jobs
            .into_par_iter()
            .map(|(index, inputs)| run_node(graph, plan, index, frame, inputs, shared))
            .collect();
        for &index in wave {
            for port in &plan.steps[index].needed_inputs {
                if let Some(source) = plan.inputs[index].get(port) {
                    values.read(&(source.node, source.port.clone()), &shared.planes);
                }
            }
        }
        for result in results {
            let index = result.index;
            let Some(outputs) = record(graph, &mut report, &mut staged, result) else { continue };
            for (port, value) in outputs {
                let key = (index, port);
                for (_, _, label) in plan.requested.iter().filter(|(i, p, _)| (*i, p) == (key.0, &key.1)) {
                    requested.insert(label.clone(), value.clone());
                }
                match values.readers.get(&key).is_some_and(|&count| count > 0) {
                    true => drop(values.values.insert(key, value)),
                    false => shared.planes.recycle(value),
                }
            }
        }
        if !report.ok {
            break 'waves;
        }
    }
    commit(&mut report, &staged, &mut requested);
    report.ms = millis(started);
    (report, requested)
}

/// Adds a node's result to its frame's report and staged files; its outputs when it succeeded.
pub(crate) fn record(
    graph: &Graph,
    report: &mut FrameReport,
    staged: &mut Vec<StagedFile>,
    result: NodeResult,
) -> Option<Vec<(String, Value)>> {
    let node = &graph.nodes[result.index];
    report.nodes.push(result.report);
    staged.extend(result.staged);
    if let Some(error) = result.error {
        report.ok = false;
        report.error = Some(FrameFailure { node: node.name.clone(), message: error.message });
        return None;
    }
    if !result.metrics.is_empty() {
        report.metrics.insert(
            node.name.clone(),
            result.metrics.into_iter().map(|(k, v)| (k, v.is_finite().then_some(v))).collect(),
        );
    }
    Some(result.outputs)
}

/// Ends a frame: its staged files moved into place when it succeeded; otherwise removed, with
/// whatever it had moved already, and its requested outputs dropped.
pub(crate) fn commit(
    report: &mut FrameReport,
    staged: &[StagedFile],
    requested: &mut BTreeMap<String, Value>,
) {
    if report.ok {
        for file in staged {
            match std::fs::rename(&file.staged, &file.target) {
                Ok(()) => report.written.push(file.target.display().to_string()),
                Err(err) => {
                    report.ok = false;
                    report.error = Some(FrameFailure {
                        node: "write".into(),
                        message: format!("{}: cannot move into place: {err}", file.target.display()),
                    });
                }
            }
        }
    }
    if !report.ok {
        for file in staged {
            let _ = std::fs::remove_file(&file.staged);
        }
        for written in report.written.drain(..) {
            let _ = std::fs::remove_file(written);
        }
        requested.clear();
    }
}

pub(crate) fn run_node(
    graph: &Graph,
    plan: &Plan,
    index: usize,
    frame: Option<i64>,
    inputs: BTreeMap<String, Value>,
    shared: &Arc<Shared>,
) -> NodeResult {
    let node = &graph.nodes[index];
    let step = &plan.steps[index];
    let started = Instant::now();
    let at_frame;
    let params = match node.kind.takes_keys() || !node.params.is_animated() {
        true => &node.params,
        false => {
            at_frame = node.params.at_frame(frame);
            &at_frame
        }
    };
    let mut context =
        NodeContext::new(&node.name, frame, params, &graph.base_dir, &step.demanded_outputs, inputs);
    context.other_frames = Some(OtherFrames::new(shared, index));
    context.pool = Some(Arc::clone(&shared.planes));
    let (status, result) = match &step.action {
        Action::Shortcut { outputs, .. } => {
            ("shortcut", apply_shortcuts(&mut context, outputs, node.declaration()))
        }
        _ => ("ran", run_guarded(node.kind.as_ref(), &mut context)),
    };
    let result = result.and_then(|()| {
        for port in &step.demanded_outputs {
            if !context.outputs().iter().any(|(name, _)| name == port) {
                return Err(NodeError::new(format!("produced no `{port}`")));
            }
        }
        Ok(())
    });
    let error = result.err().map(|error| with_input_files(error, graph, index, frame));
    // The inputs the node did not keep: their planes go to the pool when this was their end.
    for (_, value) in std::mem::take(&mut context.inputs) {
        shared.planes.recycle(value);
    }
    NodeResult {
        index,
        report: NodeReport {
            node: node.name.clone(),
            type_name: node.declaration().type_name.to_string(),
            status: if error.is_some() { "failed" } else { status },
            ms: millis(started),
            notes: std::mem::take(&mut context.notes),
            warnings: std::mem::take(&mut context.warnings),
        },
        metrics: std::mem::take(&mut context.metrics),
        staged: std::mem::take(&mut context.staged),
        outputs: context.take_outputs(),
        error,
    }
}

/// A size mismatch between a node's inputs, with the files its inputs were read from (so the
/// message names the file at fault, not only the node).
fn with_input_files(mut error: NodeError, graph: &Graph, index: usize, frame: Option<i64>) -> NodeError {
    let size_mismatch = std::error::Error::source(&error)
        .and_then(|source| source.downcast_ref::<interaxial_core::CoreError>())
        .is_some_and(|core| matches!(core, interaxial_core::CoreError::SizeMismatch { .. }));
    if !size_mismatch {
        return error;
    }
    let files: Vec<String> = graph.nodes[index]
        .inputs
        .iter()
        .filter_map(|(port, source)| {
            let upstream = &graph.nodes[source.node];
            let what = upstream.kind.describe(&upstream.params, frame, &graph.base_dir)?;
            Some(format!("`{port}` from node `{}`, which {what}", upstream.name))
        })
        .collect();
    if !files.is_empty() {
        error.message = format!("{} ({})", error.message, files.join("; "));
    }
    error
}

/// Runs a node; a panic inside it (a bug) fails the frame with a message instead of ending
/// the whole run.
fn run_guarded(kind: &dyn crate::node::NodeKind, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| kind.run(context))).unwrap_or_else(|panic| {
        let what = panic
            .downcast_ref::<&str>()
            .map(|text| (*text).to_owned())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".to_owned());
        Err(NodeError::new(format!("internal error (please report): {what}")))
    })
}

fn apply_shortcuts(
    context: &mut NodeContext<'_>,
    shortcuts: &[Shortcut],
    declaration: &NodeDeclaration,
) -> Result<(), NodeError> {
    for shortcut in shortcuts {
        match shortcut {
            Shortcut::PassThrough { output, input } => {
                let value = context.required(input)?.clone();
                context.set_output(output, value);
            }
            Shortcut::Constant { output, like, value } => {
                let port_type = declaration
                    .output(output)
                    .map(|port| port.port_type)
                    .ok_or_else(|| NodeError::new(format!("no output `{output}`")))?;
                let (width, height) = context
                    .required(like)?
                    .size()
                    .ok_or_else(|| NodeError::new(format!("input `{like}` has no size")))?;
                let plane = Plane::filled(width, height, *value);
                let filled = Value::plane_of(port_type, plane)
                    .unwrap_or_else(|| Value::Image(Arc::new(Image::zeros(width, height, 1))));
                context.set_output(output, filled);
            }
        }
    }
    Ok(())
}
