//! Planar `f32` images and single-channel maps.
//!
//! [`Plane`] is one channel (a disparity map, a backward map, a confidence map);
//! [`Image`] is a stack of planes of one size (RGB, RGBA, luminance…).
//! Pixels are stored row-major, `data[y * width + x]`.

use rayon::prelude::*;

use crate::error::{CoreError, Result};

/// Planes of at least this many samples are filled in parallel.
const PARALLEL_FILL_SAMPLES: usize = 1 << 18;

/// One channel of `width × height` `f32` samples, row-major. The default is a 0×0 plane.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Plane {
    width: usize,
    height: usize,
    data: Vec<f32>,
}

impl Plane {
    /// A plane filled with `value`.
    ///
    /// Large planes are filled by all threads: the allocator usually hands out recycled
    /// memory that must be written anyway, and one thread writing megabytes would hold up
    /// the parallel stages that follow.
    pub fn filled(width: usize, height: usize, value: f32) -> Self {
        let count = width * height;
        let data = if count >= PARALLEL_FILL_SAMPLES {
            rayon::iter::repeat_n(value, count).collect()
        } else {
            vec![value; count]
        };
        Self { width, height, data }
    }

    /// A plane of zeros.
    pub fn zeros(width: usize, height: usize) -> Self {
        Self::filled(width, height, 0.0)
    }

    /// Wraps a row-major buffer; its length must be `width * height`.
    pub fn from_vec(width: usize, height: usize, data: Vec<f32>) -> Result<Self> {
        if data.len() != width * height {
            return Err(CoreError::InvalidImage(format!(
                "buffer of {} samples for a {width}x{height} plane",
                data.len()
            )));
        }
        Ok(Self { width, height, data })
    }

    /// A plane whose sample at `(x, y)` is `f(x, y)`.
    pub fn from_fn(width: usize, height: usize, mut f: impl FnMut(usize, usize) -> f32) -> Self {
        let mut data = Vec::with_capacity(width * height);
        for y in 0..height {
            for x in 0..width {
                data.push(f(x, y));
            }
        }
        Self { width, height, data }
    }

    /// [`from_fn`](Self::from_fn) with the rows computed in parallel on the caller's rayon
    /// pool: the same samples, for a function that may run on any thread.
    pub fn par_from_fn(width: usize, height: usize, f: impl Fn(usize, usize) -> f32 + Sync) -> Self {
        let mut data = vec![0.0; width * height];
        if width > 0 {
            data.par_chunks_mut(width).enumerate().for_each(|(y, row)| {
                for (x, out) in row.iter_mut().enumerate() {
                    *out = f(x, y);
                }
            });
        }
        Self { width, height, data }
    }

    /// Makes this plane `width × height` for a stage that writes every sample, keeping its
    /// buffer (and so its samples, now meaningless) when the sample count is unchanged; a
    /// new buffer of zeros otherwise. This is how the `_into` stages reuse one frame's
    /// planes for the next without allocating, or touching fresh pages, again.
    pub fn reshape(&mut self, width: usize, height: usize) {
        if self.data.len() != width * height {
            *self = Self::zeros(width, height);
        }
        (self.width, self.height) = (width, height);
    }

    /// The plane in `slot`, [reshaped](Self::reshape) to `width × height` (a new one when
    /// the slot is empty).
    pub fn reshape_slot(slot: &mut Option<Plane>, width: usize, height: usize) -> &mut Plane {
        let plane = slot.get_or_insert_with(|| Plane::zeros(width, height));
        plane.reshape(width, height);
        plane
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// `(width, height)`.
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// All samples, row-major.
    pub fn data(&self) -> &[f32] {
        &self.data
    }

    /// All samples, row-major, mutable.
    pub fn data_mut(&mut self) -> &mut [f32] {
        &mut self.data
    }

    /// The buffer, row-major.
    pub fn into_vec(self) -> Vec<f32> {
        self.data
    }

    /// Row `y`.
    pub fn row(&self, y: usize) -> &[f32] {
        &self.data[y * self.width..(y + 1) * self.width]
    }

    /// Row `y`, mutable.
    pub fn row_mut(&mut self, y: usize) -> &mut [f32] {
        &mut self.data[y * self.width..(y + 1) * self.width]
    }

    /// Sample at `(x, y)`.
    pub fn get(&self, x: usize, y: usize) -> f32 {
        self.data[y * self.width + x]
    }

    /// Sets the sample at `(x, y)`.
    pub fn set(&mut self, x: usize, y: usize, value: f32) {
        self.data[y * self.width + x] = value;
    }

    /// Errors unless this plane is `width × height`; `what` names it in the message.
    pub fn expect_size(&self, what: &str, width: usize, height: usize) -> Result<()> {
        if self.size() == (width, height) {
            Ok(())
        } else {
            Err(CoreError::SizeMismatch {
                what: what.to_owned(),
                expected_width: width,
                expected_height: height,
                found_width: self.width,
                found_height: self.height,
            })
        }
    }
}

/// A new `T` (default, so empty) that `write` fills: how each stage's allocating function
/// calls its `_into` version, the one implementation.
pub(crate) fn written<T: Default>(write: impl FnOnce(&mut T) -> Result<()>) -> Result<T> {
    let mut value = T::default();
    write(&mut value)?;
    Ok(value)
}

/// Rows per parallel task of the stages that work in bands of rows: enough bands to keep
/// every thread busy to the end, few enough that per-band set-up (scratch rows, the halo
/// rows of 3×3 filters) stays small.
pub(crate) fn rows_per_band(height: usize) -> usize {
    let threads = rayon::current_num_threads().max(1);
    (height / (threads * 8)).clamp(1, 32)
}

/// A stack of [`Plane`]s of one size: the colour channels of a view.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    width: usize,
    height: usize,
    planes: Vec<Plane>,
}

impl Image {
    /// An image of `channels` planes filled with zeros.
    pub fn zeros(width: usize, height: usize, channels: usize) -> Self {
        // One zeroed allocation per plane (not clones of a first one): the pages are touched
        // only when written, by whichever thread writes them.
        Self { width, height, planes: (0..channels).map(|_| Plane::zeros(width, height)).collect() }
    }

    /// Makes this image `width × height` with `channels` planes for a stage that writes every
    /// sample, keeping the planes it has ([`Plane::reshape`]).
    pub fn reshape(&mut self, width: usize, height: usize, channels: usize) {
        self.planes.truncate(channels);
        for plane in &mut self.planes {
            plane.reshape(width, height);
        }
        while self.planes.len() < channels {
            self.planes.push(Plane::zeros(width, height));
        }
        (self.width, self.height) = (width, height);
    }

    /// Stacks planes; all must have one size and there must be at least one.
    pub fn from_planes(planes: Vec<Plane>) -> Result<Self> {
        let first = planes
            .first()
            .ok_or_else(|| CoreError::InvalidImage("an image needs at least one channel".into()))?;
        let (width, height) = first.size();
        for (index, plane) in planes.iter().enumerate() {
            plane.expect_size(&format!("channel {index}"), width, height)?;
        }
        Ok(Self { width, height, planes })
    }

    /// An image whose channel `c` at `(x, y)` is `f(c, x, y)`.
    pub fn from_fn(
        width: usize,
        height: usize,
        channels: usize,
        mut f: impl FnMut(usize, usize, usize) -> f32,
    ) -> Self {
        let planes = (0..channels).map(|c| Plane::from_fn(width, height, |x, y| f(c, x, y))).collect();
        Self { width, height, planes }
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// `(width, height)`.
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// Number of channels.
    pub fn channels(&self) -> usize {
        self.planes.len()
    }

    /// Channel `c`.
    pub fn plane(&self, c: usize) -> &Plane {
        &self.planes[c]
    }

    /// Channel `c`, mutable.
    pub fn plane_mut(&mut self, c: usize) -> &mut Plane {
        &mut self.planes[c]
    }

    /// All channels.
    pub fn planes(&self) -> &[Plane] {
        &self.planes
    }

    /// All channels, mutable.
    pub fn planes_mut(&mut self) -> &mut [Plane] {
        &mut self.planes
    }

    /// The channels.
    pub fn into_planes(self) -> Vec<Plane> {
        self.planes
    }

    /// Errors unless this image is `width × height`; `what` names it in the message.
    pub fn expect_size(&self, what: &str, width: usize, height: usize) -> Result<()> {
        if self.size() == (width, height) {
            Ok(())
        } else {
            Err(CoreError::SizeMismatch {
                what: what.to_owned(),
                expected_width: width,
                expected_height: height,
                found_width: self.width,
                found_height: self.height,
            })
        }
    }

    /// Errors unless `other` has this image's size and channel count.
    pub fn expect_same_shape(&self, what: &str, other: &Image) -> Result<()> {
        other.expect_size(what, self.width, self.height)?;
        if other.channels() != self.channels() {
            return Err(CoreError::ChannelMismatch {
                what: what.to_owned(),
                expected: self.channels(),
                found: other.channels(),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_planes_rejects_mixed_sizes() {
        let err = Image::from_planes(vec![Plane::zeros(4, 3), Plane::zeros(3, 4)]).unwrap_err();
        assert!(matches!(err, CoreError::SizeMismatch { found_width: 3, .. }), "{err}");
    }

    #[test]
    fn par_from_fn_gives_the_samples_of_from_fn() {
        let f = |x: usize, y: usize| (x * 31 + y * 7) as f32 * 0.25 - (y as f32).sqrt();
        let serial = Plane::from_fn(37, 23, f);
        let parallel = Plane::par_from_fn(37, 23, f);
        assert_eq!((parallel.size(), parallel.data()), (serial.size(), serial.data()));
        assert_eq!(Plane::par_from_fn(0, 5, f).size(), (0, 5), "an empty plane keeps its shape");
    }

    #[test]
    fn reshape_keeps_buffers_of_the_same_size_only() {
        let mut plane = Plane::filled(4, 3, 7.0);
        plane.reshape(3, 4);
        assert_eq!((plane.size(), plane.data()[0]), ((3, 4), 7.0), "same sample count: buffer kept");
        plane.reshape(5, 5);
        assert_eq!((plane.size(), plane.data()), ((5, 5), &[0.0; 25][..]), "new size: zeros");
        let mut image = Image::zeros(2, 2, 4);
        image.reshape(3, 1, 3);
        assert_eq!((image.size(), image.channels()), ((3, 1), 3));
        assert!(image.planes().iter().all(|plane| plane.size() == (3, 1)));
        image.reshape(3, 1, 5);
        assert_eq!(image.channels(), 5);
        assert!(image.planes().iter().all(|plane| plane.size() == (3, 1)));
    }

    #[test]
    fn plane_rows_are_row_major() {
        let plane = Plane::from_fn(3, 2, |x, y| (10 * y + x) as f32);
        assert_eq!(plane.row(1), &[10.0, 11.0, 12.0]);
        assert_eq!(plane.get(2, 0), 2.0);
    }
}
