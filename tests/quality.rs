//! Quality floors of `interaxial eval` on shared Middlebury scenes with ground-truth
//! disparities at alpha 0.5, and "artifact removal never lowers PSNR". The floors sit a
//! little below the measured figures (README, quality section) so a regression fails and
//! noise does not.

use std::path::Path;
use std::process::Command;

use crate::support::shared_data;

/// Small scenes covering a 2003 set (Teddy), fine texture (Cloth1) and many disparity
/// holes (Flowerpots).
const SCENES: &str = "Teddy,Cloth1,Flowerpots";

/// One row of `eval.csv`, by column name.
struct Row {
    scene: String,
    psnr_before: f64,
    psnr_after: f64,
    ssim_before: f64,
    ssim_after: f64,
    changed_fraction: f64,
}

fn eval(out: &Path, scenes: &str, extra: &[&str]) -> Vec<Row> {
    eval_at(out, scenes, "0.5", extra)
}

fn eval_at(out: &Path, scenes: &str, alpha: &str, extra: &[&str]) -> Vec<Row> {
    let data = shared_data().join("middlebury");
    let output = Command::new(env!("CARGO_BIN_EXE_interaxial"))
        .args(["eval", "--data"])
        .arg(&data)
        .args(["--alpha", alpha, "--scenes", scenes, "--out"])
        .arg(out)
        .args(extra)
        // The consistent detection unless the test picks one.
        .args(if extra.contains(&"--detection") { &[][..] } else { &["--detection", "consistent"][..] })
        .output()
        .expect("run interaxial eval");
    assert!(output.status.success(), "eval failed: {}", String::from_utf8_lossy(&output.stderr));
    let csv = std::fs::read_to_string(out.join("eval.csv")).expect("eval.csv");
    assert!(out.join("eval.md").is_file());
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).expect(name);
    lines
        .map(|line| line.split(',').collect::<Vec<_>>())
        .filter(|fields| !fields[0].starts_with("mean"))
        .map(|fields| {
            let number = |name: &str| fields[column(name)].parse::<f64>().expect(name);
            Row {
                scene: fields[column("scene")].to_owned(),
                psnr_before: number("psnr_before"),
                psnr_after: number("psnr_after"),
                ssim_before: number("ssim_before"),
                ssim_after: number("ssim_after"),
                changed_fraction: number("changed_fraction"),
            }
        })
        .collect()
}

fn check_floors_and_removal(rows: &[Row], floors: &[(&str, f64)], label: &str) {
    assert_eq!(rows.len(), floors.len(), "{label}: one row per scene");
    for (scene, floor) in floors {
        let row = rows.iter().find(|row| row.scene == *scene).expect(scene);
        assert!(row.psnr_before >= *floor, "{label} {scene}: {:.3} dB < floor {floor}", row.psnr_before);
        assert!(
            row.psnr_after >= row.psnr_before - 0.05,
            "{label} {scene}: removal lowers PSNR {:.3} -> {:.3}",
            row.psnr_before,
            row.psnr_after
        );
        assert!(
            row.ssim_after >= row.ssim_before - 0.0005,
            "{label} {scene}: removal lowers SSIM {:.4} -> {:.4}",
            row.ssim_before,
            row.ssim_after
        );
    }
}

#[test]
fn enhanced_and_paper_modes_meet_their_floors_and_removal_never_hurts() {
    let dir = tempfile::tempdir().unwrap();
    // Measured: enhanced 31.63, 42.93, 32.13 dB; paper 29.74, 41.46, 31.57 dB.
    let enhanced = eval(&dir.path().join("enhanced"), SCENES, &["--mode", "enhanced"]);
    check_floors_and_removal(
        &enhanced,
        &[("Teddy", 31.45), ("Cloth1", 42.75), ("Flowerpots", 31.95)],
        "enhanced",
    );
    let paper = eval(&dir.path().join("paper"), SCENES, &["--mode", "paper"]);
    check_floors_and_removal(&paper, &[("Teddy", 29.55), ("Cloth1", 41.25), ("Flowerpots", 31.4)], "paper");
    for (e, p) in enhanced.iter().zip(&paper) {
        assert_eq!(e.scene, p.scene);
        assert!(
            e.psnr_before >= p.psnr_before + 0.3,
            "{}: enhanced {:.3} vs paper {:.3}",
            e.scene,
            e.psnr_before,
            p.psnr_before
        );
    }
}

#[test]
fn the_paper_detection_blurs_fine_texture() {
    // Cloth1 is fine texture: the paper's top-5% rule smooths it (measured 42.93 -> 40.95 dB).
    let dir = tempfile::tempdir().unwrap();
    let paper = eval(dir.path(), "Cloth1", &["--detection", "paper"]);
    let cloth = paper.iter().find(|row| row.scene == "Cloth1").unwrap();
    assert!(
        cloth.psnr_after < cloth.psnr_before - 0.5,
        "{:.3} -> {:.3}",
        cloth.psnr_before,
        cloth.psnr_after
    );
}

#[test]
fn eval_errors_name_the_problem_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_interaxial"))
            .arg("eval")
            .args(args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap()
    };
    let missing = dir.path().join("no-such-folder");
    let output = run(&["--data", missing.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&output.stderr).contains("scenes.tsv"));
    let data = shared_data().join("middlebury");
    let output = run(&["--data", data.to_str().unwrap(), "--scenes", "Atlantis"]);
    assert_eq!(output.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&output.stderr).contains("Atlantis"));
    let output = run(&["--data", data.to_str().unwrap(), "--mode", "fancy"]);
    assert_eq!(output.status.code(), Some(2));
    let output = run(&["--data", data.to_str().unwrap(), "--oracle-mask=-1"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("oracle threshold"));
    let output = run(&["--data", data.to_str().unwrap(), "--alpha", "2.5"]);
    assert_eq!(output.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&output.stderr).contains("`alpha`"));
    assert!(!out.exists(), "no output on error");
}

/// `--oracle-mask`: above every error it marks nothing, so removal changes nothing; below,
/// it marks the pixels with large errors, more than the consistent detection finds.
#[test]
fn the_oracle_mask_replaces_the_detection() {
    let dir = tempfile::tempdir().unwrap();
    let nothing = &eval(&dir.path().join("nothing"), "Teddy", &["--oracle-mask", "1"])[0];
    assert_eq!(nothing.changed_fraction, 0.0);
    assert_eq!(nothing.psnr_after, nothing.psnr_before);
    let oracle = &eval(&dir.path().join("oracle"), "Teddy", &["--oracle-mask", "0.2"])[0];
    let consistent = &eval(&dir.path().join("consistent"), "Teddy", &[])[0];
    assert_eq!(oracle.psnr_before, consistent.psnr_before, "the same synthesis");
    assert!(
        oracle.changed_fraction > consistent.changed_fraction,
        "oracle changes {} of the pixels, consistent detection {}",
        oracle.changed_fraction,
        consistent.changed_fraction
    );
    let markdown = std::fs::read_to_string(dir.path().join("oracle").join("eval.md")).unwrap();
    assert!(markdown.contains("oracle mask (ground-truth error > 0.2)"), "{markdown}");
}

#[test]
fn enhanced_mode_beats_the_best_peer_off_centre_too() {
    // Teddy at alpha 0.75 (Fukushima: 32.37 dB; measured enhanced 32.57, paper 30.37).
    let dir = tempfile::tempdir().unwrap();
    let enhanced = eval_at(dir.path(), "Teddy", "0.75", &["--mode", "enhanced"]);
    check_floors_and_removal(&enhanced, &[("Teddy", 32.4)], "enhanced at 0.75");
}

#[test]
fn with_the_block_matcher_enhanced_mode_and_its_refinement_gain_over_paper_mode() {
    // Measured at alpha 0.5: enhanced (refined matcher) Teddy 30.13, Flowerpots 33.40 dB;
    // enhanced with `--refine none` 30.01, 32.87; paper 29.86, 32.23.
    let dir = tempfile::tempdir().unwrap();
    let scenes = "Teddy,Flowerpots";
    let matched = ["--disparity", "match"];
    let enhanced =
        eval(&dir.path().join("enhanced"), scenes, &[&matched[..], &["--mode", "enhanced"]].concat());
    check_floors_and_removal(&enhanced, &[("Teddy", 29.95), ("Flowerpots", 33.2)], "enhanced, matched");
    let paper = eval(&dir.path().join("paper"), scenes, &[&matched[..], &["--mode", "paper"]].concat());
    check_floors_and_removal(&paper, &[("Teddy", 29.7), ("Flowerpots", 32.05)], "paper, matched");
    let unrefined = eval(
        &dir.path().join("unrefined"),
        scenes,
        &[&matched[..], &["--mode", "enhanced", "--refine", "none"]].concat(),
    );
    let mean = |rows: &[Row]| rows.iter().map(|row| row.psnr_before).sum::<f64>() / rows.len() as f64;
    assert!(
        mean(&enhanced) >= mean(&paper) + 0.5,
        "enhanced {:.3} vs paper {:.3}",
        mean(&enhanced),
        mean(&paper)
    );
    assert!(
        mean(&enhanced) >= mean(&unrefined) + 0.2,
        "refined {:.3} vs unrefined {:.3}",
        mean(&enhanced),
        mean(&unrefined)
    );
}
