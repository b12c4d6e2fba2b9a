//! A pan shot cut from a Middlebury scene ([`interaxial_eval::pan`]): the optical flow finds
//! its exact motion, and `synth --frames` with matched disparities and the motion computed by
//! the flow (`--motion flow`) runs it with temporal filtering off and on, measured against the
//! exact views along the exact motion.
//!
//! `cargo test --release --test integration pan_shot -- --ignored --nocapture` prints the
//! figures the README quotes.

use std::path::Path;

use interaxial_core::flow::{FlowPreset, optical_flow};
use interaxial_core::metrics::{TemporalMeter, error_image, psnr};
use interaxial_eval::middlebury::read_index;
use interaxial_eval::pan::{PanShot, StillScene};

use crate::cli::{interaxial, stderr};
use crate::support::shared_data;

/// The scene the shot is cut from, and its view at alpha 0.5.
const SCENE: &str = "Art";
const TRUTH: &str = "view3";
/// Pixels per frame, right and down.
const STEP: (usize, usize) = (2, 1);

/// The pan over `frames` frames of crops 3/4 of the scene's width, as high as the slide
/// allows.
fn pan_shot(frames: usize) -> PanShot {
    let scenes = read_index(&shared_data().join("middlebury")).unwrap();
    let scene = scenes.iter().find(|scene| scene.name == SCENE).expect("the scene is in the index");
    let still = StillScene::read_middlebury(scene, TRUTH).unwrap();
    let (width, height) = still.left.size();
    PanShot::new(still, width * 3 / 4, height - STEP.1 * frames, STEP, frames).unwrap()
}

#[test]
fn the_flow_finds_the_pan_of_a_real_scene() {
    let shot = pan_shot(3);
    let exact = shot.motion();
    let (before, now) = (shot.frame(1).unwrap(), shot.frame(2).unwrap());
    for preset in FlowPreset::ALL {
        let found = optical_flow(&now.left, &before.left, &preset.params()).unwrap();
        let error = found.end_point_error(&exact);
        // Still, the error would be |(2, 1)| = 2.24 px.
        println!("{}: EPE {error:.3} px", preset.name());
        assert!(error < 1.0, "{}: EPE {error} px", preset.name());
    }
}

/// The shot's mean PSNR and flicker (RMS change of the error along the exact motion) of the
/// outputs `out.####.exr` in `dir`.
fn measure(shot: &PanShot, dir: &Path, prefix: &str) -> (f64, f64) {
    let motion = shot.motion();
    let mut meter = TemporalMeter::new();
    let mut sum = 0.0;
    for t in 0..shot.frames() {
        let out = interaxial_io::read_image(&dir.join(format!("{prefix}.{:04}.exr", t + 1))).unwrap();
        let truth = shot.frame(t).unwrap().truth;
        sum += psnr(&truth, &out, 1.0).unwrap();
        meter.push(error_image(&out, &truth).unwrap(), (t > 0).then_some(&motion)).unwrap();
    }
    (sum / shot.frames() as f64, meter.shot().unwrap())
}

#[test]
#[ignore = "slow: matches and filters 24 real frames twice (run it with --release)"]
fn pan_shot_with_computed_motion_flickers_less_with_the_temporal_filter() {
    const FRAMES: usize = 24;
    let shot = pan_shot(FRAMES);
    let dir = tempfile::tempdir().unwrap();
    let options = interaxial_io::WriteOptions::default();
    let mut flow_error = 0.0;
    for t in 0..FRAMES {
        let frame = shot.frame(t).unwrap();
        for (name, image) in [("left", &frame.left), ("right", &frame.right)] {
            interaxial_io::write_image(&dir.path().join(format!("{name}.{:04}.exr", t + 1)), image, &options)
                .unwrap();
        }
        if t > 0 {
            let before = shot.frame(t - 1).unwrap();
            let found = optical_flow(&frame.left, &before.left, &FlowPreset::DEFAULT.params()).unwrap();
            flow_error += found.end_point_error(&shot.motion()) / (FRAMES - 1) as f64;
        }
    }
    let run = |mode: &str| {
        let out = format!("{mode}.####.exr");
        let args = [
            "synth",
            "--frames",
            "1-24",
            "--left",
            "left.####.exr",
            "--right",
            "right.####.exr",
            "--match",
            "--alpha",
            "0.5",
            "--motion",
            "flow",
            "--temporal",
            mode,
            "--out",
            &out,
        ];
        let output = interaxial(&args, dir.path());
        assert!(output.status.success(), "--temporal {mode}: {}", stderr(&output));
        measure(&shot, dir.path(), mode)
    };
    let (psnr_off, flicker_off) = run("off");
    let (psnr_on, flicker_on) = run("on");
    let (width, height) = shot.size();
    println!(
        "pan shot: {SCENE} {width}x{height}, {FRAMES} frames, {}x{} px a frame, alpha 0.5, matched disparities, motion by the flow (EPE {flow_error:.3} px)",
        STEP.0, STEP.1
    );
    println!("  temporal off: mean PSNR {psnr_off:.3} dB, flicker {flicker_off:.5}");
    println!("  temporal on:  mean PSNR {psnr_on:.3} dB, flicker {flicker_on:.5}");
    println!(
        "  flicker {:+.1}%, PSNR {:+.3} dB",
        100.0 * (flicker_on / flicker_off - 1.0),
        psnr_on - psnr_off
    );
    assert!(flow_error < 1.0, "flow EPE {flow_error} px");
    assert!(flicker_on < flicker_off, "flicker {flicker_on} on, {flicker_off} off");
    assert!(psnr_on >= psnr_off - 0.05, "PSNR {psnr_on} dB on, {psnr_off} dB off");
}
