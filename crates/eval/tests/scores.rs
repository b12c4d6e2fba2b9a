//! The evaluation as a library: on a small Middlebury-layout folder written from the
//! synthetic scene, and on the shared Middlebury set.

use std::path::{Path, PathBuf};

use interaxial_core::confidence::Detection;
use interaxial_core::metrics::psnr;
use interaxial_core::scene::SyntheticScene;
use interaxial_core::{CoreError, Image, Plane};
use interaxial_eval::scores::{COLUMNS, with_means};
use interaxial_eval::{DisparitySource, Error, EvalOptions, Matcher, Row, Scored, evaluate, figures};
use interaxial_io::{PngDepth, write_png};

/// What the disparity files of the written scene are divided by.
const DIVISOR: f32 = 64.0;

/// The synthetic scene at `width × height` as scene `Synthetic` of a Middlebury folder in
/// `data`: 8-bit views, 16-bit disparities (× [`DIVISOR`]), ground-truth views at 0.25 and 0.5.
fn write_synthetic_scene(data: &Path, width: usize, height: usize) {
    let scene = SyntheticScene::new(width, height).unwrap();
    let folder = data.join("Synthetic");
    std::fs::create_dir_all(&folder).unwrap();
    let disparity = |plane: Plane| {
        let scaled = Plane::from_fn(width, height, |x, y| plane.get(x, y) * DIVISOR / 65535.0);
        Image::from_planes(vec![scaled]).unwrap()
    };
    write_png(&folder.join("left.png"), &scene.left(), PngDepth::Eight).unwrap();
    write_png(&folder.join("right.png"), &scene.right(), PngDepth::Eight).unwrap();
    write_png(&folder.join("dl.png"), &disparity(scene.disparity_left()), PngDepth::Sixteen).unwrap();
    write_png(&folder.join("dr.png"), &disparity(scene.disparity_right()), PngDepth::Sixteen).unwrap();
    for (alpha, name) in [(0.25, "quarter.png"), (0.5, "middle.png")] {
        write_png(&folder.join(name), &scene.view(alpha).unwrap(), PngDepth::Eight).unwrap();
    }
    let index = format!(
        "scene\tset\tsize\tWxH\tleft\tright\tdisp_left\tdisp_right\tdivisor\tviews\n\
         Synthetic\t-\t-\t{width}x{height}\tleft.png\tright.png\tdl.png\tdr.png\t{DIVISOR}\t\
         quarter.png@0.25,middle.png@0.5\n\
         NoTruth\t-\t-\t{width}x{height}\tleft.png\tright.png\tdl.png\t-\t{DIVISOR}\tmiddle.png@0.5\n"
    );
    std::fs::write(data.join("scenes.tsv"), index).unwrap();
}

fn synthetic_data() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    write_synthetic_scene(&data, 96, 64);
    (dir, data)
}

#[test]
fn every_alpha_with_a_ground_truth_view_is_scored_and_the_callback_sees_its_images() {
    let (_dir, data) = synthetic_data();
    let options = EvalOptions { alphas: vec![0.5, 0.25, 0.75], ..EvalOptions::default() };
    let mut seen = Vec::new();
    let evaluation = evaluate(&data, &options, |scored| {
        // The row's figures are those of the images handed over (up to the last bits of a
        // parallel sum).
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
        assert!(close(scored.row.psnr_before, psnr(scored.truth, scored.view, 1.0).unwrap()));
        assert!(close(scored.row.psnr_after, psnr(scored.truth, scored.removed, 1.0).unwrap()));
        assert_eq!(scored.confidence.size(), scored.view.size());
        seen.push(scored.row.clone());
        Ok(())
    })
    .unwrap();
    // The scene's own order of views (0.25, then 0.5); 0.75 has no view; one mean per alpha
    // in the options' order, none for 0.75.
    let scenes: Vec<(&str, f32)> =
        evaluation.rows.iter().map(|row| (row.scene.as_str(), row.alpha)).collect();
    assert_eq!(scenes, [("Synthetic", 0.25), ("Synthetic", 0.5), ("mean (1)", 0.5), ("mean (1)", 0.25)]);
    assert_eq!(seen, evaluation.rows[..2]);
    for row in &evaluation.rows[..2] {
        assert!(row.psnr_before > 25.0, "{row:?}");
        assert!((0.0..=1.0).contains(&row.changed_fraction) && row.match_ms == 0.0, "{row:?}");
        // The ground truth against itself: no bad pixel.
        assert_eq!(row.bad.map(|bad| bad.bad2_all), Some(0.0), "{row:?}");
        // The border strips and the interior split the view's error between them.
        let (interior, border) = (row.psnr_interior.unwrap(), row.psnr_border.unwrap());
        let mse = |db: f64| 10f64.powf(-db / 10.0);
        let f = row.border_fraction;
        assert!(f > 0.0 && f < 0.5, "{row:?}");
        let whole = -10.0 * ((1.0 - f) * mse(interior) + f * mse(border)).log10();
        assert!((whole - row.psnr_before).abs() < 1e-6, "{whole} vs {row:?}");
    }
    assert_eq!(evaluation.rows[0].view, "quarter.png");
    assert_eq!(evaluation.rows[2].psnr_after, evaluation.rows[1].psnr_after);
    assert_eq!(evaluation.settings, options.settings());
}

#[test]
fn the_block_matcher_and_the_paper_mode_give_their_own_scores() {
    let (_dir, data) = synthetic_data();
    let score = |options: EvalOptions| evaluate(&data, &options, |_| Ok(())).unwrap().rows[0].clone();
    let truth = score(EvalOptions { alphas: vec![0.5], ..EvalOptions::default() });
    let matched = |matcher: Matcher| {
        let options = EvalOptions {
            alphas: vec![0.5],
            disparity: DisparitySource::Match,
            matcher,
            ..EvalOptions::default()
        };
        score(options)
    };
    let rows = Matcher::ALL.map(matched);
    for matched in &rows {
        assert!(matched.match_ms > 0.0, "{matched:?}");
        assert!(matched.psnr_before < truth.psnr_before, "matched {matched:?}, ground truth {truth:?}");
        let bad = matched.bad.expect("the index pair's left view has a ground truth");
        assert!(bad.bad2_all > 0.0 && bad.bad2_all <= bad.bad1_all, "{matched:?}");
    }
    assert_ne!(rows[0].psnr_before, rows[1].psnr_before, "the default matcher is not the block matcher");
    assert_ne!(rows[1].psnr_before, rows[2].psnr_before, "refined or not");
    let paper = EvalOptions {
        alphas: vec![0.5],
        mode: interaxial_core::backward_map::SynthesisMode::Paper,
        ..EvalOptions::default()
    };
    let paper = score(paper);
    assert!((paper.psnr_before - truth.psnr_before).abs() > 1e-6, "paper {paper:?}, enhanced {truth:?}");
}

#[test]
fn the_tables_and_figures_are_written_where_the_markdown_links_them() {
    let (dir, data) = synthetic_data();
    let out = dir.path().join("out");
    let options = EvalOptions { alphas: vec![0.5], ..EvalOptions::default() };
    let mut sidecars = Vec::new();
    let evaluation = evaluate(&data, &options, |scored| {
        let figure = scored.figure(&options.settings());
        figures::write(&out.join("figures"), &figure)?;
        sidecars.push(figure.sidecar);
        Ok(())
    })
    .unwrap();
    let markdown = evaluation.write(&out, &sidecars).unwrap();
    assert_eq!(std::fs::read_to_string(out.join("eval.md")).unwrap(), markdown);
    let csv = std::fs::read_to_string(out.join("eval.csv")).unwrap();
    assert_eq!(csv, evaluation.csv());
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], COLUMNS.join(","));
    assert!(
        lines[1].starts_with("Synthetic,middle.png,0.5,") && lines[2].starts_with("mean (1),,0.5,"),
        "{csv}"
    );
    assert_eq!(lines.len(), 3);
    assert!(markdown.starts_with(&format!("{}. PSNR in dB", options.settings())), "{markdown}");
    assert!(markdown.contains("| Synthetic | middle.png | 0.5 |"), "{markdown}");
    assert!(
        markdown.contains(&format!("| ground truth | 0.5 | 1 | {:.2} → ", evaluation.rows[0].psnr_before))
    );
    assert!(markdown.contains("- [Synthetic_a0.50](figures/Synthetic_a0.50.png)"), "{markdown}");
    let sidecar: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("figures/Synthetic_a0.50.json")).unwrap())
            .unwrap();
    assert_eq!(sidecar["scene"], "Synthetic");
    assert_eq!(sidecar["settings"], options.settings().as_str());
    let png = interaxial_io::read_image(&out.join("figures/Synthetic_a0.50.png")).unwrap();
    assert_eq!(
        png.size(),
        (
            sidecar["figure_width"].as_u64().unwrap() as usize,
            sidecar["figure_height"].as_u64().unwrap() as usize
        )
    );
    let mut files: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|entry| entry.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(files, ["eval.csv", "eval.md", "figures"], "no temporary files left");
}

#[test]
fn errors_say_what_failed_and_keep_their_cause() {
    let (_dir, data) = synthetic_data();
    let run = |options: EvalOptions| evaluate(&data, &options, |_| Ok(())).unwrap_err();
    let unknown = run(EvalOptions { scenes: vec!["Atlantis".into()], ..EvalOptions::default() });
    assert!(matches!(&unknown, Error::UnknownScene { name, .. } if name == "Atlantis"), "{unknown}");
    let nothing = run(EvalOptions { alphas: vec![0.75], ..EvalOptions::default() });
    assert!(matches!(nothing, Error::NothingToEvaluate { .. }), "{nothing}");
    // From (left, quarter), the right view is alpha 4: the synthesis refuses it, by name.
    let pair = Some(["left".to_owned(), "quarter".to_owned()]);
    let far = EvalOptions { pair: pair.clone(), targets: vec!["right".into()], ..EvalOptions::default() };
    let far = run(EvalOptions { disparity: DisparitySource::Match, ..far });
    assert!(far.to_string().contains("alpha 4"), "{far}");
    assert!(format!("{:?}", std::error::Error::source(&far)).contains("alpha"), "{far:?}");
    // Ground truth exists for the index pair only.
    let narrow = run(EvalOptions { pair, targets: vec!["middle".into()], ..EvalOptions::default() });
    assert!(matches!(narrow, Error::Context { .. }), "{narrow}");
    let cause = std::error::Error::source(&narrow).unwrap().to_string();
    assert!(cause.contains("left.png, right.png only, not for left.png, quarter.png"), "{cause}");
    let twice = run(EvalOptions { pair: Some(["left".into(), "left.png".into()]), ..EvalOptions::default() });
    assert!(matches!(&twice, Error::SameViewTwice(name) if name == "left.png"), "{twice}");
    let bad_name = run(EvalOptions { without: vec!["sparkle".into()], ..EvalOptions::default() });
    assert!(bad_name.to_string().contains("sparkle"), "{bad_name}");

    // A missing view: the scene and its folder, then the file underneath.
    std::fs::remove_file(data.join("Synthetic/right.png")).unwrap();
    let missing = run(EvalOptions::default());
    assert!(missing.to_string().starts_with("scene Synthetic in "), "{missing}");
    let cause = std::error::Error::source(&missing).expect("the read failure");
    assert!(cause.to_string().contains("right.png"), "{cause}");

    // An error of the callback ends the run as it is.
    std::fs::copy(data.join("Synthetic/left.png"), data.join("Synthetic/right.png")).unwrap();
    let stop = |_: Scored<'_>| Err(CoreError::InvalidImage("stop".into()).into());
    let stop = evaluate(&data, &EvalOptions::default(), stop).unwrap_err();
    assert!(matches!(&stop, Error::Core(CoreError::InvalidImage(text)) if text == "stop"), "{stop}");
}

#[test]
fn external_maps_are_scored_like_the_same_maps_given_as_ground_truth() {
    let (dir, data) = synthetic_data();
    let external = dir.path().join("external");
    let folder = external.join("Synthetic").join("left_right");
    std::fs::create_dir_all(&folder).unwrap();
    // The ground truth as the other tool's maps: a PFM for the left, a PNG (× divisor) for the right.
    let scene = SyntheticScene::new(96, 64).unwrap();
    interaxial_io::write_pfm(
        &folder.join("left.pfm"),
        &Image::from_planes(vec![scene.disparity_left()]).unwrap(),
    )
    .unwrap();
    std::fs::copy(data.join("Synthetic/dr.png"), folder.join("right.png")).unwrap();
    std::fs::write(folder.join("match_ms.txt"), "42").unwrap();
    let score = |disparity: DisparitySource| {
        let options = EvalOptions { alphas: vec![0.5], disparity, ..EvalOptions::default() };
        evaluate(&data, &options, |_| Ok(())).unwrap()
    };
    let truth = score(DisparitySource::Gt).rows[0].clone();
    let evaluation = score(DisparitySource::External(external.clone()));
    let row = &evaluation.rows[0];
    assert!((row.psnr_before - truth.psnr_before).abs() < 0.05, "{row:?} vs {truth:?}");
    assert_eq!(row.match_ms, 42.0);
    assert!(row.bad.unwrap().bad2_all < 0.01, "{row:?}");
    assert_eq!(evaluation.label, "external maps (external)");

    std::fs::remove_file(folder.join("right.png")).unwrap();
    let options = EvalOptions { disparity: DisparitySource::External(external), ..EvalOptions::default() };
    let missing = evaluate(&data, &options, |_| Ok(())).unwrap_err();
    let cause = std::error::Error::source(&missing).unwrap().to_string();
    assert!(cause.contains("no right disparity map") && cause.contains("left_right"), "{cause}");
}

#[test]
fn any_pair_and_target_synthesize_at_the_alpha_their_positions_give() {
    let (_dir, data) = synthetic_data();
    // From (left, middle) the quarter view is halfway: alpha 0.5, half the index baseline.
    let options = EvalOptions {
        pair: Some(["left".into(), "middle".into()]),
        targets: vec!["quarter".into()],
        disparity: DisparitySource::Match,
        ..EvalOptions::default()
    };
    let evaluation = evaluate(&data, &options, |_| Ok(())).unwrap();
    let row = &evaluation.rows[0];
    assert_eq!((row.view.as_str(), row.alpha), ("quarter.png", 0.5));
    assert!(row.psnr_before > 25.0, "{row:?}");
    // The left view's ground truth, scaled to the pair's baseline, still scores its map.
    assert!(row.bad.unwrap().bad2_all < 0.2, "{row:?}");
    assert_eq!(evaluation.rows[1].scene, "mean (1)");
    assert!(evaluation.settings.contains("pair: left, middle"), "{}", evaluation.settings);
}

#[test]
fn the_mean_rows_average_each_alpha() {
    let row = |scene: &str, alpha: f32, psnr: f64| Row {
        scene: scene.into(),
        alpha,
        psnr_before: psnr,
        ..Row::default()
    };
    let rows = [row("A", 0.5, 30.0), row("B", 0.5, 34.0), row("A", 0.25, 40.0)];
    let all = with_means(&rows, &[0.25, 0.5, 0.75]);
    assert_eq!(all.len(), 5);
    assert_eq!((all[3].scene.as_str(), all[3].alpha, all[3].psnr_before), ("mean (1)", 0.25, 40.0));
    assert_eq!((all[4].scene.as_str(), all[4].alpha, all[4].psnr_before), ("mean (2)", 0.5, 32.0));
    assert_eq!(all[4].fields()[3], "32.000");
}

/// The shared real-data folder (`../shared/data` beside the workspace), or
/// `INTERAXIAL_SHARED_DATA` when set; `None` when it is not there.
fn shared_middlebury() -> Option<PathBuf> {
    let dir = std::env::var_os("INTERAXIAL_SHARED_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data"))
        .join("middlebury");
    dir.is_dir().then_some(dir)
}

#[test]
fn on_the_shared_middlebury_set_teddy_scores_well_and_the_detection_decides_what_changes() {
    let Some(data) = shared_middlebury() else {
        eprintln!("shared Middlebury data not found: skipped");
        return;
    };
    let score = |detection: Detection| {
        let options = EvalOptions {
            alphas: vec![0.5],
            scenes: vec!["Teddy".into()],
            detection,
            ..EvalOptions::default()
        };
        let evaluation = evaluate(&data, &options, |_| Ok(())).unwrap();
        assert_eq!(evaluation.rows.len(), 2, "Teddy and its mean");
        evaluation.rows[0].clone()
    };
    // Enhanced mode with ground-truth disparities (README, quality section).
    let teddy = score(Detection::DEFAULT);
    assert_eq!(teddy.scene, "Teddy");
    assert!(teddy.psnr_before > 31.0 && teddy.psnr_after > teddy.psnr_before - 1e-9, "{teddy:?}");
    assert!(teddy.ssim_before > 0.85, "{teddy:?}");
    // The paper's detection marks its 5% quota: the same synthesis, more pixels changed.
    let paper = score(Detection::Paper);
    // (The same synthesis; the PSNR's parallel sum may differ in its last bits.)
    assert!((paper.psnr_before - teddy.psnr_before).abs() < 1e-9, "{paper:?} vs {teddy:?}");
    assert!(paper.changed_fraction > 0.01 && paper.changed_fraction > teddy.changed_fraction, "{paper:?}");
}
