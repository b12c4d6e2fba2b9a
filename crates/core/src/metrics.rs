//! Image quality metrics: PSNR and SSIM of a frame, flicker and warping error of a shot.
//!
//! Both compare every channel and every pixel (no border crop for PSNR) and are computed in
//! `f64`. SSIM is the standard one of Wang, Bovik, Sheikh and Simoncelli ("Image quality
//! assessment: from error visibility to structural similarity", IEEE TIP 2004): an 11×11
//! Gaussian window of σ = 1.5, `K1 = 0.01`, `K2 = 0.03`, dynamic range `L = peak`, evaluated
//! where the whole window fits inside the image (the reference implementation's "valid"
//! region); per channel the mean of the SSIM map, then the mean over channels. Images
//! smaller than the window use a Gaussian truncated to the largest odd size that fits.
//!
//! Over time, a [`TemporalMeter`] compares each frame with the previous one moved along the
//! motion ([`Motion`]): the RMS over channels and over the pixels visible in both frames of
//! `i_t(p) − i_{t−1}(p − m_t(p))`, the previous frame sampled bilinearly. Fed the errors
//! `e_t = result − ground truth` ([`error_image`]) with the ground-truth motion of the new
//! view, that is the **flicker** of a result: an error that stays put on the moving content
//! does not flicker, one that comes and goes does. Fed the results themselves with a given
//! motion, it is the **warping error** of Lai et al. ("Learning Blind Video Temporal
//! Consistency", ECCV 2018) where no ground truth exists (their `E_warp` is the mean square;
//! this is its root, in image units like the flicker).

use rayon::prelude::*;

use crate::error::{CoreError, Result};
use crate::image::{Image, Plane};
use crate::motion::Motion;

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

/// `result − truth`, channel by channel (the error whose change over time is flicker).
pub fn error_image(result: &Image, truth: &Image) -> Result<Image> {
    check_inputs(truth, result, 1.0)?;
    let planes = result
        .planes()
        .iter()
        .zip(truth.planes())
        .map(|(r, t)| {
            let data = r.data().iter().zip(t.data()).map(|(r, t)| r - t).collect();
            Plane::from_vec(r.width(), r.height(), data)
        })
        .collect::<Result<Vec<_>>>()?;
    Image::from_planes(planes)
}

/// The change of a sequence of images along motion, frame by frame and over the shot (see the
/// [module docs](self)). It keeps only the previous image.
#[derive(Debug, Clone, Default)]
pub struct TemporalMeter {
    previous: Option<Image>,
    sum_squares: f64,
    samples: usize,
}

impl TemporalMeter {
    /// A meter that has seen no frame.
    pub fn new() -> Self {
        Self::default()
    }

    /// Takes the next frame's image and its backward motion from the previous frame (`None`
    /// where the shot starts or is cut: nothing to compare with). Returns the frame's RMS
    /// change, `None` when there was no previous frame, no motion or no pixel visible in
    /// both. Errors on a size or channel mismatch with the previous frame or the motion, or
    /// non-finite samples.
    pub fn push(&mut self, image: Image, motion: Option<&Motion>) -> Result<Option<f64>> {
        check_inputs(&image, &image, 1.0)?;
        let change = match (&self.previous, motion) {
            (Some(previous), Some(motion)) => {
                previous.expect_same_shape("frame after it", &image)?;
                let (sum, count) = squared_change(previous, &image, motion)?;
                self.sum_squares += sum;
                self.samples += count;
                (count > 0).then(|| (sum / count as f64).sqrt())
            }
            _ => None,
        };
        self.previous = Some(image);
        Ok(change)
    }

    /// The RMS change over every compared sample of the shot so far (`None` before two frames
    /// were compared).
    pub fn shot(&self) -> Option<f64> {
        (self.samples > 0).then(|| (self.sum_squares / self.samples as f64).sqrt())
    }
}

/// Sum of squares of `current(p) − previous(p − m(p))` over channels and the pixels where
/// the motion is visible and lands inside the previous frame, and how many samples that was.
fn squared_change(previous: &Image, current: &Image, motion: &Motion) -> Result<(f64, usize)> {
    let (mut sum, mut count) = (0.0, 0);
    for (before, now) in previous.planes().iter().zip(current.planes()) {
        let warped = motion.warp_previous(before)?;
        for (&w, &c) in warped.data().iter().zip(now.data()) {
            if w.is_finite() {
                sum += (f64::from(c) - f64::from(w)).powi(2);
                count += 1;
            }
        }
    }
    Ok((sum, count))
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

    #[test]
    fn an_error_that_moves_with_the_content_does_not_flicker() {
        // The content moves one pixel right a frame; the error is a stripe on it.
        let frame = |t: usize| Image::from_fn(16, 8, 1, |_, x, _| if x == 5 + t { 0.5 } else { 0.0 });
        let right =
            Motion::new(Plane::filled(16, 8, 1.0), Plane::zeros(16, 8), Plane::filled(16, 8, 1.0)).unwrap();
        let mut meter = TemporalMeter::new();
        assert_eq!(meter.push(frame(0), Some(&right)).unwrap(), None);
        assert_eq!(meter.push(frame(1), Some(&right)).unwrap(), Some(0.0));
        // Without the motion the stripe seems to jump: it flickers.
        let still = Motion::still(16, 8);
        let change = meter.push(frame(2), Some(&still)).unwrap().unwrap();
        // Two pixels of 0.5 in each of 8 rows, out of 16 × 8 samples.
        assert!((change - (2.0 * 0.25 / 16.0f64).sqrt()).abs() < 1e-9, "{change}");
        let shot = meter.shot().unwrap();
        assert!((shot - (2.0 * 8.0 * 0.25 / (2.0 * 128.0 - 8.0f64)).sqrt()).abs() < 1e-9, "{shot}");
        assert_eq!(meter.push(frame(3), None).unwrap(), None);
    }

    #[test]
    fn temporal_meters_reject_bad_frames() {
        let mut meter = TemporalMeter::new();
        meter.push(Image::zeros(4, 4, 3), None).unwrap();
        let still = Motion::still(4, 4);
        assert!(meter.push(Image::zeros(4, 4, 1), Some(&still)).is_err());
        let nan = Image::from_fn(4, 4, 3, |_, _, _| f32::NAN);
        assert!(meter.push(nan, Some(&still)).is_err());
        let truth = Image::from_fn(4, 4, 3, |_, _, _| 0.25);
        let error = error_image(&Image::zeros(4, 4, 3), &truth).unwrap();
        assert!(error.planes().iter().all(|p| p.data().iter().all(|&e| e == -0.25)));
    }
}
