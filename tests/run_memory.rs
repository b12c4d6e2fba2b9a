//! Peak memory of `interaxial run` on a small 4K stereo EXR sequence, in a child process
//! (Linux, `VmHWM`), against the bytes of one frame's inputs and outputs. The target is 3×;
//! the runner holds one frame at a time whatever its threads (two frames were in flight with 2
//! threads: 5.85–6.03×), measured 3.48× with 1 thread and 3.52× with 2, so the test bounds the
//! peak at 3.6× with either, to catch regressions until the target is met.
//!
//! A frame's bytes are its input file's and its output file's samples at the types they are
//! stored in (colour `f16`, disparity `f32`): what one frame must hold to be read and written.
//! `cargo test --test integration run_memory -- --ignored --nocapture` prints the figures.

use std::path::Path;

use interaxial_core::Plane;
use interaxial_core::scene::SyntheticScene;
use interaxial_io::{ExrFile, NukeDisparity, SampleType, StereoWriteOptions, write_stereo};

const WIDTH: usize = 3840;
const HEIGHT: usize = 2160;
const FRAMES: usize = 2;
/// The bound on the peak, in frames' worth of input and output bytes (the target is 3; see the
/// module docs).
const PEAK_BOUND_FRAMES: f64 = 3.6;

/// The example `stereo_exr_sequence.toml` (read, maps, synthesis, confidence, diffusion, write
/// with the plate as template) on [`FRAMES`] frames.
fn pipeline() -> String {
    let example = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/stereo_exr_sequence.toml"),
    )
    .unwrap();
    assert!(example.contains("frames = \"1-8\""), "the example's frame range changed");
    example.replace("frames = \"1-8\"", &format!("frames = \"1-{FRAMES}\""))
}

/// Writes the 4K stereo plates (both views, Nuke disparity layers); frame 2 is a copy of 1.
fn write_plates(dir: &Path) {
    let scene = SyntheticScene::new(WIDTH, HEIGHT).unwrap();
    let zeros = Plane::zeros(WIDTH, HEIGHT);
    let disparity = NukeDisparity {
        d_l: scene.disparity_left(),
        d_r: scene.disparity_right(),
        dy_l: zeros.clone(),
        dy_r: zeros,
    };
    std::fs::create_dir_all(dir.join("plates")).unwrap();
    let first = dir.join("plates/shot010.0001.exr");
    write_stereo(&first, &scene.left(), &scene.right(), Some(&disparity), &StereoWriteOptions::default())
        .unwrap();
    for frame in 2..=FRAMES {
        std::fs::copy(&first, dir.join(format!("plates/shot010.{frame:04}.exr"))).unwrap();
    }
}

/// The bytes of every channel's samples of an EXR file, at their stored types.
fn sample_bytes(path: &Path) -> u64 {
    let file = ExrFile::read(path).unwrap();
    let bytes = |sample_type: SampleType| if sample_type == SampleType::F16 { 2 } else { 4 };
    file.channels()
        .iter()
        .map(|channel| {
            let window = channel.data_window;
            (window.width * window.height) as u64 * bytes(channel.sample_type)
        })
        .sum()
}

/// Runs the graph in `dir` with `threads` workers in a child process; returns its peak
/// resident memory in bytes.
fn run_peak_bytes(dir: &Path, threads: usize) -> u64 {
    let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_interaxial"));
    command.args(["run", "g.toml", "--threads", &threads.to_string()]).current_dir(dir);
    crate::support::run_with_peak_memory(&mut command) * 1024
}

/// The runner holds one frame at a time with any number of workers (the stages are parallel
/// inside), so the budget is [`PEAK_BOUND_FRAMES`] frames' inputs and outputs with 1 thread
/// and with 2.
#[test]
#[cfg(target_os = "linux")]
#[ignore = "slow (4K frames in a debug build, about 5 minutes): run it with --ignored"]
fn a_4k_stereo_exr_run_peaks_under_its_bound_with_one_frame_in_flight() {
    let dir = tempfile::tempdir().unwrap();
    write_plates(dir.path());
    std::fs::write(dir.path().join("g.toml"), pipeline()).unwrap();
    let mut ratios = Vec::new();
    for threads in [1, 2] {
        let peak = run_peak_bytes(dir.path(), threads);
        let frame_bytes = sample_bytes(&dir.path().join("plates/shot010.0001.exr"))
            + sample_bytes(&dir.path().join("out/shot010_new.0001.exr"));
        let ratio = peak as f64 / frame_bytes as f64;
        println!(
            "4K stereo EXR run of {FRAMES} frames, {threads} thread(s): peak resident memory {} MiB, \
             one frame's inputs and outputs {} MiB, ratio {ratio:.2}",
            peak >> 20,
            frame_bytes >> 20
        );
        ratios.push((threads, ratio));
    }
    for (threads, ratio) in ratios {
        assert!(
            ratio <= PEAK_BOUND_FRAMES,
            "{threads} thread(s): peak memory is {ratio:.2} frames of inputs and outputs"
        );
    }
}
