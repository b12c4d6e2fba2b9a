//! Diffusion on the HD synthetic scene: the view synthesized at alpha 0.5 from the exact
//! disparities and its artifact map by the paper's detection (5% non-zero; stages 1–3 run
//! once). Times building the active set,
//! each scheme at its default setting, and an all-zero map.
//! `cargo bench --bench diffusion`

use std::sync::OnceLock;

use divan::Bencher;
use interaxial_core::backward_map::{BackwardMapParams, backward_maps};
use interaxial_core::confidence::{ConfidenceParams, Detection, confidence};
use interaxial_core::diffusion::{self, ActiveSet, DiffusionParams, Scheme};
use interaxial_core::scene::SyntheticScene;
use interaxial_core::synthesis::synthesize;
use interaxial_core::{Image, Plane};

fn main() {
    divan::main();
}

/// The synthesized HD view and its artifact map.
fn input() -> &'static (Image, Plane) {
    static INPUT: OnceLock<(Image, Plane)> = OnceLock::new();
    INPUT.get_or_init(|| {
        let scene = SyntheticScene::new(1920, 1080).unwrap();
        let (left, right) = (scene.left(), scene.right());
        let maps =
            backward_maps(&scene.disparity_left(), &scene.disparity_right(), &BackwardMapParams::DEFAULT)
                .unwrap();
        let view = synthesize(&left, &right, &maps).unwrap();
        // The paper's detection fills its 5% quota on any scene: the most diffusion work.
        let params = ConfidenceParams { detection: Detection::Paper, ..ConfidenceParams::DEFAULT };
        let map = confidence(&view.image, &left, &right, &maps, &params).unwrap();
        (view.image, map)
    })
}

#[divan::bench]
fn active_set(bencher: Bencher) {
    let (_, map) = input();
    bencher.bench(|| ActiveSet::new(divan::black_box(map)).unwrap());
}

#[divan::bench(args = ["paper", "stable", "exact"])]
fn diffuse_in_place(bencher: Bencher, scheme: &str) {
    let (image, map) = input();
    let params = DiffusionParams { scheme: scheme.parse::<Scheme>().unwrap(), ..DiffusionParams::DEFAULT };
    bencher
        .with_inputs(|| image.clone())
        .bench_local_refs(|image| diffusion::diffuse_in_place(image, map, &params).unwrap());
}

#[divan::bench]
fn all_zero_map(bencher: Bencher) {
    let (image, map) = input();
    let zero = Plane::zeros(map.width(), map.height());
    bencher.with_inputs(|| image.clone()).bench_local_refs(|image| {
        diffusion::diffuse_in_place(image, &zero, &DiffusionParams::DEFAULT).unwrap()
    });
}
