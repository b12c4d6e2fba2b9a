//! Render-farm tasks: the Open Job Description template in `examples/farm` checked and run by
//! `openjd` (chunked outputs byte-identical to one run), a task killed mid-frame and re-run,
//! `--skip-existing`, the thread count a farm sets, and the exit codes a farm acts on.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant, SystemTime};

use interaxial_core::scene::SyntheticScene;

/// The job bundle folder and its template.
fn template() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/farm/interaxial-job/template.yaml")
}

/// `interaxial` in `dir`, with no thread variables inherited from the test's environment.
fn interaxial(dir: &Path) -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_interaxial"));
    command.current_dir(dir).env_remove("RAYON_NUM_THREADS").env_remove("CUE_THREADS");
    command
}

fn run(dir: &Path, args: &[&str]) -> Output {
    interaxial(dir).args(args).output().unwrap()
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// `openjd`, or a failure that says how to install it.
fn openjd(args: &[&str]) -> Output {
    match Command::new("openjd").args(args).env_remove("RAYON_NUM_THREADS").env_remove("CUE_THREADS").output()
    {
        Ok(output) => output,
        Err(err) => panic!(
            "cannot run `openjd` ({err}): install the Open Job Description CLI with \
             `python3 -m pip install openjd-cli`"
        ),
    }
}

/// Stereo PNG pairs `plates/shot_left.####.png` / `shot_right` for `frames`, each frame with
/// its own textures, and the pipeline file `shot.toml` (the paper's method, two outputs per
/// frame: the new view and its artifact map).
fn shot(dir: &Path, frames: std::ops::RangeInclusive<i64>, (width, height): (usize, usize)) {
    let options = interaxial_io::WriteOptions::default();
    for frame in frames {
        let scene = SyntheticScene::with_seed(width, height, frame as u64).unwrap();
        for (view, image) in [("left", scene.left()), ("right", scene.right())] {
            let path = dir.join(format!("plates/shot_{view}.{frame:04}.png"));
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            interaxial_io::write_image(&path, &image, &options).unwrap();
        }
    }
    let max_disparity = (width / 8).max(4);
    let text = format!(
        r#"frames = "1-6"

[nodes.plate]
type = "read"
path = "plates/shot_%V.####.png"

[nodes.disp]
type = "match"
left = "plate.left"
right = "plate.right"
max_disparity = {max_disparity}

[nodes.maps]
type = "backward_maps"
disparity_left = "disp.disparity_left"
disparity_right = "disp.disparity_right"
alpha = 0.6

[nodes.view]
type = "synthesize"
left = "plate.left"
right = "plate.right"
maps = "maps.maps"

[nodes.artifacts]
type = "confidence"
image = "view.image"
left = "plate.left"
right = "plate.right"
maps = "maps.maps"

[nodes.clean]
type = "diffuse"
image = "view.image"
confidence = "artifacts.confidence"

[nodes.out]
type = "write"
image = "clean.image"
path = "out/right.####.exr"

[nodes.map]
type = "write"
image = "artifacts.confidence"
path = "out/confidence.####.exr"
"#
    );
    std::fs::write(dir.join("shot.toml"), text).unwrap();
}

/// Every file in `folder` (hidden ones included) with its bytes.
fn files(folder: &Path) -> BTreeMap<String, Vec<u8>> {
    let Ok(entries) = std::fs::read_dir(folder) else { return BTreeMap::new() };
    entries
        .map(|entry| entry.unwrap())
        .map(|entry| (entry.file_name().to_string_lossy().into_owned(), std::fs::read(entry.path()).unwrap()))
        .collect()
}

/// The outputs of `frames` as the graph names them, sorted like [`files`].
fn output_names(frames: impl IntoIterator<Item = i64>) -> Vec<String> {
    let mut names: Vec<String> = frames
        .into_iter()
        .flat_map(|f| [format!("confidence.{f:04}.exr"), format!("right.{f:04}.exr")])
        .collect();
    names.sort();
    names
}

fn report(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The outputs of one uninterrupted run over `frames`, written to `ref/` beside `out/`.
fn reference(dir: &Path, frames: &str) -> BTreeMap<String, Vec<u8>> {
    let output = run(
        dir,
        &[
            "run",
            "shot.toml",
            "--frames",
            frames,
            "--set",
            "out.path=ref/right.####.exr",
            "--set",
            "map.path=ref/confidence.####.exr",
        ],
    );
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    files(&dir.join("ref"))
}

/// `openjd check` passes on `template`.
fn assert_passes_openjd_check(template: &Path) {
    let output = openjd(&["check", template.to_str().unwrap()]);
    assert!(
        output.status.success(),
        "openjd check: {}{}",
        String::from_utf8_lossy(&output.stdout),
        stderr(&output)
    );
}

#[test]
fn the_job_template_passes_openjd_check() {
    assert_passes_openjd_check(&template());
}

#[test]
fn openjd_runs_the_template_in_chunks_with_the_outputs_of_one_run() {
    let dir = tempfile::tempdir().unwrap();
    shot(dir.path(), 1..=6, (64, 48));
    let graph = dir.path().join("shot.toml");
    let reports = dir.path().join("reports");
    let param = |name: &str, value: &Path| format!("{name}={}", value.display());
    let output = openjd(&[
        "run",
        template().to_str().unwrap(),
        "-p",
        &param("Graph", &graph),
        "-p",
        "Frames=1-6",
        "-p",
        "ChunkSize=2",
        "-p",
        &param("ReportDir", &reports),
        "-p",
        &param("Interaxial", Path::new(env!("CARGO_BIN_EXE_interaxial"))),
    ]);
    let log = format!("{}{}", String::from_utf8_lossy(&output.stdout), stderr(&output));
    assert!(output.status.success(), "openjd run failed:\n{log}");
    assert!(log.contains("Chunks run: 3"), "{log}");

    for (chunk, frames) in [("1-2", [1, 2]), ("3-4", [3, 4]), ("5-6", [5, 6])] {
        let task = report(&reports.join(format!("interaxial-{chunk}.json")));
        assert_eq!(task["chunk"], chunk);
        assert_eq!(task["frames_total"], 2, "{task}");
        assert_eq!(task["frames_failed"], 0, "{task}");
        let ran: Vec<i64> =
            task["frames"].as_array().unwrap().iter().map(|f| f["frame"].as_i64().unwrap()).collect();
        assert_eq!(ran, frames);
    }
    let chunked = files(&dir.path().join("out"));
    let names: Vec<&String> = chunked.keys().collect();
    assert_eq!(
        names,
        output_names(1..=6).iter().collect::<Vec<_>>(),
        "only complete outputs, no staged files"
    );
    let single = reference(dir.path(), "1-6");
    assert!(chunked == single, "the chunked outputs differ from one run over 1-6");
}

#[test]
fn a_task_killed_mid_frame_leaves_no_partial_file_and_its_rerun_finishes_the_chunk() {
    let dir = tempfile::tempdir().unwrap();
    // Large enough that a frame takes a good fraction of a second: the kill lands mid-frame.
    shot(dir.path(), 1..=3, (320, 240));
    let expected = reference(dir.path(), "1-3");
    let out = dir.path().join("out");
    let args =
        ["run", "shot.toml", "--chunk", "1-3", "--threads", "1", "--skip-existing", "--report", "r.json"];
    let mut task = interaxial(dir.path()).args(args).spawn().unwrap();
    let first = output_names([1]);
    let started = Instant::now();
    while !first.iter().all(|name| out.join(name).exists()) {
        assert!(started.elapsed() < Duration::from_secs(120), "frame 1 never appeared");
        assert!(task.try_wait().unwrap().is_none(), "the task ended before it was killed");
        std::thread::sleep(Duration::from_millis(2));
    }
    task.kill().unwrap();
    task.wait().unwrap();

    let after_kill = files(&out);
    assert!(!out.join("right.0002.exr").exists(), "frame 2 finished before the kill: make frames slower");
    for (name, bytes) in &after_kill {
        if !name.starts_with('.') {
            assert!(expected.get(name) == Some(bytes), "{name} is not a complete output");
        }
    }
    // A kill while a file was being staged leaves a hidden temporary beside its target.
    let stale = out.join(".right.0003.exr.partial-4000000.exr");
    std::fs::write(&stale, b"half a file").unwrap();
    let explain = run(dir.path(), &["run", "shot.toml", "--chunk", "1-3", "--explain"]);
    assert_eq!(explain.status.code(), Some(0), "{}", stderr(&explain));
    assert!(stale.exists(), "--explain only explains: it removes nothing");

    let rerun = run(dir.path(), &args);
    assert_eq!(rerun.status.code(), Some(0), "{}", stderr(&rerun));
    assert!(files(&out) == expected, "the re-run's outputs differ from one uninterrupted run");
    let task = report(&dir.path().join("r.json"));
    assert_eq!(task["frames_skipped"], 1, "{task}");
    assert_eq!(task["skipped_frames"], serde_json::json!([1]));
    assert_eq!(task["frames_total"], 2);
    let removed = task["leftovers_removed"].as_array().unwrap();
    assert!(
        removed.iter().any(|path| path.as_str().unwrap().ends_with(".right.0003.exr.partial-4000000.exr")),
        "{task}"
    );
}

#[test]
fn skip_existing_skips_exactly_the_frames_whose_outputs_all_exist() {
    let dir = tempfile::tempdir().unwrap();
    shot(dir.path(), 1..=6, (64, 48));
    let out = dir.path().join("out");
    let first = run(dir.path(), &["run", "shot.toml"]);
    assert_eq!(first.status.code(), Some(0), "{}", stderr(&first));
    let complete = files(&out);
    let old = SystemTime::UNIX_EPOCH + Duration::from_secs(1_000_000_000);
    for name in complete.keys() {
        std::fs::File::options().write(true).open(out.join(name)).unwrap().set_modified(old).unwrap();
    }
    // Frame 2 lost its view, frame 5 its artifact map: both are unfinished.
    std::fs::remove_file(out.join("right.0002.exr")).unwrap();
    std::fs::remove_file(out.join("confidence.0005.exr")).unwrap();

    let again = run(dir.path(), &["run", "shot.toml", "--skip-existing", "--report", "r.json"]);
    assert_eq!(again.status.code(), Some(0), "{}", stderr(&again));
    assert!(
        stderr(&again).contains("skipping 4 of 6 frames whose outputs exist: 1,3-4,6"),
        "{}",
        stderr(&again)
    );
    let task = report(&dir.path().join("r.json"));
    assert_eq!(task["frames_in_task"], 6);
    assert_eq!(task["frames_skipped"], 4);
    assert_eq!(task["skipped_frames"], serde_json::json!([1, 3, 4, 6]));
    assert_eq!(task["frames_total"], 2);
    assert!(files(&out) == complete, "re-run outputs differ");
    for name in output_names(1..=6) {
        let modified = std::fs::metadata(out.join(&name)).unwrap().modified().unwrap();
        let rewritten = name.contains(".0002.") || name.contains(".0005.");
        assert_eq!(modified != old, rewritten, "{name}: rewritten = {}", modified != old);
    }

    // Without --skip-existing every frame is recomputed, to the same bytes.
    let all = run(dir.path(), &["run", "shot.toml", "--chunk", "2-3", "--report", "r.json"]);
    assert_eq!(all.status.code(), Some(0), "{}", stderr(&all));
    assert_eq!(report(&dir.path().join("r.json"))["frames_skipped"], 0);
    assert_ne!(std::fs::metadata(out.join("right.0003.exr")).unwrap().modified().unwrap(), old);
    assert!(files(&out) == complete, "recomputed outputs differ");
}

#[test]
fn the_thread_count_comes_from_the_option_the_file_then_the_farm() {
    let dir = tempfile::tempdir().unwrap();
    shot(dir.path(), 1..=1, (16, 12));
    let threads = |args: &[&str], env: &[(&str, &str)]| {
        let output = interaxial(dir.path())
            .args(["run", "shot.toml", "--frames", "1", "--report", "t.json"])
            .args(args)
            .envs(env.iter().copied())
            .output()
            .unwrap();
        assert_eq!(output.status.code(), Some(0), "{args:?} {env:?}: {}", stderr(&output));
        let task = report(&dir.path().join("t.json"));
        (task["threads"].as_u64().unwrap(), task["threads_from"].as_str().unwrap().to_owned())
    };
    assert_eq!(threads(&["--threads", "3"], &[("CUE_THREADS", "2")]), (3, "--threads".into()));
    assert_eq!(threads(&["--threads", "0"], &[("CUE_THREADS", "3")]), (3, "CUE_THREADS".into()));
    assert_eq!(
        threads(&[], &[("RAYON_NUM_THREADS", "2"), ("CUE_THREADS", "3")]),
        (2, "RAYON_NUM_THREADS".into())
    );
    assert_eq!(threads(&[], &[]).1, "cores");
    let bad = interaxial(dir.path())
        .args(["run", "shot.toml", "--frames", "1"])
        .env("CUE_THREADS", "all")
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(stderr(&bad).contains("CUE_THREADS"), "{}", stderr(&bad));
}

#[test]
fn exit_codes_tell_a_farm_what_to_do() {
    let dir = tempfile::tempdir().unwrap();
    shot(dir.path(), 1..=3, (16, 12));
    // 2: nothing a retry can fix — a bad option, a bad or missing pipeline file, a chunk outside the range.
    std::fs::write(dir.path().join("bad.toml"), "[nodes.a]\ntype = \"blur\"\n").unwrap();
    for args in [
        &["run", "bad.toml"][..],
        &["run", "missing.toml"],
        &["run", "shot.toml", "--chunk", "3-1"],
        &["run", "shot.toml", "--chunk", "7-9"],
        &["run", "shot.toml", "--frames", "1-3", "--chunk", "4"],
    ] {
        let output = run(dir.path(), args);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {}", stderr(&output));
        assert!(!dir.path().join("out").exists(), "{args:?} wrote outputs");
    }
    let outside = stderr(&run(dir.path(), &["run", "shot.toml", "--chunk", "7-9"]));
    assert!(outside.contains("--chunk") && outside.contains("7-9") && outside.contains("1-6"), "{outside}");
    // 1: a frame failed (frame 4 has no plates); the others of the chunk are done with --keep-going.
    let failed = run(dir.path(), &["run", "shot.toml", "--chunk", "2-4", "--keep-going"]);
    assert_eq!(failed.status.code(), Some(1), "{}", stderr(&failed));
    assert!(stderr(&failed).contains("frame 4"), "{}", stderr(&failed));
    let names: Vec<String> = files(&dir.path().join("out")).into_keys().collect();
    assert_eq!(names, output_names(2..=3));
    // 0: every frame of the task is done (1 ran, 2 and 3 skipped).
    let done = run(dir.path(), &["run", "shot.toml", "--chunk", "1-3", "--skip-existing"]);
    assert_eq!(done.status.code(), Some(0), "{}", stderr(&done));
    assert!(stderr(&done).contains("skipping 2 of 3 frames whose outputs exist: 2-3"), "{}", stderr(&done));
}

/// The retarget job bundle's template.
fn retarget_template() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/farm/interaxial-retarget-job/template.yaml")
}

/// The screens of the retarget examples: a cinema master (12 m seen from 15 m) moved to a
/// 65-inch television (1.44 m seen from 3 m).
const SCREENS: [(&str, &str); 4] =
    [("SourceWidth", "12"), ("SourceDistance", "15"), ("TargetWidth", "1.44"), ("TargetDistance", "3")];

/// Stereo EXR plates `left.####.exr` / `right.####.exr` of frames 1–4 in `dir`, each frame
/// with its own textures.
fn retarget_shot(dir: &Path) {
    let options = interaxial_io::WriteOptions::default();
    for frame in 1..=4 {
        let scene = SyntheticScene::with_seed(160, 90, frame).unwrap();
        for (view, image) in [("left", scene.left()), ("right", scene.right())] {
            interaxial_io::write_image(&dir.join(format!("{view}.{frame:04}.exr")), &image, &options)
                .unwrap();
        }
    }
}

/// The new views of one `interaxial retarget` run over the whole shot, written to `ref/`.
fn retarget_reference(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut args = vec!["retarget", "--left", "left.####.exr", "--right", "right.####.exr", "--match"];
    args.extend(["--frames", "1-4"]);
    args.extend(["--out-left", "ref/left.####.exr", "--out-right", "ref/right.####.exr"]);
    let screens: Vec<String> = SCREENS.iter().map(|(name, _)| kebab(name)).collect();
    for ((_, value), option) in SCREENS.iter().zip(&screens) {
        args.extend([option.as_str(), value]);
    }
    let output = run(dir, &args);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    files(&dir.join("ref"))
}

/// `SourceWidth` → `--source-width`.
fn kebab(name: &str) -> String {
    name.chars().fold(String::from("-"), |mut text, c| {
        if c.is_uppercase() {
            text.push('-');
        }
        text.push(c.to_ascii_lowercase());
        text
    })
}

#[test]
fn the_retarget_job_template_passes_openjd_check() {
    assert_passes_openjd_check(&retarget_template());
}

#[test]
fn openjd_plans_the_retarget_once_and_renders_it_in_chunks_as_one_run() {
    let dir = tempfile::tempdir().unwrap();
    let shot = dir.path();
    retarget_shot(shot);
    let at = |name: &str| shot.join(name).display().to_string();
    let mut params = vec![
        format!("Left={}", at("left.####.exr")),
        format!("Right={}", at("right.####.exr")),
        "Frames=1-4".to_owned(),
        "ChunkSize=2".to_owned(),
        format!("OutLeft={}", at("tv/left.####.exr")),
        format!("OutRight={}", at("tv/right.####.exr")),
        format!("Pipeline={}", at("retarget.toml")),
        format!("ReportDir={}", at("reports")),
        format!("Interaxial={}", env!("CARGO_BIN_EXE_interaxial")),
    ];
    params.extend(SCREENS.iter().map(|(name, value)| format!("{name}={value}")));
    let template = retarget_template();
    let mut args = vec!["run", template.to_str().unwrap(), "--step", "Render", "--run-dependencies"];
    for param in &params {
        args.extend(["-p", param]);
    }
    let output = openjd(&args);
    let log = format!("{}{}", String::from_utf8_lossy(&output.stdout), stderr(&output));
    assert!(output.status.success(), "openjd run failed:\n{log}");
    // One plan, printed once, saved at the top of the pipeline the chunks render.
    assert_eq!(log.matches("plan: baseline x").count(), 1, "{log}");
    let pipeline = std::fs::read_to_string(shot.join("retarget.toml")).unwrap();
    assert!(pipeline.contains("# plan: baseline x"), "{pipeline}");
    for chunk in ["1-2", "3-4"] {
        let task = report(&shot.join(format!("reports/interaxial-{chunk}.json")));
        assert_eq!((task["chunk"].as_str(), task["frames_total"].as_i64()), (Some(chunk), Some(2)), "{task}");
    }
    let chunked = files(&shot.join("tv"));
    assert_eq!(chunked.len(), 8, "{:?}", chunked.keys());
    assert!(chunked == retarget_reference(shot), "the chunked views differ from one retarget run");
}

#[test]
fn the_opencue_layers_plan_the_retarget_once_then_render_chunks_as_one_run() {
    let dir = tempfile::tempdir().unwrap();
    let shot = dir.path();
    retarget_shot(shot);
    let scripts = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/farm");
    let bin = Path::new(env!("CARGO_BIN_EXE_interaxial")).parent().unwrap();
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap_or_default());
    let layer = |script: &str, args: &[&str]| {
        let output = Command::new("sh")
            .arg(scripts.join(script))
            .args(args)
            .env("PATH", &path)
            .env_remove("RAYON_NUM_THREADS")
            .env_remove("CUE_THREADS")
            .output()
            .unwrap();
        assert_eq!(output.status.code(), Some(0), "{script} {args:?}: {}", stderr(&output));
        String::from_utf8_lossy(&output.stdout).into_owned()
    };
    let shot_arg = shot.to_str().unwrap();
    let screens: Vec<&str> = SCREENS.iter().map(|(_, value)| *value).collect();
    let planned = layer("opencue-retarget-plan.sh", &[&[shot_arg, "1-4"][..], &screens].concat());
    assert!(planned.contains("plan: baseline x"), "{planned}");
    let pipeline = shot.join("retarget.toml");
    for (start, end) in [("1", "2"), ("3", "4")] {
        layer("opencue-layer.sh", &[pipeline.to_str().unwrap(), start, end]);
    }
    assert!(
        files(&shot.join("tv")) == retarget_reference(shot),
        "the chunked views differ from one retarget run"
    );
}
