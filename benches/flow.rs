//! The optical flow's accuracy and time per frame on the moving synthetic scene, each preset
//! side by side in one run, at HD (1920×1080) and at 480×270.
//!
//! `cargo bench --bench flow [-- --frames K --rounds R --write DIR]` renders frames 0 to K
//! (default 4) of the moving scene's left view (`SceneSequence`), as 8-bit grey (the input
//! OpenCV's DIS takes), and computes the backward motion of frames 1 to K from the frame
//! before with each preset, the presets alternating frame by frame, over R rounds (default
//! 3). It prints each preset's mean end-point error against the scene's exact motion (over
//! the pixels visible in the previous frame) and the median wall and CPU time of a frame,
//! with the target: at most 150 ms per HD frame.
//!
//! With `--write DIR` it also writes the frames (`DIR/WxH/frame_T.pgm`), the exact motion
//! (`motion_T.{x,y,visible}.f32`, little-endian rows) and its figures (`DIR/ours.json`), which
//! `benches/flow_vs_dis.py` reads to run OpenCV's DIS on the same frames and print both.

#[path = "support/timing.rs"]
mod timing;

use std::hint::black_box;
use std::path::{Path, PathBuf};

use interaxial_core::flow::{FlowPreset, optical_flow};
use interaxial_core::motion::Motion;
use interaxial_core::scene::sequence::SceneSequence;
use interaxial_core::{Image, Plane};

use timing::{count_arg, median_ms, median_of_rounds};

/// The sizes measured: HD, and a quarter of it.
const SIZES: [(usize, usize); 2] = [(1920, 1080), (480, 270)];
/// The HD target, milliseconds of wall time per frame.
const TARGET_MS: f64 = 150.0;

/// The shot at one size: 8-bit grey frames and the exact motion of frames 1 to K.
struct Shot {
    width: usize,
    height: usize,
    frames: Vec<Image>,
    motion: Vec<Motion>,
}

impl Shot {
    fn new(width: usize, height: usize, last: i64) -> Shot {
        let sequence = SceneSequence::new(width, height).expect("scene");
        let frames = (0..=last).map(|t| grey_8bit(&sequence.frame(t).expect("frame").left())).collect();
        let motion = (1..=last).map(|t| sequence.motion(t, 0.0).expect("motion")).collect();
        Shot { width, height, frames, motion }
    }

    /// Writes the frames and the exact motion under `dir`.
    fn write(&self, dir: &Path) -> std::io::Result<()> {
        std::fs::create_dir_all(dir)?;
        for (t, frame) in self.frames.iter().enumerate() {
            let header = format!("P5\n{} {}\n255\n", self.width, self.height);
            let pixels = frame.plane(0).data().iter().map(|&v| (v * 255.0).round() as u8);
            let bytes: Vec<u8> = header.into_bytes().into_iter().chain(pixels).collect();
            std::fs::write(dir.join(format!("frame_{t}.pgm")), bytes)?;
        }
        for (index, motion) in self.motion.iter().enumerate() {
            let t = index + 1;
            for (name, plane) in [("x", &motion.x), ("y", &motion.y), ("visible", &motion.visible)] {
                let bytes: Vec<u8> = plane.data().iter().flat_map(|v| v.to_le_bytes()).collect();
                std::fs::write(dir.join(format!("motion_{t}.{name}.f32")), bytes)?;
            }
        }
        Ok(())
    }
}

/// The luma of `image` rounded to 8 bits, as one channel in [0, 1].
fn grey_8bit(image: &Image) -> Image {
    let [r, g, b] = [0, 1, 2].map(|c| image.plane(c));
    let (width, height) = image.size();
    let luma = Plane::from_fn(width, height, |x, y| {
        let value = 0.2126 * r.get(x, y) + 0.7152 * g.get(x, y) + 0.0722 * b.get(x, y);
        (value.clamp(0.0, 1.0) * 255.0).round() / 255.0
    });
    Image::from_planes(vec![luma]).expect("one plane")
}

/// One preset's figures at one size.
struct Figures {
    preset: FlowPreset,
    end_point_error: f64,
    wall_ms: f64,
    cpu_ms: f64,
}

/// Each preset on every frame of `shot`, alternating frame by frame, over `rounds` rounds.
fn measure(shot: &Shot, rounds: usize) -> Vec<Figures> {
    let mut times = vec![Vec::new(); FlowPreset::ALL.len()];
    let mut errors = vec![0.0; FlowPreset::ALL.len()];
    for round in 0..rounds {
        for t in 1..shot.frames.len() {
            for (index, preset) in FlowPreset::ALL.into_iter().enumerate() {
                let params = preset.params();
                let (current, previous) = (&shot.frames[t], &shot.frames[t - 1]);
                let mut found = None;
                let time = median_ms(1, || found = Some(black_box(optical_flow(current, previous, &params))));
                times[index].push(time);
                if round == 0 {
                    let found = found.expect("ran").expect("flow");
                    errors[index] +=
                        found.end_point_error(&shot.motion[t - 1]) / (shot.frames.len() - 1) as f64;
                }
            }
        }
    }
    FlowPreset::ALL
        .into_iter()
        .zip(times.iter().zip(errors))
        .map(|(preset, (times, end_point_error))| {
            let (wall_ms, cpu_ms) = median_of_rounds(times);
            Figures { preset, end_point_error, wall_ms, cpu_ms }
        })
        .collect()
}

/// The value after `name` on the command line, if any.
fn path_arg(name: &str) -> Option<PathBuf> {
    let args: Vec<String> = std::env::args().collect();
    args.iter().position(|arg| arg == name).and_then(|at| args.get(at + 1)).map(PathBuf::from)
}

fn main() {
    let (last, rounds) = (count_arg("--frames", 4).max(1) as i64, count_arg("--rounds", 3));
    let write = path_arg("--write");
    let mut records = Vec::new();
    println!("optical flow on the moving synthetic scene's left view, frames 1..={last}, {rounds} rounds");
    println!(
        "  {:<10} {:<10} {:>9} {:>13} {:>12}",
        "size", "preset", "EPE (px)", "wall ms/frame", "CPU ms/frame"
    );
    for (width, height) in SIZES {
        let shot = Shot::new(width, height, last);
        if let Some(dir) = &write {
            shot.write(&dir.join(format!("{width}x{height}"))).expect("writing the frames");
        }
        for figures in measure(&shot, rounds) {
            let Figures { preset, end_point_error, wall_ms, cpu_ms } = figures;
            let size = format!("{width}x{height}");
            println!(
                "  {size:<10} {:<10} {end_point_error:>9.3} {wall_ms:>13.1} {cpu_ms:>12.1}",
                preset.name()
            );
            records.push(serde_json::json!({
                "size": size, "preset": preset.name(), "epe": end_point_error,
                "wall_ms": wall_ms, "cpu_ms": cpu_ms,
            }));
        }
    }
    println!("  target: at most {TARGET_MS} ms wall per HD frame");
    if let Some(dir) = &write {
        let json = serde_json::json!({ "frames": last, "rounds": rounds, "ours": records });
        std::fs::write(dir.join("ours.json"), json.to_string()).expect("writing ours.json");
    }
}
