//! The `interaxial` command: exit codes (0 success, 2 usage or pipeline error, 1 failure), messages naming the
//! file at fault, and the subcommands that share the pipeline runner.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use interaxial_core::scene::SyntheticScene;

pub(crate) fn interaxial(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_interaxial")).args(args).current_dir(dir).output().unwrap()
}

pub(crate) fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

fn stdout(output: &Output) -> String {
    String::from_utf8_lossy(&output.stdout).into_owned()
}

/// A small left/right PNG pair in `dir`, and its exact middle view.
fn pair(dir: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let scene = SyntheticScene::new(48, 32).unwrap();
    let options = interaxial_io::WriteOptions::default();
    let files = [dir.join("l.png"), dir.join("r.png"), dir.join("gt.png")];
    interaxial_io::write_image(&files[0], &scene.left(), &options).unwrap();
    interaxial_io::write_image(&files[1], &scene.right(), &options).unwrap();
    interaxial_io::write_image(&files[2], &scene.view(0.5).unwrap(), &options).unwrap();
    let [left, right, gt] = files;
    (left, right, gt)
}

#[test]
fn a_missing_frame_is_named_once_with_its_reason_once() {
    let dir = tempfile::tempdir().unwrap();
    let out = interaxial(
        &["synth", "--frames", "1-2", "--input", "nope.####.exr", "--alpha", "0.5", "--out", "o.####.exr"],
        dir.path(),
    );
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("--input frame 1") && err.contains("nope.0001.exr"), "{err}");
    assert_eq!(err.matches("(os error 2)").count(), 1, "the system's reason once: {err}");
    assert!(!dir.path().join("o.0001.exr").exists(), "nothing written");
}

#[test]
fn usage_errors_exit_with_2() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        &["run"][..],
        &["frobnicate"],
        &["nodes", "no_such_type"],
        &["run", "x.toml", "--set", "novalue"],
        &["synth", "--left", "l.png", "--right", "r.png", "--alpha", "0.5", "--out", "o.exr"],
        &["demo", "--size", "big"],
        &["stage", "diffuse", "--in", "image=a.exr", "--out", "image=b.exr"],
    ] {
        let output = interaxial(args, dir.path());
        assert_eq!(output.status.code(), Some(2), "{args:?}: {}", stderr(&output));
        assert!(!stderr(&output).is_empty(), "{args:?}");
    }
    let help = interaxial(&["--help"], dir.path());
    assert_eq!(help.status.code(), Some(0));
}

#[test]
fn a_bad_value_on_the_command_line_is_reported_against_its_option() {
    let dir = tempfile::tempdir().unwrap();
    let (left, right, _) = pair(dir.path());
    let (left, right) = (left.to_str().unwrap(), right.to_str().unwrap());
    let synth = |args: &[&'static str]| {
        let views = ["synth", "--left", left, "--right", right, "--out", "o.exr"].map(str::to_owned);
        views.into_iter().chain(args.iter().map(|arg| (*arg).to_owned())).collect::<Vec<_>>()
    };
    let given = |args: &[&str]| {
        let mut all = synth(&[]);
        all.extend(["--disp-left", left, "--disp-right", right].map(str::to_owned));
        all.extend(args.iter().map(|arg| (*arg).to_owned()));
        all
    };
    let demo = |args: &[&str]| {
        ["demo", "--size", "48x32"].iter().chain(args).map(|arg| (*arg).to_owned()).collect::<Vec<_>>()
    };
    for (args, message) in [
        (synth(&["--match", "--alpha", "2.5"]), "--alpha: 2.5 is outside [-1, 2]"),
        (synth(&["--match", "--alpha", "-1.5"]), "--alpha: -1.5 is outside [-1, 2]"),
        (synth(&["--match", "--alpha", "NaN"]), "--alpha: NaN is outside [-1, 2]"),
        (
            synth(&["--match", "--max-disp", "5000", "--alpha", "0.5"]),
            "--max-disp: 5000 is outside [-2047, 2047]",
        ),
        (
            synth(&["--match", "--min-disp", "-3000", "--alpha", "0.5"]),
            "--min-disp: -3000 is outside [-2047, 2047]",
        ),
        (
            synth(&["--match", "--max-disp", "lots", "--alpha", "0.5"]),
            "--max-disp: parameter `max_disparity`: `lots` is not a whole number or \"auto\"",
        ),
        (
            synth(&["--match", "--min-disp", "10", "--max-disp", "5", "--alpha", "0.5"]),
            "--min-disp: node `match` (match): `min_disparity` = 10 exceeds `max_disparity` = 5: the range is empty (lower \
             `min_disparity`, raise `max_disparity`, or set either to \"auto\")",
        ),
        (given(&["--disp-scale", "0", "--alpha", "0.5"]), "--disp-scale: 0 is outside [1e-6, 1000000]"),
        (demo(&["--alpha", "3"]), "--alpha: 3 is outside [-1, 2]"),
        (demo(&["--alpha", "-2"]), "--alpha: -2 is outside [-1, 2]"),
    ] {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let output = interaxial(&args, dir.path());
        assert_eq!(output.status.code(), Some(2), "{args:?}: {}", stderr(&output));
        assert_eq!(stderr(&output), format!("error: {message}\n"), "{args:?}");
    }
    assert!(!dir.path().join("o.exr").exists() && !dir.path().join("interaxial-demo").exists());
}

#[test]
fn thread_counts_have_one_limit_on_the_command_line_and_in_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let graph = "[nodes.s]\ntype = \"scene\"\nwidth = 8\nheight = 8\n[nodes.c]\ntype = \"compare\"\nimage = \"s.left\"\nreference = \"s.view\"\n";
    std::fs::write(dir.path().join("g.toml"), graph).unwrap();
    std::fs::write(dir.path().join("many.toml"), format!("threads = 99999\n{graph}")).unwrap();
    for threads in ["99999", "1025", "-1"] {
        let output = interaxial(&["run", "g.toml", "--threads", threads], dir.path());
        assert_eq!(output.status.code(), Some(2), "--threads {threads}: {}", stderr(&output));
        let message = stderr(&output);
        assert!(message.contains("--threads") && message.contains("0..=1024"), "{message}");
    }
    let file = interaxial(&["run", "many.toml"], dir.path());
    assert_eq!(file.status.code(), Some(2));
    assert!(
        stderr(&file).contains("many.toml:1:11: `threads` must be a whole number in [0, 1024]"),
        "{}",
        stderr(&file)
    );
    let most = interaxial(&["run", "g.toml", "--threads", "1024", "--explain"], dir.path());
    assert_eq!(most.status.code(), Some(0), "{}", stderr(&most));
}

#[test]
fn nodes_documents_every_declared_type() {
    let dir = tempfile::tempdir().unwrap();
    let output = interaxial(&["nodes"], dir.path());
    assert_eq!(output.status.code(), Some(0));
    let text = stdout(&output);
    for declaration in interaxial_graph::registry() {
        assert!(text.contains(&format!("{} — {}", declaration.type_name, declaration.label)), "{text}");
        for param in declaration.params.iter() {
            assert!(text.contains(param.name.as_ref()), "{}.{}", declaration.type_name, param.name);
        }
    }
    let one = stdout(&interaxial(&["nodes", "backward_maps"], dir.path()));
    assert!(
        one.contains("alpha") && one.contains("in [-1, 2], default 0.5") && !one.contains("diffuse —"),
        "{one}"
    );
}

#[test]
fn a_bad_pipeline_exits_2_with_file_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bad.toml"), "[nodes.a]\ntype = \"scene\"\nwidth = -5\n").unwrap();
    let output = interaxial(&["run", "bad.toml"], dir.path());
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains("bad.toml:3:9: node `a`: parameter `width` = -5 is out of range"),
        "{}",
        stderr(&output)
    );
    let missing = interaxial(&["run", "missing.toml"], dir.path());
    assert_eq!(missing.status.code(), Some(2));
    assert!(stderr(&missing).contains("missing.toml"), "{}", stderr(&missing));
}

#[test]
fn synth_names_the_missing_file_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let (left, _, _) = pair(dir.path());
    let args =
        ["synth", "--left", left.to_str().unwrap(), "--right", "nope.png", "--match", "--max-disp", "8"];
    let output = interaxial(
        &[&args[..], &["--alpha", "0.5", "--out", "o.exr", "--json", "r.json"]].concat(),
        dir.path(),
    );
    assert_eq!(output.status.code(), Some(1));
    let message = stderr(&output);
    assert!(message.contains("nope.png") && message.contains("read_right"), "{message}");
    assert!(!dir.path().join("o.exr").exists() && !dir.path().join("r.json").exists());
}

#[test]
fn synth_refuses_a_damaged_disparity_file_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let (left, right, _) = pair(dir.path());
    std::fs::write(dir.path().join("dl.pfm"), b"Pf\n48 32\n-1.0\n\x00\x00").unwrap();
    let output = interaxial(
        &[
            "synth",
            "--left",
            left.to_str().unwrap(),
            "--right",
            right.to_str().unwrap(),
            "--disp-left",
            "dl.pfm",
            "--disp-right",
            "dl.pfm",
            "--alpha",
            "0.5",
            "--out",
            "o.exr",
        ],
        dir.path(),
    );
    assert_eq!(output.status.code(), Some(1));
    assert!(stderr(&output).contains("dl.pfm"), "{}", stderr(&output));
    assert!(!dir.path().join("o.exr").exists());
}

#[test]
fn synth_writes_its_outputs_and_json_report() {
    let dir = tempfile::tempdir().unwrap();
    let (left, right, gt) = pair(dir.path());
    let output = interaxial(
        &[
            "synth",
            "--left",
            left.to_str().unwrap(),
            "--right",
            right.to_str().unwrap(),
            "--match",
            "--max-disp",
            "8",
            "--alpha",
            "0.5",
            "--out",
            "out.exr",
            "--raw",
            "raw.exr",
            "--confidence",
            "c.exr",
            "--gt",
            gt.to_str().unwrap(),
            "--json",
            "report.json",
            // The paper's detection always keeps its 5%: the fraction below is then non-zero.
            "--set",
            "confidence.detection=paper",
        ],
        dir.path(),
    );
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    for file in ["out.exr", "raw.exr", "c.exr"] {
        assert!(dir.path().join(file).is_file(), "{file}");
    }
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("report.json")).unwrap()).unwrap();
    for key in ["match", "backward_maps", "synthesize", "confidence", "diffuse", "read", "write"] {
        assert!(report["timings_ms"][key].as_f64().is_some(), "{key}: {report}");
    }
    let fraction = report["confidence_nonzero_fraction"].as_f64().unwrap();
    assert!(fraction > 0.0 && fraction <= 0.05 + 1e-9, "{fraction}");
    let before = report["psnr"]["before"].as_f64().unwrap();
    assert!(before > 15.0, "{report}");
    assert!(report["ssim"]["after"].as_f64().unwrap() <= 1.0);
}

#[test]
fn stage_runs_one_node_on_files() {
    let dir = tempfile::tempdir().unwrap();
    let (left, right, _) = pair(dir.path());
    let (l, r) = (format!("left={}", left.display()), format!("right={}", right.display()));
    let output = interaxial(
        &[
            "stage",
            "match",
            "--in",
            &l,
            "--in",
            &r,
            "--set",
            "min_disparity=0",
            "--set",
            "max_disparity=8",
            "--out",
            "disparity_left=dl.pfm",
        ],
        dir.path(),
    );
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let map = interaxial_io::read_map(&dir.path().join("dl.pfm"), "").unwrap();
    assert_eq!(map.size(), (48, 32));
    assert!(map.data().iter().all(|d| (0.0..=8.0).contains(d)), "disparities within the search range");
    let bad = interaxial(
        &["stage", "match", "--in", &l, "--in", &r, "--set", "window=4", "--out", "disparity_left=x.pfm"],
        dir.path(),
    );
    assert_eq!(bad.status.code(), Some(2), "an even window is refused as a usage error");
    assert!(stderr(&bad).contains("window"), "{}", stderr(&bad));
}

#[test]
fn run_explains_and_reports() {
    let dir = tempfile::tempdir().unwrap();
    let text = "[nodes.scene]\ntype = \"scene\"\nwidth = 32\nheight = 24\n\
                [nodes.maps]\ntype = \"backward_maps\"\ndisparity_left = \"scene.disparity_left\"\ndisparity_right = \"scene.disparity_right\"\n\
                [nodes.view]\ntype = \"synthesize\"\nleft = \"scene.left\"\nright = \"scene.right\"\nmaps = \"maps.maps\"\n\
                [nodes.check]\ntype = \"compare\"\nimage = \"view.image\"\nreference = \"scene.view\"\n";
    std::fs::write(dir.path().join("g.toml"), text).unwrap();
    let explain = interaxial(&["run", "g.toml", "--explain", "--set", "maps.alpha=0"], dir.path());
    assert_eq!(explain.status.code(), Some(0), "{}", stderr(&explain));
    let plan = stdout(&explain);
    assert!(plan.lines().any(|l| l.trim_start().starts_with("skip") && l.contains("maps")), "{plan}");
    assert!(!dir.path().join("run.json").exists());
    let run = interaxial(&["run", "g.toml", "--report", "run.json", "--threads", "2"], dir.path());
    assert_eq!(run.status.code(), Some(0), "{}", stderr(&run));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("run.json")).unwrap()).unwrap();
    assert!(report["frames"][0]["metrics"]["check"]["psnr"].as_f64().unwrap() > 20.0, "{report}");
    assert_eq!(report["threads"], 2);
}

#[test]
fn run_exit_code_says_whether_a_frame_failed() {
    let dir = tempfile::tempdir().unwrap();
    let options = interaxial_io::WriteOptions::default();
    let image = SyntheticScene::new(16, 8).unwrap().left();
    for frame in [1, 3] {
        interaxial_io::write_image(&dir.path().join(format!("in.{frame}.png")), &image, &options).unwrap();
    }
    let text = "frames = \"1-3\"\n[nodes.in]\ntype = \"read\"\npath = \"in.#.png\"\n\
                [nodes.out]\ntype = \"write\"\nimage = \"in.image\"\npath = \"out.#.exr\"\n";
    std::fs::write(dir.path().join("copy.toml"), text).unwrap();
    let stop = interaxial(&["run", "copy.toml", "--threads", "1"], dir.path());
    assert_eq!(stop.status.code(), Some(1));
    assert!(
        stderr(&stop).contains("frame 2, node `in`") && stderr(&stop).contains("in.2.png"),
        "{}",
        stderr(&stop)
    );
    assert!(!dir.path().join("out.3.exr").exists());
    let go_on = interaxial(&["run", "copy.toml", "--keep-going", "--report", "r.json"], dir.path());
    assert_eq!(go_on.status.code(), Some(1));
    assert!(dir.path().join("out.1.exr").exists() && dir.path().join("out.3.exr").exists());
    assert!(!dir.path().join("out.2.exr").exists());
    let ok = interaxial(&["run", "copy.toml", "--frames", "1,3"], dir.path());
    assert_eq!(ok.status.code(), Some(0), "{}", stderr(&ok));
}

#[test]
fn the_readme_node_reference_is_the_generated_one() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let (_, rest) = readme.split_once("<!-- nodes:begin -->\n").expect("README has a node reference");
    let (copy, _) = rest.split_once("<!-- nodes:end -->").unwrap();
    let generated = stdout(&interaxial(&["nodes", "--markdown"], root));
    assert!(
        copy == generated,
        "README.md's node reference is out of date: replace it with `interaxial nodes --markdown`"
    );
}

#[test]
fn option_mistakes_in_a_good_pipeline_are_usage_errors() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("g.toml"), "[nodes.s]\ntype = \"scene\"\n[nodes.c]\ntype = \"compare\"\nimage = \"s.left\"\nreference = \"s.view\"\n").unwrap();
    for args in [
        &["--set", "s.widht=3"][..],
        &["--set", "s.width=0"],
        &["--output", "s.nothing"],
        &["--frames", "3-1"],
    ] {
        let output = interaxial(&[&["run", "g.toml"][..], args].concat(), dir.path());
        assert_eq!(output.status.code(), Some(2), "{args:?}: {}", stderr(&output));
        assert!(stderr(&output).contains(args[0]), "{args:?}: {}", stderr(&output));
    }
}

#[test]
fn the_readme_explain_sample_is_what_explain_prints() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let sample: String = readme
        .lines()
        .skip_while(|line| !line.contains("plan for the run of examples/confidence_only.toml"))
        .take_while(|line| !line.trim_start().starts_with("```"))
        .map(|line| format!("{}\n", line.strip_prefix("  ").unwrap_or(line)))
        .collect();
    assert!(!sample.is_empty(), "README has no --explain sample");
    let output = interaxial(&["run", "examples/confidence_only.toml", "--explain"], root);
    assert_eq!(sample, stdout(&output), "README's --explain sample is out of date");
}

#[test]
fn nodes_ofx_explains_plugin_nodes_and_lists_those_found() {
    let dir = tempfile::tempdir().unwrap();
    let nodes_ofx = |plugin_path: &Path| {
        Command::new(env!("CARGO_BIN_EXE_interaxial"))
            .args(["nodes", "ofx"])
            .env("OFX_PLUGIN_PATH", plugin_path)
            .output()
            .unwrap()
    };
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let output = nodes_ofx(&empty);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = stdout(&output);
    assert!(text.starts_with("ofx — OpenFX plugins") && text.contains("plugin = \"<identifier>\""), "{text}");
    assert!(text.contains(&empty.display().to_string()), "names the folders searched: {text}");
    if !Path::new("/usr/OFX/Plugins").exists() {
        assert!(text.contains("no OpenFX plugin found"), "{text}");
    }

    let plugins = dir.path().join("plugins");
    interaxial_ofx_host::testing::build_plugin("params", "Params", &[], &plugins)
        .unwrap_or_else(|err| panic!("{err}"));
    let text = stdout(&nodes_ofx(&plugins));
    assert!(
        text.contains("plugin node type(s) found") && text.contains("org.interaxial.test.params"),
        "{text}"
    );
}

#[test]
fn report_help_says_its_input_is_only_read() {
    let dir = tempfile::tempdir().unwrap();
    let report = stdout(&interaxial(&["report", "--help"], dir.path()));
    assert!(!report.contains("becomes a copy") && report.contains("It is only read"), "{report}");
    // `synth` writes the copy, and still says so.
    assert!(stdout(&interaxial(&["synth", "--help"], dir.path())).contains("becomes a copy"));
}

/// A size mismatch between two inputs names the files they were read from.
#[test]
fn a_size_mismatch_names_the_files() {
    let dir = tempfile::tempdir().unwrap();
    let (left, _, _) = pair(dir.path());
    let small = dir.path().join("small.png");
    let scene = SyntheticScene::new(40, 32).unwrap();
    interaxial_io::write_image(&small, &scene.right(), &interaxial_io::WriteOptions::default()).unwrap();
    let (left, small) = (left.to_str().unwrap(), small.to_str().unwrap());
    let args = ["synth", "--left", left, "--right", small, "--match", "--max-disp", "8", "--alpha", "0.5"];
    let output = interaxial(&[&args[..], &["--out", "o.exr"]].concat(), dir.path());
    assert_eq!(output.status.code(), Some(1));
    let message = stderr(&output);
    assert!(message.contains("size mismatch"), "{message}");
    assert!(message.contains("l.png") && message.contains("small.png"), "{message}");
}

/// A file standing where an output folder should be is named as such.
#[test]
fn a_file_in_place_of_the_output_folder_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let (left, right, _) = pair(dir.path());
    std::fs::write(dir.path().join("out"), b"not a folder").unwrap();
    let (left, right) = (left.to_str().unwrap(), right.to_str().unwrap());
    let args = ["synth", "--left", left, "--right", right, "--match", "--max-disp", "8", "--alpha", "0.5"];
    let output = interaxial(&[&args[..], &["--out", "out/shot/o.exr"]].concat(), dir.path());
    assert_eq!(output.status.code(), Some(1));
    let message = stderr(&output);
    assert!(message.contains("out is a file, not a folder"), "{message}");
}

/// `synth --match` on a small pair with `extra` options: the run's output and `--json` report.
fn synth_matched(extra: &[&str]) -> (Output, Option<serde_json::Value>) {
    let dir = tempfile::tempdir().unwrap();
    let (left, right, _) = pair(dir.path());
    let args = ["synth", "--left", left.to_str().unwrap(), "--right", right.to_str().unwrap(), "--match"];
    let tail = ["--alpha", "0.5", "--out", "out.exr", "--json", "report.json"];
    let output = interaxial(&[&args[..], extra, &tail].concat(), dir.path());
    let report = std::fs::read_to_string(dir.path().join("report.json")).ok();
    (output, report.map(|text| serde_json::from_str(&text).unwrap()))
}

#[test]
fn synth_reports_the_disparity_range_it_searched_and_how_it_was_chosen() {
    let (output, report) = synth_matched(&[]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let range = &report.unwrap()["disparity_range"];
    assert_eq!((&range["min_estimated"], &range["max_estimated"]), (&true.into(), &true.into()), "{range}");
    assert_eq!(range["method"], "sgm", "{range}");
    let (min, max) = (range["min"].as_i64().unwrap(), range["max"].as_i64().unwrap());
    assert!(min <= 0 && (3..48).contains(&max), "the scene's disparities are 0..3 px: {range}");
    let note = format!("note: node `match`: searched disparities {min}..={max} px (estimated from the pair)");
    assert!(stderr(&output).contains(&note), "{}", stderr(&output));

    let (output, report) = synth_matched(&["--min-disp", "-4", "--max-disp", "12", "--match-method", "sgm"]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let range = &report.unwrap()["disparity_range"];
    assert_eq!(
        *range,
        serde_json::json!({"min": -4, "max": 12, "min_estimated": false, "max_estimated": false, "method": "sgm"})
    );

    // The paper's block matcher searches from 0 whatever the smallest disparity asked for.
    let (output, report) = synth_matched(&["--max-disp", "auto", "--match-method", "block"]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let range = &report.unwrap()["disparity_range"];
    assert_eq!((range["min"].as_i64(), &range["method"]), (Some(0), &"block".into()), "{range}");
    assert!(!stderr(&output).contains("warning:"), "{}", stderr(&output));
    let (output, _) = synth_matched(&["--min-disp", "-5", "--match-method", "block"]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let text = stderr(&output);
    assert!(
        text.contains(
            "warning: node `match`: the block method searches from 0 px, not from `min_disparity` = -5"
        ),
        "{text}"
    );
}

#[test]
fn explain_says_an_automatic_range_is_estimated_at_run_time() {
    let (output, _) = synth_matched(&["--explain"]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let plan = stdout(&output);
    let line = plan.lines().find(|line| line.contains(" match ")).unwrap_or_else(|| panic!("{plan}"));
    assert!(line.contains("auto..=auto (auto: estimated at run time), method `sgm`"), "{line}");
    let (output, _) = synth_matched(&["--explain", "--max-disp", "20"]);
    assert!(
        stdout(&output).contains("max_disparity = 20; searches disparities auto..=20"),
        "{}",
        stdout(&output)
    );
}

#[test]
fn a_range_wider_than_the_image_is_an_error_naming_the_parameter() {
    let (output, report) = synth_matched(&["--min-disp", "-30", "--max-disp", "30"]);
    assert_eq!(output.status.code(), Some(1), "{}", stderr(&output));
    let text = stderr(&output);
    assert!(text.contains("node `match`") && text.contains("max_disparity"), "{text}");
    assert!(text.contains("wider than the image (48)"), "{text}");
    assert!(report.is_none(), "no report of a failed run");
}
