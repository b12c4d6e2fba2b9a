//! The semi-global matcher as first written: census codes by direct clamped reads, each
//! aggregation path in its own pass over the row, the right view's winners read along the
//! diagonals of the cost rows. Kept as the slow, obviously correct reference the fast
//! implementation is tested against.

use rayon::prelude::*;

use super::{
    CENSUS_BITS, CENSUS_RADIUS, Checked, Cost, EDGE_STEP, Matcher, P1, P2, P2_AT_EDGE, PathRows,
    WARM_UP_ROWS, Winners, checked_with,
};
use crate::error::Result;
use crate::image::Image;
use crate::search_range::DisparityRange;

/// The first `checked_disparities`: its census and bands.
pub(crate) fn checked_disparities(
    left: &Image,
    right: &Image,
    range: DisparityRange,
    tolerance: f32,
    winners: Winners,
) -> Result<Checked> {
    let match_band = |views: &super::Views, first_row, out_left: &mut [f32], out_right: &mut [f32]| {
        Views(views).match_band(first_row, out_left, out_right)
    };
    checked_with(left, right, range, tolerance, winners, &Matcher { census, match_band })
}

/// 7×7 census codes (bit set: that neighbour is darker than the centre), replicated borders.
pub(super) fn census(grey: &[f32], width: usize, height: usize) -> Vec<u64> {
    let radius = CENSUS_RADIUS as isize;
    let mut codes = vec![0u64; width * height];
    codes.par_chunks_mut(width).enumerate().for_each(|(y, row)| {
        let clamp_row = |dy: isize| (y as isize + dy).clamp(0, height as isize - 1) as usize;
        for (x, code) in row.iter_mut().enumerate() {
            let centre = grey[y * width + x];
            let mut bits = 0u64;
            for dy in -radius..=radius {
                let neighbours = &grey[clamp_row(dy) * width..(clamp_row(dy) + 1) * width];
                for dx in -radius..=radius {
                    if dx == 0 && dy == 0 {
                        continue;
                    }
                    let nx = (x as isize + dx).clamp(0, width as isize - 1) as usize;
                    bits = (bits << 1) | u64::from(neighbours[nx] < centre);
                }
            }
            *code = bits;
        }
    });
    codes
}

/// The parent's band inputs, matched by the first methods.
struct Views<'a>(&'a super::Views<'a>);

impl Views<'_> {
    fn candidates(&self) -> usize {
        self.0.candidates()
    }

    fn valid_candidates(&self, x: usize) -> (usize, usize) {
        self.0.valid_candidates(x)
    }

    /// Census costs of row `y`: `costs[x * n + k]`, [`CENSUS_BITS`] outside the right image.
    fn row_costs(&self, y: usize, costs: &mut [Cost]) {
        let (width, n) = (self.0.width, self.candidates());
        let left = &self.0.census_left[y * width..(y + 1) * width];
        let right = &self.0.census_right[y * width..(y + 1) * width];
        for (x, column) in costs.chunks_exact_mut(n).enumerate() {
            let (lo, hi) = self.valid_candidates(x);
            column.fill(CENSUS_BITS);
            let code = left[x];
            for (k, cost) in column.iter_mut().enumerate().take(hi).skip(lo) {
                let x_right = (x as i64 - i64::from(self.0.range.min) - k as i64) as usize;
                *cost = (code ^ right[x_right]).count_ones() as Cost;
            }
        }
    }

    /// The large-jump penalty between pixels `a` and `b` (indices into the grey image).
    fn penalty(&self, a: usize, b: usize) -> Cost {
        if (self.0.grey[a] - self.0.grey[b]).abs() > EDGE_STEP { P2_AT_EDGE } else { P2 }
    }

    /// Matches rows `first_row ..` (as many as `out_left` holds) into raw disparities.
    fn match_band(&self, first_row: usize, out_left: &mut [f32], out_right: &mut [f32]) {
        let (width, n) = (self.0.width, self.candidates());
        let size = width * n;
        let rows = out_left.len() / width;
        let start = first_row.saturating_sub(WARM_UP_ROWS);
        let mut costs = vec![0; size];
        let mut horizontal = vec![0; size];
        let mut sums = vec![0; size];
        // Down, down-right (from the upper left), down-left (from the upper right).
        let mut paths = [PathRows::new(size, width), PathRows::new(size, width), PathRows::new(size, width)];
        for y in start..first_row + rows {
            self.row_costs(y, &mut costs);
            sums.fill(0);
            for (direction, path) in paths.iter_mut().enumerate() {
                let dx = [0isize, 1, -1][direction];
                for x in 0..width {
                    let column = &costs[x * n..(x + 1) * n];
                    let out = &mut path.current[x * n..(x + 1) * n];
                    let from = x as isize - dx;
                    let min = if y == start || from < 0 || from >= width as isize {
                        start_path(column, out)
                    } else {
                        let from = from as usize;
                        let p2 = self.penalty(y * width + x, (y - 1) * width + from);
                        let previous = &path.previous[from * n..(from + 1) * n];
                        step(previous, path.previous_min[from], column, out, p2)
                    };
                    path.current_min[x] = min;
                }
                add_into(&mut sums, &path.current);
                path.swap();
            }
            self.horizontal_paths(y, &costs, &mut horizontal, &mut sums);
            if y >= first_row {
                let row = y - first_row;
                let left_row = &mut out_left[row * width..(row + 1) * width];
                let right_row = &mut out_right[row * width..(row + 1) * width];
                self.winners(&sums, left_row, right_row);
            }
        }
    }

    /// Adds the left→right and right→left paths of row `y` to `sums`.
    fn horizontal_paths(&self, y: usize, costs: &[Cost], scratch: &mut [Cost], sums: &mut [Cost]) {
        let (width, n) = (self.0.width, self.candidates());
        for forward in [true, false] {
            let mut previous_min = 0;
            for i in 0..width {
                let x = if forward { i } else { width - 1 - i };
                let column = &costs[x * n..(x + 1) * n];
                let (done, rest) = scratch.split_at_mut(if forward { x * n } else { (x + 1) * n });
                previous_min = if i == 0 {
                    start_path(column, if forward { &mut rest[..n] } else { &mut done[x * n..] })
                } else if forward {
                    let p2 = self.penalty(y * width + x, y * width + x - 1);
                    step(&done[(x - 1) * n..], previous_min, column, &mut rest[..n], p2)
                } else {
                    let p2 = self.penalty(y * width + x, y * width + x + 1);
                    step(&rest[..n], previous_min, column, &mut done[x * n..], p2)
                };
            }
            add_into(sums, scratch);
        }
    }

    /// Winners of one row: left pixels over their in-image candidates, right pixels along the
    /// diagonals; NaN where there is no usable winner.
    fn winners(&self, sums: &[Cost], left_row: &mut [f32], right_row: &mut [f32]) {
        let (width, n, min) = (self.0.width, self.candidates(), self.0.range.min as f32);
        for (x, out) in left_row.iter_mut().enumerate() {
            let (lo, hi) = self.valid_candidates(x);
            let cost = |k: usize| sums[x * n + k];
            *out = best_candidate(lo, hi, n, self.0.winners, cost).map_or(f32::NAN, |k| min + k);
        }
        for (x_right, out) in right_row.iter_mut().enumerate() {
            // Right pixel x_r at disparity d = min + k is left pixel x_r + d, in the image
            // for k in [−x_r − min, width − 1 − x_r − min].
            let shift = -(x_right as i64) - i64::from(self.0.range.min);
            let lo = shift.max(0);
            let hi = (shift + width as i64).min(n as i64);
            if hi <= lo {
                continue;
            }
            let cost = |k: usize| sums[(k as i64 - shift) as usize * n + k];
            *out = best_candidate(lo as usize, hi as usize, n, self.0.winners, cost)
                .map_or(f32::NAN, |k| min + k);
        }
    }
}

/// The cheapest of candidates `lo..hi` (of `n`), with its sub-pixel offset; `None` when there
/// are none or the winner sits on the in-image edge of a wider range (the true match may lie
/// outside the other view).
fn best_candidate(
    lo: usize,
    hi: usize,
    n: usize,
    winners: Winners,
    cost: impl Fn(usize) -> Cost,
) -> Option<f32> {
    if hi <= lo {
        return None;
    }
    let best = (lo..hi).min_by_key(|&k| cost(k))?;
    let cut_by_border = (best == lo && lo > 0) || (best + 1 == hi && hi < n);
    if cut_by_border {
        return None;
    }
    if winners.uniqueness > 0.0 {
        let rival = (lo..hi).filter(|k| k.abs_diff(best) > 1).map(&cost).min();
        let threshold = f32::from(cost(best)) * (1.0 + winners.uniqueness);
        if rival.is_some_and(|rival| f32::from(rival) <= threshold) {
            return None;
        }
    }
    if !winners.subpixel || best == lo || best + 1 == hi {
        return Some(best as f32);
    }
    let (before, at, after) = (f32::from(cost(best - 1)), f32::from(cost(best)), f32::from(cost(best + 1)));
    let curvature = before + after - 2.0 * at;
    let offset = if curvature > 0.0 { ((before - after) / (2.0 * curvature)).clamp(-0.5, 0.5) } else { 0.0 };
    Some(best as f32 + offset)
}

/// The first pixel of a path: its own costs. Returns their minimum.
fn start_path(costs: &[Cost], out: &mut [Cost]) -> Cost {
    out[..costs.len()].copy_from_slice(costs);
    costs.iter().copied().min().unwrap_or(0)
}

/// One step of a path: `out[d] = costs[d] + min(previous[d], previous[d ± 1] + P1,
/// previous_min + p2) − previous_min`. Returns the minimum of `out`. The interior runs on
/// three shifted slices so that it compiles to SIMD minima.
fn step(previous: &[Cost], previous_min: Cost, costs: &[Cost], out: &mut [Cost], p2: Cost) -> Cost {
    let n = costs.len();
    let (previous, out) = (&previous[..n], &mut out[..n]);
    let jump = previous_min + p2;
    let at = |d: usize, below: Cost, above: Cost| {
        costs[d] + previous[d].min(below).min(above).min(jump) - previous_min
    };
    if n == 1 {
        out[0] = at(0, Cost::MAX, Cost::MAX);
        return out[0];
    }
    out[0] = at(0, Cost::MAX, previous[1] + P1);
    out[n - 1] = at(n - 1, previous[n - 2] + P1, Cost::MAX);
    let mut new_min = out[0].min(out[n - 1]);
    let interior = out[1..n - 1]
        .iter_mut()
        .zip(&costs[1..n - 1])
        .zip(&previous[..n - 2])
        .zip(&previous[1..n - 1])
        .zip(&previous[2..]);
    for ((((out, &cost), &below), &here), &above) in interior {
        let value = cost + here.min(below + P1).min(above + P1).min(jump) - previous_min;
        *out = value;
        new_min = new_min.min(value);
    }
    new_min
}

/// `sums += path`, element-wise.
fn add_into(sums: &mut [Cost], path: &[Cost]) {
    for (sum, &value) in sums.iter_mut().zip(path) {
        *sum += value;
    }
}
