//! `interaxial eval --figures`: one PNG and sidecar per scene and alpha, the crops on the
//! windows of largest squared error after removal (checked against an exhaustive search on
//! the PNG's own pixels), and a sidecar that agrees with the picture.

use std::path::Path;
use std::process::Command;

use interaxial_io::{Image, Plane, PngDepth, read_image, write_png};
use serde_json::Value;

use crate::support::shared_data;

fn eval(data: &Path, out: &Path, args: &[&str]) {
    let output = Command::new(env!("CARGO_BIN_EXE_interaxial"))
        .args(["eval", "--figures", "--data"])
        .arg(data)
        .arg("--out")
        .arg(out)
        .args(args)
        .output()
        .expect("run interaxial eval");
    assert!(output.status.success(), "eval failed: {}", String::from_utf8_lossy(&output.stderr));
}

fn sidecar(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("sidecar")).expect("sidecar JSON")
}

fn number(value: &Value) -> usize {
    value.as_u64().expect("a whole number") as usize
}

/// `(x, y, width, height)` of a sidecar rectangle.
fn rect(value: &Value) -> (usize, usize, usize, usize) {
    (number(&value["x"]), number(&value["y"]), number(&value["width"]), number(&value["height"]))
}

fn panel(sidecar: &Value, name: &str) -> (usize, usize, usize, usize) {
    let panels = sidecar["panels"].as_array().expect("panels");
    rect(&panels.iter().find(|p| p["name"] == name).expect(name)["rect"])
}

fn rgb(image: &Image, x: usize, y: usize) -> [f32; 3] {
    [0, 1, 2].map(|c| image.plane(c).get(x, y))
}

/// The `width × height` region of `figure` at (`x`, `y`) as an image.
fn cut(figure: &Image, (x, y, width, height): (usize, usize, usize, usize)) -> Image {
    Image::from_fn(width, height, 3, |c, dx, dy| figure.plane(c).get(x + dx, y + dy))
}

/// Sums of `plane` over every `side × side` window (index `y × columns + x`), by sliding
/// sums along rows then columns: an exhaustive search independent of the tool's table.
fn window_sums(plane: &Plane, side: usize) -> (usize, Vec<f64>) {
    let (width, height) = plane.size();
    let columns = width - side + 1;
    let mut across = vec![0.0; columns * height];
    for y in 0..height {
        let mut sum: f64 = (0..side).map(|x| f64::from(plane.get(x, y))).sum();
        across[y * columns] = sum;
        for x in 1..columns {
            sum += f64::from(plane.get(x + side - 1, y)) - f64::from(plane.get(x - 1, y));
            across[y * columns + x] = sum;
        }
    }
    let rows = height - side + 1;
    let mut sums = vec![0.0; columns * rows];
    for x in 0..columns {
        let mut sum: f64 = (0..side).map(|y| across[y * columns + x]).sum();
        sums[x] = sum;
        for y in 1..rows {
            sum += across[(y + side - 1) * columns + x] - across[(y - 1) * columns + x];
            sums[y * columns + x] = sum;
        }
    }
    (columns, sums)
}

#[test]
fn figures_crop_the_worst_windows_and_their_sidecars_agree_with_the_png() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    let data = shared_data().join("middlebury");
    eval(
        &data,
        out,
        &["--scenes", "Teddy", "--alpha", "0.25,0.5", "--mode", "paper", "--detection", "paper"],
    );
    let mut files: Vec<String> = std::fs::read_dir(out.join("figures"))
        .unwrap()
        .map(|entry| entry.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(files, ["Teddy_a0.25.json", "Teddy_a0.25.png", "Teddy_a0.50.json", "Teddy_a0.50.png"]);
    let markdown = std::fs::read_to_string(out.join("eval.md")).unwrap();
    assert!(markdown.contains("(figures/Teddy_a0.25.png)") && markdown.contains("(figures/Teddy_a0.50.png)"));

    let sidecar = sidecar(&out.join("figures/Teddy_a0.50.json"));
    let figure = read_image(&out.join("figures/Teddy_a0.50.png")).unwrap();
    // 450 × 375 images: three columns, two panel rows and three crop rows of 64 px × 4, 8-px gaps.
    assert_eq!(figure.size(), (3 * 450 + 4 * 8, 2 * 375 + 3 * 256 + 6 * 8));
    assert_eq!((number(&sidecar["figure_width"]), number(&sidecar["figure_height"])), figure.size());
    let scale = number(&sidecar["magnification"]);
    assert_eq!(scale, 4);
    let crops = sidecar["crops"].as_array().unwrap();
    assert_eq!(crops.len(), 3);
    let windows: Vec<_> = crops.iter().map(|crop| rect(&crop["window"])).collect();
    let side = 64;
    assert!(windows.iter().all(|w| w.2 == side && w.3 == side && w.0 + side <= 450 && w.1 + side <= 375));
    for (i, a) in windows.iter().enumerate() {
        for b in &windows[i + 1..] {
            assert!(
                a.0 + side <= b.0 || b.0 + side <= a.0 || a.1 + side <= b.1 || b.1 + side <= a.1,
                "{a:?} {b:?}"
            );
        }
    }

    // The after and truth panels, with each window restored from its tiles (the panels carry
    // outlines there); tile pixels away from the outlines must equal the panels'.
    let mut after = cut(&figure, panel(&sidecar, "after"));
    let mut truth = cut(&figure, panel(&sidecar, "truth"));
    for (crop, window) in crops.iter().zip(&windows) {
        let colour = crop["rgb"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap() as f32 / 255.0);
        let colour: Vec<f32> = colour.collect();
        for name in ["before", "after", "truth", "error_before", "error_after", "confidence"] {
            let (px, py, _, _) = panel(&sidecar, name);
            assert_eq!(rgb(&figure, px + window.0, py + window.1).to_vec(), colour, "outline on {name}");
        }
        let tiles = crop["tiles"].as_array().unwrap();
        for (name, target) in [("after", &mut after), ("truth", &mut truth)] {
            let tile = rect(&tiles.iter().find(|t| t["name"] == name).unwrap()["rect"]);
            assert_eq!((tile.2, tile.3), (side * scale, side * scale));
            for dy in 0..side {
                for dx in 0..side {
                    let block: Vec<[f32; 3]> = (0..scale * scale)
                        .map(|i| {
                            rgb(&figure, tile.0 + dx * scale + i % scale, tile.1 + dy * scale + i / scale)
                        })
                        .collect();
                    assert!(block.iter().all(|p| *p == block[0]), "nearest-neighbour blocks");
                    let inner = (2..side - 2).contains(&dx) && (2..side - 2).contains(&dy);
                    if inner {
                        assert_eq!(
                            rgb(target, window.0 + dx, window.1 + dy),
                            block[0],
                            "{name} tile at {dx},{dy}"
                        );
                    }
                    for (c, value) in block[0].into_iter().enumerate() {
                        target.plane_mut(c).set(window.0 + dx, window.1 + dy, value);
                    }
                }
            }
        }
    }

    // Squared error of the 8-bit panels, and how far a window's sum may be from the tool's
    // float one. The truth is 8-bit already; each `after` sample is rounded by δ, uniform in
    // ±½ code, which moves d² by 2dδ + δ²: six standard deviations of the sum of the 2dδ/3
    // (mean over 3 channels), plus the δ² bias bound of ¼ code² per pixel.
    let code = 1.0 / 255.0;
    let mean_over_channels = |f: &dyn Fn(f32) -> f32| {
        Plane::from_fn(450, 375, |x, y| {
            (0..3).map(|c| f(after.plane(c).get(x, y) - truth.plane(c).get(x, y))).sum::<f32>() / 3.0
        })
    };
    let squared = mean_over_channels(&|d| d * d);
    let variance = mean_over_channels(&|d| 4.0 * d * d / 3.0 * code * code / 12.0);
    let (columns, sums) = window_sums(&squared, side);
    let (_, variances) = window_sums(&variance, side);
    let index = |w: &(usize, usize, usize, usize)| w.1 * columns + w.0;
    let tolerance =
        |i: usize| 6.0 * variances[i].sqrt() + (side * side) as f64 * f64::from(code * code) / 4.0;
    for (k, (crop, window)) in crops.iter().zip(&windows).enumerate() {
        let found = sums[index(window)];
        let reported = crop["squared_error_after"].as_f64().unwrap();
        assert!(
            (found - reported).abs() <= tolerance(index(window)),
            "crop {k}: {found} vs sidecar {reported}"
        );
        let (best, best_index) = sums
            .iter()
            .enumerate()
            .filter(|(i, _)| {
                let (x, y) = (i % columns, i / columns);
                windows[..k]
                    .iter()
                    .all(|w| w.0 + side <= x || x + side <= w.0 || w.1 + side <= y || y + side <= w.1)
            })
            .map(|(i, &sum)| (sum, i))
            .fold((f64::MIN, 0), |a, b| if b.0 > a.0 { b } else { a });
        assert!(
            found >= best - tolerance(index(window)) - tolerance(best_index),
            "crop {k} at {window:?} sums {found}, the worst disjoint window {best}"
        );
        let psnr = -10.0 * (reported / (side * side) as f64).log10();
        assert!((crop["psnr_after"].as_f64().unwrap() - psnr).abs() < 1e-6);
    }
    assert!(
        crops[0]["squared_error_after"].as_f64() >= crops[2]["squared_error_after"].as_f64(),
        "worst first"
    );
}

/// A grey stereo pair of `width × height` with constant disparity 3, in the Middlebury
/// layout, with its middle view (shifted by half a pixel, so no synthesis is exact).
fn write_grey_scene(data: &Path, width: usize, height: usize) {
    let folder = data.join("Tiny");
    std::fs::create_dir_all(&folder).unwrap();
    let texture = |x: f32, y: usize| 0.5 + 0.4 * ((x * 0.7).sin() * ((y as f32) * 0.45).cos());
    let view = |shift: f32| Image::from_fn(width, height, 1, |_, x, y| texture(x as f32 + shift, y));
    let disparity = Image::from_fn(width, height, 1, |_, _, _| 3.0 / 255.0);
    for (name, image) in [
        ("im0.png", view(0.0)),
        ("im1.png", view(3.0)),
        ("view.png", view(1.5)),
        ("disp0.png", disparity.clone()),
    ] {
        write_png(&folder.join(name), &image, PngDepth::Eight).unwrap();
    }
    write_png(&folder.join("disp1.png"), &disparity, PngDepth::Eight).unwrap();
    let index = format!(
        "scene\tset\tsize\tWxH\tleft\tright\tdisp_left\tdisp_right\tdivisor\tviews\n\
         Tiny\t-\t-\t{width}x{height}\tim0.png\tim1.png\tdisp0.png\tdisp1.png\t1\tview.png@0.5\n"
    );
    std::fs::write(data.join("scenes.tsv"), index).unwrap();
}

#[test]
fn figures_of_a_grey_scene_smaller_than_a_crop_window() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    // 37 × 23: one 23-px window fits, no second one disjoint from it.
    write_grey_scene(&data, 37, 23);
    for (name, args) in [
        ("gt", &["--disparity", "gt", "--mode", "paper", "--detection", "paper"][..]),
        ("match", &["--disparity", "match", "--max-disp", "8"][..]),
    ] {
        let out = dir.path().join(name);
        eval(&data, &out, args);
        let figure = read_image(&out.join("figures/Tiny_a0.50.png")).unwrap();
        assert_eq!(figure.size(), (3 * 37 + 4 * 8, 3 * 23 + 4 * 8), "{name}");
        let sidecar = sidecar(&out.join("figures/Tiny_a0.50.json"));
        let crops = sidecar["crops"].as_array().unwrap();
        assert_eq!(crops.len(), 1, "{name}");
        let (x, y, width, height) = rect(&crops[0]["window"]);
        assert!((width, height, y) == (23, 23, 0) && x + width <= 37, "{name}: {x},{y} {width}×{height}");
        assert_eq!(number(&sidecar["magnification"]), 1);
        // A grey scene gives grey panels.
        let (x, y, _, _) = panel(&sidecar, "truth");
        let sample = rgb(&figure, x + 3, y + 11);
        assert!(sample[0] == sample[1] && sample[1] == sample[2], "{name}: {sample:?}");
    }
}
