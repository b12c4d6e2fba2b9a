//! References at frame offsets (`"scene.left@-1"`): checked at their line and column, run
//! across frames with the shot's head held, chunked farm runs byte-identical to whole ones, and
//! peak memory that does not grow with the shot's length.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use interaxial_core::scene::SyntheticScene;
use interaxial_core::scene::sequence::SceneSequence;
use interaxial_graph::error::{ErrorKind, Origin};
use interaxial_graph::node::Catalog;
use interaxial_graph::pipeline::{self, Graph, LoadOptions};
use interaxial_graph::plan;
use interaxial_graph::run::{self, RunOptions, Silent};
use interaxial_graph::value::Value;

const WIDTH: usize = 48;
const HEIGHT: usize = 32;

/// A moving scene beside itself one frame earlier, written per frame, and the frame
/// difference reported by a `compare` node.
fn previous_frame_graph(frames: &str, (width, height): (usize, usize)) -> String {
    format!(
        r#"frames = "{frames}"

[nodes.scene]
type = "scene"
width = {width}
height = {height}
motion = "moving"

[nodes.pair]
type = "side_by_side"
left = "scene.left"
right = "scene.left@-1"

[nodes.change]
type = "compare"
image = "scene.left"
reference = "scene.left@-1"

[nodes.out]
type = "write"
image = "pair.image"
path = "out/pair.####.pfm"
"#
    )
}

fn parse(text: &str) -> Result<Graph, interaxial_graph::error::GraphError> {
    let catalog = Catalog::builtin();
    let options = LoadOptions { catalog: &catalog, overrides: &[], frames: None };
    pipeline::parse(text, "test.toml", Path::new("."), options)
}

/// The one problem of `text`: kind, line, column, message.
fn single_error(text: &str) -> (ErrorKind, usize, usize, String) {
    let err = parse(text).expect_err("the pipeline should be refused");
    assert_eq!(err.diagnostics.len(), 1, "{err}");
    let diagnostic = &err.diagnostics[0];
    let Origin::File { line, column } = diagnostic.origin else { panic!("no location: {err}") };
    (diagnostic.kind, line, column, diagnostic.message.clone())
}

#[test]
fn bad_offsets_are_located_at_their_reference() {
    let graph = previous_frame_graph("1-3", (WIDTH, HEIGHT));
    let line = graph.lines().position(|l| l.starts_with("right =")).unwrap() + 1;
    for (written, kind, words) in [
        ("scene.left@", ErrorKind::BadParameter, "whole number of frames"),
        ("scene.left@-x", ErrorKind::BadParameter, "`@-x`"),
        ("scene.left@1.5", ErrorKind::BadParameter, "`@1.5`"),
        ("scene.left@-65", ErrorKind::OutOfRange, "outside [-64, +64]"),
        ("scene.nothing@-1", ErrorKind::MissingPort, "has no output `nothing`"),
        ("nobody.left@-1", ErrorKind::MissingNode, "missing node `nobody`"),
    ] {
        let text = graph.replace("right = \"scene.left@-1\"", &format!("right = \"{written}\""));
        let (found, at_line, column, message) = single_error(&text);
        assert_eq!((found, at_line, column), (kind, line, 9), "{written}: {message}");
        assert!(message.contains(words) && message.contains("`right`"), "{written}: {message}");
    }
    for fine in ["scene.left@+1", "scene.left@0", "scene.left@64", "scene.left@-64"] {
        parse(&graph.replace("scene.left@-1\"\n\n[nodes.change]", &format!("{fine}\"\n\n[nodes.change]")))
            .unwrap_or_else(|err| panic!("{fine}: {err}"));
    }
}

/// Two diffusions reading each other: `a` reads `b` at `a_offset`, `b` reads `a` at `b_offset`.
fn loop_graph(a_offset: &str, b_offset: &str) -> String {
    format!(
        "frames = \"1-3\"\n[nodes.s]\ntype = \"scene\"\nwidth = 16\nheight = 8\n\
         [nodes.c]\ntype = \"confidence\"\nimage = \"s.left\"\nleft = \"s.left\"\nright = \"s.right\"\nmaps = \"m.maps\"\n\
         [nodes.m]\ntype = \"backward_maps\"\ndisparity_left = \"s.disparity_left\"\ndisparity_right = \"s.disparity_right\"\n\
         [nodes.a]\ntype = \"diffuse\"\nimage = \"b.image{a_offset}\"\nconfidence = \"c.confidence\"\n\
         [nodes.b]\ntype = \"diffuse\"\nimage = \"a.image{b_offset}\"\nconfidence = \"c.confidence\"\n\
         [nodes.out]\ntype = \"write\"\nimage = \"a.image\"\npath = \"out.####.pfm\"\n"
    )
}

#[test]
fn a_loop_through_an_earlier_frame_is_no_cycle_but_one_through_the_same_or_a_later_frame_is() {
    parse(&loop_graph("@-1", "")).unwrap_or_else(|err| panic!("{err}"));
    let (kind, _, _, message) = single_error(&loop_graph("@0", ""));
    assert_eq!(kind, ErrorKind::Cycle, "{message}");
    assert!(message.contains("`a` → `b` → `a`") || message.contains("`b` → `a` → `b`"), "{message}");
    let (kind, _, _, message) = single_error(&loop_graph("@+1", "@-2"));
    assert_eq!(kind, ErrorKind::Cycle, "{message}");
    assert!(message.contains("`b.image@+1`, a later frame, inside a loop"), "{message}");
}

#[test]
fn a_loop_at_the_shots_head_names_the_node_frame_and_reference() {
    let graph = parse(&loop_graph("@-1", "")).unwrap();
    let plan = plan::plan(&graph, &[], false).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let graph = Graph { base_dir: dir.path().to_owned(), ..graph };
    let outcome =
        run::run(&graph, &plan, &RunOptions { threads: Some(2), keep_going: false }, &Silent).unwrap();
    let error = outcome.first_error.expect("the first frame has no earlier result to read");
    assert_eq!(error.frame, Some(1));
    assert!(
        error.message.contains("on frame 1") && error.message.contains("`b.image@-1`"),
        "{}",
        error.message
    );
    assert!(std::fs::read_dir(dir.path()).unwrap().next().is_none(), "a failed run wrote files");
}

/// The requested `pair.image` and the `change` metrics of every frame of `frames`.
fn run_pairs(frames: &str, threads: usize) -> (BTreeMap<i64, Value>, BTreeMap<i64, f64>) {
    let text = previous_frame_graph(frames, (WIDTH, HEIGHT));
    let graph = parse(&text).unwrap();
    let mut pairs = BTreeMap::new();
    let mut changes = BTreeMap::new();
    for &frame in graph.frames.as_ref().unwrap().frames() {
        let one =
            Graph { frames: Some(interaxial_graph::frames::FrameRange::single(frame)), ..graph.clone() };
        let plan =
            plan::plan(&one, &["pair.image".to_owned(), "change.max_error".to_owned()], false).unwrap();
        let options = RunOptions { threads: Some(threads), keep_going: false };
        let outcome = run::run(&one, &plan, &options, &Silent).unwrap();
        assert!(outcome.ok(), "{:?}", outcome.first_error);
        pairs.insert(frame, outcome.outputs["pair.image"].clone());
        let Value::Scalar(change) = outcome.outputs["change.max_error"] else { panic!("no scalar") };
        changes.insert(frame, change);
    }
    (pairs, changes)
}

#[test]
fn an_offset_reads_the_earlier_frame_and_the_shots_head_holds_its_first_frame() {
    let (pairs, changes) = run_pairs("5-8", 2);
    let sequence = SceneSequence::from_still(SyntheticScene::new(WIDTH, HEIGHT).unwrap());
    for (&frame, pair) in &pairs {
        let Value::Image(pair) = pair else { panic!("not an image") };
        let previous = sequence.frame((frame - 1).max(5)).unwrap().left();
        let current = sequence.frame(frame).unwrap().left();
        for (x, y) in [(0, 0), (7, 11), (WIDTH - 1, HEIGHT - 1)] {
            assert_eq!(pair.plane(0).get(x, y), current.plane(0).get(x, y), "frame {frame} left half");
            assert_eq!(
                pair.plane(0).get(WIDTH + x, y),
                previous.plane(0).get(x, y),
                "frame {frame} right half"
            );
        }
    }
    assert_eq!(changes[&5], 0.0, "frame 5 is compared with itself (held head)");
    assert!(changes[&6] > 0.0 && changes[&8] > 0.0, "{changes:?}");
}

fn interaxial(dir: &Path, args: &[&str]) -> std::process::Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_interaxial"));
    command.current_dir(dir).env_remove("RAYON_NUM_THREADS").env_remove("CUE_THREADS");
    command.args(args).output().unwrap()
}

/// Every file of `folder` with its bytes.
fn files(folder: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut files = BTreeMap::new();
    for entry in std::fs::read_dir(folder).into_iter().flatten().map(Result::unwrap) {
        files.insert(entry.file_name().to_string_lossy().into_owned(), std::fs::read(entry.path()).unwrap());
    }
    files
}

#[test]
fn chunks_and_skip_existing_give_the_bytes_of_one_run() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("shot.toml"), previous_frame_graph("1-8", (WIDTH, HEIGHT))).unwrap();
    let out = dir.path().join("out");
    let whole = interaxial(dir.path(), &["run", "shot.toml", "--threads", "2"]);
    assert!(whole.status.success(), "{}", String::from_utf8_lossy(&whole.stderr));
    let reference = files(&out);
    assert_eq!(reference.len(), 8);
    std::fs::remove_dir_all(&out).unwrap();
    for chunk in ["1-3", "4-4", "5-8"] {
        let task = interaxial(dir.path(), &["run", "shot.toml", "--chunk", chunk, "--threads", "1"]);
        assert!(task.status.success(), "{chunk}: {}", String::from_utf8_lossy(&task.stderr));
        let written: Vec<String> = files(&out).into_keys().collect();
        let last = chunk.rsplit('-').next().unwrap().parse::<usize>().unwrap();
        assert_eq!(written.len(), last, "chunk {chunk} wrote {written:?}");
    }
    assert!(files(&out) == reference, "chunked outputs differ from one run");
    for frame in [1, 4, 5] {
        std::fs::remove_file(out.join(format!("pair.{frame:04}.pfm"))).unwrap();
    }
    let again = interaxial(dir.path(), &["run", "shot.toml", "--skip-existing"]);
    assert!(again.status.success(), "{}", String::from_utf8_lossy(&again.stderr));
    assert!(files(&out) == reference, "--skip-existing outputs differ from one run");
}

/// Frames of the memory test's shots (192×128: 295 kB an RGB image, above the allocator's
/// threshold for mapping its own pages, so the figure is the runner's, not fragmentation's).
const MEMORY_SIZE: (usize, usize) = (192, 128);

/// Runs the previous-frame graph over `INTERAXIAL_TEST_FRAMES` frames in this process and
/// prints its peak resident memory (kB). The child of [`peak_memory_does_not_grow_with_the_shot`].
#[test]
#[ignore = "the child process of the frame-offset memory test"]
fn previous_frame_shot_child() {
    let frames = std::env::var("INTERAXIAL_TEST_FRAMES").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let text = previous_frame_graph(&format!("1-{frames}"), MEMORY_SIZE);
    let catalog = Catalog::builtin();
    let options = LoadOptions { catalog: &catalog, overrides: &[], frames: None };
    let graph = pipeline::parse(&text, "memory.toml", dir.path(), options).unwrap();
    let plan = plan::plan(&graph, &[], false).unwrap();
    let outcome =
        run::run(&graph, &plan, &RunOptions { threads: Some(2), keep_going: false }, &Silent).unwrap();
    assert!(outcome.ok(), "{:?}", outcome.first_error);
    assert_eq!(outcome.report.frames.len(), frames.parse::<usize>().unwrap());
    let status = std::fs::read_to_string("/proc/self/status").unwrap();
    let peak = status.lines().find(|l| l.starts_with("VmHWM:")).unwrap();
    println!("peak {}", peak.split_whitespace().nth(1).unwrap());
}

fn peak_kb(frames: usize) -> u64 {
    let output = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "frame_offsets::previous_frame_shot_child", "--ignored", "--nocapture"])
        .args(["--test-threads=1"])
        .env("INTERAXIAL_TEST_FRAMES", frames.to_string())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&output.stderr));
    // The test harness prints `test … ... ` on the line the child's own line follows.
    let after = stdout.split("peak ").nth(1).expect("no peak figure");
    after.split_whitespace().next().unwrap().parse().unwrap()
}

/// An `@-1` graph over 200 frames peaks within 10% of the same graph over 20 (a runner
/// keeping every frame would hold 200 × 3 images of 295 kB, 177 MB more). What still grows
/// with the shot is the run report, one entry per frame, as without offsets.
#[test]
#[cfg(target_os = "linux")]
fn peak_memory_does_not_grow_with_the_shot() {
    let short = peak_kb(20);
    let long = peak_kb(200);
    println!("peak resident memory: 20 frames {short} kB, 200 frames {long} kB");
    assert!(long as f64 <= short as f64 * 1.10, "20 frames: {short} kB, 200 frames: {long} kB");
}

#[test]
fn compare_reports_the_flicker_of_the_error_from_the_previous_frame() {
    let text = format!(
        "frames = \"5-7\"\n[nodes.scene]\ntype = \"scene\"\nwidth = {WIDTH}\nheight = {HEIGHT}\nmotion = \"moving\"\n\
         [nodes.check]\ntype = \"compare\"\nimage = \"scene.left\"\nreference = \"scene.view\"\nflicker = \"on\"\n"
    );
    let graph = parse(&text).unwrap();
    let plan = plan::plan(&graph, &[], false).unwrap();
    let outcome =
        run::run(&graph, &plan, &RunOptions { threads: Some(2), keep_going: false }, &Silent).unwrap();
    assert!(outcome.ok(), "{:?}", outcome.first_error);
    let sequence = SceneSequence::from_still(SyntheticScene::new(WIDTH, HEIGHT).unwrap());
    let error = |frame: i64| {
        let scene = sequence.frame(frame).unwrap();
        let (left, view) = (scene.left(), scene.view(0.5).unwrap());
        let pairs = left.planes().iter().zip(view.planes()).flat_map(|(l, v)| l.data().iter().zip(v.data()));
        pairs.map(|(l, v)| f64::from(l - v)).collect::<Vec<f64>>()
    };
    let frames = &outcome.report.frames;
    assert_eq!(frames[0].metrics["check"].get("flicker"), None, "no flicker on the shot's first frame");
    for (report, frame) in frames[1..].iter().zip(6..) {
        let (now, before) = (error(frame), error(frame - 1));
        let mean_square =
            now.iter().zip(&before).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / now.len() as f64;
        let flicker = report.metrics["check"]["flicker"].unwrap();
        assert!((flicker - mean_square.sqrt()).abs() < 1e-6 && flicker > 0.0, "frame {frame}: {flicker}");
    }
}
