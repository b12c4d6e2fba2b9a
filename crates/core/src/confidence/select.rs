//! Exact order statistics of large sets of floats without sorting them.
//!
//! A [`Histogram`] counts values by the top 16 bits of an order-preserving key of their bit
//! patterns (sign, exponent and 7 mantissa bits: bins under 1% wide), accumulated while the
//! values are produced. The value of a given rank lies in the bin where the cumulative count
//! crosses it; one scan collects that bin's members and `select_nth_unstable` finds the
//! value among them. The result is exactly `select_nth_unstable_by(f32::total_cmp)` over all
//! values.

use rayon::prelude::*;

/// Number of histogram bins.
const BINS: usize = 1 << 16;

/// A key whose unsigned order is `f32::total_cmp`'s order.
#[inline]
pub(super) fn key(value: f32) -> u32 {
    let bits = value.to_bits();
    if bits >> 31 == 1 { !bits } else { bits | 0x8000_0000 }
}

/// The value of a [`key`].
pub(super) fn from_key(key: u32) -> f32 {
    f32::from_bits(if key >> 31 == 1 { key & 0x7FFF_FFFF } else { !key })
}

/// The histogram bin of a value.
#[inline]
fn bin(value: f32) -> usize {
    (key(value) >> 16) as usize
}

/// Counts of values per bin of their [`key`]'s top 16 bits.
pub(super) struct Histogram {
    /// A fixed-size array, so indexing by a 16-bit bin needs no bounds check.
    bins: Box<[u32; BINS]>,
}

impl Histogram {
    /// An empty histogram.
    pub(super) fn new() -> Self {
        Self { bins: vec![0; BINS].into_boxed_slice().try_into().expect("BINS bins") }
    }

    /// Counts `values`.
    #[inline]
    pub(super) fn count(&mut self, values: impl Iterator<Item = f32>) {
        for value in values {
            self.bins[bin(value)] += 1;
        }
    }

    /// Adds another histogram's counts.
    pub(super) fn add(&mut self, other: &Self) {
        for (a, b) in self.bins.iter_mut().zip(other.bins.iter()) {
            *a += b;
        }
    }

    /// The number of values counted.
    pub(super) fn total(&self) -> usize {
        self.bins.iter().map(|&count| count as usize).sum()
    }

    /// The bin holding the value of ascending `rank`, and the number of values in lower bins.
    pub(super) fn locate(&self, rank: usize) -> (usize, usize) {
        let mut below = 0;
        for (index, &count) in self.bins.iter().enumerate() {
            let count = count as usize;
            if below + count > rank {
                return (index, below);
            }
            below += count;
        }
        unreachable!("rank {rank} beyond the {below} values counted")
    }
}

/// The value of ascending `rank` (0 = smallest, in `total_cmp` order) among the values of
/// `values` that pass `keep`, which `histogram` counted. `rank` must be below their number.
pub(super) fn nth_smallest(
    values: &[f32],
    keep: impl Fn(f32) -> bool + Sync,
    histogram: &Histogram,
    rank: usize,
) -> f32 {
    let (target, below) = histogram.locate(rank);
    let mut candidates: Vec<u32> = values
        .par_chunks(1 << 16)
        .flat_map_iter(|chunk| chunk.iter().copied().filter(|&v| bin(v) == target && keep(v)).map(key))
        .collect();
    let (_, &mut nth, _) = candidates.select_nth_unstable(rank - below);
    from_key(nth)
}

/// A robust standard deviation of non-negative deviations, `1.4826 × median` (the median
/// absolute deviation from zero, the value of rank `n / 2`; 0 for no values or a non-finite
/// median), as a range: exact once [`resolve`](Self::resolve)d, and before that the range
/// the histogram bin of the median allows — often enough to decide a comparison.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct NoiseLevel {
    /// The smallest value the noise level can have.
    pub(super) low: f32,
    /// The largest value the noise level can have.
    pub(super) high: f32,
    /// The median's histogram bin and its rank within the bin, until resolved.
    pending: Option<(usize, usize)>,
}

impl NoiseLevel {
    /// The range the histogram of the deviations allows.
    pub(super) fn new(histogram: &Histogram) -> Self {
        let count = histogram.total();
        if count == 0 {
            return Self::exact(0.0);
        }
        let (bin, below) = histogram.locate(count / 2);
        let (low, high) = (from_key((bin as u32) << 16), from_key(((bin as u32) << 16) | 0xFFFF));
        if !low.is_finite() {
            // Bins from +∞ up hold only non-finite values.
            return Self::exact(0.0);
        }
        Self {
            low: Self::of_median(low),
            high: Self::of_median(high),
            pending: Some((bin, count / 2 - below)),
        }
    }

    fn exact(value: f32) -> Self {
        Self { low: value, high: value, pending: None }
    }

    fn of_median(median: f32) -> f32 {
        if median.is_finite() { 1.4826 * median } else { 0.0 }
    }

    /// The histogram bin [`resolve`](Self::resolve) needs the members of (none when exact).
    pub(super) fn bin(&self) -> Option<usize> {
        self.pending.map(|(bin, _)| bin)
    }

    /// The exact level, given the keys of all values in [`bin`](Self::bin).
    pub(super) fn resolve(&mut self, keys: &mut [u32]) {
        if let Some((_, rank)) = self.pending.take() {
            let (_, &mut median, _) = keys.select_nth_unstable(rank);
            *self = Self::exact(Self::of_median(from_key(median)));
        }
    }
}

/// The number of values that stay non-zero when at most `fraction` of `len` may.
pub(super) fn quota(fraction: f32, len: usize) -> usize {
    ((f64::from(fraction) * len as f64).floor() as usize).min(len)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_order_like_total_cmp_and_round_trip() {
        let values =
            [f32::NEG_INFINITY, -2.5, -0.0, 0.0, 1e-40, 1.0, 3.5, f32::INFINITY, f32::NAN, -f32::NAN];
        for &a in &values {
            assert_eq!(from_key(key(a)).to_bits(), a.to_bits());
            for &b in &values {
                assert_eq!(key(a).cmp(&key(b)), a.total_cmp(&b), "{a} vs {b}");
            }
        }
    }

    #[test]
    fn nth_smallest_equals_a_full_selection() {
        let mut state = 0x2545_F491_u32;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state
        };
        // Many equal values, values spread over exponents, NaN and infinities.
        let mut values: Vec<f32> = (0..5000)
            .map(|i| match next() % 8 {
                0 => 0.0,
                1 => 1.0,
                2 => f32::from_bits(next() >> 1),
                3 if i % 97 == 0 => f32::NAN,
                4 if i % 89 == 0 => f32::INFINITY,
                _ => (next() % 1000) as f32 / 1000.0,
            })
            .collect();
        values.push(1.0);
        let keep = |v: f32| !v.is_nan();
        let mut histogram = Histogram::new();
        histogram.count(values.iter().copied().filter(|&v| keep(v)));
        let mut kept: Vec<f32> = values.iter().copied().filter(|&v| keep(v)).collect();
        assert_eq!(histogram.total(), kept.len());
        for rank in [0, 1, kept.len() / 2, kept.len() - 2, kept.len() - 1] {
            let (_, &mut expected, _) = kept.select_nth_unstable_by(rank, f32::total_cmp);
            assert_eq!(
                nth_smallest(&values, keep, &histogram, rank).to_bits(),
                expected.to_bits(),
                "rank {rank}"
            );
        }
    }

    #[test]
    fn noise_level_ranges_hold_the_exact_level() {
        assert_eq!(NoiseLevel::new(&Histogram::new()), NoiseLevel::exact(0.0));
        let infinite = [f32::INFINITY; 3];
        let mut histogram = Histogram::new();
        histogram.count(infinite.iter().copied());
        assert_eq!(NoiseLevel::new(&histogram), NoiseLevel::exact(0.0));
        let values = [1.0, 3.0, 2.0, 2.001, 0.5];
        let mut histogram = Histogram::new();
        histogram.count(values.iter().copied());
        let mut level = NoiseLevel::new(&histogram);
        assert!(
            level.low <= 1.4826 * 2.0 && 1.4826 * 2.0 <= level.high && level.low < level.high,
            "{level:?}"
        );
        let bin = level.bin().unwrap();
        let mut keys: Vec<u32> =
            values.iter().map(|&v| key(v)).filter(|&k| (k >> 16) as usize == bin).collect();
        level.resolve(&mut keys);
        assert_eq!(level, NoiseLevel::exact(1.4826 * 2.0));
        assert_eq!(level.bin(), None);
    }
}
