//! The sRGB transfer function (IEC 61966-2-1) and the perceptual encoding the matcher works on.
//!
//! [`srgb_encode`] and [`srgb_decode`] are the exact piecewise curves (linear segment below
//! 0.0031308 linear / 0.04045 encoded, the 2.4 power above), computed in `f64`, extended to
//! every real number the way extended sRGB does: **mirrored** for negative values
//! (`f(−x) = −f(x)`) and the **power segment continued** above 1, so both are odd, strictly
//! increasing and exact inverses of each other, and scene-linear values above 1 (or below 0)
//! survive a round trip. NaN stays NaN.
//!
//! The stages of the method work on scene-linear values (blending, sampling and diffusion are
//! linear operations, and the detection's terms are relative to their own maxima and noise
//! levels, so they do not depend on exposure). The block matcher and its refinement compare
//! absolute colour differences, quantised to 8 bits: on linear values a dark plate falls into a
//! few codes and shadows are matched coarsely. [`perceptual_pair`] gives them what they work
//! best on: both views divided by their common peak (exposure-invariant) and sRGB-encoded.

use rayon::prelude::*;

use crate::image::Image;

/// Linear values at or below this are on the curve's linear segment.
const LINEAR_KNEE: f64 = 0.003_130_8;
/// Encoded values at or below this are on the curve's linear segment.
const ENCODED_KNEE: f64 = 0.040_45;
/// The slope of the linear segment.
const SLOPE: f64 = 12.92;
/// The offset of the power segment.
const OFFSET: f64 = 0.055;
/// The exponent of the power segment.
const GAMMA: f64 = 2.4;

/// Linear → sRGB-encoded (`x` ≥ 0: IEC 61966-2-1; mirrored below 0, power curve above 1).
pub fn srgb_encode(linear: f32) -> f32 {
    let magnitude = f64::from(linear).abs();
    let encoded = if magnitude <= LINEAR_KNEE {
        magnitude * SLOPE
    } else {
        (1.0 + OFFSET) * magnitude.powf(1.0 / GAMMA) - OFFSET
    };
    (encoded as f32).copysign(linear)
}

/// sRGB-encoded → linear: the inverse of [`srgb_encode`].
pub fn srgb_decode(encoded: f32) -> f32 {
    let magnitude = f64::from(encoded).abs();
    let linear = if magnitude <= ENCODED_KNEE {
        magnitude / SLOPE
    } else {
        ((magnitude + OFFSET) / (1.0 + OFFSET)).powf(GAMMA)
    };
    (linear as f32).copysign(encoded)
}

/// `image` with `curve` applied to every sample of every channel.
pub fn map_samples(image: &Image, curve: impl Fn(f32) -> f32) -> Image {
    let mut out = image.clone();
    for plane in out.planes_mut() {
        plane.data_mut().iter_mut().for_each(|v| *v = curve(*v));
    }
    out
}

/// The largest finite colour sample of both images (the first three channels, those the
/// matcher compares: not alpha), or 1 when there is none above 0.
fn common_peak(left: &Image, right: &Image) -> f32 {
    let peak = [left, right]
        .iter()
        .flat_map(|image| image.planes().iter().take(3))
        .map(|plane| {
            let finite = plane.data().par_iter().copied().filter(|v| v.is_finite());
            finite.reduce(|| 0.0f32, f32::max)
        })
        .fold(0.0f32, f32::max);
    if peak > 0.0 { peak } else { 1.0 }
}

/// Both linear views divided by their common colour peak (alpha aside) and sRGB-encoded: what
/// the matcher and its refinement compare. Views whose peak is 1 (an 8/16-bit file decoded
/// from sRGB) get their code values back, to within `f32` rounding (less than 1e-6, well
/// inside the matcher's 8-bit quantisation).
pub fn perceptual_pair(left: &Image, right: &Image) -> (Image, Image) {
    let peak = common_peak(left, right);
    let encode = |v: f32| srgb_encode(v / peak);
    rayon::join(|| par_map_samples(left, encode), || par_map_samples(right, encode))
}

/// [`map_samples`], the samples shared out among threads (the same values).
fn par_map_samples(image: &Image, curve: impl Fn(f32) -> f32 + Sync) -> Image {
    let mut out = image.clone();
    for plane in out.planes_mut() {
        plane.data_mut().par_iter_mut().for_each(|v| *v = curve(*v));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::Plane;

    #[test]
    fn the_curve_meets_the_standard_at_its_landmarks() {
        assert_eq!(srgb_encode(0.0), 0.0);
        assert!((srgb_encode(1.0) - 1.0).abs() < 1e-7);
        assert!((srgb_decode(0.5) - 0.214_041).abs() < 1e-6, "{}", srgb_decode(0.5));
        assert!((srgb_encode(0.001) - 0.012_92).abs() < 1e-7, "linear segment");
        assert!((srgb_decode(0.04045) - 0.04045 / 12.92).abs() < 1e-9, "the knee is continuous");
    }

    #[test]
    fn it_is_odd_increasing_and_invertible_beyond_zero_and_one() {
        let samples = [-8.0f32, -1.5, -0.2, -0.002, 0.0, 0.002, 0.2, 0.99, 1.0, 1.5, 8.0, 100.0];
        for pair in samples.windows(2) {
            assert!(srgb_encode(pair[0]) < srgb_encode(pair[1]), "{pair:?}");
        }
        for v in samples {
            assert_eq!(srgb_encode(-v), -srgb_encode(v));
            let back = srgb_decode(srgb_encode(v));
            assert!((back - v).abs() <= 1e-6 * v.abs().max(1e-3), "{v} -> {back}");
        }
        assert!(srgb_encode(8.0) > 2.0, "the power curve continues above 1");
        assert!(srgb_encode(f32::NAN).is_nan());
    }

    #[test]
    fn perceptual_pair_is_exposure_invariant_and_gives_codes_back() {
        let codes = Image::from_fn(6, 2, 3, |c, x, y| ((c * 40 + x * 30 + y * 7) % 255) as f32 / 255.0);
        let mut codes = codes;
        codes.plane_mut(0).set(0, 0, 1.0);
        let linear = map_samples(&codes, srgb_decode);
        let (left, right) = perceptual_pair(&linear, &linear);
        let largest_difference = |a: &Image, b: &Image| {
            a.planes()
                .iter()
                .zip(b.planes())
                .flat_map(|(p, q)| p.data().iter().zip(q.data()).map(|(u, v)| (u - v).abs()))
                .fold(0.0f32, f32::max)
        };
        assert!(largest_difference(&left, &codes) < 1e-6);
        assert_eq!(left, right);
        for exposure in [0.05f32, 8.0] {
            let exposed = map_samples(&linear, |v| v * exposure);
            let (scaled, _) = perceptual_pair(&exposed, &exposed);
            assert!(largest_difference(&scaled, &codes) < 1e-5, "exposure {exposure}");
        }
        // An alpha of 1 beside a dark plate is not colour: it does not set the peak.
        let mut planes = map_samples(&linear, |v| v * 0.05).into_planes();
        planes.push(Plane::filled(6, 2, 1.0));
        let with_alpha = Image::from_planes(planes).unwrap();
        let (seen, _) = perceptual_pair(&with_alpha, &with_alpha);
        let colour = Image::from_planes(seen.into_planes()[..3].to_vec()).unwrap();
        assert!(largest_difference(&colour, &codes) < 1e-5);
    }
}
