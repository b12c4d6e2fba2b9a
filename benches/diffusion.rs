//! Diffusion on an HD RGB frame whose artifact map is non-zero on ~5% of the pixels:
//! building the active set, and each scheme at its default setting.
//! `cargo bench --bench diffusion`

use divan::Bencher;
use interaxial_core::diffusion::{self, ActiveSet, DiffusionParams, Scheme};
use interaxial_core::{Image, Plane};

fn main() {
    divan::main();
}

const WIDTH: usize = 1920;
const HEIGHT: usize = 1080;

/// A textured RGB frame in [0, 1].
fn frame() -> Image {
    Image::from_fn(WIDTH, HEIGHT, 3, |c, x, y| {
        let (x, y) = (x as f32, y as f32);
        0.5 + 0.2 * (0.37 * x + c as f32).sin() * (0.23 * y).cos()
    })
}

/// ~5% non-zero, in thin bands like the artifacts along object edges, maximum 1.
fn artifact_map() -> Plane {
    Plane::from_fn(WIDTH, HEIGHT, |x, y| {
        let band = (x + y / 8) % 64;
        let t = ((x * 7 + y * 13) % 17) as f32 / 16.0;
        if band < 3 { (0.2 + 0.8 * t) * if band == 1 { 1.0 } else { 0.6 } } else { 0.0 }
    })
}

#[divan::bench]
fn active_set(bencher: Bencher) {
    let map = artifact_map();
    bencher.bench(|| ActiveSet::new(divan::black_box(&map)).unwrap());
}

#[divan::bench(args = ["paper", "stable", "exact"])]
fn diffuse_in_place(bencher: Bencher, scheme: &str) {
    let map = artifact_map();
    let image = frame();
    let params = DiffusionParams { scheme: scheme.parse::<Scheme>().unwrap(), ..DiffusionParams::DEFAULT };
    bencher
        .with_inputs(|| image.clone())
        .bench_local_refs(|image| diffusion::diffuse_in_place(image, &map, &params).unwrap());
}

#[divan::bench]
fn zero_map(bencher: Bencher) {
    let map = Plane::zeros(WIDTH, HEIGHT);
    let image = frame();
    bencher.with_inputs(|| image.clone()).bench_local_refs(|image| {
        diffusion::diffuse_in_place(image, &map, &DiffusionParams::DEFAULT).unwrap()
    });
}
