//! Image quality metrics: PSNR and SSIM.
//!
//! Both compare every channel and every pixel (no border crop for PSNR) and are computed in
//! `f64`. SSIM is the standard one of Wang, Bovik, Sheikh and Simoncelli ("Image quality
//! assessment: from error visibility to structural similarity", IEEE TIP 2004): an 11×11
//! Gaussian window of σ = 1.5, `K1 = 0.01`, `K2 = 0.03`, dynamic range `L = peak`, evaluated
//! where the whole window fits inside the image (the reference implementation's "valid"
//! region); per channel the mean of the SSIM map, then the mean over channels. Images
//! smaller than the window use a Gaussian truncated to the largest odd size that fits.

use rayon::prelude::*;

use crate::error::{CoreError, Result};
use crate::image::{Image, Plane};

/// Checks the shapes, the peak and that every sample is finite.
fn check_inputs(reference: &Image, test: &Image, peak: f32) -> Result<()> {
    reference.expect_same_shape("test image", test)?;
    if !(peak.is_finite() && peak > 0.0) {
        return Err(CoreError::InvalidParameter {
            name: "peak",
            value: peak.to_string(),
            reason: "must be a finite number above 0".into(),
        });
    }
    for (what, image) in [("reference image", reference), ("test image", test)] {
        if image.planes().iter().any(|plane| plane.data().iter().any(|v| !v.is_finite())) {
            return Err(CoreError::InvalidImage(format!("{what} has non-finite samples")));
        }
    }
    Ok(())
}

/// Peak signal-to-noise ratio in dB over all channels and pixels, for peak value `peak`.
/// Identical images give `f64::INFINITY`. Errors on shape mismatch, a peak that is not
/// positive and finite, or non-finite samples.
pub fn psnr(reference: &Image, test: &Image, peak: f32) -> Result<f64> {
    check_inputs(reference, test, peak)?;
    let mse = mean_squared_error(reference, test);
    Ok(if mse == 0.0 { f64::INFINITY } else { 10.0 * (f64::from(peak).powi(2) / mse).log10() })
}

/// Mean squared error over all channels and pixels (shapes must match).
fn mean_squared_error(reference: &Image, test: &Image) -> f64 {
    let samples = reference.planes().iter().map(|p| p.data().len()).sum::<usize>();
    let total: f64 = reference
        .planes()
        .iter()
        .zip(test.planes())
        .map(|(a, b)| {
            a.data()
                .par_iter()
                .zip(b.data().par_iter())
                .map(|(&x, &y)| (f64::from(x) - f64::from(y)).powi(2))
                .sum::<f64>()
        })
        .sum();
    total / samples as f64
}

/// Structural similarity (mean SSIM over the valid region, then over channels), in [−1, 1].
/// Errors like [`psnr`].
pub fn ssim(reference: &Image, test: &Image, peak: f32) -> Result<f64> {
    check_inputs(reference, test, peak)?;
    let channels = reference.channels();
    let total: f64 = reference.planes().iter().zip(test.planes()).map(|(a, b)| ssim_plane(a, b, peak)).sum();
    Ok(total / channels as f64)
}

/// Normalised Gaussian taps of σ = 1.5, at most 11 taps, at most `limit` (made odd).
fn gaussian_window(limit: usize) -> Vec<f64> {
    let size = 11.min(if limit % 2 == 1 { limit } else { limit.saturating_sub(1) }).max(1);
    let radius = (size / 2) as f64;
    let taps: Vec<f64> =
        (0..size).map(|i| (-((i as f64 - radius).powi(2)) / (2.0 * 1.5 * 1.5)).exp()).collect();
    let sum: f64 = taps.iter().sum();
    taps.into_iter().map(|t| t / sum).collect()
}

/// Mean SSIM of one channel.
fn ssim_plane(a: &Plane, b: &Plane, peak: f32) -> f64 {
    let (width, height) = a.size();
    let window = gaussian_window(width.min(height));
    let size = window.len();
    let (out_w, out_h) = (width + 1 - size, height + 1 - size);
    let c1 = (0.01 * f64::from(peak)).powi(2);
    let c2 = (0.03 * f64::from(peak)).powi(2);
    // Horizontal pass of the five moments, then vertical pass and the SSIM formula per row.
    let horizontal = |y: usize| -> [Vec<f64>; 5] {
        let (ra, rb) = (a.row(y), b.row(y));
        let mut moments = [(); 5].map(|_| vec![0.0; out_w]);
        for x in 0..out_w {
            let mut m = [0.0; 5];
            for (k, &w) in window.iter().enumerate() {
                let (p, q) = (f64::from(ra[x + k]), f64::from(rb[x + k]));
                m[0] += w * p;
                m[1] += w * q;
                m[2] += w * p * p;
                m[3] += w * q * q;
                m[4] += w * p * q;
            }
            for (moment, value) in moments.iter_mut().zip(m) {
                moment[x] = value;
            }
        }
        moments
    };
    let rows: Vec<[Vec<f64>; 5]> = (0..height).into_par_iter().map(horizontal).collect();
    let total: f64 = (0..out_h)
        .into_par_iter()
        .map(|y| {
            let mut sum = 0.0;
            for x in 0..out_w {
                let mut m = [0.0; 5];
                for (k, &w) in window.iter().enumerate() {
                    for (value, moment) in m.iter_mut().zip(&rows[y + k]) {
                        *value += w * moment[x];
                    }
                }
                let (mu_a, mu_b) = (m[0], m[1]);
                let var_a = m[2] - mu_a * mu_a;
                let var_b = m[3] - mu_b * mu_b;
                let covariance = m[4] - mu_a * mu_b;
                sum += ((2.0 * mu_a * mu_b + c1) * (2.0 * covariance + c2))
                    / ((mu_a * mu_a + mu_b * mu_b + c1) * (var_a + var_b + c2));
            }
            sum
        })
        .sum();
    total / (out_w * out_h) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn noise_image(width: usize, height: usize, seed: u32) -> Image {
        Image::from_fn(width, height, 3, |c, x, y| {
            let h = (x as u32).wrapping_mul(73_856_093)
                ^ (y as u32).wrapping_mul(19_349_663)
                ^ (c as u32 + seed).wrapping_mul(83_492_791);
            (h % 1000) as f32 / 1000.0
        })
    }

    #[test]
    fn psnr_of_a_known_error() {
        let a = Image::zeros(8, 4, 3);
        let b = Image::from_fn(8, 4, 3, |_, _, _| 0.1);
        // MSE = 0.01 → PSNR = 20 dB at peak 1.
        assert!((psnr(&a, &b, 1.0).unwrap() - 20.0).abs() < 1e-4);
        assert_eq!(psnr(&a, &a, 1.0).unwrap(), f64::INFINITY);
    }

    #[test]
    fn ssim_is_one_on_identical_and_lower_on_noisy_images() {
        let a = noise_image(32, 24, 0);
        assert!((ssim(&a, &a, 1.0).unwrap() - 1.0).abs() < 1e-9);
        let b = noise_image(32, 24, 7);
        let value = ssim(&a, &b, 1.0).unwrap();
        assert!(value < 0.2, "{value}");
        let tiny = noise_image(1, 1, 0);
        assert!((ssim(&tiny, &tiny, 1.0).unwrap() - 1.0).abs() < 1e-9);
    }

    #[test]
    fn metrics_reject_bad_inputs() {
        let a = Image::zeros(4, 4, 3);
        assert!(psnr(&a, &Image::zeros(4, 4, 1), 1.0).is_err());
        assert!(psnr(&a, &a, 0.0).unwrap_err().to_string().contains("`peak`"));
        let nan = Image::from_fn(4, 4, 3, |_, _, _| f32::NAN);
        assert!(ssim(&a, &nan, 1.0).unwrap_err().to_string().contains("non-finite"));
    }
}
