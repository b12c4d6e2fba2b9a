//! Time: input clips served at frames other than the one being rendered (temporal clip
//! access), from a [`FrameSource`]; [`FrameCache`], a bounded source of frames already seen;
//! and [`Keyframes`], animated values interpolated linearly between keys.
//!
//! A render asks its source for each (clip, frame) it is missing once, and keeps what it got
//! until the render ends (the plugin may hold the images), at most
//! [`MAX_FRAMES_PER_RENDER`] frames per clip.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};

use interaxial_core::Image;

use crate::effect::lock;

/// The most other frames one render may read from one clip.
pub const MAX_FRAMES_PER_RENDER: usize = 32;

/// Where a render finds its input clips at other frames.
pub trait FrameSource: Send + Sync + std::fmt::Debug {
    /// The views (one or two) of input clip `clip` at frame `frame`, or why there are none.
    fn views(&self, clip: &str, frame: i64) -> Result<Arc<[Image]>, String>;

    /// The frames clip `clip` can offer, `(first, last)`, if known.
    fn range(&self, clip: &str) -> Option<(i64, i64)>;
}

/// `(clip, frame, views)`.
type CachedFrame = (String, i64, Arc<[Image]>);

/// The frames of each clip seen last, at most `capacity` (clip, frame) entries; the oldest
/// insertion goes first.
#[derive(Debug)]
pub struct FrameCache {
    capacity: usize,
    entries: Mutex<VecDeque<CachedFrame>>,
}

impl FrameCache {
    /// An empty cache keeping at most `capacity` (clip, frame) entries.
    pub fn new(capacity: usize) -> Self {
        Self { capacity: capacity.max(1), entries: Mutex::new(VecDeque::new()) }
    }

    /// Keeps `views` as clip `clip` at `frame` (replacing what was kept for it).
    pub fn insert(&self, clip: &str, frame: i64, views: Arc<[Image]>) {
        let mut entries = lock(&self.entries);
        entries.retain(|(known, at, _)| !(known == clip && *at == frame));
        while entries.len() >= self.capacity {
            entries.pop_front();
        }
        entries.push_back((clip.to_owned(), frame, views));
    }

    /// The frames kept for `clip`, in ascending order.
    pub fn frames(&self, clip: &str) -> Vec<i64> {
        let mut frames: Vec<i64> =
            lock(&self.entries).iter().filter(|(known, ..)| known == clip).map(|(_, at, _)| *at).collect();
        frames.sort_unstable();
        frames
    }
}

impl FrameSource for FrameCache {
    fn views(&self, clip: &str, frame: i64) -> Result<Arc<[Image]>, String> {
        let entries = lock(&self.entries);
        let found = entries.iter().find(|(known, at, _)| known == clip && *at == frame);
        found.map(|(_, _, views)| Arc::clone(views)).ok_or_else(|| {
            drop(entries);
            let kept = self.frames(clip);
            let kept = if kept.is_empty() {
                "none".to_owned()
            } else {
                kept.iter().map(i64::to_string).collect::<Vec<_>>().join(", ")
            };
            format!("frame {frame} of clip {clip} is not available (frames kept: {kept})")
        })
    }

    fn range(&self, clip: &str) -> Option<(i64, i64)> {
        let frames = self.frames(clip);
        Some((*frames.first()?, *frames.last()?))
    }
}

/// How values between two keys are found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// A straight line between neighbouring keys (the default).
    #[default]
    Linear,
    /// The earlier key's value until the next key.
    Constant,
}

/// An animated value: keys `(time, components)` in ascending time; constant before the first
/// key and after the last.
#[derive(Debug, Clone, PartialEq)]
pub struct Keyframes {
    keys: Vec<(f64, Vec<f64>)>,
    interpolation: Interpolation,
}

impl Keyframes {
    /// Keys in any order; `Err` when there are none, a time or value is not finite, two keys
    /// share a time, or keys differ in their number of components.
    pub fn new(mut keys: Vec<(f64, Vec<f64>)>, interpolation: Interpolation) -> Result<Self, String> {
        if keys.is_empty() {
            return Err("no keys".into());
        }
        if keys.iter().any(|(t, v)| !t.is_finite() || v.iter().any(|x| !x.is_finite())) {
            return Err("a key's time or value is not a finite number".into());
        }
        keys.sort_by(|a, b| a.0.total_cmp(&b.0));
        if keys.windows(2).any(|pair| pair[0].0 == pair[1].0) {
            return Err("two keys at the same time".into());
        }
        if keys.iter().any(|(_, v)| v.len() != keys[0].1.len()) {
            return Err("keys differ in their number of components".into());
        }
        Ok(Self { keys, interpolation })
    }

    /// The keys, in ascending time.
    pub fn keys(&self) -> &[(f64, Vec<f64>)] {
        &self.keys
    }

    /// The value at `time`.
    pub fn at(&self, time: f64) -> Vec<f64> {
        let after = self.keys.partition_point(|(t, _)| *t <= time);
        match (after.checked_sub(1).map(|i| &self.keys[i]), self.keys.get(after)) {
            (Some((_, value)), None) | (None, Some((_, value))) => value.clone(),
            (Some((t0, v0)), Some((t1, v1))) => match self.interpolation {
                Interpolation::Constant => v0.clone(),
                Interpolation::Linear => {
                    let s = (time - t0) / (t1 - t0);
                    v0.iter().zip(v1).map(|(a, b)| a + (b - a) * s).collect()
                }
            },
            (None, None) => Vec::new(),
        }
    }
}

impl Keyframes {
    /// The rate of change at `time` (a central difference; at a key, the mean of both sides).
    pub fn derivative(&self, time: f64) -> Vec<f64> {
        const H: f64 = 1e-4;
        let (before, after) = (self.at(time - H), self.at(time + H));
        before.iter().zip(&after).map(|(a, b)| (b - a) / (2.0 * H)).collect()
    }

    /// The integral from `from` to `to`: exact for linear keys (trapezoids between the keys).
    pub fn integral(&self, from: f64, to: f64) -> Vec<f64> {
        let (lo, hi, sign) = if from <= to { (from, to, 1.0) } else { (to, from, -1.0) };
        let mut times = vec![lo];
        times.extend(self.keys.iter().map(|(t, _)| *t).filter(|t| *t > lo && *t < hi));
        times.push(hi);
        let mut total = vec![0.0; self.keys[0].1.len()];
        for pair in times.windows(2) {
            let (a, b) = (self.at(pair[0]), self.at(pair[1] - f64::EPSILON * pair[1].abs().max(1.0)));
            let width = pair[1] - pair[0];
            total
                .iter_mut()
                .zip(a.iter().zip(&b))
                .for_each(|(sum, (x, y))| *sum += sign * width * (x + y) / 2.0);
        }
        total
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keyframes_interpolate_linearly_and_hold_outside_their_keys() {
        let keys =
            Keyframes::new(vec![(1010.0, vec![0.5]), (1001.0, vec![0.2])], Interpolation::Linear).unwrap();
        assert_eq!(keys.at(1000.0), [0.2]);
        assert!((keys.at(1004.0)[0] - 0.3).abs() < 1e-12);
        assert_eq!(keys.at(1010.0), [0.5]);
        assert_eq!(keys.at(2000.0), [0.5]);
        let held = Keyframes::new(keys.keys().to_vec(), Interpolation::Constant).unwrap();
        assert_eq!(held.at(1009.9), [0.2]);
        assert!(Keyframes::new(vec![(1.0, vec![0.0]), (1.0, vec![1.0])], Interpolation::Linear).is_err());
        assert!(Keyframes::new(vec![(1.0, vec![f64::NAN])], Interpolation::Linear).is_err());
        assert!(Keyframes::new(Vec::new(), Interpolation::Linear).is_err());
        let ramp = Keyframes::new(vec![(0.0, vec![0.0]), (10.0, vec![1.0])], Interpolation::Linear).unwrap();
        assert!((ramp.derivative(5.0)[0] - 0.1).abs() < 1e-9);
        assert!((ramp.integral(0.0, 20.0)[0] - 15.0).abs() < 1e-9, "{:?}", ramp.integral(0.0, 20.0));
        assert!((ramp.integral(10.0, 0.0)[0] + 5.0).abs() < 1e-9);
    }

    #[test]
    fn the_cache_keeps_the_last_entries_and_names_what_it_lacks() {
        let cache = FrameCache::new(2);
        let image = |v: f32| -> Arc<[Image]> { Arc::from(vec![Image::from_fn(1, 1, 1, |_, _, _| v)]) };
        cache.insert("Source", 1, image(1.0));
        cache.insert("Source", 2, image(2.0));
        cache.insert("Source", 3, image(3.0));
        assert_eq!(cache.frames("Source"), [2, 3]);
        assert_eq!(cache.range("Source"), Some((2, 3)));
        assert_eq!(cache.views("Source", 3).unwrap()[0].plane(0).get(0, 0), 3.0);
        let err = cache.views("Source", 1).unwrap_err();
        assert!(err.contains("frame 1 of clip Source") && err.contains("frames kept: 2, 3"), "{err}");
        assert_eq!(cache.range("Matte"), None);
    }
}
