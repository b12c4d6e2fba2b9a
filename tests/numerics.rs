//! Numerics end to end: the whole pipeline (backward maps → synthesis → confidence →
//! diffusion) with every diffusion scheme on extreme inputs, the "leave out what the scene
//! does not need" counters, and the `interaxial report` command.

use std::process::Command;

use interaxial_core::backward_map::{BackwardMapParams, backward_maps};
use interaxial_core::confidence::{ConfidenceParams, Detection, confidence};
use interaxial_core::diffusion::{DiffusionParams, DiffusionStats, Scheme, diffuse};
use interaxial_core::scene::SyntheticScene;
use interaxial_core::synthesis::synthesize;
use interaxial_core::{Image, Plane};

/// Stages 1–4; `None` where a stage refused its input with an error (never a panic).
struct Run {
    synthesized: Image,
    map: Plane,
    output: Image,
    stats: DiffusionStats,
}

fn pipeline(
    left: &Image,
    right: &Image,
    d_left: &Plane,
    d_right: &Plane,
    alpha: f32,
    confidence_params: &ConfidenceParams,
    scheme: Scheme,
) -> Run {
    let params = BackwardMapParams { alpha, ..BackwardMapParams::DEFAULT };
    let maps = backward_maps(d_left, d_right, &params).expect("backward maps");
    let view = synthesize(left, right, &maps).expect("synthesis");
    let map = confidence(&view.image, left, right, &maps, confidence_params).expect("confidence");
    let diffusion = DiffusionParams { scheme, ..DiffusionParams::DEFAULT };
    let diffused = diffuse(&view.image, &map, &diffusion).expect("diffusion");
    Run { synthesized: view.image, map, output: diffused.image, stats: diffused.stats }
}

fn texture(x: usize, y: usize, c: usize) -> f32 {
    0.5 + 0.4 * ((x as f32 * 0.37 + y as f32 * 0.11 + c as f32).sin())
}

fn finite(image: &Image) -> bool {
    image.planes().iter().all(|plane| plane.data().iter().all(|v| v.is_finite()))
}

fn range(image: &Image) -> (f32, f32) {
    image
        .planes()
        .iter()
        .flat_map(|p| p.data().iter().copied())
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)))
}

/// Checks what every scheme must give on any input: pixels with zero conductance nearby are
/// the synthesized view bit for bit; finite inputs give finite outputs; `stable` and `exact`
/// stay within the synthesized view's range.
fn check(run: &Run, scheme: Scheme, finite_inputs: bool, what: &str) {
    let (width, height) = run.map.size();
    let c = |x: usize, y: usize| run.map.get(x, y);
    for y in 0..height {
        for x in 0..width {
            let quiet = c(x, y) == 0.0
                && (x == 0 || c(x - 1, y) == 0.0)
                && (x + 1 == width || c(x + 1, y) == 0.0)
                && (y == 0 || c(x, y - 1) == 0.0)
                && (y + 1 == height || c(x, y + 1) == 0.0);
            if quiet {
                for (out, input) in run.output.planes().iter().zip(run.synthesized.planes()) {
                    let (a, b) = (out.get(x, y), input.get(x, y));
                    assert_eq!(a.to_bits(), b.to_bits(), "{what} {scheme}: ({x}, {y}) changed");
                }
            }
        }
    }
    assert!(run.map.data().iter().all(|v| (0.0..=1.0).contains(v)), "{what}: map outside [0, 1]");
    if finite_inputs {
        assert!(finite(&run.synthesized), "{what}: synthesized view not finite");
        assert!(finite(&run.output), "{what} {scheme}: output not finite");
        if scheme != Scheme::Paper {
            let (lo, hi) = range(&run.synthesized);
            let (out_lo, out_hi) = range(&run.output);
            let slack = 1e-5 * (hi - lo).abs().max(hi.abs()).max(1e-30);
            assert!(
                out_lo >= lo - slack && out_hi <= hi + slack,
                "{what} {scheme}: [{out_lo}, {out_hi}] outside [{lo}, {hi}]"
            );
        }
    }
}

#[test]
fn extreme_inputs_through_the_whole_pipeline() {
    let (width, height) = (40, 12);
    let left = Image::from_fn(width, height, 3, |c, x, y| texture(x, y, c));
    let right = Image::from_fn(width, height, 3, |c, x, y| texture(x + 3, y, c));
    let steady = Plane::filled(width, height, 3.0);
    let mut cases: Vec<(String, Image, Image, Plane, Plane, bool)> = Vec::new();
    for value in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1e6, -1e6, 500.0, -40.0] {
        let wild = Plane::from_fn(width, height, |x, y| if (x + 2 * y) % 5 == 0 { value } else { 3.0 });
        cases.push((
            format!("disparity {value} here and there"),
            left.clone(),
            right.clone(),
            wild.clone(),
            wild,
            true,
        ));
        let all = Plane::filled(width, height, value);
        cases.push((
            format!("disparity {value} everywhere"),
            left.clone(),
            right.clone(),
            all,
            steady.clone(),
            true,
        ));
    }
    let unknown_row = Plane::from_fn(width, height, |_, y| if y == 4 { f32::NAN } else { 3.0 });
    cases.push((
        "all-unknown row".into(),
        left.clone(),
        right.clone(),
        unknown_row.clone(),
        unknown_row,
        true,
    ));
    let hdr = |image: &Image| {
        let mut image = image.clone();
        for plane in image.planes_mut() {
            plane.data_mut().iter_mut().for_each(|v| *v = (*v - 0.3) * 1e4);
        }
        image
    };
    cases.push((
        "HDR up to 1e4 and negative".into(),
        hdr(&left),
        hdr(&right),
        steady.clone(),
        steady.clone(),
        true,
    ));
    let broken = Image::from_fn(width, height, 3, |c, x, y| match (x + y + c) % 11 {
        0 => f32::NAN,
        1 => f32::INFINITY,
        2 => f32::NEG_INFINITY,
        _ => texture(x, y, c),
    });
    cases.push(("NaN and ±Inf samples".into(), broken, right.clone(), steady.clone(), steady.clone(), false));
    for (w, h) in [(1, 1), (1, 9), (9, 1)] {
        let l = Image::from_fn(w, h, 3, |c, x, y| texture(x, y, c));
        let r = Image::from_fn(w, h, 3, |c, x, y| texture(x + 1, y, c));
        let d = Plane::filled(w, h, 1.0);
        cases.push((format!("{w}x{h} image"), l, r, d.clone(), d, true));
    }
    for (what, left, right, d_left, d_right, finite_inputs) in &cases {
        for alpha in [0.0, 0.5, 1.0] {
            for scheme in Scheme::ALL {
                let run = pipeline(left, right, d_left, d_right, alpha, &ConfidenceParams::DEFAULT, scheme);
                check(&run, scheme, *finite_inputs, &format!("{what}, alpha {alpha}"));
            }
        }
    }
}

#[test]
fn a_constant_image_gets_no_diffusion_work() {
    let image = Image::from_fn(32, 16, 3, |c, _, _| 0.25 * c as f32);
    let d = Plane::filled(32, 16, 2.0);
    for scheme in Scheme::ALL {
        let run = pipeline(&image, &image, &d, &d, 0.5, &ConfidenceParams::DEFAULT, scheme);
        assert!(run.map.data().iter().all(|&v| v == 0.0), "confidence of a constant image");
        assert_eq!((run.stats.active_pixels, run.stats.steps, run.stats.work), (0, 0, 0), "{scheme}");
        assert_eq!(run.output, run.synthesized);
    }
}

#[test]
fn diffusion_cost_follows_the_artifacts_kept() {
    // The same scene with at most 1% and at most 10% of the pixels kept by the paper's
    // detection (which fills its quota on any scene):
    // the diffusion work (pixel updates) grows with the active pixels, not the frame.
    let scene = SyntheticScene::new(240, 135).unwrap();
    let (left, right) = (scene.left(), scene.right());
    let (d_left, d_right) = (scene.disparity_left(), scene.disparity_right());
    let run = |fraction: f32| {
        let params = ConfidenceParams { max_fraction: fraction, detection: Detection::Paper };
        pipeline(&left, &right, &d_left, &d_right, 0.5, &params, Scheme::Paper).stats
    };
    let (few, many) = (run(0.01), run(0.10));
    assert_eq!(few.work, few.active_pixels as u64 * u64::from(few.steps));
    assert_eq!(many.work, many.active_pixels as u64 * u64::from(many.steps));
    let pixels = (240 * 135) as f64;
    assert!(few.active_pixels as f64 <= 0.05 * pixels, "1% kept: {} active", few.active_pixels);
    let ratio = many.work as f64 / few.work as f64;
    assert!((4.0..=12.0).contains(&ratio), "work ratio 10% / 1%: {ratio}");
}

#[test]
fn paper_warns_where_the_stable_scheme_takes_more_steps() {
    // An artifact map with a plateau of full conductance: max d(p) = 4 > 1/0.3.
    let image = Image::from_fn(24, 24, 3, |c, x, y| if (x + y + c) % 2 == 0 { 0.85 } else { 0.15 });
    let map =
        Plane::from_fn(24, 24, |x, y| if (6..18).contains(&x) && (6..18).contains(&y) { 1.0 } else { 0.0 });
    let paper = diffuse(&image, &map, &DiffusionParams { scheme: Scheme::Paper, ..DiffusionParams::DEFAULT })
        .unwrap();
    assert_eq!(paper.stats.warnings.len(), 1);
    assert!(paper.stats.warnings[0].contains("unstable time step"), "{:?}", paper.stats.warnings);
    let (lo, hi) = range(&paper.image);
    assert!(lo < -1.0 && hi > 2.0, "paper stays in [{lo}, {hi}]");
    let stable = diffuse(&image, &map, &DiffusionParams::DEFAULT).unwrap();
    assert!(stable.stats.warnings.is_empty());
    assert_eq!(stable.stats.steps, 27);
    let (lo, hi) = range(&stable.image);
    assert!(lo >= 0.15 - 1e-6 && hi <= 0.85 + 1e-6, "stable leaves the range: [{lo}, {hi}]");
}

#[test]
fn report_writes_its_csv_table_and_plot() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let output = Command::new(env!("CARGO_BIN_EXE_interaxial"))
        .args(["report", "--size", "96x54", "--repeats", "1", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let csv = std::fs::read_to_string(out.join("report.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("scheme,knob,time_ms,max_abs_err,rms_err,psnr,ssim"));
    let rows: Vec<Vec<&str>> = lines.map(|line| line.split(',').collect()).collect();
    let schemes =
        ["paper", "stable", "exact", "pipeline:none", "pipeline:stable", "matched:none", "matched:exact"];
    for scheme in schemes {
        assert!(rows.iter().any(|row| row[0] == scheme), "no {scheme} row in\n{csv}");
    }
    // The most expensive exact run reaches the f32 floor; the errors fall as the knob grows.
    let exact: Vec<f64> =
        rows.iter().filter(|row| row[0] == "exact").map(|row| row[3].parse().unwrap()).collect();
    assert!(*exact.last().unwrap() < 1e-5, "exact errors {exact:?}");
    assert!(exact.first().unwrap() > exact.last().unwrap());
    let pipeline_psnr: Vec<f64> =
        rows.iter().filter(|row| row[0].contains(':')).map(|row| row[5].parse().unwrap()).collect();
    assert!(pipeline_psnr.iter().all(|&p| p > 20.0), "pipeline PSNR {pipeline_psnr:?}");
    let stiff = std::fs::read_to_string(out.join("stiff.csv")).unwrap();
    let growth = |scheme: &str| -> f64 {
        let line = stiff
            .lines()
            .find(|line| {
                line.starts_with("\"checkerboard, c=1 everywhere\"") && line.contains(&format!(",{scheme},"))
            })
            .unwrap_or_else(|| panic!("no {scheme} line in {stiff}"));
        line.rsplit(',').nth(2).unwrap().parse().unwrap()
    };
    assert!(growth("paper") > 500.0 && growth("stable") <= 1.0 && growth("exact") <= 1.0, "{stiff}");
    let svg = std::fs::read_to_string(out.join("error_vs_time.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    for scheme in ["paper", "stable", "exact"] {
        assert!(
            svg.contains(&format!(">\n{scheme}\n<")) || svg.contains(&format!(">{scheme}<")),
            "legend {scheme}"
        );
    }
    let leftovers: Vec<_> = std::fs::read_dir(&out).unwrap().filter_map(|e| e.ok()).collect();
    assert_eq!(leftovers.len(), 3, "only the three outputs, no temporary files");
}

#[test]
fn report_rejects_a_bad_size_as_a_usage_error() {
    let dir = tempfile::tempdir().unwrap();
    let output = Command::new(env!("CARGO_BIN_EXE_interaxial"))
        .args(["report", "--size", "96by54", "--out"])
        .arg(dir.path().join("r"))
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("WIDTHxHEIGHT"));
    assert!(!dir.path().join("r").exists(), "nothing written on a usage error");
}

/// A 64×48 synthetic frame as files in `dir`: PNG views, PFM disparities, the PNG view at 0.5.
fn frame_files(dir: &std::path::Path) -> [std::path::PathBuf; 5] {
    let scene = SyntheticScene::new(64, 48).unwrap();
    let files = ["l.png", "r.png", "dl.pfm", "dr.pfm", "gt.png"].map(|name| dir.join(name));
    let options = interaxial_io::WriteOptions::default();
    interaxial_io::write_image(&files[0], &scene.left(), &options).unwrap();
    interaxial_io::write_image(&files[1], &scene.right(), &options).unwrap();
    let map = |plane: Plane| Image::from_planes(vec![plane]).unwrap();
    interaxial_io::write_pfm(&files[2], &map(scene.disparity_left())).unwrap();
    interaxial_io::write_pfm(&files[3], &map(scene.disparity_right())).unwrap();
    interaxial_io::write_image(&files[4], &scene.view(0.5).unwrap(), &options).unwrap();
    files
}

fn report_on(dir: &std::path::Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_interaxial"))
        .args(["report", "--repeats", "1", "--out", "report"])
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// `report.csv` of `dir` as rows of fields, header checked.
fn report_rows(dir: &std::path::Path) -> Vec<Vec<String>> {
    let csv = std::fs::read_to_string(dir.join("report/report.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("scheme,knob,time_ms,max_abs_err,rms_err,psnr,ssim"));
    lines.map(|line| line.split(',').map(str::to_owned).collect()).collect()
}

#[test]
fn report_runs_on_a_given_frame_scored_against_its_ground_truth() {
    let dir = tempfile::tempdir().unwrap();
    frame_files(dir.path());
    let frame = ["--left", "l.png", "--right", "r.png", "--disp-left", "dl.pfm", "--disp-right", "dr.pfm"];
    let output = report_on(dir.path(), &[&frame[..], &["--gt", "gt.png"]].concat());
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    assert!(String::from_utf8_lossy(&output.stdout).contains("frame l.png"));
    let rows = report_rows(dir.path());
    for scheme in ["paper", "stable", "exact"] {
        let sweep: Vec<&Vec<String>> = rows.iter().filter(|row| row[0] == scheme).collect();
        assert!(sweep.len() >= 5, "{scheme} sweep {rows:?}");
        assert!(sweep.iter().all(|row| row[3].parse::<f64>().is_ok()), "{scheme} errors {rows:?}");
    }
    let pipeline: Vec<&Vec<String>> = rows.iter().filter(|row| row[0].starts_with("pipeline:")).collect();
    for scheme in ["none", "paper", "stable", "exact"] {
        assert!(pipeline.iter().any(|row| row[0] == format!("pipeline:{scheme}")), "{rows:?}");
    }
    assert_eq!(pipeline.len(), 7, "{rows:?}");
    assert!(!rows.iter().any(|row| row[0].starts_with("matched:")), "no matcher rows with given maps");
    for row in &pipeline {
        let psnr: f64 = row[5].parse().unwrap_or_else(|_| panic!("PSNR of {row:?}"));
        let ssim: f64 = row[6].parse().unwrap_or_else(|_| panic!("SSIM of {row:?}"));
        assert!(psnr > 20.0 && (0.5..=1.0).contains(&ssim), "{row:?}");
    }

    // Matched disparities and no ground truth: `matched:` rows with empty metrics.
    let output =
        report_on(dir.path(), &["--left", "l.png", "--right", "r.png", "--match", "--max-disp", "16"]);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let rows = report_rows(dir.path());
    let matched: Vec<&Vec<String>> = rows.iter().filter(|row| row[0].starts_with("matched:")).collect();
    assert_eq!(matched.len(), 7, "{rows:?}");
    assert!(matched.iter().all(|row| row[5].is_empty() && row[6].is_empty()), "{rows:?}");

    // One stereo EXR with its Nuke disparity layers, as `synth --input` takes it.
    let scene = SyntheticScene::new(64, 48).unwrap();
    let zero = Plane::filled(64, 48, 0.0);
    let disparity = interaxial_io::NukeDisparity {
        d_l: scene.disparity_left(),
        d_r: scene.disparity_right(),
        dy_l: zero.clone(),
        dy_r: zero,
    };
    let shot = dir.path().join("shot.exr");
    let options = interaxial_io::StereoWriteOptions::default();
    interaxial_io::write_stereo(&shot, &scene.left(), &scene.right(), Some(&disparity), &options).unwrap();
    // Its ground truth in the same (linear) colour space: a PNG would be decoded from sRGB.
    let truth = dir.path().join("gt.exr");
    interaxial_io::write_image(&truth, &scene.view(0.5).unwrap(), &interaxial_io::WriteOptions::default())
        .unwrap();
    let output = report_on(dir.path(), &["--input", "shot.exr", "--gt", "gt.exr"]);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let rows = report_rows(dir.path());
    let pipeline: Vec<&Vec<String>> = rows.iter().filter(|row| row[0].starts_with("pipeline:")).collect();
    assert_eq!(pipeline.len(), 7, "{rows:?}");
    assert!(pipeline.iter().all(|row| row[5].parse::<f64>().is_ok_and(|psnr| psnr > 20.0)), "{rows:?}");
}

#[test]
fn report_names_the_bad_input_of_a_given_frame() {
    let dir = tempfile::tempdir().unwrap();
    frame_files(dir.path());
    let small = SyntheticScene::new(32, 24).unwrap();
    let options = interaxial_io::WriteOptions::default();
    interaxial_io::write_image(&dir.path().join("small.png"), &small.left(), &options).unwrap();
    let given = ["--left", "l.png", "--disp-left", "dl.pfm", "--disp-right", "dr.pfm"];
    for (args, named) in [
        (vec!["--right", "missing.png"], "missing.png"),
        (vec!["--right", "small.png"], "small.png"),
        (vec!["--right", "r.png", "--gt", "small.png"], "small.png"),
    ] {
        let output = report_on(dir.path(), &[&given[..], &args].concat());
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.contains(named), "{args:?}: {stderr}");
        assert!(!dir.path().join("report").exists(), "{args:?}: nothing written");
    }
    let output =
        report_on(dir.path(), &["--size", "64x48", "--left", "l.png", "--right", "r.png", "--match"]);
    assert_eq!(output.status.code(), Some(2), "{}", String::from_utf8_lossy(&output.stderr));
}
