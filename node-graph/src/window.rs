//! Frames that read other frames. A graph with a reference at a frame offset
//! (`"plate.left@-1"`) runs as units — one node on one frame — each started once the units it
//! reads are done, a window of frames at a time:
//!
//! - A frame outside the shot's span (its first to last frame, whatever part of it a farm
//!   task runs) is read at the nearest end: at the shot's head `@-1` reads the first frame, as
//!   compositing hosts hold it. A loop through an earlier frame (a node reading its own past)
//!   has nothing to read there: that input is absent on those frames (an error naming the
//!   node, frame and reference when the input is required).
//! - Frames the run does not output (before a chunk, or between the frames `--skip-existing`
//!   left) are computed only as far as the window needs them: their nodes read inputs, and
//!   never write their files. So a chunked run gives the bytes of a whole one.
//! - Memory is bounded by the window, not the shot: output frames are expanded into units
//!   only a little ahead of the earliest unit still pending, units start only within one
//!   frame per worker (in the order frames can run) of it, and a unit is forgotten, its values
//!   dropped, once it is done, read by all its readers, and too far behind for any frame still
//!   to expand to read it ([`Window::horizon`]); the planes of its dropped values go to the
//!   run's pool ([`crate::pool`]). The ready units of the window run in parallel.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::time::Instant;

use rayon::prelude::*;

use crate::check::depends_on;
use crate::node::StagedFile;
use crate::pipeline::{Graph, Source};
use crate::plan::Plan;
use crate::pool::PlanePool;
use crate::run::{FrameFailure, FrameReport, FrameResults, Job, commit, record, run_node};
use crate::value::Value;

/// Whether a node the plan runs reads an input at a frame offset.
pub(crate) fn reads_other_frames(graph: &Graph, plan: &Plan) -> bool {
    largest_offset(graph, plan) > 0
}

/// The largest |offset| of an input a node the plan runs reads.
fn largest_offset(graph: &Graph, plan: &Plan) -> i64 {
    (0..graph.nodes.len())
        .filter(|&index| plan.is_active(index))
        .flat_map(|index| {
            plan.steps[index].needed_inputs.iter().filter_map(move |port| plan.inputs[index].get(port))
        })
        .map(|source| source.offset.abs())
        .max()
        .unwrap_or(0)
}

/// (node, frame, message) of a failure.
type Failure = (String, i64, String);

/// One node on one frame.
struct Unit {
    node: usize,
    frame: i64,
    /// The unit each needed input (in the plan's order) reads; `None` when absent on this frame.
    inputs: Vec<Option<usize>>,
    consumers: Vec<usize>,
    /// Inputs not done yet.
    waiting: usize,
    /// When it may start: its frame, or later when it reads a later frame.
    priority: i64,
    /// The position (in the run's frames) of the frame it is part of, `None` for a frame
    /// computed only for others.
    output: Option<usize>,
    done: bool,
    /// The first failure among it and its inputs.
    failure: Option<Failure>,
    /// Reads still to come, per output port.
    reads_left: BTreeMap<String, usize>,
    /// Its outputs, kept while reads may come.
    values: BTreeMap<String, Value>,
}

/// A frame the run outputs, while its units run.
struct Assembly {
    report: FrameReport,
    staged: Vec<StagedFile>,
    requested: BTreeMap<String, Value>,
    /// Units of it not done yet.
    remaining: usize,
    /// Whether all its units exist.
    expanded: bool,
    started: Option<Instant>,
}

/// The units alive, the output frames being assembled, and what decides which units exist.
struct Window<'g> {
    graph: &'g Graph,
    plan: &'g Plan,
    span: (i64, i64),
    units: HashMap<usize, Unit>,
    known: HashMap<(usize, i64), usize>,
    next_id: usize,
    pending: BTreeSet<(i64, usize)>,
    /// The output frames begun and not finished, by position.
    assemblies: HashMap<usize, Assembly>,
    /// The run's frames (`None` for a run without frame numbers), and which are finished.
    frames: &'g [Option<i64>],
    finished: Vec<bool>,
    positions: HashMap<i64, usize>,
    /// How far behind the next frame to expand a unit may still be read: the largest offset
    /// times one more than the number of nodes (a path through every node).
    horizon: i64,
}

/// Runs `frames` of a graph with references at frame offsets (see the module's docs).
pub(crate) fn run(job: &Job<'_>) -> FrameResults {
    let Job { graph, plan, frames, keep_going, progress, shared, .. } = *job;
    let numbered = frames.iter().any(Option::is_some);
    let outputs: Vec<i64> = frames.iter().map(|frame| frame.unwrap_or(0)).collect();
    let span = match (graph.span, numbered) {
        (Some(span), true) => span,
        _ => (outputs.iter().copied().min().unwrap_or(0), outputs.iter().copied().max().unwrap_or(0)),
    };
    let active = (0..graph.nodes.len()).filter(|&index| plan.is_active(index)).count() as i64;
    let mut window = Window {
        graph,
        plan,
        span,
        units: HashMap::new(),
        known: HashMap::new(),
        next_id: 0,
        pending: BTreeSet::new(),
        assemblies: HashMap::new(),
        frames,
        finished: vec![false; frames.len()],
        positions: outputs.iter().enumerate().map(|(position, &frame)| (frame, position)).collect(),
        horizon: largest_offset(graph, plan).saturating_mul(active + 1),
    };
    let mut order: Vec<usize> = (0..outputs.len()).collect();
    order.sort_by_key(|&position| outputs[position]);
    let mut to_expand = order.into_iter().peekable();
    let mut results: FrameResults = (0..frames.len()).map(|_| None).collect();
    let workers = i64::try_from(job.workers()).unwrap_or(1);
    let mut stopped = false;
    loop {
        // Expand output frames up to a little ahead of the earliest pending unit.
        while let Some(&position) = to_expand.peek() {
            let ahead = window.pending.first().map(|&(lowest, _)| lowest + workers + window.horizon);
            if ahead.is_some_and(|ahead| outputs[position] >= ahead) {
                break;
            }
            window.expand(outputs[position], position);
            to_expand.next();
        }
        let next_frame = to_expand.peek().map_or(i64::MAX, |&position| outputs[position]);
        window.forget(next_frame.saturating_sub(window.horizon), &shared.planes);
        let Some(&(lowest, _)) = window.pending.first() else { break };
        if stopped {
            break;
        }
        let batch: Vec<usize> = window
            .pending
            .range(..(lowest.saturating_add(workers), 0))
            .map(|&(_, id)| id)
            .filter(|id| window.units[id].waiting == 0)
            .collect();
        let sealed = next_frame.saturating_sub(window.horizon);
        let mut jobs = Vec::with_capacity(batch.len());
        for &id in &batch {
            window.pending.remove(&(window.units[&id].priority, id));
            match window.gather_inputs(id, sealed) {
                Ok(inputs) => jobs.push((id, window.units[&id].node, window.units[&id].frame, inputs)),
                Err(failure) => window.unit(id).failure = Some(failure),
            }
        }
        let ran: Vec<_> = job.install(|| {
            jobs.into_par_iter()
                .with_max_len(1)
                .map(|(id, node, frame, inputs)| {
                    (id, run_node(graph, plan, node, numbered.then_some(frame), inputs, shared))
                })
                .collect()
        });
        for (id, result) in ran {
            window.keep_result(id, result);
        }
        for &id in &batch {
            if let Some(position) = window.finish(id) {
                let Some(mut assembly) = window.assemblies.remove(&position) else { continue };
                commit(&mut assembly.report, &assembly.staged, &mut assembly.requested);
                assembly.report.ms = assembly.started.map_or(0.0, |at| at.elapsed().as_secs_f64() * 1000.0);
                stopped |= !assembly.report.ok && !keep_going;
                progress.frame_done(&assembly.report);
                shared.planes.frame_done();
                results[position] = Some((assembly.report, assembly.requested));
            }
        }
    }
    for assembly in window.assemblies.values() {
        for file in &assembly.staged {
            let _ = std::fs::remove_file(&file.staged);
        }
    }
    results
}

impl Assembly {
    fn new(frame: Option<i64>) -> Self {
        Self {
            report: FrameReport::empty(frame),
            staged: Vec::new(),
            requested: BTreeMap::new(),
            remaining: 0,
            expanded: false,
            started: None,
        }
    }
}

impl Window<'_> {
    /// The output frame at `position`, begun if it was not.
    fn assembly(&mut self, position: usize) -> &mut Assembly {
        let frame = self.frames[position];
        self.assemblies.entry(position).or_insert_with(|| Assembly::new(frame))
    }

    fn unit(&mut self, id: usize) -> &mut Unit {
        self.units.get_mut(&id).expect("a unit alive")
    }

    /// Makes every unit output frame `frame` (at `position`) needs.
    fn expand(&mut self, frame: i64, position: usize) {
        let active = (0..self.graph.nodes.len()).filter(|&index| self.plan.is_active(index));
        let mut stack: Vec<(usize, i64, bool)> = active.map(|node| (node, frame, false)).collect();
        while let Some((node, at, inputs_made)) = stack.pop() {
            if self.known.contains_key(&(node, at)) {
                continue;
            }
            let reads = self.reads(node, at);
            if inputs_made {
                self.create(node, at, &reads);
                continue;
            }
            stack.push((node, at, true));
            stack.extend(reads.iter().flatten().map(|&(source, source_at, _)| (source, source_at, false)));
        }
        self.assembly(position).expanded = true;
    }

    /// What `node` reads on `frame`: per needed input, the (node, frame, port) or `None`.
    fn reads(&self, node: usize, frame: i64) -> Vec<Option<(usize, i64, String)>> {
        let plan = self.plan;
        plan.steps[node]
            .needed_inputs
            .iter()
            .map(|port| {
                let source = plan.inputs[node].get(port)?;
                let at = source_frame(self.graph, node, source, frame, self.span)?;
                Some((source.node, at, source.port.clone()))
            })
            .collect()
    }

    fn create(&mut self, node: usize, frame: i64, reads: &[Option<(usize, i64, String)>]) {
        let id = self.next_id;
        self.next_id += 1;
        let mut unit = Unit {
            node,
            frame,
            inputs: Vec::with_capacity(reads.len()),
            consumers: Vec::new(),
            waiting: 0,
            priority: frame,
            output: self.positions.get(&frame).copied().filter(|&p| !self.finished[p]),
            done: false,
            failure: None,
            reads_left: BTreeMap::new(),
            values: BTreeMap::new(),
        };
        for read in reads {
            let source = read.as_ref().map(|(source, at, port)| {
                let source_id = self.known[&(*source, *at)];
                let upstream = self.unit(source_id);
                upstream.consumers.push(id);
                *upstream.reads_left.entry(port.clone()).or_default() += 1;
                let (done, priority) = (upstream.done, upstream.priority);
                unit.waiting += usize::from(!done);
                unit.priority = unit.priority.max(priority);
                source_id
            });
            unit.inputs.push(source);
        }
        if let Some(position) = unit.output {
            self.assembly(position).remaining += 1;
        }
        self.pending.insert((unit.priority, id));
        self.known.insert((node, frame), id);
        self.units.insert(id, unit);
    }

    /// The inputs of unit `id`, each moved out of its producer at its last read when that
    /// producer is `sealed` (before frame `sealed`: no reader is still to come); or why it
    /// cannot run (an input failed, or a required input is absent on its frame).
    fn gather_inputs(&mut self, id: usize, sealed: i64) -> Result<BTreeMap<String, Value>, Failure> {
        let graph = self.graph;
        let (node_index, frame, sources) = {
            let unit = &self.units[&id];
            (unit.node, unit.frame, unit.inputs.clone())
        };
        let node = &graph.nodes[node_index];
        if let Some(position) = self.units[&id].output {
            self.assembly(position).started.get_or_insert_with(Instant::now);
        }
        let mut inputs = BTreeMap::new();
        let mut failure = None;
        for (port, source) in self.plan.steps[node_index].needed_inputs.iter().zip(sources) {
            let Some(source) = source else {
                let required = node.declaration().input(port).is_some_and(|declared| declared.required);
                if required && failure.is_none() {
                    let reference =
                        node.inputs.get(port).map(|s| reference_text(graph, s)).unwrap_or_default();
                    let message = format!(
                        "input `{port}` reads `{reference}`, which loops back to `{}` before the shot's first frame: nothing to read on this frame",
                        node.name
                    );
                    failure = Some((node.name.clone(), frame, message));
                }
                continue;
            };
            let source_port = &self.plan.inputs[node_index][port].port;
            let upstream = self.unit(source);
            if let Some(upstream_failure) = &upstream.failure {
                failure.get_or_insert_with(|| upstream_failure.clone());
            }
            let left = upstream.reads_left.get_mut(source_port).map(|count| {
                *count = count.saturating_sub(1);
                *count
            });
            let value = match left == Some(0) && upstream.frame < sealed {
                true => upstream.values.remove(source_port),
                false => upstream.values.get(source_port).cloned(),
            };
            if let Some(value) = value {
                inputs.insert(port.clone(), value);
            }
        }
        match failure {
            Some(failure) => Err(failure),
            None => Ok(inputs),
        }
    }

    /// Keeps what unit `id` produced: in its frame's report when it is part of an output frame
    /// (else its staged files are removed: such a frame writes nothing), its values for
    /// its readers, the requested ones for the run's outputs.
    fn keep_result(&mut self, id: usize, result: crate::run::NodeResult) {
        let graph = self.graph;
        let (node, frame, output) = {
            let unit = &self.units[&id];
            (unit.node, unit.frame, unit.output)
        };
        let mut context_frame = (FrameReport::empty(None), Vec::new());
        let (report, staged) = match output {
            Some(position) => {
                let assembly = self.assembly(position);
                (&mut assembly.report, &mut assembly.staged)
            }
            None => (&mut context_frame.0, &mut context_frame.1),
        };
        let outputs = record(graph, report, staged, result);
        let failure = match outputs.is_none() {
            true => Some(report.error.as_ref().map(|error| error.message.clone()).unwrap_or_default()),
            false => None,
        };
        for file in &context_frame.1 {
            let _ = std::fs::remove_file(&file.staged);
        }
        for (port, value) in outputs.into_iter().flatten() {
            if let Some(position) = output {
                let labels = self.plan.requested.iter().filter(|(i, p, _)| *i == node && *p == port);
                for (_, _, label) in labels {
                    self.assembly(position).requested.insert(label.clone(), value.clone());
                }
            }
            // Kept even with no reader yet: one may come until the unit is sealed.
            self.unit(id).values.insert(port, value);
        }
        if let Some(message) = failure {
            self.unit(id).failure = Some((graph.nodes[node].name.clone(), frame, message));
        }
    }

    /// Marks unit `id` done, tells its consumers, and returns the output frame it completed.
    fn finish(&mut self, id: usize) -> Option<usize> {
        let unit = self.unit(id);
        unit.done = true;
        let (consumers, output, failure) = (unit.consumers.clone(), unit.output, unit.failure.clone());
        for consumer in consumers {
            if let Some(consumer) = self.units.get_mut(&consumer) {
                consumer.waiting = consumer.waiting.saturating_sub(1);
            }
        }
        let position = output?;
        let assembly = self.assembly(position);
        if let (Some((node, frame, message)), None) = (failure, &assembly.report.error) {
            assembly.report.ok = false;
            let message = format!("on frame {frame}: {message}");
            assembly.report.error = Some(FrameFailure { node, message });
        }
        assembly.remaining -= 1;
        if assembly.remaining > 0 || !assembly.expanded {
            return None;
        }
        self.finished[position] = true;
        Some(position)
    }

    /// Drops the values no reader is left for, and forgets the units done with, among the
    /// units before frame `sealed` (no unit still to be made reads them).
    fn forget(&mut self, sealed: i64, pool: &PlanePool) {
        let mut gone = Vec::new();
        for (&id, unit) in self.units.iter_mut().filter(|(_, unit)| unit.frame < sealed) {
            let reads_left = &unit.reads_left;
            let (kept, dead): (BTreeMap<_, _>, BTreeMap<_, _>) = std::mem::take(&mut unit.values)
                .into_iter()
                .partition(|(port, _)| reads_left.get(port).is_some_and(|&left| left > 0));
            unit.values = kept;
            dead.into_values().for_each(|value| pool.recycle(value));
            if unit.done && unit.values.is_empty() && unit.reads_left.values().all(|&left| left == 0) {
                gone.push(id);
            }
        }
        for id in gone {
            if let Some(unit) = self.units.remove(&id) {
                self.known.remove(&(unit.node, unit.frame));
            }
        }
    }
}

/// `node.port@-1`, as the pipeline wrote it.
fn reference_text(graph: &Graph, source: &Source) -> String {
    format!("{}.{}{}", graph.nodes[source.node].name, source.port, source.at_offset())
}

/// The frame `reader` reads `source` at on `frame`: clamped into the shot's `span`, or `None`
/// for a loop back to the reader before the span.
fn source_frame(graph: &Graph, reader: usize, source: &Source, frame: i64, span: (i64, i64)) -> Option<i64> {
    let wanted = frame.saturating_add(source.offset);
    if (span.0..=span.1).contains(&wanted) {
        return Some(wanted);
    }
    match depends_on(graph, source.node, reader) {
        true => None,
        false => Some(wanted.clamp(span.0, span.1)),
    }
}
