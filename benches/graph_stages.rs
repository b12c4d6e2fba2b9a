//! The four stages through the node graph against the core's `Frame`, side by side in one run.
//!
//! `cargo bench --bench graph_stages [-- --frames N --rounds R]` runs the stage nodes of the
//! example `stereo_exr_sequence.toml` (`backward_maps` → `synthesize` → `confidence` →
//! `diffuse`, alpha = 0.6, default parameters) with `interaxial_graph::run` over N frames (default 8) of the synthetic HD scene
//! (1920×1080, exact disparities), fed by a node that hands out the scene's planes and read by
//! a node that drops the new view. A frame's time runs from the source node to the sink node
//! (wall and CPU time of all threads), so it holds the stages and the runner's work between
//! them. Round by round (default 5) it alternates with N runs of the same four stages through
//! one `core::frame::Frame`. It prints the medians over the frames after the first (a frame of a
//! sequence; the graph's first frame, whose planes are all new, is shown apart) and the ratio
//! graph / `Frame` (target: at most 1.15).

#[path = "support/timing.rs"]
mod timing;

use std::borrow::Cow;
use std::path::Path;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Instant;

use interaxial_core::backward_map::BackwardMapParams;
use interaxial_core::frame::{Frame, FrameParams};
use interaxial_core::scene::SyntheticScene;
use interaxial_core::{Image, Plane};
use interaxial_graph::declaration::{Channels, NodeDeclaration, PortDeclaration, PortType};
use interaxial_graph::error::NodeError;
use interaxial_graph::node::{Catalog, NodeContext, NodeKind};
use interaxial_graph::pipeline::{Graph, LoadOptions, parse};
use interaxial_graph::run::{RunOptions, Silent, run};
use interaxial_graph::value::Value;
use timing::{count_arg, median_of_rounds, process_cpu_ns};

/// The example graph's alpha.
const ALPHA: f64 = 0.6;

/// When a frame left the source and reached the sink: (wall, CPU ns) each.
#[derive(Debug, Default)]
struct Stamps {
    source: Vec<(Instant, u64)>,
    sink: Vec<(Instant, u64)>,
}

static STAMPS: Mutex<Stamps> = Mutex::new(Stamps { source: Vec::new(), sink: Vec::new() });

fn stamp(of: fn(&mut Stamps) -> &mut Vec<(Instant, u64)>) {
    let mut stamps = STAMPS.lock().unwrap_or_else(PoisonError::into_inner);
    of(&mut stamps).push((Instant::now(), process_cpu_ns()));
}

/// The scene's views and disparities, handed out on every frame.
#[derive(Debug)]
struct Source {
    declaration: NodeDeclaration,
    values: Vec<(&'static str, Value)>,
}

impl NodeKind for Source {
    fn declaration(&self) -> &NodeDeclaration {
        &self.declaration
    }
    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        stamp(|stamps| &mut stamps.source);
        for (port, value) in &self.values {
            context.set_output(port, value.clone());
        }
        Ok(())
    }
}

/// Takes the new view and drops it.
#[derive(Debug)]
struct Sink(NodeDeclaration);

impl NodeKind for Sink {
    fn declaration(&self) -> &NodeDeclaration {
        &self.0
    }
    fn is_sink(&self) -> bool {
        true
    }
    fn run(&self, _context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        stamp(|stamps| &mut stamps.sink);
        Ok(())
    }
}

fn declaration(
    name: &'static str,
    inputs: Vec<PortDeclaration>,
    outputs: Vec<PortDeclaration>,
) -> NodeDeclaration {
    NodeDeclaration {
        type_name: Cow::Borrowed(name),
        label: Cow::Borrowed(name),
        doc: Cow::Borrowed("benchmark"),
        inputs: Cow::Owned(inputs),
        outputs: Cow::Owned(outputs),
        params: Cow::Owned(Vec::new()),
    }
}

/// The example graph's stages between the source and the sink, over `frames` frames.
fn graph(scene: &Scene, frames: usize) -> Graph {
    let image = PortType::Image(Channels::Any);
    let values = vec![
        ("left", Value::Image(Arc::clone(&scene.left))),
        ("right", Value::Image(Arc::clone(&scene.right))),
        ("disparity_left", Value::Disparity(Arc::clone(&scene.disparity_left))),
        ("disparity_right", Value::Disparity(Arc::clone(&scene.disparity_right))),
    ];
    let outputs = values
        .iter()
        .map(|(port, value)| PortDeclaration::required(port, value.port_type(), "scene"))
        .collect();
    let mut catalog = Catalog::builtin();
    catalog.add(Arc::new(Source { declaration: declaration("source", Vec::new(), outputs), values }));
    let sink_input = PortDeclaration::required("image", image, "the new view");
    catalog.add(Arc::new(Sink(declaration("sink", vec![sink_input], Vec::new()))));
    let options = LoadOptions { catalog: &catalog, overrides: &[], frames: None };
    parse(&stages(frames), "graph_stages.toml", Path::new("."), options).expect("the benchmark's graph")
}

/// The example `stereo_exr_sequence.toml` over `frames` frames, its `read` node replaced by
/// the source and its `write` node by the sink.
fn stages(frames: usize) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/stereo_exr_sequence.toml");
    let example = std::fs::read_to_string(path).expect("the example graph");
    let read = "type = \"read\"\npath = \"plates/shot010.####.exr\"";
    let (stages, _write) = example.split_once("[nodes.out]").expect("the example's write node");
    assert!(stages.contains(read) && stages.contains("frames = \"1-8\""), "the example changed");
    let stages = stages.replace(read, "type = \"source\"").replace("1-8", &format!("1-{frames}"));
    format!("{stages}[nodes.out]\ntype = \"sink\"\nimage = \"clean.image\"\n")
}

/// The HD scene's inputs.
struct Scene {
    left: Arc<Image>,
    right: Arc<Image>,
    disparity_left: Arc<Plane>,
    disparity_right: Arc<Plane>,
}

/// Per frame (wall ms, CPU ms) of a graph run over `frames` frames.
fn graph_frames(graph: &Graph, plan: &interaxial_graph::plan::Plan, frames: usize) -> Vec<(f64, f64)> {
    *STAMPS.lock().unwrap_or_else(PoisonError::into_inner) = Stamps::default();
    let outcome = run(graph, plan, &RunOptions::default(), &Silent).expect("a pool");
    assert!(outcome.ok(), "{:?}", outcome.first_error);
    let stamps = STAMPS.lock().unwrap_or_else(PoisonError::into_inner);
    assert_eq!((stamps.source.len(), stamps.sink.len()), (frames, frames));
    stamps
        .source
        .iter()
        .zip(&stamps.sink)
        .map(|((wall0, cpu0), (wall1, cpu1))| {
            ((*wall1 - *wall0).as_secs_f64() * 1e3, cpu1.saturating_sub(*cpu0) as f64 / 1e6)
        })
        .collect()
}

/// Per run (wall ms, CPU ms) of `frames` runs of one `Frame`; the first one allocates.
fn core_frames(scene: &Scene, frames: usize) -> Vec<(f64, f64)> {
    let params = FrameParams {
        maps: BackwardMapParams { alpha: ALPHA as f32, ..BackwardMapParams::DEFAULT },
        ..FrameParams::default()
    };
    let mut frame = Frame::new();
    (0..frames)
        .map(|_| {
            let (start, cpu) = (Instant::now(), process_cpu_ns());
            frame
                .run(&scene.left, &scene.right, &scene.disparity_left, &scene.disparity_right, &params)
                .expect("four stages");
            (start.elapsed().as_secs_f64() * 1e3, process_cpu_ns().saturating_sub(cpu) as f64 / 1e6)
        })
        .collect()
}

fn main() {
    let frames = count_arg("--frames", 8).max(2);
    let rounds = count_arg("--rounds", 5).max(1);
    let hd = SyntheticScene::new(1920, 1080).expect("HD scene");
    let scene = Scene {
        left: Arc::new(hd.left()),
        right: Arc::new(hd.right()),
        disparity_left: Arc::new(hd.disparity_left()),
        disparity_right: Arc::new(hd.disparity_right()),
    };
    let graph = graph(&scene, frames);
    let plan = interaxial_graph::plan::plan(&graph, &[], false).expect("a plan");
    // Per round: (graph's first frame, graph's later frames, Frame's later frames), each a median.
    let mut times: [Vec<(f64, f64)>; 4] = Default::default();
    for _ in 0..rounds {
        let graph_times = graph_frames(&graph, &plan, frames);
        // The run's pool threads end now; the CPU count sums live threads only.
        std::thread::sleep(std::time::Duration::from_millis(300));
        let core_times = core_frames(&scene, frames);
        times[0].push(graph_times[0]);
        times[1].push(median_of_rounds(&graph_times[1..]));
        times[2].push(core_times[0]);
        times[3].push(median_of_rounds(&core_times[1..]));
    }
    let [graph_first, graph_later, core_first, core_later] = times.map(|round| median_of_rounds(&round));
    println!("four stages, HD, alpha {ALPHA}: {frames} frames per run, median of {rounds} rounds\n");
    println!("| path | first frame (new planes) wall | CPU | later frames wall | CPU |");
    println!("|---|---:|---:|---:|---:|");
    for (name, first, later) in [
        ("graph (`interaxial_graph::run`)", graph_first, graph_later),
        ("core `Frame`", core_first, core_later),
    ] {
        println!(
            "| {name} | {:.1} ms | {:.1} ms | {:.1} ms | {:.1} ms |",
            first.0, first.1, later.0, later.1
        );
    }
    println!(
        "| ratio graph / `Frame` (target at most 1.15 for later frames) | {:.2} | {:.2} | **{:.2}** | {:.2} |",
        graph_first.0 / core_first.0,
        graph_first.1 / core_first.1,
        graph_later.0 / core_later.0,
        graph_later.1 / core_later.1
    );
}
