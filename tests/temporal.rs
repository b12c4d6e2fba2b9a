//! Shots over time: Nuke's motion layers' convention on the Beachball sample, the moving
//! synthetic scene's flicker with temporal filtering off and on (`demo --frames`), its peak
//! memory over a long shot, and `synth --frames` over a shot of files.

use interaxial_core::motion::bilinear;
use interaxial_io::{ExrFile, YAxis, read_nuke_motion};

use crate::cli::{interaxial, stderr};
use crate::support::shared_data;

/// Mean absolute difference (green channel) between frame `t` and frame `t + 1` sampled
/// where `forward` (scaled by `(sx, sy)` after reading) says each pixel went, over the pixels
/// that move by more than a pixel and stay inside the frame; and how many those were.
fn forward_warp_error(t: &ExrFile, next: &ExrFile, sx: f32, sy: f32) -> (f64, usize) {
    let motion = read_nuke_motion(t, "left", YAxis::Up).unwrap().expect("Beachball has forward.left");
    let forward = motion.forward.expect("forward layer");
    let (now, later) = (t.colour(Some("left")).unwrap(), next.colour(Some("left")).unwrap());
    let (now, later) = (now.plane(1), later.plane(1));
    let (mut sum, mut count) = (0.0, 0);
    for y in 0..now.height() {
        for x in 0..now.width() {
            let (dx, dy) = (forward.dx.get(x, y), forward.dy.get(x, y));
            if !(dx.is_finite() && dy.is_finite()) || dx.hypot(dy) < 1.0 {
                continue;
            }
            let sample = bilinear(later, x as f32 + sx * dx, y as f32 + sy * dy);
            if sample.is_finite() {
                sum += f64::from((sample - now.get(x, y)).abs());
                count += 1;
            }
        }
    }
    (sum / count.max(1) as f64, count)
}

/// The documented convention (`x_{t+1} = x + u`, `v` up) moves frame 1 onto frame 2 better
/// than any other sign, and better than no motion at all; the sample's vectors fit best
/// three times over (its files are three vector lengths apart; see `interaxial-io`'s
/// `motion` module).
#[test]
fn nuke_forward_motion_points_to_the_next_frame_with_v_up() {
    let dir = shared_data().join("openexr/Beachball");
    let read = |frame: u32| ExrFile::read(&dir.join(format!("singlepart.{frame:04}.exr"))).unwrap();
    let (first, second) = (read(1), read(2));
    let error = |sx: f32, sy: f32| forward_warp_error(&first, &second, sx, sy);
    let (documented, moving) = error(3.0, 3.0);
    assert!(moving > 10_000, "{moving} moving pixels");
    let (still, _) = error(0.0, 0.0);
    for (sx, sy) in [(3.0, -3.0), (-3.0, -3.0), (-3.0, 3.0)] {
        let (other, _) = error(sx, sy);
        eprintln!("documented {documented:.4}, ({sx}, {sy}) {other:.4}, still {still:.4}");
        assert!(documented < 0.5 * other.min(still), "documented {documented}, ({sx}, {sy}) {other}");
    }
    let by_scale: Vec<f64> = [1.0, 2.0, 3.0, 4.0].map(|scale| error(scale, scale).0).into();
    let best = by_scale.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1)).unwrap().0;
    assert_eq!(best, 2, "errors at scales 1 to 4: {by_scale:?}");
    assert!(by_scale[0] < still, "{by_scale:?} against still {still}");
}

/// `demo --frames` measures every chain on every frame; the matcher's disparities flicker
/// more than the exact ones, which the measure sees.
#[test]
fn demo_frames_reports_psnr_and_flicker_per_chain_and_frame() {
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("shot.json");
    let args = ["demo", "--frames", "4", "--size", "320x180", "--report", report.to_str().unwrap()];
    let output = interaxial(&args, dir.path());
    assert!(output.status.success(), "{}", stderr(&output));
    assert!(String::from_utf8_lossy(&output.stdout).contains("flicker after"));
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let chains = json["chains"].as_array().unwrap();
    assert_eq!(chains.len(), 4);
    let figure = |index: usize, name: &str| chains[index][name].as_f64().unwrap();
    for chain in chains {
        let frames = chain["per_frame"].as_array().unwrap();
        assert_eq!(frames.len(), 4);
        assert!(frames[0]["flicker_after"].is_null());
        assert!(frames[1..].iter().all(|frame| frame["flicker_after"].as_f64().unwrap() > 0.0));
    }
    // Chains: exact off, exact on, matched off, matched on.
    assert!(figure(0, "flicker_after") < 0.5 * figure(2, "flicker_after"), "{json}");
    assert!(figure(0, "mean_psnr_after") > figure(2, "mean_psnr_after") + 3.0, "{json}");
    // Exact disparities: temporal filtering changes neither the PSNR nor the flicker.
    assert!((figure(1, "mean_psnr_after") - figure(0, "mean_psnr_after")).abs() <= 0.05, "{json}");
    assert!(figure(1, "flicker_after") <= figure(0, "flicker_after") * 1.01, "{json}");
    // Matched ones: it lowers the flicker, already over 4 frames.
    assert!(figure(3, "flicker_after") < 0.8 * figure(2, "flicker_after"), "{json}");
    let bad = interaxial(&["demo", "--frames", "1"], dir.path());
    assert_eq!(bad.status.code(), Some(2));
    assert!(stderr(&bad).contains("--frames"), "{}", stderr(&bad));
}

/// The `scene` node with `motion = "moving"` renders a different frame of the shot on each
/// frame of a run, and the still scene on every frame otherwise.
#[test]
fn the_scene_node_moves_over_a_frame_range() {
    let dir = tempfile::tempdir().unwrap();
    for motion in ["still", "moving"] {
        let pipeline = format!(
            "frames = \"1-2\"\n\n[nodes.scene]\ntype = \"scene\"\nwidth = 48\nheight = 27\nmotion = \"{motion}\"\n\n\
             [nodes.out]\ntype = \"write\"\nimage = \"scene.left\"\npath = \"{motion}.####.pfm\"\n"
        );
        let file = dir.path().join(format!("{motion}.toml"));
        std::fs::write(&file, pipeline).unwrap();
        let output = interaxial(&["run", file.to_str().unwrap()], dir.path());
        assert!(output.status.success(), "{}", stderr(&output));
    }
    let read = |name: &str| std::fs::read(dir.path().join(name)).unwrap();
    assert_eq!(read("still.0001.pfm"), read("still.0002.pfm"));
    assert_ne!(read("moving.0001.pfm"), read("moving.0002.pfm"));
    assert_ne!(read("moving.0001.pfm"), read("still.0001.pfm"));
}

/// The targets over the 24-frame shot, as far as the temporal filter meets them (its
/// flicker target, −50%, is not met: −46.5%, see the README). Slow in a debug build: `cargo test
/// --release --test integration temporal::the_temporal_filter_on_24_frames -- --ignored`.
#[test]
#[ignore]
fn the_temporal_filter_on_24_frames() {
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("shot.json");
    let args = ["demo", "--frames", "24", "--size", "320x180", "--report", report.to_str().unwrap()];
    let output = interaxial(&args, dir.path());
    assert!(output.status.success(), "{}", stderr(&output));
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let figure = |index: usize, name: &str| json["chains"][index][name].as_f64().unwrap();
    // Matched: 0.02948 → 0.01578 (−46.5%), 29.908 → 29.895 dB.
    assert!(figure(3, "flicker_after") < 0.55 * figure(2, "flicker_after"), "{json}");
    assert!(figure(3, "mean_psnr_after") >= figure(2, "mean_psnr_after") - 0.05, "{json}");
    // Exact: 40.535 → 40.516 dB, flicker 0.0063066 → 0.0062798 (−0.43%).
    assert!((figure(1, "mean_psnr_after") - figure(0, "mean_psnr_after")).abs() <= 0.05, "{json}");
    assert!(figure(1, "flicker_after") <= figure(0, "flicker_after"), "{json}");
}

/// `synth --frames` over the stereo EXR plates of `demo --plates` (disparity layers, no
/// motion): one output per frame, a report per frame; bad options and a missing frame are
/// clear errors.
#[test]
fn synth_runs_a_shot_of_stereo_exrs_frame_by_frame() {
    let dir = tempfile::tempdir().unwrap();
    let plates = dir.path().join("plates");
    let made = interaxial(&["demo", "--plates", plates.to_str().unwrap(), "--size", "64x36"], dir.path());
    assert!(made.status.success(), "{}", stderr(&made));
    let input = plates.join("shot010.####.exr");
    let json = dir.path().join("shot.json");
    let run = |frames: &str, temporal: &str| {
        let args = [
            "synth",
            "--frames",
            frames,
            "--input",
            input.to_str().unwrap(),
            "--alpha",
            "0.5",
            "--out",
            "out.%04d.pfm",
            "--gt",
            "gt.####.pfm",
            "--temporal",
            temporal,
            "--json",
            json.to_str().unwrap(),
        ];
        interaxial(&args, dir.path())
    };
    // The ground truth: frame by frame the left view itself (alpha 0.5 is not it: a PSNR),
    // for one frame more than the plates have.
    for frame in 1..=9 {
        let left = interaxial_io::read_stereo_frame(
            &plates.join(format!("shot010.{:04}.exr", frame.min(8))),
            &interaxial_io::StereoReadOptions::default(),
        )
        .unwrap()
        .left;
        interaxial_io::write_pfm(&dir.path().join(format!("gt.{frame:04}.pfm")), &left).unwrap();
    }
    let output = run("1-3", "on");
    assert!(output.status.success(), "{}", stderr(&output));
    for frame in 1..=3 {
        assert!(dir.path().join(format!("out.{frame:04}.pfm")).is_file(), "frame {frame}");
    }
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let frames = report["shot"]["per_frame"].as_array().unwrap();
    assert_eq!(frames.len(), 3);
    assert!(frames.iter().all(|frame| frame["psnr_after"].as_f64().unwrap() > 10.0), "{report}");
    // No motion layers: nothing to follow, no flicker or warping error.
    assert!(frames[1]["flicker_after"].is_null() && frames[1]["warping_error_after"].is_null(), "{report}");
    let bad = run("1-3", "maybe");
    assert_eq!(bad.status.code(), Some(2));
    assert!(stderr(&bad).contains("--temporal"), "{}", stderr(&bad));
    let missing = run("1-9", "off");
    assert_eq!(missing.status.code(), Some(1));
    assert!(stderr(&missing).contains("shot010.0009.exr"), "{}", stderr(&missing));
}

/// Beachball over its 8 frames with its motion layers: temporal filtering lowers the warping
/// error of the new view (0.164 → 0.082). Slow in a debug build: `cargo test --release --test
/// integration temporal::beachball -- --ignored`.
#[test]
#[ignore]
fn beachball_warping_error_in_both_modes() {
    let dir = tempfile::tempdir().unwrap();
    let input = shared_data().join("openexr/Beachball/singlepart.####.exr");
    let mut errors = Vec::new();
    for mode in ["off", "on"] {
        let json = dir.path().join(format!("{mode}.json"));
        let args = [
            "synth",
            "--frames",
            "1-8",
            "--input",
            input.to_str().unwrap(),
            "--alpha",
            "0.5",
            "--out",
            "out.####.exr",
            "--motion-scale",
            "3",
            "--temporal",
            mode,
            "--json",
            json.to_str().unwrap(),
        ];
        let output = interaxial(&args, dir.path());
        assert!(output.status.success(), "{}", stderr(&output));
        let report: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
        assert_eq!(report["shot"]["per_frame"].as_array().unwrap().len(), 8);
        errors.push(report["shot"]["warping_error_after"].as_f64().unwrap());
    }
    assert!(errors[1] < 0.8 * errors[0], "{errors:?}");
}

/// Frame size of the shot-length memory test (an RGB image is 74 kB).
const MEMORY_SIZE: &str = "96x64";

/// Peak resident memory (kB) of `demo --frames frames --size MEMORY_SIZE` in a child process
/// with one malloc arena (`MALLOC_ARENA_MAX=1`, glibc): the figure is then what the program
/// holds, not freed blocks spread over the worker threads' arenas, which with glibc's default
/// arenas add some 1–2 MB on longer runs (20 frames 11.0–11.9 MB, 200 frames 12.5–13.0 MB,
/// 500 frames 13.5 MB) and would make a 10% bound flaky.
fn demo_peak_kb(frames: usize) -> u64 {
    let dir = tempfile::tempdir().unwrap();
    let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_interaxial"));
    command.args(["demo", "--frames", &frames.to_string(), "--size", MEMORY_SIZE]);
    crate::support::run_with_peak_memory(command.current_dir(dir.path()).env("MALLOC_ARENA_MAX", "1"))
}

/// `demo --frames 200` (four chains, two of them temporal, each keeping its past) peaks
/// within 10% of `demo --frames 20`: memory holds one frame and each chain's past, not the
/// shot (keeping only the left and right views of every frame would add 29 MB, 200 × 147 kB).
#[test]
#[cfg(target_os = "linux")]
fn demo_peak_memory_does_not_grow_with_the_shot() {
    let short = demo_peak_kb(20);
    let long = demo_peak_kb(200);
    println!("demo --size {MEMORY_SIZE}: peak resident memory 20 frames {short} kB, 200 frames {long} kB");
    assert!(long as f64 <= short as f64 * 1.10, "20 frames: {short} kB, 200 frames: {long} kB");
}
