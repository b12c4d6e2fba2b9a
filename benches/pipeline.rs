//! Benchmarks of each stage and the whole pipeline on the synthetic HD scene: 1920×1080,
//! a new view at alpha = 0.5 from the exact disparities, the block matcher searching
//! disparities 0..=144, the default matcher searching the range it estimates.
//!
//! `four_stages_hd` is a frame of a sequence: backward maps, synthesis, confidence and
//! in-place diffusion into the planes of the previous frame (`Frame`, the steady state of a
//! sequence); `four_stages_hd_allocating` is a lone frame, its planes allocated anew.
//!
//! Run with `cargo bench --bench pipeline`; the README's performance section lists the
//! figures and the machine they came from.
//!
//! Besides divan's wall-clock table, the run ends with the CPU time of all threads per
//! iteration (Linux, from `/proc/self/stat`): on a shared machine wall-clock times grow with
//! the load, the work done does not. On an idle machine the wall time of a stage lies between
//! its CPU time divided by the cores and its CPU time.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{LazyLock, Mutex};

use divan::{Bencher, black_box};
use interaxial_core::backward_map::{BackwardMapParams, BackwardMaps, backward_maps};
use interaxial_core::border_fill::fill_border_strips;
use interaxial_core::confidence::{ConfidenceParams, Detection, confidence};
use interaxial_core::diffusion::{DiffusionParams, Scheme, diffuse};
use interaxial_core::frame::{Frame, FrameParams};
use interaxial_core::matcher::{DisparityPair, MatchMethod, MatchParams, block_match, match_auto};
use interaxial_core::refine::{Refinement, refine_pair};
use interaxial_core::scene::SyntheticScene;
use interaxial_core::search_range::estimate_range;
use interaxial_core::synthesis::{Synthesis, synthesize};
use interaxial_core::{Image, Plane};

const WIDTH: usize = 1920;
const HEIGHT: usize = 1080;
const ALPHA: f32 = 0.5;
/// The matcher setting for HD frames.
const MAX_DISPARITY: usize = 144;

/// The scene and every stage's input, computed once.
struct Fixture {
    left: Image,
    right: Image,
    disparity_left: Plane,
    disparity_right: Plane,
    maps: BackwardMaps,
    synthesis: Synthesis,
    confidence: Plane,
}

static HD: LazyLock<Fixture> = LazyLock::new(|| {
    let scene = SyntheticScene::new(WIDTH, HEIGHT).expect("HD scene");
    let (left, right) = (scene.left(), scene.right());
    let (disparity_left, disparity_right) = (scene.disparity_left(), scene.disparity_right());
    let maps = backward_maps(&disparity_left, &disparity_right, &map_params()).expect("backward maps");
    let synthesis = synthesize(&left, &right, &maps).expect("synthesis");
    let confidence =
        confidence(&synthesis.image, &left, &right, &maps, &ConfidenceParams::DEFAULT).expect("confidence");
    Fixture { left, right, disparity_left, disparity_right, maps, synthesis, confidence }
});

fn map_params() -> BackwardMapParams {
    BackwardMapParams { alpha: ALPHA, ..BackwardMapParams::DEFAULT }
}

fn match_params() -> MatchParams {
    MatchParams { max_disparity: MAX_DISPARITY, ..MatchParams::DEFAULT }
}

fn main() {
    divan::main();
    let lines = CPU_TIMES.lock().map(|lines| lines.join("\n")).unwrap_or_default();
    if !lines.is_empty() {
        println!("\nCPU time of all threads per iteration\n{lines}");
    }
}

/// One line per benchmark, printed after divan's table.
static CPU_TIMES: Mutex<Vec<String>> = Mutex::new(Vec::new());

/// CPU seconds used so far by all threads of this process, when the OS tells.
fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are the 12th and 13th.
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// Runs `work` under divan and records its CPU time per iteration.
fn bench_with_cpu_time<T>(bencher: Bencher, name: &str, work: impl Fn() -> T + Sync) {
    let iterations = AtomicU64::new(0);
    let start = process_cpu_seconds();
    bencher.bench(|| {
        iterations.fetch_add(1, Ordering::Relaxed);
        work()
    });
    if let (Some(start), Some(end)) = (start, process_cpu_seconds()) {
        let count = iterations.load(Ordering::Relaxed).max(1) as f64;
        let line = format!("  {name:<32} {:8.1} ms", 1e3 * (end - start) / count);
        if let Ok(mut lines) = CPU_TIMES.lock() {
            lines.push(line);
        }
    }
}

#[divan::bench(sample_count = 20)]
fn backward_maps_hd(bencher: Bencher) {
    let f = &*HD;
    bench_with_cpu_time(bencher, "backward_maps_hd", || {
        backward_maps(black_box(&f.disparity_left), &f.disparity_right, &map_params()).unwrap()
    });
}

#[divan::bench(sample_count = 20)]
fn synthesize_hd(bencher: Bencher) {
    let f = &*HD;
    bench_with_cpu_time(bencher, "synthesize_hd", || {
        synthesize(black_box(&f.left), &f.right, &f.maps).unwrap()
    });
}

/// Both detections: `consistent` (the default) and the paper's.
#[divan::bench(sample_count = 20, args = ["consistent", "paper"])]
fn confidence_hd(bencher: Bencher, detection: &str) {
    let f = &*HD;
    let params =
        ConfidenceParams { detection: Detection::from_name(detection).unwrap(), ..ConfidenceParams::DEFAULT };
    let name = format!("confidence_hd/{detection}");
    bench_with_cpu_time(bencher, &name, || {
        confidence(black_box(&f.synthesis.image), &f.left, &f.right, &f.maps, &params).unwrap()
    });
}

#[divan::bench(sample_count = 20, args = [Scheme::Paper, Scheme::Stable])]
fn diffuse_hd(bencher: Bencher, scheme: Scheme) {
    let f = &*HD;
    let params = DiffusionParams { scheme, ..DiffusionParams::DEFAULT };
    let name = format!("diffuse_hd/{scheme}");
    bench_with_cpu_time(bencher, &name, || {
        diffuse(black_box(&f.synthesis.image), &f.confidence, &params).unwrap()
    });
}

fn frame_params() -> FrameParams {
    FrameParams { maps: map_params(), ..FrameParams::default() }
}

/// Backward maps, synthesis, confidence and diffusion (in place on the synthesized view)
/// from given disparities into `frame`.
fn four_stages(f: &Fixture, frame: &mut Frame, disparity_left: &Plane, disparity_right: &Plane) {
    frame.run(&f.left, &f.right, disparity_left, disparity_right, &frame_params()).unwrap();
}

/// The four stages on a frame of a sequence (target: 40 ms): the planes of the previous
/// frame are reused ([`Frame`]), as when frames are processed one after another.
#[divan::bench(sample_count = 20)]
fn four_stages_hd(bencher: Bencher) {
    let f = &*HD;
    let frame = Mutex::new(Frame::new());
    bench_with_cpu_time(bencher, "four_stages_hd", || {
        let mut frame = frame.lock().unwrap();
        four_stages(f, &mut frame, black_box(&f.disparity_left), &f.disparity_right);
    });
}

/// The four stages on a lone frame: every plane allocated (and its pages first touched) anew.
#[divan::bench(sample_count = 20)]
fn four_stages_hd_allocating(bencher: Bencher) {
    let f = &*HD;
    bench_with_cpu_time(bencher, "four_stages_hd_allocating", || {
        let mut frame = Frame::new();
        four_stages(f, &mut frame, black_box(&f.disparity_left), &f.disparity_right);
        frame
    });
}

/// The block matcher at max disparity 144 (target: 250 ms).
#[divan::bench(sample_count = 10)]
fn block_match_hd(bencher: Bencher) {
    let f = &*HD;
    bench_with_cpu_time(bencher, "block_match_hd", || {
        block_match(black_box(&f.left), &f.right, &match_params()).unwrap()
    });
}

/// The default matcher as a shot runs it (target: 500 ms): the range estimated on a coarse
/// level, semi-global matching over it, then the default refinement (weighted median, then
/// sub-pixel disparities).
#[divan::bench(sample_count = 10)]
fn default_match_refine_hd(bencher: Bencher) {
    let f = &*HD;
    bench_with_cpu_time(bencher, "default_match_refine_hd", || {
        let (matched, _) =
            match_auto(black_box(&f.left), &f.right, MatchMethod::DEFAULT, &MatchParams::DEFAULT).unwrap();
        refine_pair(&f.left, &f.right, matched.pair, Refinement::DEFAULT).unwrap()
    });
}

/// The colour fill of the border strips on the default matcher's refined HD maps (target:
/// a few tens of ms). The input copy is part of each iteration (about 2 ms).
#[divan::bench(sample_count = 10)]
fn border_fill_hd(bencher: Bencher) {
    static REFINED: LazyLock<DisparityPair> = LazyLock::new(|| {
        let f = &*HD;
        let (matched, _) =
            match_auto(&f.left, &f.right, MatchMethod::DEFAULT, &MatchParams::DEFAULT).expect("matched");
        refine_pair(&f.left, &f.right, matched.pair, Refinement::WeightedMedian).expect("refined")
    });
    let f = &*HD;
    let pair = &*REFINED;
    bench_with_cpu_time(bencher, "border_fill_hd", || {
        fill_border_strips(black_box(&f.left), &f.right, pair.clone()).unwrap()
    });
}

/// The automatic range alone.
#[divan::bench(sample_count = 10)]
fn estimate_range_hd(bencher: Bencher) {
    let f = &*HD;
    bench_with_cpu_time(bencher, "estimate_range_hd", || {
        estimate_range(black_box(&f.left), &f.right).unwrap()
    });
}

/// The matcher's cost does not grow with the window (running box sums): 960×540 scene, max
/// disparity 72, windows 5, 9 and 21.
#[divan::bench(sample_count = 10, args = [5, 9, 21])]
fn block_match_window_960(bencher: Bencher, window: usize) {
    static SCENE: LazyLock<(Image, Image)> = LazyLock::new(|| {
        let scene = SyntheticScene::new(960, 540).expect("960x540 scene");
        (scene.left(), scene.right())
    });
    let (left, right) = &*SCENE;
    let params = MatchParams { window, max_disparity: 72, ..MatchParams::DEFAULT };
    let name = format!("block_match_window_960/{window}");
    bench_with_cpu_time(bencher, &name, || block_match(black_box(left), right, &params).unwrap());
}

/// Matcher, then the four stages on its disparities: the `--match` pipeline.
#[divan::bench(sample_count = 10)]
fn pipeline_with_matcher_hd(bencher: Bencher) {
    let f = &*HD;
    bench_with_cpu_time(bencher, "pipeline_with_matcher_hd", || {
        let pair = block_match(black_box(&f.left), &f.right, &match_params()).unwrap();
        let mut frame = Frame::new();
        four_stages(f, &mut frame, &pair.left, &pair.right);
        frame
    });
}

/// The matcher's post-processing (`refine = weighted_median`) on both matched maps of the HD
/// scene (target: 100 ms). The input copy is part of each iteration (about 2 ms).
#[divan::bench(sample_count = 10)]
fn refine_hd(bencher: Bencher) {
    static MATCHED: LazyLock<DisparityPair> = LazyLock::new(|| {
        let f = &*HD;
        block_match(&f.left, &f.right, &match_params()).expect("matched disparities")
    });
    let f = &*HD;
    let pair = &*MATCHED;
    bench_with_cpu_time(bencher, "refine_hd", || {
        refine_pair(black_box(&f.left), &f.right, pair.clone(), Refinement::WeightedMedian).unwrap()
    });
}
