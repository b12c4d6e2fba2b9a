//! A procedural rectified stereo scene with exact ground truth at any alpha.
//!
//! [`SyntheticScene`] is the embedded default data of the toolkit and the ground truth of many
//! tests: a slanted, textured background plane and a few fronto-parallel textured shapes at
//! different depths, among them a repetitive stripe pattern and a low-texture patch (the two
//! classic failure sources of block matching that the paper names).
//!
//! # Geometry
//! Cameras are rectified and the scene is described in left-view pixel coordinates. A surface
//! point at left position `(x_l, y)` with disparity `d` appears in the view at position
//! `alpha` (0 = left camera, 1 = right camera) at `x = x_l − alpha·d`, on the same row.
//! Fronto-parallel shapes have a constant `d`; the background plane has
//! `d = a + b·x_l + c·y`, which is exactly the disparity of a 3-D plane. Bigger disparity is
//! closer.
//!
//! Every view is rendered by casting one ray per sample: the sample at `(x, y)` of view
//! `alpha` sees the front-most surface (largest disparity) whose projection covers it. Colours
//! are the mean of 2×2 samples per pixel (anti-aliasing); disparity maps are taken at pixel
//! centres, so they are exact and consistent with occlusions: `d_l` is the disparity of the
//! surface each left pixel sees, `d_r` that of the surface each right pixel sees. The
//! background covers every ray, so no map ever holds NaN. Pixel `x` covers `[x − ½, x + ½]`.
//!
//! The layout and disparities scale with the width (the largest disparity is 7% of it:
//! 67.2 px at 960×540, 134.4 px at 1920×1080), and textures are band-limited for the render
//! size (noise octaves finer than 1.5 px are left out), so every size shows the same scene.
//! Rendering is deterministic for a given seed.
//!
//! ```
//! use interaxial_core::scene::SyntheticScene;
//! let scene = SyntheticScene::new(192, 108).unwrap();
//! let (left, right) = (scene.left(), scene.right());
//! let middle = scene.view(0.5).unwrap();
//! let d_l = scene.disparity_left();
//! assert_eq!(left.size(), (192, 108));
//! assert_eq!(right.channels(), 3);
//! assert_eq!(middle.size(), d_l.size());
//! assert!(d_l.data().iter().all(|d| d.is_finite() && *d <= scene.disparity_max()));
//! ```

use rayon::prelude::*;

use crate::error::Result;
use crate::image::{Image, Plane};
use crate::param::ParamRange;

pub mod sequence;

/// A procedural stereo scene with exact ground truth (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticScene {
    width: usize,
    height: usize,
    seed: u64,
    background: Background,
    shapes: Vec<Shape>,
}

/// Width of the scene when none is given.
pub const DEFAULT_WIDTH: usize = 960;
/// Height of the scene when none is given.
pub const DEFAULT_HEIGHT: usize = 540;
/// Seed of [`SyntheticScene::new`].
pub const DEFAULT_SEED: u64 = 0x1A7E_2A41;

/// The slanted background plane: `d = a + b·u + c·v` in its own coordinates `(u, v)`
/// (left-view pixels of the still scene), placed by `placement`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Background {
    a: f64,
    b: f64,
    c: f64,
    texture: Texture,
    placement: Placement,
}

/// A fronto-parallel shape: an outline and a disparity in its own coordinates, a texture,
/// placed by `placement`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Shape {
    outline: Outline,
    disparity: f64,
    texture: Texture,
    placement: Placement,
}

/// Where a surface's own coordinates `(u, v)` land in the left view: `x_l = scale·u + x`,
/// `y = scale·v + y`, and its disparities are multiplied by `scale` (a surface that comes
/// closer grows and its disparity with it). The still scene places every surface at the
/// identity; a [`sequence`] moves them from frame to frame.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Placement {
    scale: f64,
    x: f64,
    y: f64,
}

impl Placement {
    const IDENTITY: Self = Self { scale: 1.0, x: 0.0, y: 0.0 };

    /// The surface's own coordinates of left-view position `(x_l, y)`.
    fn to_surface(self, x_left: f64, y: f64) -> (f64, f64) {
        ((x_left - self.x) / self.scale, (y - self.y) / self.scale)
    }

    /// The left-view position of the surface's own coordinates `(u, v)`.
    fn to_left(self, u: f64, v: f64) -> (f64, f64) {
        (self.scale * u + self.x, self.scale * v + self.y)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Outline {
    Rectangle { x0: f64, x1: f64, y0: f64, y1: f64 },
    Ellipse { cx: f64, cy: f64, rx: f64, ry: f64 },
}

impl Outline {
    fn contains(&self, x: f64, y: f64) -> bool {
        match *self {
            Outline::Rectangle { x0, x1, y0, y1 } => x >= x0 && x < x1 && y >= y0 && y < y1,
            Outline::Ellipse { cx, cy, rx, ry } => {
                let (u, v) = ((x - cx) / rx, (y - cy) / ry);
                u * u + v * v < 1.0
            }
        }
    }
}

/// How a surface is coloured, as a function of its left-view coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Texture {
    /// Multi-octave value noise around a base colour: `contrast` scales the luminance noise.
    Noise { base: [f32; 3], contrast: f32, salt: u32 },
    /// Vertical sinusoidal stripes between two colours, `period` in reference pixels.
    Stripes { dark: [f32; 3], light: [f32; 3], period: f64 },
}

/// Which surface a ray hits: the index (0 = background, shapes from 1), its disparity, the
/// left-view column of the point and its coordinates `(u, v)` on the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Hit {
    surface: usize,
    disparity: f64,
    x_left: f64,
    u: f64,
    v: f64,
}

/// Textures are defined on a 960-pixel-wide reference frame and scaled to the render size.
const REFERENCE_WIDTH: f64 = 960.0;
/// Noise octaves whose lattice cell is smaller than this (render pixels) are band-limited away.
const FINEST_CELL_PX: f64 = 1.5;
/// Colour samples per pixel along each axis.
const SUPERSAMPLING: usize = 2;

impl SyntheticScene {
    /// Valid widths: at most 4096, so that the largest scene and the four stages after it
    /// (about 75 bytes a pixel in all) fit in about 1.2 GiB.
    pub const WIDTH: ParamRange = ParamRange::new("width", 1.0, 4096.0);
    /// Valid heights, at most 4096 (see [`Self::WIDTH`]).
    pub const HEIGHT: ParamRange = ParamRange::new("height", 1.0, 4096.0);
    /// Valid view positions: interpolation between the cameras and some extrapolation.
    pub const ALPHA: ParamRange = ParamRange::new("alpha", -2.0, 3.0);

    /// The scene at `width × height` with the default seed.
    pub fn new(width: usize, height: usize) -> Result<Self> {
        Self::with_seed(width, height, DEFAULT_SEED)
    }

    /// The scene at `width × height`; `seed` changes the textures, not the layout.
    pub fn with_seed(width: usize, height: usize, seed: u64) -> Result<Self> {
        Self::WIDTH.check(width as f64)?;
        Self::HEIGHT.check(height as f64)?;
        let (w, h) = (width as f64, height as f64);
        let salt =
            |k: u32| (seed as u32) ^ ((seed >> 32) as u32).rotate_left(7) ^ k.wrapping_mul(0x9E37_79B9);
        let background = Background {
            a: 0.010 * w,
            b: 0.022,
            c: 0.004 * w / h,
            texture: Texture::Noise { base: [0.42, 0.50, 0.36], contrast: 0.9, salt: salt(1) },
            placement: Placement::IDENTITY,
        };
        let noise = |base, k| Texture::Noise { base, contrast: 0.8, salt: salt(k) };
        let rect = |x0: f64, x1: f64, y0: f64, y1: f64| Outline::Rectangle {
            x0: x0 * w,
            x1: x1 * w,
            y0: y0 * h,
            y1: y1 * h,
        };
        let shapes = vec![
            // Repetitive stripes: a matching ambiguity every period (11.5 px at 960 wide).
            Shape {
                outline: rect(0.40, 0.52, 0.66, 0.88),
                disparity: 0.044 * w,
                texture: Texture::Stripes {
                    dark: [0.20, 0.16, 0.30],
                    light: [0.85, 0.80, 0.62],
                    period: 11.5,
                },
                placement: Placement::IDENTITY,
            },
            // Low texture: a flat colour with noise well below the quantisation of 8-bit video.
            Shape {
                outline: rect(0.76, 0.88, 0.66, 0.86),
                disparity: 0.048 * w,
                texture: Texture::Noise { base: [0.70, 0.62, 0.50], contrast: 0.004, salt: salt(2) },
                placement: Placement::IDENTITY,
            },
            Shape {
                outline: rect(0.08, 0.30, 0.14, 0.54),
                disparity: 0.052 * w,
                texture: noise([0.62, 0.34, 0.26], 3),
                placement: Placement::IDENTITY,
            },
            Shape {
                outline: Outline::Ellipse { cx: 0.27 * w, cy: 0.64 * h, rx: 0.08 * w, ry: 0.13 * h },
                disparity: 0.060 * w,
                texture: noise([0.30, 0.44, 0.66], 4),
                placement: Placement::IDENTITY,
            },
            Shape {
                outline: Outline::Ellipse { cx: 0.62 * w, cy: 0.36 * h, rx: 0.18 * h, ry: 0.18 * h },
                disparity: 0.070 * w,
                texture: noise([0.76, 0.66, 0.30], 5),
                placement: Placement::IDENTITY,
            },
        ];
        Ok(Self { width, height, seed, background, shapes })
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

    /// The texture seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The left view (RGB, values in [0, 1]).
    pub fn left(&self) -> Image {
        self.render_view(0.0)
    }

    /// The right view (RGB, values in [0, 1]).
    pub fn right(&self) -> Image {
        self.render_view(1.0)
    }

    /// The view at position `alpha` (0 = left camera, 1 = right camera): the exact ground
    /// truth for a view synthesized at that alpha.
    pub fn view(&self, alpha: f32) -> Result<Image> {
        Self::ALPHA.check_f32(alpha)?;
        Ok(self.render_view(f64::from(alpha)))
    }

    /// Exact `d_l`: for each left pixel, the disparity of the surface it sees.
    pub fn disparity_left(&self) -> Plane {
        self.render_disparity(0.0)
    }

    /// Exact `d_r`: for each right pixel, the disparity of the surface it sees.
    pub fn disparity_right(&self) -> Plane {
        self.render_disparity(1.0)
    }

    /// For each pixel of the view at `alpha`, the disparity of the surface it sees.
    pub fn disparity(&self, alpha: f32) -> Result<Plane> {
        Self::ALPHA.check_f32(alpha)?;
        Ok(self.render_disparity(f64::from(alpha)))
    }

    /// The largest disparity of the still scene (in either view): a safe `max_disparity` for
    /// matching is its ceiling. (A [`sequence`] frame's may differ by its dolly's scale.)
    pub fn disparity_max(&self) -> f32 {
        let background_max = self.background.a
            + self.background.b.max(0.0) * self.width as f64
            + self.background.c.max(0.0) * self.height as f64;
        self.shapes.iter().map(|s| s.disparity).fold(background_max, f64::max) as f32
    }

    /// Left pixels that the right camera does not see (hidden behind a closer surface or
    /// outside the right frame): 1.0 there, 0.0 elsewhere.
    pub fn occlusion_left(&self) -> Plane {
        self.render_occlusion(0.0, 1.0)
    }

    /// Right pixels that the left camera does not see: 1.0 there, 0.0 elsewhere.
    pub fn occlusion_right(&self) -> Plane {
        self.render_occlusion(1.0, 0.0)
    }

    /// The front-most surface on the ray through `(x, y)` of the view at `alpha`.
    ///
    /// On the background, `d = s·(a + b·u + c·v)` with `u = (x_l − o_x)/s`, so
    /// `d = s·(a + c·v) − b·o_x + b·x_l` and `x_l = x + α·d` solves in closed form.
    fn cast(&self, alpha: f64, x: f64, y: f64) -> Hit {
        let bg = &self.background;
        let place = &bg.placement;
        let v = (y - place.y) / place.scale;
        let constant = place.scale * (bg.a + bg.c * v) - bg.b * place.x;
        let x_left = (x + alpha * constant) / (1.0 - alpha * bg.b);
        let (u, _) = place.to_surface(x_left, y);
        let disparity = place.scale * (bg.a + bg.b * u + bg.c * v);
        let mut hit = Hit { surface: 0, disparity, x_left, u, v };
        for (index, shape) in self.shapes.iter().enumerate() {
            let disparity = shape.placement.scale * shape.disparity;
            let x_left = x + alpha * disparity;
            let (u, v) = shape.placement.to_surface(x_left, y);
            if disparity > hit.disparity && shape.outline.contains(u, v) {
                hit = Hit { surface: index + 1, disparity, x_left, u, v };
            }
        }
        hit
    }

    /// Where the point `(u, v)` of `surface` appears in the view at `alpha`: `(x, y)` and its
    /// disparity.
    fn project(&self, surface: usize, u: f64, v: f64, alpha: f64) -> (f64, f64, f64) {
        let (placement, disparity) = match surface {
            0 => {
                let bg = &self.background;
                (&bg.placement, bg.a + bg.b * u + bg.c * v)
            }
            _ => {
                let shape = &self.shapes[surface - 1];
                (&shape.placement, shape.disparity)
            }
        };
        let (x_left, y) = placement.to_left(u, v);
        let disparity = placement.scale * disparity;
        (x_left - alpha * disparity, y, disparity)
    }

    fn texture(&self, surface: usize) -> &Texture {
        if surface == 0 { &self.background.texture } else { &self.shapes[surface - 1].texture }
    }

    fn render_view(&self, alpha: f64) -> Image {
        let (width, height) = self.size();
        let pixels_per_reference = width as f64 / REFERENCE_WIDTH;
        let mut rgb = vec![[0.0f32; 3]; width * height];
        rgb.par_chunks_mut(width).enumerate().for_each(|(y, row)| {
            for (x, out) in row.iter_mut().enumerate() {
                let mut sum = [0.0f32; 3];
                for sy in 0..SUPERSAMPLING {
                    for sx in 0..SUPERSAMPLING {
                        let xs = x as f64 + (sx as f64 + 0.5) / SUPERSAMPLING as f64 - 0.5;
                        let ys = y as f64 + (sy as f64 + 0.5) / SUPERSAMPLING as f64 - 0.5;
                        let hit = self.cast(alpha, xs, ys);
                        let colour = shade(
                            self.texture(hit.surface),
                            hit.u / pixels_per_reference,
                            hit.v / pixels_per_reference,
                            pixels_per_reference,
                        );
                        for c in 0..3 {
                            sum[c] += colour[c];
                        }
                    }
                }
                let n = (SUPERSAMPLING * SUPERSAMPLING) as f32;
                *out = sum.map(|s| s / n);
            }
        });
        let planes = (0..3).map(|c| Plane::from_fn(width, height, |x, y| rgb[y * width + x][c])).collect();
        Image::from_planes(planes).expect("three planes of one size")
    }

    fn render_disparity(&self, alpha: f64) -> Plane {
        let (width, height) = self.size();
        let mut data = vec![0.0f32; width * height];
        data.par_chunks_mut(width).enumerate().for_each(|(y, row)| {
            for (x, out) in row.iter_mut().enumerate() {
                *out = self.cast(alpha, x as f64, y as f64).disparity as f32;
            }
        });
        Plane::from_vec(width, height, data).expect("buffer of width × height")
    }

    /// 1.0 where the surface seen from `alpha` is not the one seen at the same scene point
    /// from `other_alpha` (or falls outside that view's frame).
    fn render_occlusion(&self, alpha: f64, other_alpha: f64) -> Plane {
        let (width, height) = self.size();
        let mut data = vec![0.0f32; width * height];
        data.par_chunks_mut(width).enumerate().for_each(|(y, row)| {
            for (x, out) in row.iter_mut().enumerate() {
                let hit = self.cast(alpha, x as f64, y as f64);
                let x_other = hit.x_left - other_alpha * hit.disparity;
                let inside = x_other >= -0.5 && x_other < width as f64 - 0.5;
                let seen = inside && self.cast(other_alpha, x_other, y as f64).surface == hit.surface;
                *out = if seen { 0.0 } else { 1.0 };
            }
        });
        Plane::from_vec(width, height, data).expect("buffer of width × height")
    }
}

/// The colour of `texture` at reference coordinates `(u, v)`, band-limited for a render scale
/// of `pixels_per_reference`.
fn shade(texture: &Texture, u: f64, v: f64, pixels_per_reference: f64) -> [f32; 3] {
    match *texture {
        Texture::Noise { base, contrast, salt } => {
            let luminance = fractal_noise(u, v, salt, pixels_per_reference, 64.0);
            let mut colour = [0.0f32; 3];
            for (c, out) in colour.iter_mut().enumerate() {
                let chroma = value_noise(u / 24.0, v / 24.0, salt ^ (0x51_7C_C1 + c as u32));
                let value = base[c] * (1.0 + contrast * luminance) + 0.08 * contrast.min(1.0) * chroma;
                *out = value.clamp(0.0, 1.0);
            }
            colour
        }
        Texture::Stripes { dark, light, period } => {
            let t = (0.5 + 0.5 * (std::f64::consts::TAU * u / period).sin()) as f32;
            std::array::from_fn(|c| dark[c] + (light[c] - dark[c]) * t)
        }
    }
}

/// Sum of value-noise octaves from `coarsest` reference pixels down to the finest cell that is
/// still at least [`FINEST_CELL_PX`] render pixels; roughly in [−1, 1].
fn fractal_noise(u: f64, v: f64, salt: u32, pixels_per_reference: f64, coarsest: f64) -> f32 {
    let mut cell = coarsest;
    let mut amplitude = 0.5f32;
    let mut sum = 0.0f32;
    let mut octave = 0u32;
    while cell * pixels_per_reference >= FINEST_CELL_PX && cell >= 1.0 {
        sum +=
            amplitude * value_noise(u / cell, v / cell, salt.wrapping_add(octave.wrapping_mul(0x2545_F491)));
        cell /= 2.0;
        amplitude *= 0.9;
        octave += 1;
    }
    sum / 1.6
}

/// Smoothly interpolated lattice noise in [−1, 1] with unit cells.
fn value_noise(u: f64, v: f64, salt: u32) -> f32 {
    let (iu, iv) = (floor(u), floor(v));
    let (fu, fv) = ((u - iu) as f32, (v - iv) as f32);
    let (i, j) = (iu as i64 as u32, iv as i64 as u32);
    let corner = |di: u32, dj: u32| lattice(i.wrapping_add(di), j.wrapping_add(dj), salt);
    let smooth = |t: f32| t * t * (3.0 - 2.0 * t);
    let (su, sv) = (smooth(fu), smooth(fv));
    let top = corner(0, 0) + (corner(1, 0) - corner(0, 0)) * su;
    let bottom = corner(0, 1) + (corner(1, 1) - corner(0, 1)) * su;
    top + (bottom - top) * sv
}

/// `x.floor()` without the library call that baseline x86-64 makes of it (texture
/// coordinates are far inside the `i64` range).
fn floor(x: f64) -> f64 {
    let truncated = x as i64 as f64;
    if truncated > x { truncated - 1.0 } else { truncated }
}

/// A pseudo-random value in [−1, 1] for lattice point `(i, j)`.
fn lattice(i: u32, j: u32, salt: u32) -> f32 {
    let mut h = i.wrapping_mul(0x8DA6_B343) ^ j.wrapping_mul(0xD816_3841) ^ salt.wrapping_mul(0xCB1A_B31F);
    h ^= h >> 16;
    h = h.wrapping_mul(0x7FEB_352D);
    h ^= h >> 15;
    h = h.wrapping_mul(0x846C_A68B);
    h ^= h >> 16;
    (h >> 8) as f32 / (1u32 << 23) as f32 - 1.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_matches_the_standard_library() {
        for x in [-3.5, -3.0, -0.25, -0.0, 0.0, 0.75, 2.0, 1e9 + 0.5, -1e9 - 0.5] {
            assert_eq!(floor(x), f64::floor(x), "{x}");
        }
    }

    #[test]
    fn rejects_zero_size_and_bad_alpha() {
        let err = SyntheticScene::new(0, 10).unwrap_err().to_string();
        assert!(err.contains("width"), "{err}");
        let scene = SyntheticScene::new(64, 36).unwrap();
        let err = scene.view(f32::NAN).unwrap_err().to_string();
        assert!(err.contains("alpha"), "{err}");
    }

    #[test]
    fn rendering_is_deterministic_and_seeded() {
        let a = SyntheticScene::new(96, 54).unwrap();
        let b = SyntheticScene::new(96, 54).unwrap();
        let c = SyntheticScene::with_seed(96, 54, 7).unwrap();
        assert_eq!(a.left(), b.left());
        assert_ne!(a.left(), c.left());
        assert_eq!(a.disparity_left(), c.disparity_left());
    }

    #[test]
    fn alpha_zero_and_one_are_the_cameras() {
        let scene = SyntheticScene::new(96, 54).unwrap();
        assert_eq!(scene.view(0.0).unwrap(), scene.left());
        assert_eq!(scene.view(1.0).unwrap(), scene.right());
        assert_eq!(scene.disparity(1.0).unwrap(), scene.disparity_right());
    }

    #[test]
    fn disparities_are_finite_and_bounded() {
        let scene = SyntheticScene::new(320, 180).unwrap();
        let max = scene.disparity_max();
        assert!((max - 0.07 * 320.0).abs() < 1e-3, "{max}");
        for map in [scene.disparity_left(), scene.disparity_right(), scene.disparity(0.5).unwrap()] {
            assert!(map.data().iter().all(|d| d.is_finite() && *d > 0.0 && *d <= max));
        }
    }

    #[test]
    fn left_and_right_maps_agree_where_both_see_the_point() {
        let scene = SyntheticScene::new(320, 180).unwrap();
        let (d_l, d_r, occluded) = (scene.disparity_left(), scene.disparity_right(), scene.occlusion_left());
        let (mut visible, mut agree) = (0, 0);
        for y in 0..180 {
            for x in 0..320 {
                if occluded.get(x, y) != 0.0 {
                    continue;
                }
                visible += 1;
                let d = d_l.get(x, y);
                let x_r = (x as f32 - d).round().clamp(0.0, 319.0) as usize;
                // Rounding to the nearest right pixel moves at most half a pixel along the
                // background plane, whose disparity slope is 0.022.
                if (d_r.get(x_r, y) - d).abs() <= 0.5 * 0.022 + 1e-3 {
                    agree += 1;
                }
            }
        }
        assert!(visible > 320 * 180 * 8 / 10, "{visible}");
        // Only pixels next to a depth edge may round onto the other surface.
        assert!(agree as f64 > 0.98 * visible as f64, "{agree} of {visible}");
    }

    #[test]
    fn shapes_occlude_the_background() {
        let scene = SyntheticScene::new(320, 180).unwrap();
        let occluded = scene.occlusion_left();
        let fraction = occluded.data().iter().filter(|v| **v != 0.0).count() as f64 / (320.0 * 180.0);
        // Left border band (~0.01–0.036 of the width) plus the strips left of each shape.
        assert!(fraction > 0.02 && fraction < 0.15, "{fraction}");
        // The left edge sees nothing the right camera sees; the right edge sees everything.
        assert_eq!(occluded.get(0, 90), 1.0);
        assert_eq!(occluded.get(319, 5), 0.0);
    }
}
