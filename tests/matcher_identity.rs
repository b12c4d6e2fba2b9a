//! The default matcher's output, fingerprinted: the semi-global matcher, its range estimate
//! and the weighted-median refinement must give bit for bit the disparities of their first
//! implementation (recorded below on x86-64 Linux) however they are made faster, on the
//! shared Middlebury scene Art (matched at full size) and on the synthetic HD scene (matched
//! at half size and upsampled). The core's unit tests compare the fast code with the first
//! one (`sgm/reference.rs`, `refine/reference.rs`) directly on synthetic pairs.

use interaxial_core::Image;
use interaxial_core::Plane;
use interaxial_core::colour::perceptual_pair;
use interaxial_core::matcher::{DisparityPair, MatchMethod, MatchParams, match_pair};
use interaxial_core::refine::{Refinement, refine_pair};
use interaxial_core::scene::SyntheticScene;
use interaxial_core::search_range::{DisparityRange, estimate_range};

use crate::support::shared_data;

/// FNV-1a over the bit patterns of a map's samples.
fn fingerprint(plane: &Plane) -> u64 {
    plane
        .data()
        .iter()
        .flat_map(|d| d.to_bits().to_le_bytes())
        .fold(0xcbf2_9ce4_8422_2325, |hash, byte| (hash ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3))
}

fn fingerprints(pair: &DisparityPair) -> [u64; 2] {
    [fingerprint(&pair.left), fingerprint(&pair.right)]
}

/// The estimated range, the matched maps' and the refined maps' fingerprints of a pair.
fn default_matcher(left: &Image, right: &Image) -> (DisparityRange, [u64; 2], [u64; 2]) {
    let range = estimate_range(left, right).unwrap().range;
    let params = MatchParams::DEFAULT.with_range(range);
    let matched = match_pair(left, right, MatchMethod::SemiGlobal, &params).unwrap().pair;
    let matched_prints = fingerprints(&matched);
    let refined = refine_pair(left, right, matched, Refinement::WeightedMedian).unwrap();
    (range, matched_prints, fingerprints(&refined))
}

#[test]
fn the_default_matcher_gives_its_first_disparities_on_art() {
    let folder = shared_data().join("middlebury/Art");
    let image = |name: &str| interaxial_io::read_image(&folder.join(name)).unwrap();
    let (left, right) = perceptual_pair(&image("view1.png"), &image("view5.png"));
    let (range, matched, refined) = default_matcher(&left, &right);
    assert_eq!(range, DisparityRange { min: 29, max: 118 });
    assert_eq!(matched, [14849341213939902446, 2830181040664056026], "matched");
    assert_eq!(refined, [10877637903266285339, 8995921172882952498], "refined");
}

#[test]
fn the_default_matcher_gives_its_first_disparities_on_the_synthetic_hd_scene() {
    let scene = SyntheticScene::new(1920, 1080).unwrap();
    let (range, matched, refined) = default_matcher(&scene.left(), &scene.right());
    assert_eq!(range, DisparityRange { min: 0, max: 200 });
    assert_eq!(matched, [8275142879536844261, 15321434970153706165], "matched");
    assert_eq!(refined, [4004484843016967310, 7678514790140598660], "refined");
}
