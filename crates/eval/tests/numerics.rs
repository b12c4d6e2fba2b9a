//! The numerics report as a library, on a small synthetic scene and on a frame in memory.

use interaxial_core::diffusion::Scheme;
use interaxial_eval::numerics::{self, DiffusionInput, PipelineRows, Stereo, stiff_rows};

#[test]
fn the_report_sweeps_every_scheme_and_scores_both_pipelines() {
    let stereo = Stereo::synthetic(48, 32, 0.5).unwrap();
    let input = DiffusionInput::new(&stereo, "synthetic scene 48x32").unwrap();
    assert_eq!(input.source, "synthetic scene 48x32, alpha 0.5, paper detection");
    assert!(
        input
            .summary()
            .starts_with("diffusion input: synthetic scene 48x32, alpha 0.5, paper detection, 48x32x3,")
    );
    let report = numerics::measure(&input, &stereo, PipelineRows::GivenAndMatched, 1).unwrap();
    let of = |scheme: &str| -> Vec<&numerics::Row> {
        report.rows.iter().filter(|row| row.scheme == scheme).collect()
    };
    let exact = of("exact");
    assert!(exact.len() >= 9, "{exact:?}");
    let errors: Vec<f64> = exact.iter().map(|row| row.max_abs_err.unwrap()).collect();
    assert!(errors.last().unwrap() < &1e-5 && errors[0] > errors[errors.len() - 1], "{errors:?}");
    assert_eq!(of("paper").len(), 6);
    assert_eq!(of("stable").len(), 5);
    for scheme in ["paper", "stable", "exact"] {
        assert_eq!(of(scheme).iter().filter(|row| row.default).count(), 1, "one default {scheme} row");
    }
    for prefix in ["pipeline", "matched"] {
        let rows: Vec<_> =
            report.rows.iter().filter(|row| row.scheme.starts_with(&format!("{prefix}:"))).collect();
        assert_eq!(rows.len(), 7, "{prefix}");
        assert!(
            rows.iter().all(|row| row.psnr.is_some_and(|db| db > 20.0) && row.max_abs_err.is_none()),
            "{rows:?}"
        );
    }
    assert_eq!(report.stiff.len(), 9);

    let csv = report.csv();
    assert_eq!(csv.lines().count(), report.rows.len() + 1);
    assert!(csv.starts_with("scheme,knob,time_ms,max_abs_err,rms_err,psnr,ssim\npaper,1,"), "{csv}");
    let table = report.table();
    assert_eq!(table.matches(" (default)").count(), report.rows.iter().filter(|row| row.default).count());
    assert!(table.starts_with("\nscheme "), "{table}");
    assert!(report.stiff_table().lines().nth(1).unwrap().starts_with("stiff cases (64x64 checkerboard"));
    let svg = report.plot().unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("synthetic scene 48x32, alpha 0.5, paper detection"));

    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("nested/report");
    report.write(&out).unwrap();
    assert_eq!(std::fs::read_to_string(out.join("report.csv")).unwrap(), csv);
    assert_eq!(std::fs::read_to_string(out.join("stiff.csv")).unwrap(), report.stiff_csv());
    assert_eq!(std::fs::read_to_string(out.join("error_vs_time.svg")).unwrap(), svg);
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 3, "no temporary files");
}

#[test]
fn a_frame_in_memory_without_ground_truth_gets_only_its_own_pipeline_rows_unscored() {
    let mut stereo = Stereo::synthetic(40, 24, 0.25).unwrap();
    stereo.truth = None;
    let rows = numerics::pipeline_rows("matched", &stereo.matched().unwrap(), 1).unwrap();
    let names: Vec<&str> = rows.iter().map(|row| row.scheme.as_str()).collect();
    assert_eq!(
        names,
        [
            "matched:none",
            "matched:paper",
            "matched:stable",
            "matched:stable",
            "matched:stable",
            "matched:exact",
            "matched:exact"
        ]
    );
    assert!(rows.iter().all(|row| row.psnr.is_none() && row.ssim.is_none()));
    // The stable rows' knob is their iteration count; the default is the middle one.
    let stable: Vec<(u32, bool)> = rows[2..5].iter().map(|row| (row.knob, row.default)).collect();
    assert_eq!(stable, [(10, false), (20, true), (40, false)]);
    let input = DiffusionInput::new(&stereo, "frame l.png").unwrap();
    let report = numerics::measure(&input, &stereo, PipelineRows::Given, 1).unwrap();
    let prefixed: Vec<&str> =
        report.rows.iter().map(|row| row.scheme.as_str()).filter(|s| s.contains(':')).collect();
    assert!(prefixed.len() == 7 && prefixed.iter().all(|s| s.starts_with("pipeline:")), "{prefixed:?}");
    let csv = report.csv();
    assert!(csv.lines().last().unwrap().ends_with(",,,,"), "no errors and no scores: {csv}");
}

#[test]
fn only_the_paper_scheme_amplifies_the_stiff_checkerboard() {
    let rows = stiff_rows().unwrap();
    for row in &rows {
        assert!((row.range.1 - row.range.0 - row.growth).abs() < 1e-6, "{row:?}");
        match row.scheme {
            Scheme::Paper => assert!(row.growth > 10.0, "{row:?}"),
            Scheme::Stable | Scheme::Exact => assert!(row.growth <= 1.0 + 1e-4, "{row:?}"),
        }
    }
}
