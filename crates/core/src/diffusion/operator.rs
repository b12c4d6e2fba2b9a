//! The diffusion operator restricted to its active pixels: a compact list of the pixels with
//! `c > 0` at themselves or a 4-neighbour, each with its four edge weights and the compact
//! indices of its neighbours. Borders and zero-weight edges point back at the pixel itself,
//! so they contribute `0·(u − u) = 0` and never read a pixel outside the set.

use std::array;
use std::ops::{Add, AddAssign, Mul, Sub};

use rayon::prelude::*;

use crate::error::{CoreError, Result};
use crate::image::{Image, Plane};

/// Pixels per parallel task: below this a sweep runs on one thread.
const CHUNK: usize = 8192;

/// Sample type of the kernels: `f32` for the schemes, `f64` for the reference.
pub(crate) trait Real:
    Copy + Send + Sync + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + AddAssign
{
    const ZERO: Self;
    fn from_f32(value: f32) -> Self;
    fn from_f64(value: f64) -> Self;
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    fn from_f32(value: f32) -> Self {
        value
    }
    fn from_f64(value: f64) -> Self {
        value as f32
    }
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    fn from_f32(value: f32) -> Self {
        f64::from(value)
    }
    fn from_f64(value: f64) -> Self {
        value
    }
}

/// One active pixel: edge weights (left, right, up, down; 0 = no edge) and the compact
/// indices of the pixels above and below (the pixel itself where there is no edge). The
/// horizontal neighbours of a pixel with a non-zero edge are the previous and next entries.
#[derive(Debug, Clone, Copy)]
struct Node {
    weights: [f32; 4],
    vertical: [u32; 2],
}

/// The active pixels of a conductance map and the graph Laplacian `L` on them.
#[derive(Debug, Clone)]
pub struct ActiveSet {
    width: usize,
    height: usize,
    /// Row-major pixel index of each active pixel, increasing.
    pixels: Vec<u32>,
    /// `row_starts[y]..row_starts[y + 1]` are the active pixels of row `y`.
    row_starts: Vec<usize>,
    nodes: Vec<Node>,
    max_degree: f32,
}

impl ActiveSet {
    /// Finds the active pixels of `conductance`, which must be finite and in [0, 1].
    pub fn new(conductance: &Plane) -> Result<Self> {
        check_size(conductance)?;
        let nonzero = nonzero_in_rows(conductance)?;
        Ok(Self::from_nonzero_rows(conductance, &nonzero))
    }

    /// [`new`](Self::new) when the non-zero samples of `conductance` are known: `nonzero`
    /// lists their row-major indices, increasing, and every listed value is in (0, 1], every
    /// other one is 0 (as [`confidence`](crate::confidence) writes its map). Skips the scan
    /// of the whole map; the set is the one `new` finds.
    pub(crate) fn from_nonzero(conductance: &Plane, nonzero: &[u32]) -> Result<Self> {
        check_size(conductance)?;
        let (width, height) = conductance.size();
        debug_assert!(nonzero.windows(2).all(|pair| pair[0] < pair[1]), "increasing indices");
        let mut rows = vec![Vec::new(); height];
        for &index in nonzero {
            let index = index as usize;
            let (x, y) = (index % width, index / width);
            let value = conductance.data()[index];
            if !(0.0..=1.0).contains(&value) {
                return Err(out_of_range(conductance, x, y, value));
            }
            if value > 0.0 {
                rows[y].push(x as u32);
            }
        }
        Ok(Self::from_nonzero_rows(conductance, &rows))
    }

    /// The set given, per row, the x of the non-zero conductances.
    fn from_nonzero_rows(conductance: &Plane, nonzero: &[Vec<u32>]) -> Self {
        let (width, height) = conductance.size();
        let row_lists: Vec<Vec<u32>> =
            (0..height).into_par_iter().map(|y| active_in_row(nonzero, width, y)).collect();
        let mut row_starts = Vec::with_capacity(height + 1);
        let mut total = 0;
        row_starts.push(0);
        for list in &row_lists {
            total += list.len();
            row_starts.push(total);
        }
        let nodes_by_row: Vec<Vec<Node>> =
            (0..height).into_par_iter().map(|y| row_nodes(conductance, &row_lists, &row_starts, y)).collect();
        let nodes: Vec<Node> = nodes_by_row.into_iter().flatten().collect();
        let pixels: Vec<u32> = row_lists
            .iter()
            .enumerate()
            .flat_map(|(y, list)| list.iter().map(move |&x| (y * width) as u32 + x))
            .collect();
        let max_degree = nodes
            .par_iter()
            .with_min_len(CHUNK)
            .map(|node| node.weights.iter().sum::<f32>())
            .reduce(|| 0.0, f32::max);
        Self { width, height, pixels, row_starts, nodes, max_degree }
    }

    /// Number of active pixels.
    pub fn len(&self) -> usize {
        self.pixels.len()
    }

    /// Whether no pixel is active (all-zero conductance): diffusion does nothing.
    pub fn is_empty(&self) -> bool {
        self.pixels.is_empty()
    }

    /// `(width, height)` of the conductance map.
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// Row-major pixel index of each active pixel, increasing.
    pub fn pixels(&self) -> &[u32] {
        &self.pixels
    }

    /// `max d(p)`, the largest sum of edge weights at a pixel (0 when nothing is active).
    pub fn max_degree(&self) -> f32 {
        self.max_degree
    }

    /// `steps` explicit steps `u ← u + Δt·Σₙ w·(u(n) − u)` on every channel of `image`.
    pub(crate) fn explicit(&self, image: &mut Image, time_step: f32, steps: u32) {
        self.for_channel_groups(image, |set, planes| match planes.len() {
            1 => set.explicit_group::<1>(planes, time_step, steps),
            _ => set.explicit_group::<4>(planes, time_step, steps),
        });
    }

    /// `Σ a_k·T_k(X)·u` with `X = L/h − I`, `h = max d(p)`, on every channel of `image`.
    pub(crate) fn chebyshev(&self, image: &mut Image, coefficients: &[f64]) {
        self.for_channel_groups(image, |set, planes| match planes.len() {
            1 => set.chebyshev_group::<1>(planes, coefficients),
            _ => set.chebyshev_group::<4>(planes, coefficients),
        });
    }

    /// [`Self::chebyshev`] in `f64`, returning each channel's values at the active pixels.
    pub(crate) fn chebyshev_f64(&self, image: &Image, coefficients: &[f64]) -> Vec<Vec<f64>> {
        image
            .planes()
            .iter()
            .map(|plane| {
                let values = self.gather::<f64, 1>(std::slice::from_ref(plane));
                let result = self.chebyshev_values(values, coefficients);
                result.into_iter().map(|[value]| value).collect()
            })
            .collect()
    }

    /// Calls `run` on groups of up to four channels: they are processed together as the
    /// lanes of one `[f32; 4]` (unused lanes are zero), which vectorises every pixel update.
    fn for_channel_groups(&self, image: &mut Image, run: impl Fn(&Self, &mut [Plane])) {
        for group in image.planes_mut().chunks_mut(4) {
            run(self, group);
        }
    }

    fn explicit_group<const C: usize>(&self, planes: &mut [Plane], time_step: f32, steps: u32) {
        let mut current = self.gather::<f32, C>(planes);
        let mut next = current.clone();
        for _ in 0..steps {
            self.explicit_step(time_step, &current, &mut next);
            std::mem::swap(&mut current, &mut next);
        }
        self.scatter(planes, &current);
    }

    fn chebyshev_group<const C: usize>(&self, planes: &mut [Plane], coefficients: &[f64]) {
        let values = self.gather::<f32, C>(planes);
        let result = self.chebyshev_values(values, coefficients);
        self.scatter(planes, &result);
    }

    /// The three-term recurrence `T_{k+1} = 2·X·T_k − T_{k−1}`, accumulating `a_k·T_k·u`.
    fn chebyshev_values<S: Real, const C: usize>(
        &self,
        values: Vec<[S; C]>,
        coefficients: &[f64],
    ) -> Vec<[S; C]> {
        let scale = |a: f64, v: &[S; C]| -> [S; C] { array::from_fn(|c| S::from_f64(a) * v[c]) };
        let mut sum: Vec<[S; C]> = values.iter().map(|v| scale(coefficients[0], v)).collect();
        if coefficients.len() < 2 || self.max_degree <= 0.0 {
            return sum;
        }
        let inverse_h = S::from_f64(1.0 / f64::from(self.max_degree));
        let mut previous = values;
        let mut current = previous.clone();
        let mut next = previous.clone();
        self.chebyshev_step(inverse_h, None, &previous, &mut current, &mut sum, coefficients[1]);
        for &a in &coefficients[2..] {
            self.chebyshev_step(inverse_h, Some(&previous), &current, &mut next, &mut sum, a);
            std::mem::swap(&mut previous, &mut current);
            std::mem::swap(&mut current, &mut next);
        }
        sum
    }

    /// `next = 2·X·current − previous` (or `X·current` for the first term); `sum += a·next`.
    fn chebyshev_step<S: Real, const C: usize>(
        &self,
        inverse_h: S,
        previous: Option<&[[S; C]]>,
        current: &[[S; C]],
        next: &mut [[S; C]],
        sum: &mut [[S; C]],
        a: f64,
    ) {
        let a = S::from_f64(a);
        let two = S::from_f32(2.0);
        next.par_chunks_mut(CHUNK).zip(sum.par_chunks_mut(CHUNK)).enumerate().for_each(
            |(chunk, (next, sum))| {
                let start = chunk * CHUNK;
                for (offset, (next, sum)) in next.iter_mut().zip(sum.iter_mut()).enumerate() {
                    let k = start + offset;
                    let flux = self.flux(k, current);
                    let u = current[k];
                    for c in 0..C {
                        // X·u = L·u / h − u, and L·u = −flux.
                        let x_u = S::ZERO - flux[c] * inverse_h - u[c];
                        next[c] = match previous {
                            Some(previous) => two * x_u - previous[k][c],
                            None => x_u,
                        };
                        sum[c] += a * next[c];
                    }
                }
            },
        );
    }

    /// One explicit step from `current` into `next`.
    fn explicit_step<const C: usize>(&self, time_step: f32, current: &[[f32; C]], next: &mut [[f32; C]]) {
        next.par_chunks_mut(CHUNK).enumerate().for_each(|(chunk, next)| {
            let start = chunk * CHUNK;
            for (offset, next) in next.iter_mut().enumerate() {
                let k = start + offset;
                let flux = self.flux(k, current);
                let u = current[k];
                *next = array::from_fn(|c| u[c] + time_step * flux[c]);
            }
        });
    }

    /// `Σₙ w(k, n)·(u(n) − u(k))` over left, right, up, down, in that order.
    #[inline(always)]
    fn flux<S: Real, const C: usize>(&self, k: usize, values: &[[S; C]]) -> [S; C] {
        let node = &self.nodes[k];
        let u = values[k];
        let mut flux = [S::ZERO; C];
        let neighbours = [
            k - usize::from(node.weights[0] > 0.0),
            k + usize::from(node.weights[1] > 0.0),
            node.vertical[0] as usize,
            node.vertical[1] as usize,
        ];
        for (neighbour, &weight) in neighbours.into_iter().zip(&node.weights) {
            let n = values[neighbour];
            let weight = S::from_f32(weight);
            for c in 0..C {
                flux[c] += weight * (n[c] - u[c]);
            }
        }
        flux
    }

    fn gather<S: Real, const C: usize>(&self, planes: &[Plane]) -> Vec<[S; C]> {
        self.pixels
            .par_iter()
            .with_min_len(CHUNK)
            .map(|&pixel| {
                array::from_fn(|c| planes.get(c).map_or(S::ZERO, |p| S::from_f32(p.data()[pixel as usize])))
            })
            .collect()
    }

    fn scatter<const C: usize>(&self, planes: &mut [Plane], values: &[[f32; C]]) {
        let width = self.width;
        for (c, plane) in planes.iter_mut().enumerate() {
            plane.data_mut().par_chunks_mut(width.max(1)).enumerate().for_each(|(y, row)| {
                let offset = y * width;
                for k in self.row_starts[y]..self.row_starts[y + 1] {
                    row[self.pixels[k] as usize - offset] = values[k][c];
                }
            });
        }
    }
}

/// Errors when `conductance` has more pixels than the compact indices can number.
fn check_size(conductance: &Plane) -> Result<()> {
    let (width, height) = conductance.size();
    if u32::try_from(width.saturating_mul(height)).is_err() {
        return Err(CoreError::InvalidImage(format!(
            "{width}x{height} conductance map: too many pixels for diffusion"
        )));
    }
    Ok(())
}

/// The error for a conductance `value` at `(x, y)` outside [0, 1] or NaN.
fn out_of_range(conductance: &Plane, x: usize, y: usize, value: f32) -> CoreError {
    let (width, height) = conductance.size();
    CoreError::InvalidImage(format!(
        "conductance at ({x}, {y}) of the {width}x{height} map is {value}: \
         it must be a finite number in [0, 1]"
    ))
}

/// Per row, the x of the non-zero conductances; errors on a value outside [0, 1] or NaN.
fn nonzero_in_rows(conductance: &Plane) -> Result<Vec<Vec<u32>>> {
    let height = conductance.height();
    (0..height)
        .into_par_iter()
        .map(|y| {
            let row = conductance.row(y);
            let mut nonzero = Vec::new();
            // Artifact maps are mostly zero: skip all-zero runs sixteen samples at a time.
            for (chunk_index, chunk) in row.chunks(16).enumerate() {
                if chunk.iter().fold(0u32, |bits, value| bits | value.to_bits()) == 0 {
                    continue;
                }
                for (offset, &value) in chunk.iter().enumerate() {
                    let x = chunk_index * 16 + offset;
                    if !(0.0..=1.0).contains(&value) {
                        return Err(out_of_range(conductance, x, y, value));
                    }
                    if value > 0.0 {
                        nonzero.push(x as u32);
                    }
                }
            }
            Ok(nonzero)
        })
        .collect()
}

/// The x of the active pixels of row `y`: `c > 0` at the pixel or a 4-neighbour.
fn active_in_row(nonzero: &[Vec<u32>], width: usize, y: usize) -> Vec<u32> {
    let here = &nonzero[y];
    let mut widened = Vec::with_capacity(here.len() + 2);
    for &x in here {
        for candidate in [x.wrapping_sub(1), x, x + 1] {
            let inside = (candidate as usize) < width;
            if inside && widened.last().is_none_or(|&last| last < candidate) {
                widened.push(candidate);
            }
        }
    }
    let empty = Vec::new();
    let above = if y > 0 { &nonzero[y - 1] } else { &empty };
    let below = nonzero.get(y + 1).unwrap_or(&empty);
    merge(&merge(&widened, above), below)
}

/// The sorted union of two sorted lists without repeats.
fn merge(a: &[u32], b: &[u32]) -> Vec<u32> {
    if b.is_empty() {
        return a.to_vec();
    }
    let mut merged = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() || j < b.len() {
        let next = match (a.get(i), b.get(j)) {
            (Some(&x), Some(&y)) => x.min(y),
            (Some(&x), None) => x,
            (None, Some(&y)) => y,
            (None, None) => unreachable!(),
        };
        merged.push(next);
        while a.get(i) == Some(&next) {
            i += 1;
        }
        while b.get(j) == Some(&next) {
            j += 1;
        }
    }
    merged
}

/// The nodes of row `y`: weights `(c(p) + c(n)) / 2` and compact neighbour indices.
fn row_nodes(conductance: &Plane, rows: &[Vec<u32>], row_starts: &[usize], y: usize) -> Vec<Node> {
    let height = conductance.height();
    let row = conductance.row(y);
    let start = row_starts[y];
    // Cursors into the rows above and below, advanced as x increases.
    let mut cursor_above = 0;
    let mut cursor_below = 0;
    rows[y]
        .iter()
        .enumerate()
        .map(|(i, &x)| {
            let x = x as usize;
            let k = (start + i) as u32;
            let c = row[x];
            let mut node = Node { weights: [0.0; 4], vertical: [k; 2] };
            let mut link = |edge: usize, neighbour_c: f32, index: &dyn Fn() -> u32| {
                let weight = 0.5 * (c + neighbour_c);
                if weight > 0.0 {
                    if edge >= 2 {
                        node.vertical[edge - 2] = index();
                    }
                    node.weights[edge] = weight;
                }
            };
            if x > 0 {
                link(0, row[x - 1], &|| k - 1);
            }
            if x + 1 < row.len() {
                link(1, row[x + 1], &|| k + 1);
            }
            if y > 0 {
                let list = &rows[y - 1];
                while cursor_above < list.len() && (list[cursor_above] as usize) < x {
                    cursor_above += 1;
                }
                let index = (row_starts[y - 1] + cursor_above) as u32;
                link(2, conductance.get(x, y - 1), &|| index);
            }
            if y + 1 < height {
                let list = &rows[y + 1];
                while cursor_below < list.len() && (list[cursor_below] as usize) < x {
                    cursor_below += 1;
                }
                let index = (row_starts[y + 1] + cursor_below) as u32;
                link(3, conductance.get(x, y + 1), &|| index);
            }
            node
        })
        .collect()
}
