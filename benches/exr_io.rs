//! EXR and input-file read/write times, one JSON line per file, for
//! `benches/exr_vs_openexr.py` (which times the OpenEXR library and OpenCV on the same files
//! in the same run and prints the ratios).
//!
//! - `cargo bench --bench exr_io -- --dir DIR --prepare` writes into DIR, from the synthetic
//!   HD (1920×1080) scene, an RGBA half-float frame `hd_<c>.exr` for each common compression
//!   `c` (none, zip, zips, piz, dwaa) and a pipeline's inputs (`left.png`, `right.png`, 8-bit
//!   sRGB, and `disparity_left.pfm`, `disparity_right.pfm`), one JSON line per file.
//! - `cargo bench --bench exr_io -- --dir DIR [--repeat N] FILE…` times, for each EXR,
//!   `ExrFile::read` (the whole file: every part, channel and attribute) and `ExrFile::write`
//!   with the file's own compression (to `DIR/ours_<name>`), and for other files `read_image`.
//!   Each time is the median of N runs (default 7) in the run's rayon pool, as wall time and
//!   as CPU time of all threads (Linux; which a loaded machine does not inflate).

#[path = "support/timing.rs"]
#[allow(dead_code)]
mod timing;

use std::path::{Path, PathBuf};

use timing::median_ms;

use interaxial_core::scene::SyntheticScene;
use interaxial_io::{
    Compression, ExrFile, ExrWriteOptions, Image, Plane, SampleType, WriteOptions, read_image, write_image,
    write_maps, write_pfm,
};

const HD_COMPRESSIONS: [Compression; 5] =
    [Compression::None, Compression::Zip, Compression::Zips, Compression::Piz, Compression::Dwaa];

struct Args {
    dir: PathBuf,
    repeat: usize,
    prepare: bool,
    files: Vec<PathBuf>,
}

fn parse_args() -> Args {
    let mut args = Args {
        dir: std::env::temp_dir().join("interaxial-exr-io"),
        repeat: 7,
        prepare: false,
        files: vec![],
    };
    let mut iter = std::env::args().skip(1);
    while let Some(arg) = iter.next() {
        match arg.as_str() {
            "--bench" => {}
            "--prepare" => args.prepare = true,
            "--dir" => args.dir = iter.next().expect("--dir DIR").into(),
            "--repeat" => args.repeat = iter.next().and_then(|n| n.parse().ok()).expect("--repeat N"),
            _ => args.files.push(arg.into()),
        }
    }
    args
}

/// Writes the HD scene's pipeline inputs: both views as PNG, both disparities as PFM.
fn write_hd_inputs(dir: &Path, scene: &SyntheticScene) -> Vec<PathBuf> {
    let png = WriteOptions::default();
    let paths =
        ["left.png", "right.png", "disparity_left.pfm", "disparity_right.pfm"].map(|name| dir.join(name));
    write_image(&paths[0], &scene.left(), &png).expect("left view written");
    write_image(&paths[1], &scene.right(), &png).expect("right view written");
    write_pfm(&paths[2], &Image::from_planes(vec![scene.disparity_left()]).expect("a map"))
        .expect("map written");
    write_pfm(&paths[3], &Image::from_planes(vec![scene.disparity_right()]).expect("a map"))
        .expect("map written");
    paths.into()
}

/// Writes the HD RGBA half frame in every compression of [`HD_COMPRESSIONS`].
fn write_hd_frames(dir: &Path, scene: &SyntheticScene) -> Vec<PathBuf> {
    let left = scene.left();
    let [r, g, b] = left.planes() else { panic!("the scene is RGB") };
    // A soft matte: the green channel's brightness, clamped.
    let alpha = Plane::from_fn(1920, 1080, |x, y| g.get(x, y).clamp(0.0, 1.0));
    let channels: [(&str, &Plane); 4] = [("R", r), ("G", g), ("B", b), ("A", &alpha)];
    HD_COMPRESSIONS
        .iter()
        .map(|&compression| {
            let path = dir.join(format!("hd_{compression}.exr"));
            let options =
                ExrWriteOptions { compression: Some(compression), sample_type: Some(SampleType::F16) };
            write_maps(&path, &channels, &options).expect("HD frame written");
            path
        })
        .collect()
}

fn time_exr(path: &Path, dir: &Path, repeat: usize) {
    let file = ExrFile::read(path).unwrap_or_else(|err| panic!("{err}"));
    let (read_ms, read_cpu_ms) = median_ms(repeat, || drop(ExrFile::read(path).expect("read")));
    let out = dir.join(format!("ours_{}", path.file_name().expect("a file").to_string_lossy()));
    let options = ExrWriteOptions { compression: Some(file.compression()), sample_type: None };
    let (write_ms, write_cpu_ms) = median_ms(repeat, || file.write(&out, &options).expect("write"));
    let bytes = std::fs::metadata(&out).expect("written").len();
    println!(
        "{{\"kind\": \"exr\", \"path\": {:?}, \"compression\": \"{}\", \"read_ms\": {read_ms:.2}, \"read_cpu_ms\": {read_cpu_ms:.2}, \"write_ms\": {write_ms:.2}, \"write_cpu_ms\": {write_cpu_ms:.2}, \"out\": {:?}, \"out_bytes\": {bytes}}}",
        path.display().to_string(),
        file.compression(),
        out.display().to_string(),
    );
}

fn time_input(path: &Path, repeat: usize) {
    let (read_ms, read_cpu_ms) =
        median_ms(repeat, || drop(read_image(path).unwrap_or_else(|err| panic!("{err}"))));
    println!(
        "{{\"kind\": \"input\", \"path\": {:?}, \"read_ms\": {read_ms:.2}, \"read_cpu_ms\": {read_cpu_ms:.2}}}",
        path.display().to_string()
    );
}

fn main() {
    let args = parse_args();
    std::fs::create_dir_all(&args.dir).expect("bench folder");
    if args.prepare {
        let scene = SyntheticScene::new(1920, 1080).expect("HD scene");
        let mut files = write_hd_frames(&args.dir, &scene);
        files.extend(write_hd_inputs(&args.dir, &scene));
        for path in files {
            println!("{{\"kind\": \"prepared\", \"path\": {:?}}}", path.display().to_string());
        }
    }
    for path in &args.files {
        match path.extension().and_then(|e| e.to_str()) {
            Some("exr") => time_exr(path, &args.dir, args.repeat),
            _ => time_input(path, args.repeat),
        }
    }
}
