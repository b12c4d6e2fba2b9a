//! The plugin loaded through the project's OpenFX host adapter (`interaxial-ofx-host`), as a
//! compositing host would: every effect renders, and a graph using the `ofx` node for Novel
//! View gives the same image as the built-in nodes, bit for bit.

use std::path::Path;
use std::sync::Arc;

use interaxial_core::nuke::Eye;
use interaxial_core::scene::SyntheticScene;
use interaxial_core::{Image, Plane};
use interaxial_graph::node::Catalog;
use interaxial_graph::pipeline::{self, LoadOptions};
use interaxial_graph::plan;
use interaxial_graph::run::{self, RunOptions, Silent};
use interaxial_graph::value::Value;
use interaxial_ofx_abi::{kFnOfxImagePlaneStereoDisparityLeft, kFnOfxImagePlaneStereoDisparityRight};
use interaxial_ofx_host::node::OfxFamily;
use interaxial_ofx_host::{Context, Instance, ParamValue, RenderRequest, Scan, scan};

fn scanned() -> (tempfile::TempDir, Scan) {
    let (dir, root) = crate::bundle();
    let scan = scan(&[root]);
    assert!(scan.problems.is_empty(), "{:?}", scan.problems);
    (dir, scan)
}

/// A disparity map as the plugin's clips take it: x in R, y = 0 in G.
fn disparity_image(plane: &Plane) -> Image {
    let (width, height) = plane.size();
    Image::from_planes(vec![plane.clone(), Plane::zeros(width, height)]).unwrap()
}

/// Renders one effect; `max_disparity` is set where the effect has it (the scene is small).
fn render(scan: &Scan, identifier: &str, context: Context, inputs: &[(&str, &[Image])]) -> Vec<Image> {
    let plugin = scan.find(identifier).unwrap();
    let instance = Instance::new(plugin, Some(context)).unwrap_or_else(|err| panic!("{err}"));
    if instance.param("max_disparity").is_some() {
        instance
            .set_param("max_disparity", ParamValue::String(c"12".into()))
            .unwrap_or_else(|err| panic!("{err}"));
    }
    instance
        .render(&RenderRequest { time: 1.0, inputs })
        .unwrap_or_else(|err| panic!("{identifier} ({context:?}): {err}"))
}

#[test]
fn every_effect_renders_through_the_host_adapter() {
    let _lock = crate::lock();
    let (_dir, scan) = scanned();
    let mut ids: Vec<&str> = scan.plugins.iter().map(|p| p.info.identifier.as_str()).collect();
    ids.sort_unstable();
    assert_eq!(
        ids,
        [
            "org.interaxial.NovelView",
            "org.interaxial.NovelViewPacked",
            "org.interaxial.backward_maps",
            "org.interaxial.confidence",
            "org.interaxial.diffuse",
            "org.interaxial.match",
            "org.interaxial.synthesize",
        ]
    );
    let scene = SyntheticScene::new(40, 24).unwrap();
    let (left, right) = (scene.left(), scene.right());
    let (d_l, d_r) = (disparity_image(&scene.disparity_left()), disparity_image(&scene.disparity_right()));
    let one = |image: &Image| vec![image.clone()];
    let (l, r, dl, dr) = (one(&left), one(&right), one(&d_l), one(&d_r));

    let disparity = render(&scan, "org.interaxial.match", Context::General, &[("Left", &l), ("Right", &r)]);
    assert_eq!(disparity[0].size(), (40, 24));
    // The matcher also runs on one stereo Source clip (Filter), with the same result.
    let pair = [left.clone(), right.clone()];
    let filtered = render(&scan, "org.interaxial.match", Context::Filter, &[("Source", &pair)]);
    assert_eq!(filtered[0], disparity[0], "Filter and General matchers agree");
    let maps = render(
        &scan,
        "org.interaxial.backward_maps",
        Context::General,
        &[("DisparityLeft", &dl), ("DisparityRight", &dr)],
    );
    let synthesized = render(
        &scan,
        "org.interaxial.synthesize",
        Context::General,
        &[("Left", &l), ("Right", &r), ("Maps", &maps)],
    );
    let confidence = render(
        &scan,
        "org.interaxial.confidence",
        Context::General,
        &[("Image", &synthesized), ("Left", &l), ("Right", &r), ("Maps", &maps)],
    );
    let cleaned = render(
        &scan,
        "org.interaxial.diffuse",
        Context::General,
        &[("Image", &synthesized), ("Confidence", &confidence)],
    );
    let novel = render(&scan, "org.interaxial.NovelView", Context::General, &[("Left", &l), ("Right", &r)]);
    let stereo = [left.clone(), right.clone()];
    let both = render(&scan, "org.interaxial.NovelView", Context::Filter, &[("Source", &stereo)]);
    assert_eq!(both.len(), 2, "a view-aware effect on a stereo input renders both views");
    let packed_frame = Image::from_fn(80, 24, 3, |c, x, y| {
        if x < 40 { left.plane(c).get(x, y) } else { right.plane(c).get(x - 40, y) }
    });
    let packed =
        render(&scan, "org.interaxial.NovelViewPacked", Context::Filter, &[("Source", &[packed_frame])]);
    assert_eq!(packed[0].size(), (80, 24));
    // The plugin works in RGBA (its clip preferences); the graph's RGB comes back as RGB.
    assert_eq!(novel[0].channels(), 3);
    for (name, image) in [("synthesize", &synthesized[0]), ("diffuse", &cleaned[0]), ("NovelView", &novel[0])]
    {
        assert_eq!(image.size(), (40, 24), "{name}");
        let finite = image.planes().iter().take(3).all(|p| p.data().iter().all(|v| v.is_finite()));
        assert!(finite, "{name}: colour must be finite");
    }
    // The Filter context's right view is the General context's new view.
    let same = |a: &Image, b: &Image| a.planes()[..3] == b.planes()[..3];
    assert!(same(&both[1], &novel[0]), "Filter right view differs from the General new view");
    assert!(same(&both[0], &left), "the Filter left view stays the original");
    assert!(!same(&novel[0], &left) && !same(&novel[0], &right), "the new view is new");
}

/// The built-in chain and the `ofx` Novel View node on the same RGBA pair. (The plugin asks for
/// RGBA in its clip preferences, so on RGB inputs it would see an alpha channel the built-in
/// nodes do not: a test plugin, itself an `ofx` node, makes the pair RGBA for both.)
const BUILT_IN: &str = r#"
[nodes.pair]
type = "scene"
width = 48
height = 32

[nodes.left]
type = "ofx"
plugin = "org.interaxial.test.toRgba"
Source = "pair.left"

[nodes.right]
type = "ofx"
plugin = "org.interaxial.test.toRgba"
Source = "pair.right"

[nodes.disp]
type = "match"
left = "left.Output"
right = "right.Output"
max_disparity = 16

[nodes.maps]
type = "backward_maps"
disparity_left = "disp.disparity_left"
disparity_right = "disp.disparity_right"

[nodes.view]
type = "synthesize"
left = "left.Output"
right = "right.Output"
maps = "maps.maps"

[nodes.conf]
type = "confidence"
image = "view.image"
left = "left.Output"
right = "right.Output"
maps = "maps.maps"

[nodes.clean]
type = "diffuse"
image = "view.image"
confidence = "conf.confidence"

[nodes.novel]
type = "ofx"
plugin = "org.interaxial.NovelView"
Left = "left.Output"
Right = "right.Output"
max_disparity = "16"
"#;

fn run_outputs(root: &Path, text: &str, outputs: &[&str]) -> std::collections::BTreeMap<String, Value> {
    let mut catalog = Catalog::builtin();
    catalog.add_family(Arc::new(OfxFamily::new(vec![root.to_path_buf()])));
    let options = LoadOptions { catalog: &catalog, overrides: &[], frames: None };
    let graph = pipeline::parse(text, "novel.toml", root, options).unwrap_or_else(|err| panic!("{err}"));
    let requested: Vec<String> = outputs.iter().map(|o| (*o).to_owned()).collect();
    let plan = plan::plan(&graph, &requested, false).unwrap();
    let outcome =
        run::run(&graph, &plan, &RunOptions { threads: Some(1), keep_going: false }, &Silent).unwrap();
    assert!(outcome.ok(), "{:?}", outcome.first_error);
    outcome.outputs
}

fn image<'a>(outputs: &'a std::collections::BTreeMap<String, Value>, key: &str) -> &'a Image {
    match outputs.get(key) {
        Some(Value::Image(image)) => image,
        other => panic!("{key}: {other:?}"),
    }
}

/// The plugin's output equals the built-in nodes' bit for bit (float).
fn assert_same_image(plugin: &Image, built_in: &Image, what: &str) {
    assert_eq!((plugin.size(), plugin.channels(), built_in.channels()), (built_in.size(), 4, 4), "{what}");
    let differing: usize = (0..4)
        .map(|c| {
            let pairs = plugin.plane(c).data().iter().zip(built_in.plane(c).data());
            pairs.filter(|(a, b)| a.to_bits() != b.to_bits()).count()
        })
        .sum();
    assert_eq!(differing, 0, "{what}: samples that differ from the built-in nodes");
}

#[test]
fn the_ofx_novel_view_node_equals_the_built_in_nodes_bit_for_bit() {
    let _lock = crate::lock();
    let (_dir, root) = crate::bundle();
    interaxial_ofx_host::testing::build_plugin("to_rgba", "ToRgba", &[], &root)
        .unwrap_or_else(|err| panic!("{err}"));
    let outputs = run_outputs(&root, BUILT_IN, &["clean.image", "novel.Output"]);
    let (built_in, plugin) = (image(&outputs, "clean.image"), image(&outputs, "novel.Output"));
    assert_same_image(plugin, built_in, "default parameters");
    let at_half = plugin.clone();

    // With the disparities given as clips (the graph's maps, in the core's convention), and
    // parameters set in the pipeline: a choice is spelled the same for the plugin as for the
    // built-in nodes.
    let with_maps = BUILT_IN
        .replace("[nodes.maps]", "[nodes.maps]\nalpha = 0.25")
        .replace("[nodes.clean]", "[nodes.clean]\nscheme = \"paper\"")
        .replace(
            "Right = \"right.Output\"\n",
            "Right = \"right.Output\"\nDisparityLeft = \"disp.disparity_left\"\n\
             DisparityRight = \"disp.disparity_right\"\nalpha = 0.25\nscheme = \"paper\"\n\
             disparity_convention = \"interaxial\"\n",
        );
    let outputs = run_outputs(&root, &with_maps, &["clean.image", "novel.Output"]);
    let (built_in, plugin) = (image(&outputs, "clean.image"), image(&outputs, "novel.Output"));
    assert_same_image(plugin, built_in, "alpha 0.25, paper scheme, disparities as clips");
    assert_ne!(*plugin, at_half, "the pipeline's alpha reaches the plugin");
}

/// Through the host's render (as a graph node renders): Nuke's disparity planes attached to
/// the stereo `Source` give the view the Nuke-convention disparity clips give, not the
/// matcher's.
#[test]
fn nuke_planes_on_the_source_equal_nuke_convention_clips_through_a_host_render() {
    let _lock = crate::lock();
    let (_dir, scan) = scanned();
    let scene = SyntheticScene::new(40, 24).unwrap();
    let (left, right) = (scene.left(), scene.right());
    let nuke = crate::load_sequence::in_nuke_convention;
    let (disparity_r, disparity_l) =
        (nuke(Eye::Left, &scene.disparity_left()), nuke(Eye::Right, &scene.disparity_right()));
    let (l, r) = (vec![left.clone()], vec![right.clone()]);
    let (dl, dr) = (vec![disparity_image(&disparity_r)], vec![disparity_image(&disparity_l)]);
    let clips =
        [("Left", &l[..]), ("Right", &r[..]), ("DisparityLeft", &dl[..]), ("DisparityRight", &dr[..])];
    let from_clips = render(&scan, "org.interaxial.NovelView", Context::General, &clips);

    let plugin = scan.find("org.interaxial.NovelView").unwrap();
    let instance = Instance::new(plugin, Some(Context::Filter)).unwrap_or_else(|err| panic!("{err}"));
    instance.set_param("max_disparity", ParamValue::String(c"12".into())).unwrap();
    let stereo = [left, right];
    let request = RenderRequest { time: 1.0, inputs: &[("Source", &stereo)] };
    let matched = instance.render(&request).unwrap_or_else(|err| panic!("{err}"));
    for (plane, image) in
        [(kFnOfxImagePlaneStereoDisparityRight, &dl[0]), (kFnOfxImagePlaneStereoDisparityLeft, &dr[0])]
    {
        instance.attach_plane("Source", plane.to_str().unwrap(), image.clone()).unwrap();
    }
    // disparityR holds −d_l (the DisparityLeft clip's R), disparityL holds d_r.
    let from_planes = instance.render(&request).unwrap_or_else(|err| panic!("{err}"));
    assert!(from_planes[1] == from_clips[0], "planes and clips give the same view");
    assert!(matched[1] != from_planes[1], "without planes the matcher runs");
}
