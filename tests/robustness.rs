//! Hostile and mistaken input found by fuzzing, each refused with an error that names the file
//! (or the pipeline file's line and column) instead of a crash, an abort on allocation or an
//! error blamed on the output: EXR headers edited one attribute at a time, devices given as
//! inputs, frame patterns too wide to print, runs stopped by a signal. Cases that would
//! allocate without bound run the tool in a child process capped at 1 GiB of address space.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use interaxial_core::scene::SyntheticScene;
use interaxial_io::{ExrFile, Image, NukeDisparity, Plane, StereoWriteOptions, read_image, write_stereo};

use crate::support::shared_data;

/// Address space of a capped child, in kB.
const CHILD_ADDRESS_SPACE_KB: u64 = 1 << 20;

/// `interaxial ARGS` in `dir`, in a child process capped at [`CHILD_ADDRESS_SPACE_KB`].
fn capped_interaxial(dir: &Path, args: &[&str]) -> Output {
    Command::new("sh")
        .current_dir(dir)
        .arg("-c")
        .arg(format!("ulimit -v {CHILD_ADDRESS_SPACE_KB} && exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_interaxial"))
        .args(args)
        .env_remove("RAYON_NUM_THREADS")
        .output()
        .unwrap()
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// Asserts that the tool failed with exit code 1 (not a crash) and said `what` about `file`.
fn assert_refused(output: &Output, file: &str, what: &str) {
    let message = stderr(output);
    assert_eq!(output.status.code(), Some(1), "{:?}: {message}", output.status);
    assert!(message.contains(file) && message.contains(what), "{message:?} lacks {file:?} or {what:?}");
}

/// A `width × height` stereo EXR with noisy views and Nuke disparity layers (ZIP, f16 colour).
fn stereo_exr(path: &Path, (width, height): (usize, usize)) {
    let noise = |c: usize, x: usize, y: usize| ((x * 7919 + y * 104_729 + c * 31) % 251) as f32 / 250.0;
    let left = Image::from_fn(width, height, 3, noise);
    let right = Image::from_fn(width, height, 3, |c, x, y| noise(c, x + 1, y));
    let zeros = Plane::zeros(width, height);
    let disparity =
        NukeDisparity { d_l: zeros.clone(), d_r: zeros.clone(), dy_l: zeros.clone(), dy_r: zeros };
    write_stereo(path, &left, &right, Some(&disparity), &StereoWriteOptions::default()).unwrap();
}

/// The byte range of the value of the first header's attribute `name` of type `type_name`.
fn attribute_value(bytes: &[u8], name: &str, type_name: &str) -> std::ops::Range<usize> {
    let key = format!("{name}\0{type_name}\0");
    let start = bytes.windows(key.len()).position(|w| w == key.as_bytes()).expect("the attribute exists");
    let size_at = start + key.len();
    let size = i32::from_le_bytes(bytes[size_at..size_at + 4].try_into().unwrap()) as usize;
    size_at + 4..size_at + 4 + size
}

/// A copy of the EXR `source` as `target` with one attribute's value replaced (same length).
fn edited(source: &Path, target: &Path, name: &str, type_name: &str, value: &[u8]) -> PathBuf {
    let mut bytes = std::fs::read(source).unwrap();
    let range = attribute_value(&bytes, name, type_name);
    assert_eq!(range.len(), value.len(), "{name} keeps its size");
    bytes[range].copy_from_slice(value);
    std::fs::write(target, bytes).unwrap();
    target.to_owned()
}

fn window(corners: [i32; 4]) -> Vec<u8> {
    corners.iter().flat_map(|c| c.to_le_bytes()).collect()
}

#[test]
fn a_huge_display_window_is_refused_before_anything_is_allocated() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.exr");
    stereo_exr(&good, (16, 8));
    for (name, corners) in [("wide.exr", [0, 0, 65535, 65535]), ("tall.exr", [0, 0, 2047, 99520])] {
        edited(&good, &dir.path().join(name), "displayWindow", "box2i", &window(corners));
        let synth =
            capped_interaxial(dir.path(), &["synth", "--input", name, "--alpha", "0.5", "--out", "o.exr"]);
        assert_refused(&synth, name, "is too large (at most 32768 pixels a side and 67108864 pixels)");
        std::fs::write(
            dir.path().join("read.toml"),
            format!("[nodes.in]\ntype = \"read\"\npath = \"{name}\"\n\n[nodes.out]\ntype = \"write\"\nimage = \"in.image\"\npath = \"o.png\"\n"),
        )
        .unwrap();
        let run = capped_interaxial(dir.path(), &["run", "read.toml"]);
        assert_refused(&run, name, "is too large");
    }
    assert!(!dir.path().join("o.exr").exists() && !dir.path().join("o.png").exists());
}

#[test]
fn unsupported_compression_is_refused_before_the_pixels_are_allocated() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.exr");
    stereo_exr(&good, (512, 8));
    // HTJ2K (10) with 65535 rows: 1.3 GB of pixels that a 100 kB file was allowed to announce.
    let htj2k = edited(&good, &dir.path().join("htj2k.exr"), "compression", "compression", &[10]);
    let tall = window([0, 0, 511, 65534]);
    edited(&htj2k, &htj2k, "dataWindow", "box2i", &tall);
    edited(&htj2k, &htj2k, "displayWindow", "box2i", &tall);
    let synth =
        capped_interaxial(dir.path(), &["synth", "--input", "htj2k.exr", "--alpha", "0.5", "--out", "o.exr"]);
    assert_refused(&synth, "htj2k.exr", "uses ht j2k 256 compression, which is not supported");
}

#[test]
fn invalid_input_headers_are_refused_naming_the_input() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.exr");
    stereo_exr(&good, (16, 8));
    // A scan-line file (the stereo one is tiled, where a random line order is allowed).
    let scan_lines = shared_data().join("openexr/Beachball/singlepart.0001.exr");
    let cases: [(&Path, &str, &str, Vec<u8>, &str); 4] = [
        (&good, "pixelAspectRatio", "float", f32::INFINITY.to_le_bytes().to_vec(), "pixel aspect ratio"),
        (&good, "screenWindowWidth", "float", (-1.0f32).to_le_bytes().to_vec(), "screen window width"),
        (&scan_lines, "lineOrder", "lineOrder", vec![2], "unspecified line order in scan line images"),
        (
            &good,
            "displayWindow",
            "box2i",
            window([2047, 1555, 0, 0]),
            "displayWindow (2047, 1555)–(0, 0) is inverted",
        ),
    ];
    for (source, name, type_name, value, what) in cases {
        let path = edited(source, &dir.path().join(format!("{name}.exr")), name, type_name, &value);
        let err = ExrFile::read(&path).unwrap_err();
        assert_eq!(err.path(), path, "{err}");
        assert!(err.to_string().contains(what), "{name}: {err}");
    }
    // Through the tool, the input is named and no output is written.
    let synth = capped_interaxial(
        dir.path(),
        &["synth", "--input", "pixelAspectRatio.exr", "--alpha", "0.5", "--out", "new_view.exr"],
    );
    assert_refused(&synth, "pixelAspectRatio.exr", "pixel aspect ratio");
    assert!(!stderr(&synth).contains("new_view.exr"), "{}", stderr(&synth));
    assert!(!dir.path().join("new_view.exr").exists());
}

#[cfg(unix)]
#[test]
fn devices_pipes_and_folders_are_not_read_as_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let zero = dir.path().join("zero.exr");
    std::os::unix::fs::symlink("/dev/zero", &zero).unwrap();
    let synth =
        capped_interaxial(dir.path(), &["synth", "--input", "zero.exr", "--alpha", "0.5", "--out", "o.exr"]);
    assert_refused(&synth, "zero.exr", "not a regular file");
    for name in ["zero.pfm", "zero.png"] {
        std::os::unix::fs::symlink("/dev/zero", dir.path().join(name)).unwrap();
        let err = read_image(&dir.path().join(name)).unwrap_err();
        assert!(err.to_string().contains("not a regular file"), "{name}: {err}");
    }
    let folder = dir.path().join("folder.exr");
    std::fs::create_dir(&folder).unwrap();
    let err = read_image(&folder).unwrap_err();
    assert_eq!(err.path(), folder);
    assert!(err.to_string().contains("not a regular file"), "{err}");
    let fifo = dir.path().join("fifo.exr");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let err = read_image(&fifo).unwrap_err();
    assert!(err.to_string().contains("not a regular file"), "a pipe is refused, not waited on: {err}");
}

#[test]
fn frame_placeholders_too_wide_to_print_are_refused_at_their_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    stereo_exr(&dir.path().join("in.0001.exr"), (16, 8));
    let pipelines = [
        (
            "write.toml",
            "[nodes.scene]\ntype = \"scene\"\nwidth = 16\nheight = 8\n\n[nodes.out]\ntype = \"write\"\nimage = \"scene.left\"\npath = \"out/left.%4294967296d.png\"\n",
            "6:8",
        ),
        (
            "read.toml",
            "frames = \"1\"\n\n[nodes.in]\ntype = \"read\"\npath = \"in.%65536d.exr\"\n\n[nodes.out]\ntype = \"write\"\nimage = \"in.left\"\npath = \"o.####.png\"\n",
            "3:8",
        ),
        (
            "template.toml",
            "frames = \"1\"\n\n[nodes.in]\ntype = \"read\"\npath = \"in.####.exr\"\n\n[nodes.out]\ntype = \"write\"\nimage = \"in.left\"\npath = \"o.####.exr\"\ntemplate = \"in.%0100000d.exr\"\n",
            "7:8",
        ),
    ];
    for (file, text, at) in pipelines {
        std::fs::write(dir.path().join(file), text).unwrap();
        for args in [vec!["run", file, "--explain"], vec!["run", file]] {
            let output = capped_interaxial(dir.path(), &args);
            let message = stderr(&output);
            assert_eq!(output.status.code(), Some(2), "{args:?}: {message}");
            assert!(message.contains(&format!("{file}:{at}")), "{args:?}: {message}");
            assert!(message.contains("is too wide (at most 32 digits)"), "{args:?}: {message}");
        }
    }
    assert!(!dir.path().join("out").exists());
}

/// A pipeline whose frames stage a file early (`left`) and write another late (`view`), so
/// that a temporary file exists for most of each frame.
fn slow_pipeline(dir: &Path) {
    let text = "frames = \"1-50\"\n\n[nodes.scene]\ntype = \"scene\"\nwidth = 640\nheight = 360\n\n\
        [nodes.left]\ntype = \"write\"\nimage = \"scene.left\"\npath = \"out/left.####.exr\"\n\n\
        [nodes.maps]\ntype = \"backward_maps\"\ndisparity_left = \"scene.disparity_left\"\n\
        disparity_right = \"scene.disparity_right\"\nalpha = 0.5\n\n\
        [nodes.view]\ntype = \"synthesize\"\nleft = \"scene.left\"\nright = \"scene.right\"\nmaps = \"maps.maps\"\n\n\
        [nodes.out]\ntype = \"write\"\nimage = \"view.image\"\npath = \"out/view.####.exr\"\n";
    std::fs::write(dir.join("slow.toml"), text).unwrap();
}

fn hidden_files(folder: &Path) -> Vec<String> {
    let Ok(entries) = std::fs::read_dir(folder) else { return Vec::new() };
    entries
        .map(|entry| entry.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|name| name.starts_with('.'))
        .collect()
}

#[cfg(unix)]
#[test]
fn a_run_stopped_by_sigterm_or_sigint_removes_its_temporary_files() {
    use std::os::unix::process::ExitStatusExt as _;
    for (signal, number) in [("TERM", 15), ("INT", 2)] {
        let dir = tempfile::tempdir().unwrap();
        slow_pipeline(dir.path());
        let out = dir.path().join("out");
        let mut run = Command::new(env!("CARGO_BIN_EXE_interaxial"))
            .current_dir(dir.path())
            .args(["run", "slow.toml", "--threads", "1"])
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let started = Instant::now();
        while hidden_files(&out).is_empty() {
            assert!(started.elapsed() < Duration::from_secs(120), "no temporary file appeared");
            assert!(run.try_wait().unwrap().is_none(), "the run ended before it was stopped");
            std::thread::sleep(Duration::from_millis(1));
        }
        let kill = Command::new("kill").args([format!("-{signal}"), run.id().to_string()]).status().unwrap();
        assert!(kill.success());
        let status = run.wait().unwrap();
        assert_eq!(status.signal(), Some(number), "SIG{signal}: ended as the signal ends it: {status:?}");
        assert_eq!(hidden_files(&out), Vec::<String>::new(), "SIG{signal} left temporary files");
    }
}

#[test]
fn a_later_run_removes_the_nested_temporary_files_a_killed_run_left() {
    let dir = tempfile::tempdir().unwrap();
    let text = "frames = \"1-2\"\n\n[nodes.scene]\ntype = \"scene\"\nwidth = 16\nheight = 8\n\n\
        [nodes.out]\ntype = \"write\"\nimage = \"scene.left\"\npath = \"out/left.####.exr\"\n";
    std::fs::write(dir.path().join("p.toml"), text).unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    let left = [
        ".left.0001.exr.partial-4000000.exr",
        "..left.0001.exr.partial-4000000.exr.AbC123.partial",
        "..left.0002.exr.partial-17.exr.zz9Xy0.partial",
    ];
    for name in left {
        std::fs::write(out.join(name), b"half a file").unwrap();
    }
    // Another output's temporaries and look-alikes are not this run's to remove.
    let kept = [".right.0001.exr.partial-4000000.exr", "..left.0001.exr.partial-x.exr.AbC123.partial"];
    for name in kept {
        std::fs::write(out.join(name), b"keep").unwrap();
    }
    let run = capped_interaxial(dir.path(), &["run", "p.toml", "--report", "r.json"]);
    assert_eq!(run.status.code(), Some(0), "{}", stderr(&run));
    let mut hidden = hidden_files(&out);
    hidden.sort();
    assert_eq!(hidden, kept.iter().rev().map(|s| s.to_string()).collect::<Vec<_>>());
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("r.json")).unwrap()).unwrap();
    let removed: Vec<&str> = report["leftovers_removed"]
        .as_array()
        .unwrap()
        .iter()
        .map(|path| Path::new(path.as_str().unwrap()).file_name().unwrap().to_str().unwrap())
        .collect();
    for name in left {
        assert!(removed.contains(&name), "{name} not in {removed:?}");
    }
}

/// Renders the scene at `INTERAXIAL_TEST_SCENE_SIDE`² and runs the four stages on it, then
/// prints the peak resident memory. Run by
/// [`the_largest_scene_and_its_four_stages_fit_in_a_few_gib`] in child processes.
#[test]
#[ignore = "run in a child process by the_largest_scene_and_its_four_stages_fit_in_a_few_gib"]
fn scene_and_stages_child() {
    use interaxial_core::backward_map::{BackwardMapParams, backward_maps};
    use interaxial_core::confidence::{ConfidenceParams, confidence};
    use interaxial_core::diffusion::{DiffusionParams, diffuse};
    use interaxial_core::synthesis::synthesize;
    let side: usize = std::env::var("INTERAXIAL_TEST_SCENE_SIDE").unwrap().parse().unwrap();
    let scene = SyntheticScene::new(side, side).unwrap();
    let (left, right) = (scene.left(), scene.right());
    let maps = backward_maps(&scene.disparity_left(), &scene.disparity_right(), &BackwardMapParams::DEFAULT)
        .unwrap();
    let view = synthesize(&left, &right, &maps).unwrap();
    let map = confidence(&view.image, &left, &right, &maps, &ConfidenceParams::DEFAULT).unwrap();
    let clean = diffuse(&view.image, &map, &DiffusionParams::DEFAULT).unwrap();
    assert_eq!(clean.image.size(), (side, side));
    let status = std::fs::read_to_string("/proc/self/status").unwrap();
    let peak = status.lines().find(|l| l.starts_with("VmHWM:")).unwrap();
    println!("peak {}", peak.split_whitespace().nth(1).unwrap());
}

/// Peak resident memory in kB of [`scene_and_stages_child`] at `side`².
fn scene_and_stages_peak_kb(side: usize) -> u64 {
    let output = Command::new(std::env::current_exe().unwrap())
        .args([
            "robustness::scene_and_stages_child",
            "--exact",
            "--ignored",
            "--nocapture",
            "--test-threads=1",
        ])
        .env("INTERAXIAL_TEST_SCENE_SIDE", side.to_string())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{stdout}{}", stderr(&output));
    // The test harness may print its own `test … ` on the same line.
    let after = stdout.split("peak ").nth(1).expect("the child prints its peak");
    after.split_whitespace().next().unwrap().parse().unwrap()
}

/// The scene's declared size range is one that runs: the memory the scene and the four stages
/// take per pixel (measured between two sizes), times the largest declared scene, stays under
/// 4 GiB (the README documents about 1.2 GiB).
#[test]
fn the_largest_scene_and_its_four_stages_fit_in_a_few_gib() {
    let (small, large) = (192usize, 640usize);
    let (small_kb, large_kb) = (scene_and_stages_peak_kb(small), scene_and_stages_peak_kb(large));
    let bytes_per_pixel =
        (large_kb.saturating_sub(small_kb) * 1024) as f64 / (large * large - small * small) as f64;
    let largest = SyntheticScene::WIDTH.max * SyntheticScene::HEIGHT.max;
    let largest_gib = bytes_per_pixel * largest / f64::from(1u32 << 30);
    println!("{bytes_per_pixel:.0} bytes a pixel: {largest_gib:.2} GiB at the largest scene");
    assert!(bytes_per_pixel > 10.0, "the measure works: {bytes_per_pixel} bytes a pixel");
    assert!(largest_gib < 4.0, "{largest_gib:.1} GiB at the largest declared scene");
}
