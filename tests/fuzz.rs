//! Property tests on hostile input (`proptest`): mutated bytes of a small valid stereo EXR,
//! mutated pipeline files, random frame patterns and ranges. Each property holds for every case:
//! no panic, no abort, and an error that says where the problem is (the file, or a line and
//! column). A few hundred cases each by default; `INTERAXIAL_FUZZ_CASES` sets the count (see
//! the README). The EXR cases run in a child process capped at 1 GiB of address space, so an
//! unbounded allocation fails the test instead of the machine.

use std::path::Path;
use std::process::Command;

use interaxial_graph::error::Origin;
use interaxial_graph::frames::{FramePattern, FrameRange, MAX_FRAME_WIDTH};
use interaxial_graph::node::Catalog;
use interaxial_graph::pipeline::{self, LoadOptions};
use interaxial_io::{ExrFile, Image, NukeDisparity, Plane, StereoWriteOptions, read_image, write_stereo};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

/// Cases per property: `INTERAXIAL_FUZZ_CASES`, else `default`.
fn cases(default: u32) -> u32 {
    std::env::var("INTERAXIAL_FUZZ_CASES").ok().and_then(|text| text.parse().ok()).unwrap_or(default)
}

fn runner(cases: u32) -> TestRunner {
    TestRunner::new(Config { cases, failure_persistence: None, ..Config::default() })
}

/// A small valid stereo EXR with disparity layers: 12 × 6, ZIP, f16 colour and f32 disparity.
fn seed_exr(path: &Path) -> Vec<u8> {
    let left = Image::from_fn(12, 6, 3, |c, x, y| ((x * 5 + y * 3 + c) % 7) as f32 / 7.0);
    let right = Image::from_fn(12, 6, 3, |c, x, y| ((x * 3 + y * 5 + c) % 7) as f32 / 7.0);
    let plane = Plane::from_fn(12, 6, |x, _| x as f32 * 0.25);
    let disparity =
        NukeDisparity { d_l: plane.clone(), d_r: plane.clone(), dy_l: plane.clone(), dy_r: plane };
    write_stereo(path, &left, &right, Some(&disparity), &StereoWriteOptions::default()).unwrap();
    std::fs::read(path).unwrap()
}

/// Edits of a file: bytes overwritten (position as a fraction of the length, to reach the
/// header and the pixel data alike), then an optional cut.
fn mutations() -> impl Strategy<Value = (Vec<(f64, u8)>, Option<f64>)> {
    (prop::collection::vec((0.0..1.0f64, any::<u8>()), 1..12), prop::option::of(0.0..1.0f64))
}

fn mutate(seed: &[u8], (edits, cut): &(Vec<(f64, u8)>, Option<f64>)) -> Vec<u8> {
    let mut bytes = seed.to_vec();
    for &(at, value) in edits {
        // Headers are the first few hundred bytes: half of the edits land there.
        let span = if value % 2 == 0 { bytes.len().min(400) } else { bytes.len() };
        let index = ((at * span as f64) as usize).min(bytes.len() - 1);
        bytes[index] = value;
    }
    if let Some(fraction) = cut {
        bytes.truncate((fraction * bytes.len() as f64) as usize);
    }
    bytes
}

/// Reads mutated copies of the seed EXR; each read succeeds or fails with an error naming the
/// file. Run by [`mutated_exr_files_are_read_or_refused_in_bounded_memory`] in a capped child.
#[test]
#[ignore = "run in a memory-capped child process by mutated_exr_files_are_read_or_refused_in_bounded_memory"]
fn mutated_exr_child() {
    let dir = tempfile::tempdir().unwrap();
    let seed = seed_exr(&dir.path().join("seed.exr"));
    let path = dir.path().join("mutated.exr");
    runner(cases(256))
        .run(&mutations(), |mutation| {
            std::fs::write(&path, mutate(&seed, &mutation)).unwrap();
            for result in [ExrFile::read(&path).map(drop), read_image(&path).map(drop)] {
                if let Err(err) = result {
                    prop_assert_eq!(err.path(), path.as_path(), "{}", err);
                    prop_assert!(err.to_string().starts_with(&path.display().to_string()), "{}", err);
                }
            }
            Ok(())
        })
        .unwrap();
    println!("fuzzed EXR reads passed");
}

#[test]
fn mutated_exr_files_are_read_or_refused_in_bounded_memory() {
    let output = Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 1048576 && exec \"$0\" \"$@\"")
        .arg(std::env::current_exe().unwrap())
        .args(["fuzz::mutated_exr_child", "--exact", "--ignored", "--nocapture", "--test-threads=1"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success() && stdout.contains("fuzzed EXR reads passed"),
        "the child failed, crashed or ran out of memory ({:?}):\n{stdout}\n{}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
}

/// A pipeline file that passes the checker, to mutate.
const SEED_PIPELINE: &str = r#"frames = "1-3"
threads = 2

[nodes.in]
type = "read"
path = "plates/shot_%V.####.png"

[nodes.disp]
type = "match"
left = "in.left"
right = "in.right"
max_disparity = 16

[nodes.maps]
type = "backward_maps"
disparity_left = "disp.disparity_left"
disparity_right = "disp.disparity_right"
alpha = 0.5

[nodes.view]
type = "synthesize"
left = "in.left"
right = "in.right"
maps = "maps.maps"

[nodes.out]
type = "write"
image = "view.image"
path = "out/right.%04d.exr"
"#;

/// Text edits: characters replaced, inserted or removed at fractions of the length.
fn text_edits() -> impl Strategy<Value = Vec<(f64, u8, char)>> {
    let interesting = prop::sample::select(vec![
        '"', '=', '[', ']', '.', '#', '%', '\n', ' ', '-', '0', '9', 'x', '{', '}', ',', '\'', '\\', 'é',
    ]);
    let character = prop_oneof![interesting, any::<char>()];
    prop::collection::vec((0.0..1.0f64, 0..3u8, character), 1..8)
}

fn edit_text(seed: &str, edits: &[(f64, u8, char)]) -> String {
    let mut chars: Vec<char> = seed.chars().collect();
    for &(at, operation, character) in edits {
        let index = ((at * chars.len() as f64) as usize).min(chars.len().saturating_sub(1));
        match operation {
            0 if !chars.is_empty() => chars[index] = character,
            1 => chars.insert(index, character),
            _ if !chars.is_empty() => drop(chars.remove(index)),
            _ => {}
        }
    }
    chars.into_iter().collect()
}

#[test]
fn mutated_pipeline_files_give_located_errors_and_never_panic() {
    let catalog = Catalog::builtin();
    let parse = |text: &str| {
        let options = LoadOptions { catalog: &catalog, overrides: &[], frames: None };
        pipeline::parse(text, "fuzz.toml", Path::new("."), options)
    };
    assert!(parse(SEED_PIPELINE).is_ok(), "the seed is valid");
    runner(cases(512))
        .run(&text_edits(), |edits| {
            let text = edit_text(SEED_PIPELINE, &edits);
            if let Err(err) = parse(&text) {
                prop_assert!(!err.diagnostics.is_empty());
                for diagnostic in &err.diagnostics {
                    let located = matches!(diagnostic.origin, Origin::File { line, column } if line >= 1 && column >= 1);
                    prop_assert!(located, "{:?} has no line:column in\n{}", diagnostic, text);
                }
            }
            Ok(())
        })
        .unwrap();
}

/// Pattern text built from the pieces that matter to the parser.
fn pattern_text() -> impl Strategy<Value = String> {
    let piece = prop_oneof![
        Just("#".to_owned()),
        Just("%".to_owned()),
        Just("%d".to_owned()),
        Just("%V".to_owned()),
        Just("%v".to_owned()),
        Just("%%".to_owned()),
        (0u64..u64::MAX).prop_map(|width| format!("%0{width}d")),
        (0usize..80).prop_map(|width| format!("%{width}d")),
        (1usize..80).prop_map(|width| "#".repeat(width)),
        prop::sample::select(vec!["shot.", "/", "_", "-", ".exr", "a"]).prop_map(str::to_owned),
        any::<char>().prop_map(String::from),
    ];
    prop::collection::vec(piece, 0..8).prop_map(|pieces| pieces.concat())
}

#[test]
fn frame_patterns_parse_or_refuse_and_render_within_the_width_limit() {
    runner(cases(1024))
        .run(&(pattern_text(), any::<i64>()), |(text, frame)| {
            if let Ok(pattern) = FramePattern::parse(&text) {
                let rendered = pattern.render(Some(frame), None);
                // Each placeholder prints at most MAX_FRAME_WIDTH characters (or the number).
                prop_assert!(rendered.len() <= text.len() * (MAX_FRAME_WIDTH + 21), "{}", rendered);
            }
            Ok(())
        })
        .unwrap();
}

#[test]
fn frame_ranges_parse_or_refuse_without_panicking() {
    let item = prop_oneof![
        any::<i64>().prop_map(|n| n.to_string()),
        (any::<i32>(), any::<i32>()).prop_map(|(a, b)| format!("{a}-{b}")),
        (any::<i16>(), any::<i16>(), any::<i64>()).prop_map(|(a, b, s)| format!("{a}-{b}x{s}")),
        (any::<i64>(), any::<i64>(), any::<i64>()).prop_map(|(a, b, s)| format!("{a}-{b}:{s}")),
        prop::collection::vec(prop::sample::select(b"-0123456789x:, ".to_vec()), 0..12)
            .prop_map(|bytes| String::from_utf8(bytes).expect("ASCII")),
    ];
    runner(cases(1024))
        .run(&prop::collection::vec(item, 1..4), |items| {
            let text = items.join(",");
            if let Ok(range) = FrameRange::parse(&text) {
                prop_assert!(range.frames().len() <= 4_000_000, "{} frames", range.frames().len());
                let unique: std::collections::HashSet<&i64> = range.frames().iter().collect();
                prop_assert_eq!(unique.len(), range.frames().len(), "duplicates are removed");
            }
            Ok(())
        })
        .unwrap();
}
