//! Retargeting a shot to another screen, checked on the synthetic scene, whose geometry is
//! known: the plan is applied with the four stages and the vergence shift, the new pair is
//! matched, and its measured parallax on the target screen must land within 2% of the budget
//! at both ends. The command line prints the plan, writes both views, and refuses budgets it
//! cannot meet, saying what is possible.

use std::process::Command;

use interaxial_core::backward_map::BackwardMapParams;
use interaxial_core::disparities::{DisparitySettings, compute_disparities};
use interaxial_core::frame::{Frame, FrameParams};
use interaxial_core::retarget::{
    Budget, Edges, Hero, Parallax, Plan, Viewing, plan, plan_nonlinear, shot_depth, translate,
};
use interaxial_core::scene::SyntheticScene;
use interaxial_core::scene::sequence::SceneSequence;
use interaxial_core::{Image, Plane};

const CINEMA: Viewing = Viewing { screen_width: 12.0, distance: 15.0, interocular: Viewing::INTEROCULAR };
const TELEVISION: Viewing = Viewing { screen_width: 1.44, distance: 3.0, interocular: Viewing::INTEROCULAR };

#[test]
fn the_retargeted_pair_measures_the_budget_within_two_percent() {
    let scene = SyntheticScene::new(480, 270).unwrap();
    let depth = shot_depth([&scene.disparity_left()], 1.0).unwrap();
    let plan = plan(depth, &CINEMA, &TELEVISION, &Budget::DEFAULT).unwrap();
    assert_lands_on_the_budget(&plan, &retargeted(&scene, &plan, &DisparitySettings::DEFAULT));
}

#[test]
fn the_nonlinear_plan_lands_on_the_budget_and_keeps_the_subject_gradient() {
    let scene = SyntheticScene::new(480, 270).unwrap();
    let truth = scene.disparity_left();
    let depth = shot_depth([&truth], 1.0).unwrap();
    // The subject: the nearest quarter of the shot's disparities.
    let subject = [shot_depth([&truth], 25.0).unwrap().near, depth.near];
    let linear = plan(depth, &CINEMA, &TELEVISION, &Budget::DEFAULT).unwrap();
    let nonlinear = plan_nonlinear(depth, &CINEMA, &TELEVISION, &Budget::DEFAULT, subject).unwrap();
    assert!(nonlinear.curve.is_some(), "{nonlinear:?}");
    let settings = DisparitySettings::DEFAULT;
    let measured = retargeted(&scene, &nonlinear, &settings);
    let measured = without_gross_errors(&truth, &measured, &nonlinear);
    assert_lands_on_the_budget(&nonlinear, &measured);
    // The disparity gradient over the subject: the least-squares slope of the new pair's
    // measured disparity against the original's, on the subject's pixels.
    let gradient = |measured: &Plane| subject_slope(&truth, measured, subject);
    let (kept, scaled) = (
        gradient(&measured),
        gradient(&without_gross_errors(&truth, &retargeted(&scene, &linear, &settings), &linear)),
    );
    println!("subject gradient: nonlinear {kept:.3}, linear {scaled:.3} (the original's is 1)");
    assert!((kept - 1.0).abs() < 0.1, "nonlinear {kept}");
    assert!((kept - 1.0).abs() < (scaled - 1.0).abs() / 2.0, "nonlinear {kept}, linear {scaled}");
}

/// The left disparity (sub-pixel, measured by matching) of the scene's pair after `plan`,
/// hero left: the right view at the planned baseline (or curve), then the vergence shift.
fn retargeted(scene: &SyntheticScene, plan: &Plan, settings: &DisparitySettings) -> Plane {
    let (left, right) = (scene.left(), scene.right());
    let [_, position] = Hero::Left.positions(plan.scale as f32).unwrap();
    let remap = plan.view_remap(Hero::Left, true).unwrap();
    let params = FrameParams {
        maps: BackwardMapParams { alpha: position.unwrap(), remap, ..BackwardMapParams::DEFAULT },
        ..FrameParams::default()
    };
    let mut frame = Frame::new();
    frame.run(&left, &right, &scene.disparity_left(), &scene.disparity_right(), &params).unwrap();
    let shifts = Hero::Left.shifts(plan.shift as f32);
    let [new_left, new_right] = translate([&left, frame.view()], shifts, Edges::Extend).unwrap();
    let (matched, _) = compute_disparities(&new_left, &new_right, settings).unwrap();
    sub_pixel(&new_left, &new_right, &matched.left)
}

/// `measured` without its gross matching errors: samples more than 3 px from what `plan` maps
/// the true disparity to (the strip the vergence shift uncovers, 6% of the width, occlusions,
/// and the stripe pattern matched a period off). Asserts they are under 10%.
fn without_gross_errors(truth: &Plane, measured: &Plane, plan: &Plan) -> Plane {
    let mut kept = measured.clone();
    let mut gross = 0usize;
    for (value, &d) in kept.data_mut().iter_mut().zip(truth.data()) {
        if (f64::from(*value) - plan.remap(f64::from(d))).abs() > 3.0 {
            *value = f32::NAN;
            gross += 1;
        }
    }
    let share = gross as f64 / truth.data().len() as f64;
    println!("gross matching errors left out: {:.2}% of the pixels", share * 100.0);
    assert!(share < 0.1, "{share}");
    kept
}

/// Asserts the measured disparities' parallax on the television is within 2% of the
/// plan's budget at both ends.
fn assert_lands_on_the_budget(plan: &Plan, disparity: &Plane) {
    let measured = shot_depth([disparity], 1.0).unwrap();
    let parallax =
        Parallax::of(f64::from(measured.far), f64::from(measured.near), measured.width, &TELEVISION);
    let (behind, in_front) = plan.budget;
    let error = |got: f64, want: f64| (got - want).abs() / want;
    println!(
        "budget {:.1} / {:.1} mm; measured {:.1} / {:.1} mm (errors {:.2}%, {:.2}%)",
        behind * 1e3,
        in_front * 1e3,
        parallax.behind * 1e3,
        parallax.in_front * 1e3,
        error(parallax.behind, behind) * 100.0,
        error(parallax.in_front, in_front) * 100.0
    );
    assert!(error(parallax.behind, behind) < 0.02, "behind: {parallax:?} against {behind}");
    assert!(error(parallax.in_front, in_front) < 0.02, "in front: {parallax:?} against {in_front}");
}

/// The least-squares slope of `measured` against `truth` over the pixels whose true disparity
/// lies within `subject`.
fn subject_slope(truth: &Plane, measured: &Plane, subject: [f32; 2]) -> f64 {
    let pairs: Vec<(f64, f64)> = truth
        .data()
        .iter()
        .zip(measured.data())
        .filter(|(d, m)| (subject[0]..=subject[1]).contains(*d) && m.is_finite())
        .map(|(&d, &m)| (f64::from(d), f64::from(m)))
        .collect();
    let n = pairs.len() as f64;
    let (mean_d, mean_m) = pairs.iter().fold((0.0, 0.0), |(a, b), (d, m)| (a + d / n, b + m / n));
    let covariance: f64 = pairs.iter().map(|(d, m)| (d - mean_d) * (m - mean_m)).sum();
    let variance: f64 = pairs.iter().map(|(d, _)| (d - mean_d).powi(2)).sum();
    covariance / variance
}

/// The matched (whole-pixel) disparities refined to sub-pixel: the parabola through the sum
/// of squared differences over a 7×7 window at the match and its two neighbours.
fn sub_pixel(left: &Image, right: &Image, matched: &Plane) -> Plane {
    let (width, height) = left.size();
    let cost = |x: usize, y: usize, d: i64| -> Option<f64> {
        let mut sum = 0.0;
        for dy in -3i64..=3 {
            for dx in -3i64..=3 {
                let (xl, yy) = (x as i64 + dx, y as i64 + dy);
                let xr = xl - d;
                if xl < 0
                    || xr < 0
                    || xl >= width as i64
                    || xr >= width as i64
                    || yy < 0
                    || yy >= height as i64
                {
                    return None;
                }
                for plane in 0..left.channels() {
                    let a = left.plane(plane).get(xl as usize, yy as usize);
                    let b = right.plane(plane).get(xr as usize, yy as usize);
                    sum += f64::from(a - b).powi(2);
                }
            }
        }
        Some(sum)
    };
    Plane::from_fn(width, height, |x, y| {
        let d = matched.get(x, y);
        if !d.is_finite() {
            return f32::NAN;
        }
        let d = d.round() as i64;
        match (cost(x, y, d - 1), cost(x, y, d), cost(x, y, d + 1)) {
            (Some(a), Some(b), Some(c)) if a + c - 2.0 * b > 0.0 => {
                (d as f64 + 0.5 * (a - c) / (a + c - 2.0 * b)).clamp(d as f64 - 0.5, d as f64 + 0.5) as f32
            }
            _ => d as f32,
        }
    })
}

fn retarget(dir: &std::path::Path, extra: &[&str]) -> std::process::Output {
    let scene = |file: &str| dir.join(file).to_string_lossy().into_owned();
    Command::new(env!("CARGO_BIN_EXE_interaxial"))
        .args(["stage", "scene", "--set", "width=160", "--set", "height=90"])
        .args([
            "--out",
            &format!("left={}", scene("left.exr")),
            "--out",
            &format!("right={}", scene("right.exr")),
        ])
        .args(["--out", &format!("disparity_left={}", scene("dl.exr"))])
        .args(["--out", &format!("disparity_right={}", scene("dr.exr"))])
        .output()
        .unwrap();
    Command::new(env!("CARGO_BIN_EXE_interaxial"))
        .args(["retarget", "--left", "left.exr", "--right", "right.exr", "--disp-left", "dl.exr"])
        .args(["--disp-right", "dr.exr", "--source-width", "12", "--source-distance", "15"])
        .args(["--target-width", "1.44", "--target-distance", "3"])
        .args(extra)
        .current_dir(dir)
        .output()
        .unwrap()
}

#[test]
fn the_command_prints_the_plan_and_writes_the_new_pair() {
    let dir = tempfile::tempdir().unwrap();
    let output = retarget(dir.path(), &["--hero", "none", "--out-left", "l.exr", "--out-right", "r.exr"]);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    assert!(stdout.contains("plan: baseline x") && stdout.contains("target, after:"), "{stdout}");
    assert!(stdout.contains("65.0 mm behind"), "{stdout}");
    for file in ["l.exr", "r.exr"] {
        assert!(dir.path().join(file).is_file(), "{file}");
    }
}

#[test]
fn an_impossible_budget_says_what_is_possible_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    // A shot 160 px wide has little depth in pixels: a full television budget needs a
    // baseline far beyond twice the original.
    let output = retarget(dir.path(), &["--near-degrees", "5", "--out-left", "l.exr"]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "a farm must not retry it");
    assert!(
        stderr.contains("needs a baseline scale of") && stderr.contains("possible is up to 2"),
        "{stderr}"
    );
    assert!(!dir.path().join("l.exr").exists());
    let output = retarget(dir.path(), &["--hero", "both"]);
    assert!(String::from_utf8_lossy(&output.stderr).contains("left, right, none"));
}

#[test]
fn synth_places_either_hero_and_the_convergence() {
    let dir = tempfile::tempdir().unwrap();
    retarget(dir.path(), &["--percentile", "1"]);
    let synth = |extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_interaxial"))
            .args(["synth", "--left", "left.exr", "--right", "right.exr", "--disp-left", "dl.exr"])
            .args(["--disp-right", "dr.exr"])
            .args(extra)
            .current_dir(dir.path())
            .output()
            .unwrap()
    };
    let output = synth(&["--alpha", "1.5", "--hero", "none", "--out", "r.exr"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("--out-left"));
    let both = ["--alpha", "1.5", "--hero", "none", "--out", "r.exr", "--out-left", "l.exr"];
    let output = synth(&[&both[..], &["--convergence", "2%", "--edges", "scale"]].concat());
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let left = interaxial_io::read_image(&dir.path().join("l.exr")).unwrap();
    let right = interaxial_io::read_image(&dir.path().join("r.exr")).unwrap();
    assert_ne!(left, right);
    let output = synth(&["--alpha", "0.5", "--out", "x.exr", "--convergence", "5qq"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("`convergence`"));
    // Hero right: the right view is kept, so the new left view differs from the original left.
    let output = synth(&["--alpha", "0.5", "--hero", "right", "--out", "l2.exr"]);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let original = interaxial_io::read_image(&dir.path().join("left.exr")).unwrap();
    assert_ne!(interaxial_io::read_image(&dir.path().join("l2.exr")).unwrap(), original);
}

/// Over a shot of 3 frames given as patterns, one plan from the percentiles of every frame's
/// disparities (not the first frame's), applied to each frame; here non-linear.
#[test]
fn a_shot_of_three_frames_gets_one_plan_from_all_of_them() {
    let dir = tempfile::tempdir().unwrap();
    let writes: String = [("left", "l"), ("right", "r"), ("disparity_left", "dl"), ("disparity_right", "dr")]
        .iter()
        .map(|(port, file)| {
            format!(
                "[nodes.{file}]\ntype = \"write\"\nimage = \"scene.{port}\"\npath = \"{file}.####.exr\"\n\n"
            )
        })
        .collect();
    let pipeline = format!(
        "frames = \"0-2\"\n\n[nodes.scene]\ntype = \"scene\"\nwidth = 160\nheight = 90\nmotion = \"moving\"\n\n{writes}"
    );
    std::fs::write(dir.path().join("shot.toml"), pipeline).unwrap();
    let made = Command::new(env!("CARGO_BIN_EXE_interaxial"))
        .args(["run", "shot.toml"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(made.status.success(), "{}", String::from_utf8_lossy(&made.stderr));
    let output = Command::new(env!("CARGO_BIN_EXE_interaxial"))
        .args(["retarget", "--left", "l.####.exr", "--right", "r.####.exr", "--disp-left", "dl.####.exr"])
        .args(["--disp-right", "dr.####.exr", "--frames", "0-2", "--mapping", "nonlinear"])
        .args(["--source-width", "12", "--source-distance", "15", "--target-width", "1.44"])
        .args(["--target-distance", "3", "--out-left", "nl.####.exr", "--out-right", "nr.####.exr"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let sequence = SceneSequence::new(160, 90).unwrap();
    let frames: Vec<Plane> = (0..=2).map(|t| sequence.frame(t).unwrap().disparity_left()).collect();
    let line = |depth: interaxial_core::retarget::ShotDepth| {
        format!("shot disparity: {:.2} px (far) .. {:.2} px (near)", depth.far, depth.near)
    };
    let shot = line(shot_depth(&frames, 1.0).unwrap());
    assert!(stdout.contains(&shot), "{shot}\n{stdout}");
    assert!(!stdout.contains(&line(shot_depth(&frames[..1], 1.0).unwrap())), "{stdout}");
    assert!(stdout.contains("mapping: nonlinear"), "{stdout}");
    for frame in 0..=2 {
        for view in ["nl", "nr"] {
            assert!(dir.path().join(format!("{view}.{frame:04}.exr")).is_file(), "{view} {frame}");
        }
    }
}
