//! Bad input to the readers and writers: each case gives an error that names the file and the
//! problem, and no output file appears. The damaged-file corpus is read in a child process
//! whose address space is capped, so an unbounded allocation fails the test instead of the
//! machine.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use interaxial_io::{
    ExrFile, ExrWriteOptions, Image, IoError, NukeDisparity, Plane, StereoReadOptions, StereoWriteOptions,
    WriteOptions, read_image, read_map, read_stereo_frame, write_image, write_maps, write_stereo,
};

use crate::support::shared_data;

fn beachball_frame_1() -> PathBuf {
    shared_data().join("openexr/Beachball/singlepart.0001.exr")
}

fn entries(folder: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(folder).unwrap().map(|entry| entry.unwrap().path()).collect()
}

/// Asserts that the error names `path` and says `what`.
fn assert_names(err: &IoError, path: &Path, what: &str) {
    let message = err.to_string();
    assert!(message.contains(&path.display().to_string()), "{message:?} does not name {}", path.display());
    assert!(message.contains(what), "{message:?} does not say {what:?}");
    assert_eq!(err.path(), path);
}

#[test]
fn a_missing_file_is_named() {
    let folder = tempfile::tempdir().unwrap();
    let path = folder.path().join("missing.0001.exr");
    let err = read_image(&path).unwrap_err();
    assert!(matches!(err, IoError::Io { .. }), "{err}");
    assert_names(&err, &path, "No such file");
    let err = read_stereo_frame(&path, &StereoReadOptions::default()).unwrap_err();
    assert_names(&err, &path, "No such file");
}

#[test]
fn an_unknown_format_is_named() {
    let folder = tempfile::tempdir().unwrap();
    let path = folder.path().join("frame.tga");
    std::fs::write(&path, b"\0\0\x02\0not an image format this crate reads").unwrap();
    let err = read_image(&path).unwrap_err();
    assert!(matches!(err, IoError::UnknownFormat { .. }), "{err}");
    assert_names(&err, &path, "unknown image format");
    let output = folder.path().join("out.tiff");
    let err = write_image(&output, &Image::zeros(2, 2, 3), &WriteOptions::default()).unwrap_err();
    assert_names(&err, &output, "unknown image format");
    assert_eq!(entries(folder.path()), [path]);
}

#[test]
fn a_truncated_exr_is_named() {
    let folder = tempfile::tempdir().unwrap();
    let path = folder.path().join("cut.exr");
    let bytes = std::fs::read(beachball_frame_1()).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let err = ExrFile::read(&path).unwrap_err();
    assert!(matches!(err, IoError::Truncated { .. }), "{err}");
    assert_names(&err, &path, "truncated");
}

#[test]
fn damaged_files_without_an_extension_are_recognised_as_exr() {
    let path = shared_data().join("openexr/Damaged/openexr_2.2.0_memory_allocation_error_2_exr");
    let err = read_image(&path).unwrap_err();
    assert!(matches!(err, IoError::ImplausibleSize { .. }), "{err}");
    assert_names(&err, &path, "lists 23068682 chunks, whose offset table alone exceeds the file");
}

#[test]
fn a_truncated_pfm_is_named() {
    let folder = tempfile::tempdir().unwrap();
    let path = folder.path().join("d.pfm");
    std::fs::write(&path, b"Pf\n4 4\n-1.0\n\0\0\0\0").unwrap();
    let err = read_map(&path, "").unwrap_err();
    assert_names(&err, &path, "truncated");
}

#[test]
fn a_missing_channel_lists_the_available_ones() {
    let path = beachball_frame_1();
    let err = read_map(&path, "disparity.x").unwrap_err();
    assert!(matches!(err, IoError::MissingChannel { .. }), "{err}");
    assert_names(&err, &path, "no channel \"disparity.x\"");
    assert!(err.to_string().contains("disparityL.x"), "{err}");
}

#[test]
fn a_missing_view_lists_the_available_ones() {
    let path = beachball_frame_1();
    let options = StereoReadOptions { left_view: "hero".into(), ..StereoReadOptions::default() };
    let err = read_stereo_frame(&path, &options).unwrap_err();
    assert!(matches!(err, IoError::MissingView { .. }), "{err}");
    assert_names(&err, &path, "no view \"hero\" (views: right, left)");
}

#[test]
fn views_of_different_sizes_are_refused_and_nothing_is_written() {
    let folder = tempfile::tempdir().unwrap();
    let path = folder.path().join("stereo.exr");
    let err = write_stereo(
        &path,
        &Image::zeros(8, 4, 3),
        &Image::zeros(8, 5, 3),
        None,
        &StereoWriteOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(err, IoError::SizeMismatch { .. }), "{err}");
    assert_names(&err, &path, "right view is 8x5, expected 8x4");
    let maps = [("disparity.x", &Plane::zeros(8, 4)), ("confidence", &Plane::zeros(4, 4))];
    let err = write_maps(&folder.path().join("maps.exr"), &maps, &ExrWriteOptions::default()).unwrap_err();
    assert!(err.to_string().contains("channel confidence is 4x4, expected 8x4"), "{err}");
    let disparity = NukeDisparity {
        d_l: Plane::zeros(8, 4),
        d_r: Plane::zeros(7, 4),
        dy_l: Plane::zeros(8, 4),
        dy_r: Plane::zeros(8, 4),
    };
    let image = Image::zeros(8, 4, 3);
    let err =
        write_stereo(&path, &image, &image, Some(&disparity), &StereoWriteOptions::default()).unwrap_err();
    assert!(err.to_string().contains("disparityL.x is 7x4"), "{err}");
    assert!(entries(folder.path()).is_empty(), "{:?}", entries(folder.path()));
}

#[test]
fn a_new_view_of_the_wrong_size_is_refused_and_nothing_is_written() {
    let frame =
        read_stereo_frame(&shared_data().join("openexr/MultiView/Fog.exr"), &StereoReadOptions::default())
            .unwrap();
    let folder = tempfile::tempdir().unwrap();
    let output = folder.path().join("out.exr");
    let err = frame
        .write_with_new_view(&output, &Image::zeros(100, 67, 1), None, &ExrWriteOptions::default())
        .unwrap_err();
    assert!(matches!(err, IoError::SizeMismatch { .. }), "{err}");
    assert!(err.to_string().contains("the new view is 100x67, expected 1000x672"), "{err}");
    let err = frame
        .write_with_new_view(&output, &Image::zeros(1000, 672, 3), None, &ExrWriteOptions::default())
        .unwrap_err();
    assert!(err.to_string().contains("view has 1 colour channels, the new image 3"), "{err}");
    assert!(entries(folder.path()).is_empty());
}

#[test]
fn non_finite_samples_are_refused_where_not_allowed() {
    let folder = tempfile::tempdir().unwrap();
    // Colour with NaN: refused on reading…
    let path = folder.path().join("nan.pfm");
    let mut image = Image::from_fn(4, 3, 3, |c, x, y| (c + x + y) as f32);
    image.plane_mut(2).set(3, 1, f32::NAN);
    image.plane_mut(2).set(0, 2, f32::INFINITY);
    interaxial_io::write_pfm(&path, &image).unwrap();
    let err = read_image(&path).unwrap_err();
    assert!(matches!(err, IoError::NonFinite { count: 2, x: 3, y: 1, .. }), "{err}");
    assert_names(&err, &path, "colour channel 2 has 2 non-finite samples (first at x=3, y=1)");
    // …and on writing a PNG, which leaves no file behind.
    let png = folder.path().join("nan.png");
    let err = write_image(&png, &image, &WriteOptions::default()).unwrap_err();
    assert_names(&err, &png, "non-finite");
    assert_eq!(entries(folder.path()), std::slice::from_ref(&path));
    // Maps may be NaN (unknown disparity): read back as written.
    let map = folder.path().join("d.exr");
    write_maps(&map, &[("d", image.plane(2))], &ExrWriteOptions::default()).unwrap();
    let back = read_map(&map, "d").unwrap();
    assert!(back.get(3, 1).is_nan() && back.get(0, 2) == f32::INFINITY);
}

#[test]
fn a_nan_new_view_is_refused_and_nothing_is_written() {
    let frame =
        read_stereo_frame(&shared_data().join("openexr/MultiView/Fog.exr"), &StereoReadOptions::default())
            .unwrap();
    let folder = tempfile::tempdir().unwrap();
    let output = folder.path().join("out.exr");
    let mut new_right = frame.right.clone();
    new_right.plane_mut(0).set(10, 20, f32::NAN);
    let err = frame.write_with_new_view(&output, &new_right, None, &ExrWriteOptions::default()).unwrap_err();
    assert_names(
        &err,
        &output,
        "the new view colour channel 0 has 1 non-finite samples (first at x=10, y=20)",
    );
    let err =
        write_stereo(&output, &frame.left, &new_right, None, &StereoWriteOptions::default()).unwrap_err();
    assert_names(&err, &output, "right view colour channel 0 has 1 non-finite");
    assert!(entries(folder.path()).is_empty());
}

#[test]
fn infinite_disparity_is_refused() {
    let folder = tempfile::tempdir().unwrap();
    let path = folder.path().join("stereo.exr");
    let image = Image::zeros(6, 4, 3);
    let mut d_l = Plane::zeros(6, 4);
    d_l.set(5, 3, f32::NEG_INFINITY);
    let zeros = Plane::zeros(6, 4);
    let disparity = NukeDisparity { d_l, d_r: zeros.clone(), dy_l: zeros.clone(), dy_r: zeros };
    write_stereo(&path, &image, &image, Some(&disparity), &StereoWriteOptions::default()).unwrap();
    let err = read_stereo_frame(&path, &StereoReadOptions::default()).unwrap_err();
    assert!(matches!(err, IoError::NonFinite { count: 1, x: 5, y: 3, .. }), "{err}");
    assert_names(&err, &path, "disparity channel disparityR.x");
}

/// Per-file time limit for a damaged file (they take milliseconds).
const DAMAGED_FILE_SECONDS: f64 = 2.0;
/// Address space of the child process reading the corpus, and the peak resident memory it may
/// reach (the largest damaged file is 251 kB).
const CHILD_ADDRESS_SPACE_KB: u64 = 1 << 20;
const CHILD_PEAK_RSS_KB: u64 = 64 << 10;

fn damaged_files() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = entries(&shared_data().join("openexr/Damaged"))
        .into_iter()
        .filter(|path| path.file_name().is_some_and(|name| name != "README.md"))
        .collect();
    files.sort();
    files
}

/// Reads every damaged file in this process and prints one line per file and the peak RSS.
/// Run by [`damaged_files_give_errors_in_bounded_time_and_memory`] in a capped child process.
#[test]
#[ignore = "run in a memory-capped child process by damaged_files_give_errors_in_bounded_time_and_memory"]
fn damaged_files_child() {
    for path in damaged_files() {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        println!("reading {name}");
        let start = Instant::now();
        let result = ExrFile::read(&path);
        let seconds = start.elapsed().as_secs_f64();
        match result {
            Ok(_) => println!("accepted {name} {seconds:.3}"),
            Err(err) => {
                assert_eq!(err.path(), path, "{err}");
                println!("refused {name} {seconds:.3} {err}");
            }
        }
    }
    let status = std::fs::read_to_string("/proc/self/status").unwrap();
    let peak = status.lines().find(|l| l.starts_with("VmHWM:")).unwrap();
    println!("peak {}", peak.split_whitespace().nth(1).unwrap());
}

#[test]
fn damaged_files_give_errors_in_bounded_time_and_memory() {
    let files = damaged_files();
    assert_eq!(files.len(), 75, "the corpus has 75 damaged files");
    let test_binary = std::env::current_exe().unwrap();
    let start = Instant::now();
    let output = Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {CHILD_ADDRESS_SPACE_KB} && exec \"$0\" \"$@\""))
        .arg(&test_binary)
        .args(["io_errors::damaged_files_child", "--exact", "--ignored", "--nocapture", "--test-threads=1"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    let last_started = stdout.lines().rfind(|l| l.starts_with("reading ")).unwrap_or("reading nothing");
    assert!(
        output.status.success(),
        "the child crashed or ran out of its {CHILD_ADDRESS_SPACE_KB} kB while {last_started}:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(start.elapsed() < Duration::from_secs(60), "the corpus took {:?}", start.elapsed());
    let mut refused = 0;
    for line in stdout.lines() {
        let fields: Vec<&str> = line.split(' ').collect();
        match fields[0] {
            "accepted" => panic!("damaged file {} was read without error", fields[1]),
            "refused" => {
                let seconds: f64 = fields[2].parse().unwrap();
                assert!(seconds < DAMAGED_FILE_SECONDS, "{} took {seconds} s", fields[1]);
                refused += 1;
            }
            "peak" => {
                let peak_kb: u64 = fields[1].parse().unwrap();
                assert!(peak_kb < CHILD_PEAK_RSS_KB, "peak resident memory {peak_kb} kB");
            }
            _ => {}
        }
    }
    assert_eq!(refused, files.len(), "{stdout}");
}
