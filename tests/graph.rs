//! The node graph: pipeline errors located at their line and column, execution plans of the
//! degenerate cases, graph runs equal to calling the core directly, frame sequences.

use std::path::Path;

use interaxial_core::backward_map::{BackwardMapParams, backward_maps};
use interaxial_core::confidence::{ConfidenceParams, Detection, confidence};
use interaxial_core::diffusion::{DiffusionParams, diffuse};
use interaxial_core::disparities::{Bound, DisparitySettings, compute_disparities};
use interaxial_core::scene::SyntheticScene;
use interaxial_core::synthesis::synthesize;
use interaxial_graph::builder::GraphBuilder;
use interaxial_graph::error::{ErrorKind, GraphError, Origin};
use interaxial_graph::node::Catalog;
use interaxial_graph::pipeline::{self, Graph, LoadOptions, Override};
use interaxial_graph::plan::{self, Action};
use interaxial_graph::run::{self, RunOptions, Silent};
use interaxial_graph::value::Value;

fn parse_with(text: &str, overrides: &[Override]) -> Result<Graph, GraphError> {
    let catalog = Catalog::builtin();
    let options = LoadOptions { catalog: &catalog, overrides, frames: None };
    pipeline::parse(text, "test.toml", Path::new("."), options)
}

fn parse(text: &str) -> Graph {
    parse_with(text, &[]).unwrap_or_else(|err| panic!("{err}"))
}

/// The single diagnostic of a bad pipeline: its kind, line, column and message.
fn single_error(text: &str) -> (ErrorKind, usize, usize, String) {
    let err = parse_with(text, &[]).expect_err("the pipeline should be refused");
    assert_eq!(err.diagnostics.len(), 1, "{err}");
    let diagnostic = &err.diagnostics[0];
    let Origin::File { line, column } = diagnostic.origin else { panic!("no location: {err}") };
    assert!(err.to_string().starts_with(&format!("test.toml:{line}:{column}: ")), "{err}");
    (diagnostic.kind, line, column, diagnostic.message.clone())
}

const CHAIN: &str = r#"
[nodes.scene]
type = "scene"
width = 48
height = 32

[nodes.maps]
type = "backward_maps"
disparity_left = "scene.disparity_left"
disparity_right = "scene.disparity_right"
alpha = 0.5

[nodes.view]
type = "synthesize"
left = "scene.left"
right = "scene.right"
maps = "maps.maps"

[nodes.conf]
type = "confidence"
image = "view.image"
left = "scene.left"
right = "scene.right"
maps = "maps.maps"

[nodes.clean]
type = "diffuse"
image = "view.image"
confidence = "conf.confidence"

[nodes.check]
type = "compare"
image = "clean.image"
reference = "scene.view"
"#;

#[test]
fn syntax_errors_point_at_the_bad_token() {
    let (kind, line, column, message) = single_error("[nodes.a]\ntype = \"scene\"\nwidth = = 3\n");
    assert_eq!((kind, line), (ErrorKind::Syntax, 3));
    assert!(column >= 7, "column {column}: {message}");
}

#[test]
fn unknown_node_type_is_located_at_its_value() {
    let (kind, line, column, message) = single_error("[nodes.a]\ntype = \"sceen\"\n");
    assert_eq!((kind, line, column), (ErrorKind::UnknownNodeType, 2, 8));
    assert!(message.contains("`sceen`") && message.contains("`scene`"), "{message}");
}

#[test]
fn unknown_parameter_is_located_at_its_key() {
    let (kind, line, column, message) = single_error("[nodes.a]\ntype = \"scene\"\n  widht = 3\n");
    assert_eq!((kind, line, column), (ErrorKind::UnknownParameter, 3, 3));
    assert!(message.contains("`widht`") && message.contains("`width`"), "{message}");
}

#[test]
fn out_of_range_parameter_names_the_range() {
    let text = CHAIN.replace("alpha = 0.5", "alpha = 2.5");
    let line = text.lines().position(|l| l.starts_with("alpha")).unwrap() + 1;
    let (kind, found_line, column, message) = single_error(&text);
    assert_eq!((kind, found_line, column), (ErrorKind::OutOfRange, line, 9));
    assert!(message.contains("`alpha` = 2.5") && message.contains("[-1, 2]"), "{message}");
}

#[test]
fn values_the_core_refuses_are_located_too() {
    // The window range allows 8, the core's own validation wants an odd window.
    let text = "[nodes.s]\ntype = \"scene\"\n[nodes.m]\ntype = \"match\"\nleft = \"s.left\"\nright = \"s.right\"\nwindow = 8\n[nodes.c]\ntype = \"compare\"\nimage = \"s.left\"\nreference = \"s.right\"\n";
    let (kind, line, column, message) = single_error(text);
    assert_eq!((kind, line, column), (ErrorKind::BadParameter, 7, 10), "{message}");
    assert!(message.contains("window"), "{message}");
}

#[test]
fn wrong_value_types_and_choices_are_refused() {
    let text = CHAIN.replace("alpha = 0.5", "alpha = \"half\"");
    let (kind, _, _, message) = single_error(&text);
    assert_eq!(kind, ErrorKind::BadParameter);
    assert!(message.contains("must be a number"), "{message}");
    let text = CHAIN
        .replace("confidence = \"conf.confidence\"", "confidence = \"conf.confidence\"\nscheme = \"fast\"");
    let (kind, _, _, message) = single_error(&text);
    assert_eq!(kind, ErrorKind::BadParameter);
    assert!(message.contains("`paper`, `stable`, `exact`"), "{message}");
}

#[test]
fn reference_to_a_missing_node_names_the_nodes() {
    let text = CHAIN.replace("image = \"clean.image\"", "image = \"claen.image\"");
    let line = text.lines().position(|l| l.contains("claen")).unwrap() + 1;
    let (kind, found_line, column, message) = single_error(&text);
    assert_eq!((kind, found_line, column), (ErrorKind::MissingNode, line, 9));
    assert!(message.contains("`claen`") && message.contains("`clean`"), "{message}");
}

#[test]
fn reference_to_a_missing_port_lists_the_outputs() {
    let text = CHAIN.replace("maps = \"maps.maps\"\n\n[nodes.conf]", "maps = \"maps.map\"\n\n[nodes.conf]");
    let line = text.lines().position(|l| l.contains("maps.map\"")).unwrap() + 1;
    let (kind, found_line, column, message) = single_error(&text);
    assert_eq!((kind, found_line, column), (ErrorKind::MissingPort, line, 8));
    assert!(message.contains("no output `map`") && message.contains("`maps`"), "{message}");
}

#[test]
fn type_mismatch_says_both_types() {
    let text = CHAIN.replace("confidence = \"conf.confidence\"", "confidence = \"scene.disparity_left\"");
    let line =
        text.lines().position(|l| l.contains("scene.disparity_left") && l.starts_with("confidence")).unwrap()
            + 1;
    let (kind, found_line, column, message) = single_error(&text);
    assert_eq!((kind, found_line, column), (ErrorKind::TypeMismatch, line, 14));
    assert!(message.contains("takes Confidence") && message.contains("is Disparity"), "{message}");
}

#[test]
fn cycles_name_their_nodes_in_order() {
    let text = "[nodes.a]\ntype = \"diffuse\"\nimage = \"b.image\"\nconfidence = \"c.confidence\"\n\
                [nodes.b]\ntype = \"diffuse\"\nimage = \"a.image\"\nconfidence = \"c.confidence\"\n\
                [nodes.c]\ntype = \"read\"\npath = \"c.pfm\"\n\
                [nodes.out]\ntype = \"write\"\nimage = \"a.image\"\npath = \"out.pfm\"\n";
    let (kind, line, _, message) = single_error(text);
    assert_eq!(kind, ErrorKind::Cycle);
    assert!(line == 1 || line == 5, "line {line}");
    assert!(message.contains("`a` → `b` → `a`") || message.contains("`b` → `a` → `b`"), "{message}");
}

#[test]
fn unconnected_required_input_is_located_at_the_node() {
    let text = CHAIN.replace("maps = \"maps.maps\"\n\n[nodes.conf]", "\n[nodes.conf]");
    let line = text.lines().position(|l| l == "[nodes.view]").unwrap() + 1;
    let (kind, found_line, column, message) = single_error(&text);
    assert_eq!((kind, found_line, column), (ErrorKind::Unconnected, line, 8));
    assert!(message.contains("required input `maps` (BackwardMaps)"), "{message}");
}

#[test]
fn a_missing_required_parameter_is_one_problem_not_a_cascade() {
    let text = "[nodes.s]\ntype = \"scene\"\n[nodes.w]\ntype = \"write\"\nimage = \"s.left\"\n";
    let (kind, line, column, message) = single_error(text);
    assert_eq!((kind, line, column), (ErrorKind::Unconnected, 3, 8));
    assert!(message.contains("required parameter `path` is not set"), "{message}");
}

#[test]
fn every_problem_is_reported_at_once() {
    let text = CHAIN.replace("alpha = 0.5", "alpha = 7").replace("type = \"compare\"", "type = \"compar\"");
    let err = parse_with(&text, &[]).unwrap_err();
    let kinds: Vec<_> = err.diagnostics.iter().map(|d| d.kind).collect();
    assert!(kinds.contains(&ErrorKind::OutOfRange) && kinds.contains(&ErrorKind::UnknownNodeType), "{err}");
}

#[test]
fn overrides_apply_and_are_checked() {
    let set = |text: &str| Override::parse(text).unwrap();
    let graph = parse_with(CHAIN, &[set("maps.alpha=0.25")]).unwrap();
    let maps = &graph.nodes[graph.index_of("maps").unwrap()];
    assert_eq!(maps.params.number("alpha").unwrap(), 0.25);
    for (text, kind, needle) in [
        ("maps.alpha=3", ErrorKind::OutOfRange, "[-1, 2]"),
        ("maps.alhpa=0.1", ErrorKind::UnknownParameter, "`alhpa`"),
        ("mpas.alpha=0.1", ErrorKind::MissingNode, "`mpas`"),
        ("clean.iterations=2.5", ErrorKind::BadParameter, "whole number"),
    ] {
        let err = parse_with(CHAIN, &[set(text)]).unwrap_err();
        let diagnostic = &err.diagnostics[0];
        assert_eq!(diagnostic.kind, kind, "{err}");
        assert_eq!(diagnostic.origin, Origin::CommandLine(format!("--set {text}")));
        assert!(diagnostic.message.contains(needle), "{err}");
    }
    assert!(Override::parse("alpha=0.3").is_err());
}

/// [`CHAIN`], built in code.
fn chain() -> GraphBuilder {
    chain_from("scene")
}

/// [`CHAIN`] with its disparities from node `disparities`.
fn chain_from(disparities: &str) -> GraphBuilder {
    let mut builder = Graph::builder("chain");
    builder.node("scene", "scene").param("width", 48).param("height", 32);
    builder
        .node("maps", "backward_maps")
        .connect("disparity_left", &format!("{disparities}.disparity_left"))
        .connect("disparity_right", &format!("{disparities}.disparity_right"))
        .param("alpha", 0.5);
    builder.node("view", "synthesize").connect("left", "scene.left").connect("right", "scene.right");
    builder.connect("maps", "maps.maps");
    builder
        .node("conf", "confidence")
        .connect("image", "view.image")
        .connect("left", "scene.left")
        .connect("right", "scene.right")
        .connect("maps", "maps.maps");
    builder.node("clean", "diffuse").connect("image", "view.image").connect("confidence", "conf.confidence");
    builder.node("check", "compare").connect("image", "clean.image").connect("reference", "scene.view");
    builder
}

#[test]
fn a_built_graph_is_the_graph_its_pipeline_file_describes() {
    let built = chain().build(&Catalog::builtin()).unwrap_or_else(|err| panic!("{err}"));
    let parsed = parse(CHAIN);
    assert_eq!(built.nodes.len(), parsed.nodes.len());
    for (built, parsed) in built.nodes.iter().zip(&parsed.nodes) {
        assert_eq!(built.name, parsed.name);
        assert_eq!(built.declaration().type_name, parsed.declaration().type_name);
        assert_eq!(built.params, parsed.params, "{}", built.name);
        assert_eq!(built.inputs, parsed.inputs, "{}", built.name);
    }
}

#[test]
fn a_built_graph_reports_every_problem_against_its_origin() {
    let mut builder = chain();
    builder.node("maps_far", "backward_maps").connect("disparity_left", "scene.disparity_left");
    builder.connect("disparity_right", "scene.disparity_right").param("alpha", 2.5).from_option("--alpha");
    builder.node("maps_near", "backward_maps").connect("disparity_left", "scene.disparity_left");
    builder.connect("disparity_right", "scene.nothing").param("alpha", 2.5).from_option("--alpha");
    builder.overrides(&[Override::parse("clean.iterations=-2").unwrap()]);
    let err = builder.build(&Catalog::builtin()).unwrap_err();
    let found: Vec<(ErrorKind, String)> =
        err.to_string().lines().zip(&err.diagnostics).map(|(line, d)| (d.kind, line.to_owned())).collect();
    assert_eq!(
        found[..2],
        [
            (ErrorKind::OutOfRange, "--alpha: 2.5 is outside [-1, 2]".to_owned()),
            (
                ErrorKind::OutOfRange,
                "--set clean.iterations=-2: node `clean`: parameter `iterations` = -2 is out of range [0, 1000]"
                    .to_owned()
            ),
        ],
        "one problem per value, however many nodes it went to: {err}"
    );
    assert_eq!(found.len(), 3, "{err}");
    assert_eq!(found[2].0, ErrorKind::MissingPort);
    assert!(found[2].1.starts_with("chain: node `maps_near`: input `disparity_right`"), "{err}");
}

#[test]
fn a_built_graph_names_each_node_once() {
    let mut builder = chain();
    builder.node("maps", "backward_maps");
    let err = builder.build(&Catalog::builtin()).unwrap_err();
    assert!(err.to_string().contains("chain: node `maps` is declared twice"), "{err}");
}

#[test]
fn a_built_connection_names_an_input_and_a_parameter_names_a_parameter() {
    let mut builder = Graph::builder("roles");
    builder.node("scene", "scene").connect("width", "a.b");
    builder.node("maps", "backward_maps").param("disparity_left", "scene.disparity_left");
    let err = builder.build(&Catalog::builtin()).unwrap_err();
    let text = err.to_string();
    assert!(text.contains("node `scene` (scene) has no input `width` (inputs: none)"), "{text}");
    assert!(text.contains("node `maps` (backward_maps) has no parameter `disparity_left`"), "{text}");
}

#[test]
fn bad_frame_ranges_are_located() {
    let (kind, line, column, message) = single_error(&format!("frames = \"10-1\"\n{CHAIN}"));
    assert_eq!((kind, line, column), (ErrorKind::BadSetting, 1, 10));
    assert!(message.contains("ends before it starts"), "{message}");
}

fn step<'p>(graph: &Graph, plan: &'p plan::Plan, name: &str) -> &'p Action {
    &plan.steps[graph.index_of(name).unwrap()].action
}

#[test]
fn alpha_zero_passes_the_left_image_through() {
    let graph = parse(&CHAIN.replace("alpha = 0.5", "alpha = 0"));
    let plan = plan::plan(&graph, &[], false).unwrap();
    assert!(matches!(step(&graph, &plan, "view"), Action::Shortcut { .. }));
    assert!(matches!(step(&graph, &plan, "maps"), Action::Skip { .. }), "{:?}", plan.steps);
    // Diffusion knows its conductance is zero, so the confidence map is not even made.
    assert!(matches!(step(&graph, &plan, "clean"), Action::Shortcut { .. }));
    let Action::Skip { reason } = step(&graph, &plan, "conf") else { panic!("{:?}", plan.steps) };
    assert!(reason.contains("`clean` does not need it"), "{reason}");
    let text = plan::explain(&graph, &plan, None);
    assert!(text.contains("alpha = 0: the new view is the left image"), "{text}");
    assert!(text.contains("the confidence map is all zero"), "{text}");
    // The scene renders only what the short-cuts need: no disparities.
    let scene = &plan.steps[graph.index_of("scene").unwrap()];
    assert!(!scene.demanded_outputs.iter().any(|port| port.starts_with("disparity")), "{scene:?}");

    let outcome =
        run::run(&graph, &plan_for(&graph, "clean.image"), &RunOptions::default(), &Silent).unwrap();
    let cleaned = image_output(&outcome.outputs, "clean.image");
    let scene = SyntheticScene::new(48, 32).unwrap();
    assert_eq!(*cleaned, scene.left(), "alpha = 0 must give the left image bit for bit");
}

#[test]
fn alpha_one_passes_the_right_image_through() {
    let graph = parse(&CHAIN.replace("alpha = 0.5", "alpha = 1"));
    let plan = plan::plan(&graph, &[], false).unwrap();
    let text = plan::explain(&graph, &plan, None);
    assert!(text.contains("alpha = 1: the new view is the right image"), "{text}");
    assert!(matches!(step(&graph, &plan, "maps"), Action::Skip { .. }));
    let outcome =
        run::run(&graph, &plan_for(&graph, "clean.image"), &RunOptions::default(), &Silent).unwrap();
    assert_eq!(*image_output(&outcome.outputs, "clean.image"), SyntheticScene::new(48, 32).unwrap().right());
}

#[test]
fn a_confidence_only_graph_leaves_diffusion_out() {
    let graph = parse(&CHAIN.replace(
        "type = \"compare\"\nimage = \"clean.image\"",
        "type = \"compare\"\nimage = \"view.image\"",
    ));
    let plan = plan::plan(&graph, &["conf.confidence".to_owned()], false).unwrap();
    let Action::Skip { reason } = step(&graph, &plan, "clean") else { panic!("{:?}", plan.steps) };
    assert_eq!(reason, "not needed by any output");
    assert!(matches!(step(&graph, &plan, "check"), Action::Skip { .. }));
    assert_eq!(step(&graph, &plan, "conf"), &Action::Run);
    let text = plan::explain(&graph, &plan, None);
    assert!(
        text.lines().any(|l| l.contains("skip") && l.contains("clean") && l.contains("not needed")),
        "{text}"
    );
}

fn plan_for(graph: &Graph, output: &str) -> plan::Plan {
    plan::plan(graph, &[output.to_owned()], false).unwrap()
}

fn image_output<'a>(
    outputs: &'a std::collections::BTreeMap<String, Value>,
    key: &str,
) -> &'a interaxial_core::Image {
    match outputs.get(key) {
        Some(Value::Image(image)) => image,
        other => panic!("{key}: {other:?}"),
    }
}

#[test]
fn a_graph_run_equals_the_core_functions_bit_for_bit() {
    let mut builder = chain_from("disp");
    builder.node("disp", "match").connect("left", "scene.left").connect("right", "scene.right");
    builder.param("max_disparity", 12);
    // The paper's detection always keeps its 5%, so the diffusion has work to compare.
    builder.overrides(&[Override::parse("conf.detection=paper").unwrap()]);
    let graph = builder.build(&Catalog::builtin()).unwrap_or_else(|err| panic!("{err}"));
    let options = RunOptions { threads: Some(2), keep_going: false };
    let outcome = run::run(&graph, &plan_for(&graph, "clean.image"), &options, &Silent).unwrap();
    assert!(outcome.ok(), "{:?}", outcome.first_error);

    let scene = SyntheticScene::new(48, 32).unwrap();
    let (left, right) = (scene.left(), scene.right());
    let settings = DisparitySettings { max_disparity: Bound::Given(12), ..DisparitySettings::DEFAULT };
    let (pair, _) = compute_disparities(&left, &right, &settings).unwrap();
    let maps = backward_maps(&pair.left, &pair.right, &BackwardMapParams::DEFAULT).unwrap();
    let view = synthesize(&left, &right, &maps).unwrap();
    let paper = ConfidenceParams { detection: Detection::Paper, ..ConfidenceParams::DEFAULT };
    let map = confidence(&view.image, &left, &right, &maps, &paper).unwrap();
    let expected = if map.data().iter().all(|&c| c == 0.0) {
        view.image.clone()
    } else {
        diffuse(&view.image, &map, &DiffusionParams::DEFAULT).unwrap().image
    };
    assert_eq!(*image_output(&outcome.outputs, "clean.image"), expected);
    assert_ne!(expected, view.image, "the scene should have artifacts to remove");
}

/// The diffuse node works in place on the synthesized view only when nothing else reads it:
/// with the raw view requested too, both outputs are the core's results.
#[test]
fn diffusion_in_place_leaves_a_shared_view_unchanged() {
    let text = CHAIN.replace("type = \"confidence\"\n", "type = \"confidence\"\ndetection = \"paper\"\n");
    let graph = parse(&text);
    let requested = ["view.image".to_owned(), "clean.image".to_owned()];
    let plan = plan::plan(&graph, &requested, false).unwrap();
    let outcome = run::run(&graph, &plan, &RunOptions::default(), &Silent).unwrap();
    assert!(outcome.ok(), "{:?}", outcome.first_error);

    let scene = SyntheticScene::new(48, 32).unwrap();
    let (left, right) = (scene.left(), scene.right());
    let maps = backward_maps(&scene.disparity_left(), &scene.disparity_right(), &BackwardMapParams::DEFAULT)
        .unwrap();
    let view = synthesize(&left, &right, &maps).unwrap();
    let paper = ConfidenceParams { detection: Detection::Paper, ..ConfidenceParams::DEFAULT };
    let map = confidence(&view.image, &left, &right, &maps, &paper).unwrap();
    let clean = diffuse(&view.image, &map, &DiffusionParams::DEFAULT).unwrap().image;
    assert_ne!(clean, view.image, "the diffusion changes the view");
    assert_eq!(*image_output(&outcome.outputs, "view.image"), view.image);
    assert_eq!(*image_output(&outcome.outputs, "clean.image"), clean);
}

#[test]
fn nodes_run_once_per_frame_and_compare_reaches_the_report() {
    let graph = parse(CHAIN);
    let plan = plan::plan(&graph, &[], false).unwrap();
    let outcome = run::run(&graph, &plan, &RunOptions::default(), &Silent).unwrap();
    assert!(outcome.ok());
    let frame = &outcome.report.frames[0];
    let mut names: Vec<_> = frame.nodes.iter().map(|n| n.node.as_str()).collect();
    names.sort_unstable();
    assert_eq!(names, ["check", "clean", "conf", "maps", "scene", "view"]);
    let psnr = frame.metrics["check"]["psnr"].unwrap();
    assert!(psnr > 20.0 && psnr < 80.0, "psnr {psnr}");
    assert!(frame.metrics["check"]["ssim"].unwrap() <= 1.0);
    let json = serde_json::to_value(&outcome.report).unwrap();
    assert!(json["nodes"]["clean"]["total_ms"].as_f64().unwrap() >= 0.0, "{json}");
}

// ---- Examples and frame sequences, on small generated data in temporary folders ----

const WIDTH: usize = 64;
const HEIGHT: usize = 40;

fn example(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples").join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|err| panic!("{}: {err}", path.display()))
}

/// Checks `text` as if it were a pipeline file in `dir`.
fn load_in(dir: &Path, text: &str, frames: Option<&str>) -> Graph {
    let catalog = Catalog::builtin();
    let options = LoadOptions { catalog: &catalog, overrides: &[], frames };
    pipeline::parse(text, "example.toml", dir, options).unwrap_or_else(|err| panic!("{err}"))
}

fn run_in(graph: &Graph, keep_going: bool) -> run::RunOutcome {
    let plan = plan::plan(graph, &[], false).unwrap();
    run::run(graph, &plan, &RunOptions { threads: Some(1), keep_going }, &Silent).unwrap()
}

fn scene() -> SyntheticScene {
    SyntheticScene::new(WIDTH, HEIGHT).unwrap()
}

fn write_png_pair(dir: &Path) {
    std::fs::create_dir_all(dir.join("plates")).unwrap();
    let options = interaxial_io::WriteOptions::default();
    interaxial_io::write_image(&dir.join("plates/left.png"), &scene().left(), &options).unwrap();
    interaxial_io::write_image(&dir.join("plates/right.png"), &scene().right(), &options).unwrap();
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|entries| entries.map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect())
        .unwrap_or_default();
    names.sort();
    names
}

#[test]
fn example_stereo_pair_runs_the_full_pipeline() {
    let dir = tempfile::tempdir().unwrap();
    write_png_pair(dir.path());
    let graph = load_in(dir.path(), &example("stereo_pair.toml"), None);
    let outcome = run_in(&graph, false);
    assert!(outcome.ok(), "{:?}", outcome.first_error);
    let written = interaxial_io::read_image(&dir.path().join("out/right_new.exr")).unwrap();
    assert_eq!((written.size(), written.channels()), ((WIDTH, HEIGHT), 3));
    assert_eq!(files_in(&dir.path().join("out")), ["confidence.exr", "right_new.exr"]);
    let ran: Vec<_> = outcome.report.frames[0].nodes.iter().map(|n| n.node.as_str()).collect();
    assert!(ran.contains(&"disp") && ran.contains(&"clean"), "{ran:?}");
}

#[test]
fn example_given_disparities_never_runs_a_matcher() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("plates")).unwrap();
    let scene = scene();
    let zeros = interaxial_core::Plane::zeros(WIDTH, HEIGHT);
    let disparity = interaxial_io::NukeDisparity {
        d_l: scene.disparity_left(),
        d_r: scene.disparity_right(),
        dy_l: zeros.clone(),
        dy_r: zeros,
    };
    let plate = dir.path().join("plates/shot010_disparity.exr");
    let options = interaxial_io::StereoWriteOptions::default();
    interaxial_io::write_stereo(&plate, &scene.left(), &scene.right(), Some(&disparity), &options).unwrap();

    let graph = load_in(dir.path(), &example("given_disparities.toml"), None);
    assert!(graph.nodes.iter().all(|node| node.declaration().type_name != "match"));
    let outcome = run_in(&graph, false);
    assert!(outcome.ok(), "{:?}", outcome.first_error);
    let frame = interaxial_io::read_stereo_frame(
        &dir.path().join("out/shot010_new.exr"),
        &interaxial_io::StereoReadOptions::default(),
    )
    .unwrap();
    assert_eq!(frame.left.size(), (WIDTH, HEIGHT));
    // The given disparities, read back from the plate, drive the maps: the written view is the
    // core's result on the plate's own data (up to the f16 storage of the output).
    let plate =
        interaxial_io::read_stereo_frame(&plate, &interaxial_io::StereoReadOptions::default()).unwrap();
    let given = plate.disparity.as_ref().unwrap();
    let maps = backward_maps(&given.d_l, &given.d_r, &BackwardMapParams::DEFAULT).unwrap();
    let view = synthesize(&plate.left, &plate.right, &maps).unwrap();
    let map = confidence(&view.image, &plate.left, &plate.right, &maps, &ConfidenceParams::DEFAULT).unwrap();
    let expected = diffuse(&view.image, &map, &DiffusionParams::DEFAULT).unwrap().image;
    for (written, expected) in frame.right.planes().iter().zip(expected.planes()) {
        for (a, b) in written.data().iter().zip(expected.data()) {
            assert!((a - b).abs() <= b.abs().max(1.0) / 1024.0, "{a} vs {b}");
        }
    }
    assert_eq!(frame.left, plate.left, "the left view is written unchanged");
}

fn write_sequence(dir: &Path, frames: &[i64]) {
    std::fs::create_dir_all(dir.join("plates")).unwrap();
    let options = interaxial_io::WriteOptions::default();
    let scene = scene();
    for frame in frames {
        for (view, image) in [("left", scene.left()), ("right", scene.right())] {
            let path = dir.join(format!("plates/shot010_{view}.{frame}.exr"));
            interaxial_io::write_image(&path, &image, &options).unwrap();
        }
    }
}

#[test]
fn example_sequence_writes_one_file_per_frame() {
    let dir = tempfile::tempdir().unwrap();
    write_sequence(dir.path(), &[1001, 1002, 1003]);
    let graph = load_in(dir.path(), &example("sequence.toml"), None);
    let plan = plan::plan(&graph, &[], false).unwrap();
    let outcome =
        run::run(&graph, &plan, &RunOptions { threads: Some(2), keep_going: false }, &Silent).unwrap();
    assert!(outcome.ok(), "{:?}", outcome.first_error);
    assert_eq!(
        files_in(&dir.path().join("out")),
        ["shot010_right.1001.exr", "shot010_right.1002.exr", "shot010_right.1003.exr"]
    );
    assert_eq!(outcome.report.nodes["disp"].frames, 3);
}

#[test]
fn a_missing_frame_stops_the_run_and_names_frame_and_node() {
    let dir = tempfile::tempdir().unwrap();
    write_sequence(dir.path(), &[1001, 1003]);
    let graph = load_in(dir.path(), &example("sequence.toml"), None);
    let outcome = run_in(&graph, false);
    assert!(!outcome.ok());
    let error = outcome.first_error.as_ref().unwrap();
    assert_eq!((error.frame, error.node.as_str()), (Some(1002), "plate"));
    assert!(error.message.contains("shot010_left.1002.exr"), "{error}");
    assert_eq!((outcome.report.frames_failed, outcome.report.frames_not_run), (1, 1));
    assert_eq!(files_in(&dir.path().join("out")), ["shot010_right.1001.exr"]);
}

#[test]
fn keep_going_records_the_missing_frame_and_runs_the_others() {
    let dir = tempfile::tempdir().unwrap();
    write_sequence(dir.path(), &[1001, 1003]);
    let graph = load_in(dir.path(), &example("sequence.toml"), None);
    let outcome = run_in(&graph, true);
    assert!(!outcome.ok(), "a failed frame must still fail the run");
    assert_eq!((outcome.report.frames_failed, outcome.report.frames_not_run), (1, 0));
    assert_eq!(files_in(&dir.path().join("out")), ["shot010_right.1001.exr", "shot010_right.1003.exr"]);
    let failed = &outcome.report.frames[1];
    assert_eq!((failed.frame, failed.ok), (Some(1002), false));
    let json = serde_json::to_value(&outcome.report).unwrap();
    assert_eq!(json["frames"][1]["error"]["node"], "plate", "{json}");
    assert!(json["planned"].as_object().unwrap().is_empty(), "every node runs: {json}");
}

#[test]
fn a_failing_frame_leaves_no_output_behind() {
    let dir = tempfile::tempdir().unwrap();
    write_png_pair(dir.path());
    // The first write succeeds; the second cannot (disparity maps do not go to JPEG): the
    // frame fails and the first write's file must not appear either.
    let text = format!(
        "{}\n[nodes.bad]\ntype = \"write\"\nimage = \"disp.disparity_left\"\npath = \"out/disparity.jpg\"\n",
        example("stereo_pair.toml")
    );
    let graph = load_in(dir.path(), &text, None);
    let outcome = run_in(&graph, false);
    let error = outcome.first_error.as_ref().expect("the frame should fail");
    assert_eq!(error.node, "bad");
    assert!(error.message.contains("disparity.jpg"), "{error}");
    assert_eq!(files_in(&dir.path().join("out")), Vec::<String>::new(), "no output, no temporary file");
}

#[test]
fn example_confidence_only_explains_that_diffusion_is_skipped() {
    let dir = tempfile::tempdir().unwrap();
    write_png_pair(dir.path());
    let graph = load_in(dir.path(), &example("confidence_only.toml"), None);
    let plan = plan::plan(&graph, &[], false).unwrap();
    let text = plan::explain(&graph, &plan, None);
    let clean = text.lines().find(|l| l.contains(" clean ")).unwrap_or_else(|| panic!("{text}"));
    assert!(clean.trim_start().starts_with("skip") && clean.contains("not needed by any output"), "{text}");
    let outcome = run::run(&graph, &plan, &RunOptions::default(), &Silent).unwrap();
    assert!(outcome.ok(), "{:?}", outcome.first_error);
    assert!(outcome.report.frames[0].nodes.iter().all(|n| n.node != "clean"));
    assert_eq!(outcome.report.planned["clean"], "skipped: not needed by any output");
    let map = interaxial_io::read_map(&dir.path().join("out/confidence.exr"), "confidence").unwrap();
    assert!(map.data().iter().all(|c| (0.0..=1.0).contains(c)));
    assert!(map.data().iter().any(|&c| c > 0.0));
}

#[test]
fn frame_patterns_need_frames() {
    let dir = tempfile::tempdir().unwrap();
    let text = example("sequence.toml").replace("frames = \"1001-1003\"", "");
    let graph = load_in(dir.path(), &text, None);
    let err = plan::plan(&graph, &[], false).unwrap_err();
    assert!(err.to_string().contains("frame placeholder"), "{err}");
    let graph = load_in(dir.path(), &text, Some("7"));
    assert!(plan::plan(&graph, &[], false).is_ok());
}

#[test]
fn a_repeated_node_runs_once_per_frame() {
    // Two chains that each match the same pair with the same parameters.
    let mut builder = chain();
    for (suffix, alpha) in [("a", 0.5), ("b", 0.25)] {
        builder.node(&format!("disp_{suffix}"), "match").connect("left", "scene.left");
        builder.connect("right", "scene.right").param("max_disparity", 10);
        builder
            .node(&format!("maps_{suffix}"), "backward_maps")
            .connect("disparity_left", &format!("disp_{suffix}.disparity_left"))
            .connect("disparity_right", &format!("disp_{suffix}.disparity_right"))
            .param("alpha", alpha);
    }
    let graph = builder.build(&Catalog::builtin()).unwrap_or_else(|err| panic!("{err}"));
    let requested = ["maps_a.maps".to_owned(), "maps_b.maps".to_owned(), "disp_b.disparity_left".to_owned()];
    let plan = plan::plan(&graph, &requested, false).unwrap();
    let Action::Skip { reason } = step(&graph, &plan, "disp_b") else { panic!("{:?}", plan.steps) };
    assert!(reason.contains("as `disp_a`"), "{reason}");
    assert_eq!(step(&graph, &plan, "maps_b"), &Action::Run, "different alpha: not a repeat");
    let outcome = run::run(&graph, &plan, &RunOptions::default(), &Silent).unwrap();
    let ran: Vec<_> = outcome.report.frames[0].nodes.iter().map(|n| n.node.as_str()).collect();
    assert_eq!(ran.iter().filter(|name| name.starts_with("disp")).count(), 1, "{ran:?}");
    let Some(Value::Disparity(plane)) = outcome.outputs.get("disp_b.disparity_left") else { panic!() };
    assert_eq!(plane.size(), (48, 32));
    let (Some(Value::BackwardMaps(a)), Some(Value::BackwardMaps(b))) =
        (outcome.outputs.get("maps_a.maps"), outcome.outputs.get("maps_b.maps"))
    else {
        panic!("{:?}", outcome.outputs.keys())
    };
    assert_eq!((a.alpha, b.alpha), (0.5, 0.25));
}

#[test]
fn example_synthetic_runs_without_input_files() {
    let dir = tempfile::tempdir().unwrap();
    let set = |text: &str| Override::parse(text).unwrap();
    let overrides = [set("scene.width=64"), set("scene.height=40"), set("disp.max_disparity=12")];
    let catalog = Catalog::builtin();
    let options = LoadOptions { catalog: &catalog, overrides: &overrides, frames: None };
    let graph = pipeline::parse(&example("synthetic.toml"), "synthetic.toml", dir.path(), options).unwrap();
    let outcome = run_in(&graph, false);
    assert!(outcome.ok(), "{:?}", outcome.first_error);
    let metrics = &outcome.report.frames[0].metrics;
    let (before, after) = (metrics["before"]["psnr"].unwrap(), metrics["after"]["psnr"].unwrap());
    assert!(before > 20.0 && after > 20.0, "{before} {after}");
    assert!(dir.path().join("out/synthetic_right.exr").is_file());
}

#[test]
fn given_disparities_on_the_beachball_stereo_exr() {
    // A real multi-view EXR with Nuke disparity layers, through the example pipeline.
    let plate = crate::support::shared_data().join("openexr/Beachball/singlepart.0001.exr");
    let dir = tempfile::tempdir().unwrap();
    let text = example("given_disparities.toml")
        .replace("plates/shot010_disparity.exr", &plate.display().to_string().replace('\\', "/"));
    let graph = load_in(dir.path(), &text, None);
    let outcome = run_in(&graph, false);
    assert!(outcome.ok(), "{:?}", outcome.first_error);
    assert_eq!(outcome.report.warnings, [], "the plate's disparity layers are plausible");
    let written = dir.path().join("out/shot010_new.exr");
    let frame =
        interaxial_io::read_stereo_frame(&written, &interaxial_io::StereoReadOptions::default()).unwrap();
    let original =
        interaxial_io::read_stereo_frame(&plate, &interaxial_io::StereoReadOptions::default()).unwrap();
    assert_eq!(frame.left, original.left, "the left view is kept as it is");
    assert_eq!(frame.right.size(), original.right.size());
    let changed = frame
        .right
        .plane(0)
        .data()
        .iter()
        .zip(original.right.plane(0).data())
        .filter(|(a, b)| a != b)
        .count();
    assert!(
        changed > frame.right.width() * frame.right.height() / 100,
        "the right view moved: {changed} pixels changed"
    );
}

#[test]
fn example_stereo_exr_sequence_writes_the_new_view_into_each_plate() {
    // The Beachball frames are a Nuke stereo EXR sequence; one frame keeps the test short.
    let beachball = crate::support::shared_data().join("openexr/Beachball");
    let plates = beachball.display().to_string().replace('\\', "/");
    let text = example("stereo_exr_sequence.toml")
        .replace("plates/shot010.####.exr", &format!("{plates}/singlepart.####.exr"))
        .replace("plates/shot010.%04d.exr", &format!("{plates}/singlepart.%04d.exr"));
    let dir = tempfile::tempdir().unwrap();
    let graph = load_in(dir.path(), &text, Some("1"));
    assert!(graph.nodes.iter().all(|node| node.declaration().type_name != "match"));
    let outcome = run_in(&graph, false);
    assert!(outcome.ok(), "{:?}", outcome.first_error);
    assert_eq!(files_in(&dir.path().join("out")), ["shot010_new.0001.exr"]);
    let written = interaxial_io::ExrFile::read(&dir.path().join("out/shot010_new.0001.exr")).unwrap();
    let plate = interaxial_io::ExrFile::read(&beachball.join("singlepart.0001.exr")).unwrap();
    let names =
        |file: &interaxial_io::ExrFile| file.channels().iter().map(|c| c.name.clone()).collect::<Vec<_>>();
    assert_eq!(names(&written), names(&plate), "every channel of the plate is in the output");
    let same = |name: &str| {
        let (a, b) = (written.find_by_name(name).unwrap(), plate.find_by_name(name).unwrap());
        written.sample_bits(a) == plate.sample_bits(b)
    };
    for name in ["left.R", "left.Z", "forward.left.u"] {
        assert!(same(name), "{name} is kept bit for bit");
    }
    for name in ["Z", "disparityL.x", "forward.right.u"] {
        assert!(!same(name), "{name} is re-synthesized for the new view");
    }
    let red = |file: &interaxial_io::ExrFile| file.sample_bits(file.find(Some("right"), "R").unwrap());
    assert_ne!(red(&written), red(&plate), "the right view is the new one");
}

#[test]
fn several_frames_into_one_file_is_refused_before_running() {
    let text = "frames = \"1-3\"\n[nodes.s]\ntype = \"scene\"\nwidth = 8\nheight = 8\n\
                [nodes.out]\ntype = \"write\"\nimage = \"s.left\"\npath = \"still.exr\"\n";
    let graph = parse(text);
    let err = plan::plan(&graph, &[], false).unwrap_err();
    assert!(err.to_string().contains("test.toml:6:8: node `out`: the run has 3 frames"), "{err}");
    let single = parse(&text.replace("frames = \"1-3\"", "frames = \"2\""));
    assert!(plan::plan(&single, &[], false).is_ok());
}

/// A node type made at run time, with an owned declaration (as the OpenFX host adapter makes
/// them): it panics, standing for a bug in a plug-in.
#[derive(Debug)]
struct Panicking(interaxial_graph::NodeDeclaration);

impl interaxial_graph::node::NodeKind for Panicking {
    fn declaration(&self) -> &interaxial_graph::NodeDeclaration {
        &self.0
    }
    fn is_sink(&self) -> bool {
        true
    }
    fn run(
        &self,
        _context: &mut interaxial_graph::node::NodeContext<'_>,
    ) -> Result<(), interaxial_graph::error::NodeError> {
        panic!("plug-in bug")
    }
}

#[test]
fn run_time_node_types_check_like_built_ins_and_a_panic_fails_only_the_frame() {
    use interaxial_graph::declaration::{Channels, PortDeclaration, PortType};
    let declaration = interaxial_graph::NodeDeclaration {
        type_name: "ofx.test.panic".to_owned().into(),
        label: "Panics".to_owned().into(),
        doc: "for tests".to_owned().into(),
        inputs: vec![PortDeclaration {
            name: "source".to_owned().into(),
            port_type: PortType::Image(Channels::Any),
            required: true,
            doc: "any image".to_owned().into(),
        }]
        .into(),
        outputs: Vec::new().into(),
        params: Vec::new().into(),
    };
    let mut catalog = Catalog::builtin();
    catalog.add(std::sync::Arc::new(Panicking(declaration)));
    let options = LoadOptions { catalog: &catalog, overrides: &[], frames: None };
    let text = "frames = \"1-2\"\n[nodes.s]\ntype = \"scene\"\nwidth = 8\nheight = 8\n[nodes.p]\ntype = \"ofx.test.panic\"\nsource = \"s.disparity_left\"\n";
    let err = pipeline::parse(text, "test.toml", Path::new("."), options).unwrap_err();
    assert_eq!(err.diagnostics[0].kind, ErrorKind::TypeMismatch, "{err}");
    let graph =
        pipeline::parse(&text.replace("s.disparity_left", "s.left"), "test.toml", Path::new("."), options)
            .unwrap();
    let plan = plan::plan(&graph, &[], false).unwrap();
    let outcome =
        run::run(&graph, &plan, &RunOptions { threads: Some(1), keep_going: true }, &Silent).unwrap();
    assert_eq!(outcome.report.frames_failed, 2);
    let error = outcome.first_error.unwrap();
    assert_eq!((error.frame, error.node.as_str()), (Some(1), "p"));
    assert!(error.message.contains("plug-in bug"), "{error}");
}
