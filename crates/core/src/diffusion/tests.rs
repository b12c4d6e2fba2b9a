//! Unit tests of the diffusion schemes: the active set against the dense sweep, the Bessel
//! coefficients, the stiff cases of the paper's scheme, and the invariants every scheme keeps.

use proptest::prelude::*;

use super::*;

/// The paper's update on every pixel, written directly from its formula (replicated borders
/// contribute `I(p) − I(p) = 0`; zero-weight edges are skipped like in the active set).
fn dense_paper_step(plane: &Plane, conductance: &Plane, time_step: f32) -> Plane {
    let (width, height) = plane.size();
    Plane::from_fn(width, height, |x, y| {
        let u = plane.get(x, y);
        let c = conductance.get(x, y);
        let neighbours = [
            (x > 0).then(|| (x - 1, y)),
            (x + 1 < width).then(|| (x + 1, y)),
            (y > 0).then(|| (x, y - 1)),
            (y + 1 < height).then(|| (x, y + 1)),
        ];
        let mut flux = 0.0_f32;
        for (nx, ny) in neighbours.into_iter().flatten() {
            let weight = 0.5 * (c + conductance.get(nx, ny));
            if weight > 0.0 {
                flux += weight * (plane.get(nx, ny) - u);
            }
        }
        u + time_step * flux
    })
}

/// A deterministic pseudo-random sequence in [0, 1) (xorshift), so tests need no seed files.
fn noise(seed: u64) -> impl FnMut() -> f32 {
    let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32
    }
}

fn random_image(width: usize, height: usize, channels: usize, seed: u64) -> Image {
    let mut next = noise(seed);
    Image::from_fn(width, height, channels, |_, _, _| next())
}

/// A map that is zero except on a few blobs, like an artifact map (about `fraction` non-zero).
fn blob_conductance(width: usize, height: usize, fraction: f32, seed: u64) -> Plane {
    let mut next = noise(seed);
    Plane::from_fn(width, height, |_, _| {
        let r = next();
        if r < fraction { r / fraction } else { 0.0 }
    })
}

fn plateau(width: usize, height: usize, x0: usize, y0: usize, size: usize) -> Plane {
    Plane::from_fn(width, height, |x, y| {
        if (x0..x0 + size).contains(&x) && (y0..y0 + size).contains(&y) { 1.0 } else { 0.0 }
    })
}

fn checkerboard(width: usize, height: usize, low: f32, high: f32) -> Image {
    Image::from_fn(width, height, 1, |_, x, y| if (x + y) % 2 == 0 { high } else { low })
}

fn params(scheme: Scheme) -> DiffusionParams {
    DiffusionParams { scheme, ..DiffusionParams::DEFAULT }
}

fn range(image: &Image) -> (f32, f32) {
    image
        .planes()
        .iter()
        .flat_map(|p| p.data().iter().copied())
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)))
}

/// Output range over input range.
fn growth(input: &Image, output: &Image) -> f32 {
    let (lo, hi) = range(input);
    let (out_lo, out_hi) = range(output);
    (out_hi - out_lo) / (hi - lo)
}

fn assert_in_range(input: &Image, output: &Image, slack: f32, what: &str) {
    let (lo, hi) = range(input);
    let (out_lo, out_hi) = range(output);
    let margin = slack * (hi - lo);
    assert!(
        out_lo >= lo - margin && out_hi <= hi + margin,
        "{what}: output [{out_lo}, {out_hi}] leaves input [{lo}, {hi}]"
    );
}

fn dot(a: &Image, b: &Image) -> f64 {
    a.planes()
        .iter()
        .zip(b.planes())
        .flat_map(|(p, q)| p.data().iter().zip(q.data()))
        .map(|(&x, &y)| f64::from(x) * f64::from(y))
        .sum()
}

fn max_abs_diff(a: &Image, b: &Image) -> f32 {
    a.planes()
        .iter()
        .zip(b.planes())
        .flat_map(|(p, q)| p.data().iter().zip(q.data()))
        .map(|(&x, &y)| (x - y).abs())
        .fold(0.0, f32::max)
}

/// Largest deviation of `output` from the f64 reference, over the active pixels.
fn error_against_reference(input: &Image, output: &Image, conductance: &Plane, time: f64) -> f64 {
    let set = ActiveSet::new(conductance).unwrap();
    let reference = reference(input, &set, time);
    let mut worst = 0.0_f64;
    for (c, values) in reference.iter().enumerate() {
        for (&pixel, &value) in set.pixels().iter().zip(values) {
            let got = f64::from(output.plane(c).data()[pixel as usize]);
            worst = worst.max((got - value).abs());
        }
    }
    worst
}

// ---------------------------------------------------------------------------------------
// Bessel coefficients and the Chebyshev expansion.

#[test]
fn scaled_bessel_matches_tabulated_values() {
    // Reference values: e^{-z}·I_k(z) from mpmath at 17 significant digits.
    let cases = [
        (1.0, 0, 0.465_759_607_593_640_5),
        (1.0, 1, 0.207_910_415_349_708_47),
        (1.0, 2, 0.049_938_776_894_223_54),
        (50.0, 0, 0.056_561_626_647_454_19),
        (50.0, 10, 0.020_668_428_584_210_59),
        (0.001, 3, 2.081_251_171_397_724_8e-11),
        (200.0, 60, 3.640_544_558_483_873_3e-6),
    ];
    for (z, k, expected) in cases {
        let got = scaled_bessel(z, k + 1)[k];
        assert!(((got - expected) / expected).abs() < 1e-12, "z {z} k {k}: {got} vs {expected}");
    }
}

#[test]
fn chebyshev_series_meets_its_tail_bound_on_the_whole_interval() {
    for (z, tolerance) in [(0.5, 1e-6), (6.0, 1e-6), (24.0, 1e-6), (24.0, 1e-12), (300.0, 1e-8)] {
        let terms = terms_for_tolerance(z, tolerance) as usize;
        let a = chebyshev_coefficients(z, terms);
        let mut worst = 0.0_f64;
        for i in 0..=400 {
            let x = -1.0 + 2.0 * f64::from(i) / 400.0;
            // T_k(x) = cos(k·acos x).
            let theta = x.acos();
            let series: f64 = a.iter().enumerate().map(|(k, a)| a * (k as f64 * theta).cos()).sum();
            worst = worst.max((series - (-z * (x + 1.0)).exp()).abs());
        }
        // The a₀ correction moves the series by at most the tail again.
        assert!(worst <= 2.0 * tolerance, "z {z}: error {worst} with {terms} terms");
        // And the bound is not wildly pessimistic: one term fewer is not enough.
        let fewer = terms_for_tolerance(z, tolerance * 1e3);
        assert!(fewer < terms as u32, "z {z}: tolerance does not change the term count");
    }
}

#[test]
fn corrected_series_is_exactly_one_at_eigenvalue_zero() {
    for terms in [1, 2, 5, 17, 40] {
        let a = chebyshev_coefficients(24.0, terms);
        let at_zero: f64 = a.iter().enumerate().map(|(k, a)| if k % 2 == 0 { *a } else { -a }).sum();
        assert!((at_zero - 1.0).abs() < 1e-15, "{terms} terms: p(0) = {at_zero}");
    }
}

#[test]
fn chebyshev_needs_far_fewer_terms_than_explicit_steps() {
    // z = T·max d for the default T = 6 on a c = 1 plateau (max d = 4).
    let terms = terms_for_tolerance(24.0, 1e-6);
    assert!((20..=40).contains(&terms), "{terms} terms");
}

// ---------------------------------------------------------------------------------------
// The active set.

#[test]
fn active_set_equals_the_dense_sweep_bit_for_bit() {
    let (width, height) = (37, 23);
    let conductance = blob_conductance(width, height, 0.08, 3);
    let image = random_image(width, height, 3, 4);
    let mut dense = image.clone();
    for _ in 0..20 {
        for c in 0..3 {
            *dense.plane_mut(c) = dense_paper_step(dense.plane(c), &conductance, 0.3);
        }
    }
    let out = diffuse(&image, &conductance, &params(Scheme::Paper)).unwrap();
    for c in 0..3 {
        for (i, (a, b)) in out.image.plane(c).data().iter().zip(dense.plane(c).data()).enumerate() {
            assert_eq!(a.to_bits(), b.to_bits(), "channel {c} pixel {i}: {a} vs {b}");
        }
    }
}

#[test]
fn active_pixels_are_the_conductance_support_and_its_neighbours() {
    // Two isolated pixels, one in a corner: 5 + 3 active pixels.
    let mut conductance = Plane::zeros(9, 7);
    conductance.set(4, 3, 0.5);
    conductance.set(0, 0, 1.0);
    let set = ActiveSet::new(&conductance).unwrap();
    // (0,0) (1,0) (0,1); (4,2) (3,3) (4,3) (5,3) (4,4), row-major.
    assert_eq!(set.pixels(), &[0, 1, 9, 22, 30, 31, 32, 40]);
    // d(p) at the centre pixel: 4 edges of (0.5 + 0) / 2.
    assert_eq!(set.max_degree(), 1.0);
}

#[test]
fn zero_conductance_does_no_work_and_changes_nothing() {
    let mut image = random_image(16, 9, 3, 1);
    image.plane_mut(1).set(3, 3, f32::NAN);
    for scheme in Scheme::ALL {
        let out = diffuse(&image, &Plane::zeros(16, 9), &params(scheme)).unwrap();
        assert_eq!(out.stats.active_pixels, 0, "{scheme}");
        assert_eq!(out.stats.steps, 0, "{scheme}");
        assert_eq!(out.stats.work, 0, "{scheme}");
        assert!(out.stats.warnings.is_empty(), "{scheme}");
        for (a, b) in out.image.planes().iter().zip(image.planes()) {
            let bits = |p: &Plane| p.data().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(a), bits(b), "{scheme}");
        }
    }
}

#[test]
fn pixels_away_from_conductance_are_bit_for_bit_unchanged() {
    let (width, height) = (30, 20);
    let conductance = blob_conductance(width, height, 0.05, 8);
    let set = ActiveSet::new(&conductance).unwrap();
    let image = random_image(width, height, 3, 9);
    for scheme in Scheme::ALL {
        let out = diffuse(&image, &conductance, &params(scheme)).unwrap();
        let mut changed = 0;
        for i in 0..width * height {
            let active = set.pixels().binary_search(&(i as u32)).is_ok();
            for c in 0..3 {
                let (a, b) = (out.image.plane(c).data()[i], image.plane(c).data()[i]);
                if !active {
                    assert_eq!(a.to_bits(), b.to_bits(), "{scheme}: inactive pixel {i} changed");
                } else if a != b {
                    changed += 1;
                }
            }
        }
        assert!(changed > 0, "{scheme}: nothing diffused");
    }
}

#[test]
fn nan_outside_the_active_set_does_not_spread() {
    // (3, 2) is active only through its right neighbour; its left neighbour is NaN.
    let mut conductance = Plane::zeros(8, 5);
    conductance.set(4, 2, 1.0);
    let mut image = random_image(8, 5, 1, 2);
    image.plane_mut(0).set(2, 2, f32::NAN);
    image.plane_mut(0).set(4, 0, f32::INFINITY);
    for scheme in Scheme::ALL {
        let out = diffuse(&image, &conductance, &params(scheme)).unwrap();
        assert_eq!(out.stats.active_pixels, 5);
        for (x, y) in [(3, 2), (4, 2), (5, 2), (4, 1), (4, 3)] {
            let value = out.image.plane(0).get(x, y);
            assert!(value.is_finite(), "{scheme}: ({x}, {y}) = {value}");
        }
        assert!(out.image.plane(0).get(2, 2).is_nan());
    }
}

#[test]
fn counters_follow_the_active_pixels() {
    let (width, height) = (200, 100);
    let few = blob_conductance(width, height, 0.01, 5);
    let many = blob_conductance(width, height, 0.10, 5);
    let image = random_image(width, height, 3, 6);
    let run = |conductance: &Plane| diffuse(&image, conductance, &params(Scheme::Paper)).unwrap();
    let (few, many) = (run(&few).stats, run(&many).stats);
    assert_eq!(few.work, few.active_pixels as u64 * 20);
    assert_eq!(many.work, many.active_pixels as u64 * 20);
    let ratio = many.work as f64 / few.work as f64;
    assert!((5.0..=10.5).contains(&ratio), "10% vs 1% non-zero: work ratio {ratio}");
}

// ---------------------------------------------------------------------------------------
// Parameters and errors.

#[test]
fn defaults_are_the_papers_with_the_stable_scheme() {
    let defaults = DiffusionParams::default();
    assert_eq!(defaults, DiffusionParams::DEFAULT);
    assert_eq!((defaults.scheme, defaults.time_step, defaults.iterations), (Scheme::Stable, 0.3, 20));
    assert!(defaults.validate().is_ok());
    assert!((defaults.final_time() - 6.0).abs() < 1e-6);
}

#[test]
fn invalid_parameters_are_named() {
    let cases = [
        ("time_step", DiffusionParams { time_step: f32::NAN, ..DiffusionParams::DEFAULT }),
        ("time_step", DiffusionParams { time_step: -0.1, ..DiffusionParams::DEFAULT }),
        ("iterations", DiffusionParams { iterations: 5000, ..DiffusionParams::DEFAULT }),
        ("tolerance", DiffusionParams { tolerance: 0.0, ..DiffusionParams::DEFAULT }),
    ];
    let image = Image::zeros(4, 4, 3);
    for (name, params) in cases {
        let err = diffuse(&image, &Plane::zeros(4, 4), &params).unwrap_err();
        assert!(matches!(err, CoreError::InvalidParameter { name: n, .. } if n == name), "{err}");
    }
    let err = "implicit".parse::<Scheme>().unwrap_err().to_string();
    assert!(err.contains("scheme") && err.contains("paper, stable, exact"), "{err}");
    for scheme in Scheme::ALL {
        assert_eq!(scheme.name().parse::<Scheme>().unwrap(), scheme);
    }
}

#[test]
fn bad_conductance_is_a_clear_error() {
    let image = Image::zeros(6, 4, 3);
    let err = diffuse(&image, &Plane::zeros(5, 4), &DiffusionParams::DEFAULT).unwrap_err();
    assert!(err.to_string().contains("conductance"), "{err}");
    for bad in [f32::NAN, -0.5, 2.0, f32::INFINITY] {
        let mut conductance = Plane::zeros(6, 4);
        conductance.set(2, 1, bad);
        let err = diffuse(&image, &conductance, &DiffusionParams::DEFAULT).unwrap_err().to_string();
        assert!(err.contains("conductance at (2, 1)"), "{err}");
    }
}

#[test]
fn empty_and_degenerate_images_are_fine() {
    for (width, height) in [(0, 0), (1, 1), (1, 7), (7, 1)] {
        let image = random_image(width, height, 3, 1);
        let conductance = Plane::filled(width, height, 1.0);
        for scheme in Scheme::ALL {
            let out = diffuse(&image, &conductance, &params(scheme)).unwrap();
            assert_eq!(out.stats.active_pixels, width * height);
            if width * height > 0 {
                assert_in_range(&image, &out.image, 1e-5, scheme.name());
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Stiff cases (issue: "Numerics").

#[test]
fn paper_amplifies_a_checkerboard_under_full_conductance() {
    // c = 1 everywhere: the checkerboard mode grows by |1 − 0.3·8| = 1.4 per step,
    // 1.4²⁰ ≈ 837 in the interior (the Neumann border lowers the top eigenvalue a little).
    let image = checkerboard(64, 64, 0.0, 1.0);
    let conductance = Plane::filled(64, 64, 1.0);
    let paper = diffuse(&image, &conductance, &params(Scheme::Paper)).unwrap();
    let factor = growth(&image, &paper.image);
    assert!((600.0..=900.0).contains(&factor), "paper growth {factor}");
    let warning = &paper.stats.warnings[0];
    assert!(warning.contains("0.3") && warning.contains("0.25"), "{warning}");
    for scheme in [Scheme::Stable, Scheme::Exact] {
        let out = diffuse(&image, &conductance, &params(scheme)).unwrap();
        assert_in_range(&image, &out.image, 1e-6, scheme.name());
        assert!(out.stats.warnings.is_empty());
        // What is left is the border's slow modes (the checkerboard is not an eigenvector
        // at a Neumann border): about 1.3% of the range after T = 6.
        let factor = growth(&image, &out.image);
        assert!(factor < 0.05, "{scheme} does not smooth the checkerboard: {factor}");
    }
    let stable = diffuse(&image, &conductance, &params(Scheme::Stable)).unwrap();
    assert_eq!(stable.stats.steps, 27, "⌈6·4/0.9⌉ steps");
}

#[test]
fn paper_amplifies_checkerboards_on_small_plateaus() {
    // Measured facts of the issue: a 4×4 plateau of c = 1 grows about 11×, a 9×9 one ~511×.
    for (size, low, high) in [(4, 8.0, 14.0), (9, 400.0, 600.0)] {
        let image = checkerboard(size + 8, size + 8, 0.0, 1.0);
        let conductance = plateau(size + 8, size + 8, 4, 4, size);
        let paper = diffuse(&image, &conductance, &params(Scheme::Paper)).unwrap();
        let factor = growth(&image, &paper.image);
        assert!((low..=high).contains(&factor), "{size}x{size}: paper growth {factor}");
        assert_eq!(paper.stats.warnings.len(), 1);
        for scheme in [Scheme::Stable, Scheme::Exact] {
            let out = diffuse(&image, &conductance, &params(scheme)).unwrap();
            assert_in_range(&image, &out.image, 1e-6, scheme.name());
        }
    }
}

#[test]
fn repetitive_texture_under_a_disparity_error() {
    // A fine repetitive texture in [0.15, 0.85], and the artifact map a 1-px disparity error
    // leaves on it: a 40×40 region of full conductance, falling off at its border.
    let (width, height) = (64, 64);
    let image = Image::from_fn(width, height, 1, |_, x, y| {
        0.5 + 0.35 * (std::f32::consts::PI * (x as f32 + 0.5 * y as f32)).cos()
    });
    let conductance = Plane::from_fn(width, height, |x, y| {
        let inside = |v: usize| (12..52).contains(&v);
        if inside(x) && inside(y) { 1.0 } else { 0.0 }
    });
    let (lo, hi) = range(&image);
    assert!(lo >= 0.149 && hi <= 0.851);
    let paper = diffuse(&image, &conductance, &params(Scheme::Paper)).unwrap();
    let (out_lo, out_hi) = range(&paper.image);
    assert!(out_lo < -5.0 && out_hi > 5.0, "paper output [{out_lo}, {out_hi}]");
    assert!(!paper.stats.warnings.is_empty());
    for scheme in [Scheme::Stable, Scheme::Exact] {
        let out = diffuse(&image, &conductance, &params(scheme)).unwrap();
        assert_in_range(&image, &out.image, 1e-6, scheme.name());
    }
}

#[test]
fn paper_does_not_warn_below_the_bound() {
    let conductance = Plane::filled(16, 16, 0.5); // max d = 2: bound 0.5 > 0.3
    let image = checkerboard(16, 16, 0.0, 1.0);
    let out = diffuse(&image, &conductance, &params(Scheme::Paper)).unwrap();
    assert!(out.stats.warnings.is_empty(), "{:?}", out.stats.warnings);
    assert_in_range(&image, &out.image, 1e-6, "paper");
    // Stable takes exactly the paper's steps here.
    let stable = diffuse(&image, &conductance, &params(Scheme::Stable)).unwrap();
    assert_eq!(stable.image, out.image);
    assert_eq!(stable.stats.steps, 20);
}

// ---------------------------------------------------------------------------------------
// Invariants of every scheme.

/// Paper on a map whose time step is stable, so its round-off does not grow.
fn invariant_cases() -> Vec<(Scheme, Plane)> {
    let tame = Plane::from_fn(40, 30, |x, y| if (x / 5 + y / 5) % 3 == 0 { 0.6 } else { 0.0 });
    let harsh = blob_conductance(40, 30, 0.3, 11);
    vec![
        (Scheme::Paper, tame.clone()),
        (Scheme::Stable, tame),
        (Scheme::Stable, harsh.clone()),
        (Scheme::Exact, harsh),
    ]
}

#[test]
fn mass_is_conserved_per_connected_component() {
    for (scheme, conductance) in invariant_cases() {
        let image = random_image(40, 30, 1, 12);
        let out = diffuse(&image, &conductance, &params(scheme)).unwrap();
        let set = ActiveSet::new(&conductance).unwrap();
        // Label the components of the active set along non-zero edges.
        let components = components(&conductance, &set);
        let mut before = vec![0.0_f64; components.len()];
        let mut after = before.clone();
        for (component, pixels) in components.iter().enumerate() {
            for &pixel in pixels {
                before[component] += f64::from(image.plane(0).data()[pixel]);
                after[component] += f64::from(out.image.plane(0).data()[pixel]);
            }
            let (b, a) = (before[component], after[component]);
            assert!((a - b).abs() <= 1e-5 * pixels.len() as f64, "{scheme}: {b} → {a}");
        }
        assert!(components.len() > 3, "{scheme}: the test needs several components");
    }
}

/// Connected components of the graph with edges of non-zero weight.
fn components(conductance: &Plane, set: &ActiveSet) -> Vec<Vec<usize>> {
    let (width, height) = conductance.size();
    let mut label = vec![usize::MAX; width * height];
    let mut result = Vec::new();
    for &start in set.pixels() {
        let start = start as usize;
        if label[start] != usize::MAX {
            continue;
        }
        let id = result.len();
        let mut stack = vec![start];
        let mut members = Vec::new();
        label[start] = id;
        while let Some(p) = stack.pop() {
            members.push(p);
            let (x, y) = (p % width, p / width);
            let mut visit = |q: usize| {
                let w = conductance.data()[p] + conductance.data()[q];
                if w > 0.0 && label[q] == usize::MAX {
                    label[q] = id;
                    stack.push(q);
                }
            };
            if x > 0 {
                visit(p - 1);
            }
            if x + 1 < width {
                visit(p + 1);
            }
            if y > 0 {
                visit(p - width);
            }
            if y + 1 < height {
                visit(p + width);
            }
        }
        result.push(members);
    }
    result
}

#[test]
fn operator_is_symmetric() {
    for (scheme, conductance) in invariant_cases() {
        let u = random_image(40, 30, 3, 21);
        let v = random_image(40, 30, 3, 22);
        let du = diffuse(&u, &conductance, &params(scheme)).unwrap().image;
        let dv = diffuse(&v, &conductance, &params(scheme)).unwrap().image;
        let (left, right) = (dot(&du, &v), dot(&u, &dv));
        assert!((left - right).abs() <= 1e-5 * left.abs(), "{scheme}: {left} vs {right}");
    }
}

#[test]
fn operator_is_affine_covariant() {
    for (scheme, conductance) in invariant_cases() {
        let u = random_image(40, 30, 3, 31);
        let (a, b) = (-2.5_f32, 7.0_f32);
        let mut shifted = u.clone();
        for plane in shifted.planes_mut() {
            plane.data_mut().iter_mut().for_each(|v| *v = a * *v + b);
        }
        let du = diffuse(&u, &conductance, &params(scheme)).unwrap().image;
        let mut expected = du.clone();
        for plane in expected.planes_mut() {
            plane.data_mut().iter_mut().for_each(|v| *v = a * *v + b);
        }
        let got = diffuse(&shifted, &conductance, &params(scheme)).unwrap().image;
        let error = max_abs_diff(&got, &expected);
        assert!(error < 1e-5 * (a.abs() + b.abs()), "{scheme}: error {error}");
    }
}

#[test]
fn exact_matches_the_f64_reference_to_its_tolerance() {
    let conductance = blob_conductance(48, 32, 0.4, 41);
    let image = random_image(48, 32, 3, 42);
    for tolerance in [1e-2, 1e-4, 1e-6] {
        let params = DiffusionParams { scheme: Scheme::Exact, tolerance, ..DiffusionParams::DEFAULT };
        let out = diffuse(&image, &conductance, &params).unwrap();
        let error = error_against_reference(&image, &out.image, &conductance, 6.0);
        // Range of the input is < 1; f32 round-off adds a few 1e-7.
        assert!(error <= f64::from(tolerance) + 1e-6, "tolerance {tolerance}: error {error}");
    }
}

#[test]
fn stable_is_close_to_the_exact_solution() {
    let conductance = blob_conductance(48, 32, 0.4, 51);
    let image = random_image(48, 32, 1, 52);
    let out = diffuse(&image, &conductance, &params(Scheme::Stable)).unwrap();
    let error = error_against_reference(&image, &out.image, &conductance, 6.0);
    assert!(error < 0.05, "stable error {error}");
}

#[test]
fn reference_agrees_with_many_small_runge_kutta_steps() {
    // A second method: classical RK4 on du/dt = −L·u over all pixels, 20 000 steps of
    // 3e-4 (error O(Δt⁴·λ⁴) ≈ 1e-12 with λ ≤ 8).
    let (width, height) = (9, 7);
    let conductance = blob_conductance(width, height, 0.6, 61);
    let image = random_image(width, height, 1, 62);
    let set = ActiveSet::new(&conductance).unwrap();
    let reference = &reference(&image, &set, 6.0)[0];
    let c = |x: usize, y: usize| conductance.get(x, y);
    let flux = |u: &[f64]| -> Vec<f64> {
        (0..width * height)
            .map(|p| {
                let (x, y) = (p % width, p / width);
                let mut sum = 0.0;
                let mut edge = |q: usize, qx: usize, qy: usize| {
                    // The weights of the system, as the active set rounds them to f32.
                    let w = 0.5 * (c(x, y) + c(qx, qy));
                    if w > 0.0 {
                        sum += f64::from(w) * (u[q] - u[p]);
                    }
                };
                if x > 0 {
                    edge(p - 1, x - 1, y);
                }
                if x + 1 < width {
                    edge(p + 1, x + 1, y);
                }
                if y > 0 {
                    edge(p - width, x, y - 1);
                }
                if y + 1 < height {
                    edge(p + width, x, y + 1);
                }
                sum
            })
            .collect()
    };
    let mut u: Vec<f64> = image.plane(0).data().iter().map(|&v| f64::from(v)).collect();
    let steps = 20_000;
    let dt = 6.0 / f64::from(steps);
    let axpy = |u: &[f64], k: &[f64], s: f64| u.iter().zip(k).map(|(a, b)| a + s * b).collect::<Vec<_>>();
    for _ in 0..steps {
        let k1 = flux(&u);
        let k2 = flux(&axpy(&u, &k1, dt / 2.0));
        let k3 = flux(&axpy(&u, &k2, dt / 2.0));
        let k4 = flux(&axpy(&u, &k3, dt));
        for i in 0..u.len() {
            u[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    for (&pixel, &value) in set.pixels().iter().zip(reference) {
        let error = (u[pixel as usize] - value).abs();
        assert!(error < 1e-10, "pixel {pixel}: reference {value}, RK4 {}", u[pixel as usize]);
    }
}

// ---------------------------------------------------------------------------------------
// Random small cases.

fn small_case() -> impl Strategy<Value = (usize, usize, Vec<f32>, Vec<f32>)> {
    (1usize..9, 1usize..9).prop_flat_map(|(width, height)| {
        let n = width * height;
        let conductance = proptest::collection::vec(
            prop_oneof![3 => Just(0.0_f32), 1 => Just(1.0_f32), 2 => 0.0_f32..=1.0],
            n,
        );
        let values = proptest::collection::vec(-10.0_f32..10.0, n);
        (Just(width), Just(height), conductance, values)
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn invariants_hold_on_random_small_cases((width, height, c, values) in small_case()) {
        let conductance = Plane::from_vec(width, height, c).unwrap();
        let image = Image::from_planes(vec![Plane::from_vec(width, height, values).unwrap()]).unwrap();
        let set = ActiveSet::new(&conductance).unwrap();
        // Active set = dense sweep, bit for bit.
        let mut dense = image.plane(0).clone();
        for _ in 0..20 {
            dense = dense_paper_step(&dense, &conductance, 0.3);
        }
        let paper = diffuse(&image, &conductance, &params(Scheme::Paper)).unwrap();
        prop_assert_eq!(paper.image.plane(0).data(), dense.data());
        for scheme in [Scheme::Stable, Scheme::Exact] {
            let out = diffuse(&image, &conductance, &params(scheme)).unwrap();
            // Inactive pixels unchanged, bit for bit.
            for i in 0..width * height {
                if set.pixels().binary_search(&(i as u32)).is_err() {
                    prop_assert_eq!(out.image.plane(0).data()[i].to_bits(), image.plane(0).data()[i].to_bits());
                }
            }
            // Maximum principle.
            let (lo, hi) = range(&image);
            let (out_lo, out_hi) = range(&out.image);
            let margin = 1e-5 * (hi - lo).max(1.0);
            prop_assert!(out_lo >= lo - margin && out_hi <= hi + margin,
                "{}: [{}, {}] outside [{}, {}]", scheme, out_lo, out_hi, lo, hi);
            // Mass per component.
            for pixels in components(&conductance, &set) {
                let before: f64 = pixels.iter().map(|&p| f64::from(image.plane(0).data()[p])).sum();
                let after: f64 = pixels.iter().map(|&p| f64::from(out.image.plane(0).data()[p])).sum();
                prop_assert!((after - before).abs() <= 1e-4 * pixels.len() as f64, "{}: {} → {}", scheme, before, after);
            }
            // Work counter.
            prop_assert_eq!(out.stats.work, set.len() as u64 * u64::from(out.stats.steps));
        }
        // Exact against the f64 reference, relative to the input range (20 max).
        let exact = diffuse(&image, &conductance, &params(Scheme::Exact)).unwrap();
        let error = error_against_reference(&image, &exact.image, &conductance, 6.0);
        prop_assert!(error <= 20.0 * 1e-6 + 2e-5, "exact error {}", error);
    }
}
