//! Image quality metrics: PSNR and SSIM.

use crate::error::Result;
use crate::image::Image;

/// Peak signal-to-noise ratio in dB over all channels and pixels, for peak value `peak`.
pub fn psnr(reference: &Image, test: &Image, peak: f32) -> Result<f64> {
    let _ = (reference, test, peak);
    Err(crate::CoreError::InvalidImage("psnr: not implemented yet".into()))
}
