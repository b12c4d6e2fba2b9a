//! The plugin's path against the core's: an HD (1920×1080) float RGBA Novel View render
//! through the project's OpenFX host adapter (`interaxial-ofx-host` loading the project's
//! plugin library, pixel conversion to and from the host's buffers included), side by side
//! with the same four stages through the core's [`Frame`], in one run.
//!
//! The plugin library is built by its own package, so build it first:
//!
//! ```text
//! cargo build --release -p interaxial-ofx
//! cargo bench --bench plugin_path [-- --repeat N --rounds R --library PATH]
//! ```
//!
//! The library is looked for beside the benchmark (`target/release/` and its `deps/`), or
//! given with `--library`; without it the benchmark says so and skips. Both paths get the
//! synthetic scene's views as RGBA and its exact disparities (the plugin's `interaxial`
//! disparity convention), alpha = 0.5, every other parameter at its default; both keep the
//! planes of the previous frame (the plugin keeps a `Frame` and its inputs' planes per
//! instance, the host adapter its clips' buffers, and the caller the views it renders into,
//! `Instance::render_into`). The two paths
//! alternate round by round; each time is the median of N runs (default 7), then the median
//! over R rounds (default 3), as wall and CPU time. Target: the plugin within 1.2× of the core.

#[path = "support/timing.rs"]
mod timing;

use std::path::PathBuf;
use std::sync::Arc;

use interaxial_core::backward_map::BackwardMapParams;
use interaxial_core::frame::{Frame, FrameParams};
use interaxial_core::scene::SyntheticScene;
use interaxial_core::{Image, Plane};
use interaxial_ofx_host::{Context, HostSuites, Instance, ParamValue, RenderRequest, scan_offering};
use timing::{median_ms, median_of_rounds};

const WIDTH: usize = 1920;
const HEIGHT: usize = 1080;
const ALPHA: f32 = 0.5;
const NOVEL_VIEW: &str = "org.interaxial.NovelView";
const LIBRARY: &str = "libinteraxial_ofx.so";

struct Args {
    repeat: usize,
    rounds: usize,
    library: Option<PathBuf>,
}

fn parse_args() -> Args {
    let mut parsed = Args { repeat: 7, rounds: 3, library: None };
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut value = |what: &str| args.next().unwrap_or_else(|| panic!("{what} needs a value"));
        match arg.as_str() {
            "--repeat" => parsed.repeat = value("--repeat").parse().expect("--repeat N"),
            "--rounds" => parsed.rounds = value("--rounds").parse().expect("--rounds N"),
            "--library" => parsed.library = Some(value("--library").into()),
            _ => {}
        }
    }
    parsed
}

/// The built plugin library: given, or beside this benchmark (its folder and the parent).
fn find_library(given: Option<PathBuf>) -> Option<PathBuf> {
    if given.is_some() {
        return given.filter(|path| path.is_file());
    }
    let exe = std::env::current_exe().ok()?;
    let deps = exe.parent()?;
    [deps.join(LIBRARY), deps.parent()?.join(LIBRARY)].into_iter().find(|path| path.is_file())
}

/// A bundle holding `library`, in a temporary folder (the scan root).
fn bundle(library: &std::path::Path) -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let arch =
        dir.path().join("Interaxial.ofx.bundle/Contents").join(interaxial_ofx_host::discovery::ARCH_DIR);
    std::fs::create_dir_all(&arch).expect("bundle folders");
    std::fs::copy(library, arch.join("Interaxial.ofx")).expect("library copied into the bundle");
    dir
}

/// Three colour planes and an alpha of 1.
fn rgba(image: Image) -> Image {
    let (width, height) = image.size();
    let mut planes = image.into_planes();
    planes.push(Plane::from_fn(width, height, |_, _| 1.0));
    Image::from_planes(planes).expect("RGBA")
}

struct Inputs {
    left: Image,
    right: Image,
    disparity_left: Image,
    disparity_right: Image,
}

fn novel_view_instance(root: PathBuf) -> Instance {
    let suites = HostSuites { nuke_planes: true, vegas_stereo: false, memory: false, multithread: false };
    let scan = scan_offering(&[root], suites);
    assert!(scan.problems.is_empty(), "{:?}", scan.problems);
    let plugin = Arc::clone(scan.find(NOVEL_VIEW).unwrap_or_else(|err| panic!("{err}")));
    let instance = Instance::new(&plugin, Some(Context::General)).unwrap_or_else(|err| panic!("{err}"));
    let set = |name: &str, value: ParamValue| {
        instance.set_param(name, value).unwrap_or_else(|err| panic!("{name}: {err}"))
    };
    set("alpha", ParamValue::Double(vec![f64::from(ALPHA)]));
    // The core's convention: the scene's disparities as they are.
    set("disparity_convention", ParamValue::Int(vec![1]));
    instance
}

/// Renders one frame into `views` (the last frame's, whose planes are reused).
fn render(instance: &Instance, inputs: &Inputs, views: &mut Vec<Image>) {
    let clips: [(&str, &[Image]); 4] = [
        ("Left", std::slice::from_ref(&inputs.left)),
        ("Right", std::slice::from_ref(&inputs.right)),
        ("DisparityLeft", std::slice::from_ref(&inputs.disparity_left)),
        ("DisparityRight", std::slice::from_ref(&inputs.disparity_right)),
    ];
    let request = RenderRequest { time: 1.0, inputs: &clips };
    instance.render_into(&request, 1, None, views).unwrap_or_else(|err| panic!("{err}"));
}

fn main() {
    let args = parse_args();
    let Some(library) = find_library(args.library.clone()) else {
        println!(
            "plugin_path: skipped, no plugin library ({LIBRARY}) found beside the benchmark or given with \
             --library; build it first with `cargo build --release -p interaxial-ofx`"
        );
        return;
    };
    let scene = SyntheticScene::new(WIDTH, HEIGHT).expect("HD scene");
    let grey = |plane: Plane| Image::from_planes(vec![plane]).expect("one plane");
    let inputs = Inputs {
        left: rgba(scene.left()),
        right: rgba(scene.right()),
        disparity_left: grey(scene.disparity_left()),
        disparity_right: grey(scene.disparity_right()),
    };
    let folder = bundle(&library);
    let instance = novel_view_instance(folder.path().to_path_buf());
    let params = FrameParams {
        maps: BackwardMapParams { alpha: ALPHA, ..BackwardMapParams::DEFAULT },
        ..FrameParams::default()
    };
    let mut frame = Frame::new();
    let core = |frame: &mut Frame| {
        let (dl, dr) = (inputs.disparity_left.plane(0), inputs.disparity_right.plane(0));
        frame.run(&inputs.left, &inputs.right, dl, dr, &params).expect("four stages");
    };
    core(&mut frame);
    let mut views = Vec::new();
    render(&instance, &inputs, &mut views);
    let through_host = &views[0];
    assert_eq!(through_host.size(), frame.view().size(), "the plugin renders a whole frame");
    let difference = through_host
        .planes()
        .iter()
        .zip(frame.view().planes())
        .flat_map(|(a, b)| a.data().iter().zip(b.data()).map(|(a, b)| (a - b).abs()))
        .fold(0.0f32, f32::max);
    let (mut plugin_times, mut core_times) = (Vec::new(), Vec::new());
    for _ in 0..args.rounds {
        plugin_times.push(median_ms(args.repeat, || render(&instance, &inputs, &mut views)));
        core_times.push(median_ms(args.repeat, || core(&mut frame)));
    }
    let (plugin, core) = (median_of_rounds(&plugin_times), median_of_rounds(&core_times));
    println!(
        "HD float RGBA Novel View ({} runs, median of {} rounds), library {}; largest difference \
         between the two views {difference:e}\n",
        args.repeat,
        args.rounds,
        library.display()
    );
    println!("| path | wall | CPU |");
    println!("|---|---:|---:|");
    println!("| through the host adapter and the plugin | {:.1} ms | {:.1} ms |", plugin.0, plugin.1);
    println!("| core `Frame` | {:.1} ms | {:.1} ms |", core.0, core.1);
    println!("| ratio (target: at most 1.2) | **{:.2}** | {:.2} |", plugin.0 / core.0, plugin.1 / core.1);
}
