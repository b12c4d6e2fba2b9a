//! The planes of a run, handed from the values that die to the nodes that need new ones.
//!
//! A stage node takes the planes of its outputs from the run's [`PlanePool`]
//! ([`NodeContext::reused_plane`](crate::node::NodeContext::reused_plane)) and writes them with
//! the core's `_into` functions, as `core::frame::Frame` does. When the runner drops a value
//! nothing reads any more (after its last reader ran, or left over in a node's inputs) and it
//! holds the only reference, the planes of it that the pool handed out go back to the pool:
//! from the second frame of one size on, the stages allocate no plane and touch no fresh page.
//! Every `_into` function writes every sample, so a plane's former contents never show.
//!
//! The pool keeps only planes it handed out (the stages' own, not a read node's: those are
//! freed, so the pool does not hold a frame's inputs while its outputs are written), and per
//! sample count at most as many as the nodes took in one frame (the most taken in a finished
//! frame, or so far in the first): one frame's stage planes at most, never the shot's.

use std::collections::{HashMap, HashSet};
use std::sync::{Arc, Mutex, PoisonError};

use interaxial_core::{Image, Plane};

use crate::value::Value;

/// Free planes by sample count, and how many the nodes take per frame.
#[derive(Debug, Default)]
pub struct PlanePool {
    bins: Mutex<Bins>,
}

#[derive(Debug, Default)]
struct Bins {
    /// Free planes by sample count.
    free: HashMap<usize, Vec<Plane>>,
    /// Planes taken since the last [`PlanePool::frame_done`], by sample count.
    taken: HashMap<usize, usize>,
    /// The most planes taken in one finished frame, by sample count.
    most_taken: HashMap<usize, usize>,
    /// The buffers (addresses) of the planes handed out and not back yet.
    lent: HashSet<usize>,
}

/// A plane's buffer, to know it again.
fn address(plane: &Plane) -> usize {
    plane.data().as_ptr() as usize
}

/// More addresses lent than this, and the oldest are forgotten (planes a stage dropped).
const MAX_LENT: usize = 4096;

impl Bins {
    /// How many free planes of `len` samples the pool keeps.
    fn capacity(&self, len: usize) -> usize {
        let most = self.most_taken.get(&len).copied().unwrap_or(0);
        most.max(self.taken.get(&len).copied().unwrap_or(0))
    }
}

impl PlanePool {
    /// An empty pool.
    pub fn new() -> Self {
        Self::default()
    }

    fn bins(&self) -> std::sync::MutexGuard<'_, Bins> {
        self.bins.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// A `width × height` plane for a stage that writes every sample: a free one of that
    /// sample count (its samples meaningless), else a new plane of zeros.
    pub fn take(&self, width: usize, height: usize) -> Plane {
        let len = width * height;
        let mut bins = self.bins();
        *bins.taken.entry(len).or_default() += 1;
        let plane = match bins.free.get_mut(&len).and_then(Vec::pop) {
            Some(mut plane) => {
                plane.reshape(width, height);
                plane
            }
            None => Plane::zeros(width, height),
        };
        if len > 0 {
            bins.lent.insert(address(&plane));
        }
        plane
    }

    /// A `width × height` image of `channels` planes taken from the pool ([`take`](Self::take)).
    pub fn take_image(&self, width: usize, height: usize, channels: usize) -> Image {
        let planes = (0..channels).map(|_| self.take(width, height)).collect();
        Image::from_planes(planes).unwrap_or_else(|_| Image::zeros(width, height, channels))
    }

    /// Keeps the planes of `value` when it holds the only reference to them and the pool has
    /// room for them; drops them otherwise.
    pub fn recycle(&self, value: Value) {
        match value {
            Value::Image(image) => {
                if let Ok(image) = Arc::try_unwrap(image) {
                    image.into_planes().into_iter().for_each(|plane| self.put(plane));
                }
            }
            Value::Disparity(plane) | Value::Confidence(plane) | Value::Mask(plane) => {
                if let Ok(plane) = Arc::try_unwrap(plane) {
                    self.put(plane);
                }
            }
            Value::BackwardMaps(maps) => {
                if let Ok(maps) = Arc::try_unwrap(maps) {
                    maps.left.into_iter().chain(maps.right).for_each(|plane| self.put(plane));
                }
            }
            Value::Motion(motion) => {
                if let Ok(motion) = Arc::try_unwrap(motion) {
                    [motion.x, motion.y, motion.visible].into_iter().for_each(|plane| self.put(plane));
                }
            }
            Value::Scalar(_) => {}
        }
    }

    /// Keeps `plane` if the pool lent it and has room for it.
    fn put(&self, plane: Plane) {
        let len = plane.data().len();
        let mut bins = self.bins();
        if len == 0 || !bins.lent.remove(&address(&plane)) {
            return;
        }
        let capacity = bins.capacity(len);
        let free = bins.free.entry(len).or_default();
        if free.len() < capacity {
            free.push(plane);
        }
    }

    /// A frame finished: what it took bounds what the pool keeps.
    pub fn frame_done(&self) {
        let mut bins = self.bins();
        let taken: Vec<(usize, usize)> = bins.taken.drain().collect();
        for (len, count) in taken {
            let most = bins.most_taken.entry(len).or_default();
            *most = (*most).max(count);
        }
        if bins.lent.len() > MAX_LENT {
            bins.lent.clear();
        }
    }

    /// How many free planes the pool holds (for tests and reports).
    pub fn free_planes(&self) -> usize {
        self.bins().free.values().map(Vec::len).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane_value(plane: Plane) -> Value {
        Value::Confidence(Arc::new(plane))
    }

    #[test]
    fn a_dead_plane_is_handed_to_the_next_taker_of_its_size() {
        let pool = PlanePool::new();
        let first = pool.take(4, 3);
        let address = first.data().as_ptr();
        pool.recycle(plane_value(first));
        assert_eq!(pool.free_planes(), 1);
        // Same sample count, another shape: the buffer is reused and reshaped.
        let again = pool.take(3, 4);
        assert_eq!((again.data().as_ptr(), again.size()), (address, (3, 4)));
        // Another sample count: a new plane of zeros.
        let other = pool.take(5, 5);
        assert!(other.size() == (5, 5) && other.data().iter().all(|&v| v == 0.0));
    }

    #[test]
    fn a_shared_value_is_not_taken() {
        let pool = PlanePool::new();
        let value = plane_value(pool.take(2, 2));
        let reader = value.clone();
        pool.recycle(value);
        assert_eq!(pool.free_planes(), 0, "a reader still holds it");
        pool.recycle(reader);
        assert_eq!(pool.free_planes(), 1);
    }

    #[test]
    fn the_pool_keeps_the_planes_it_lent_and_no_others() {
        let pool = PlanePool::new();
        // Frame 1 takes two planes, and they come back.
        let taken = [pool.take(8, 8), pool.take(8, 8)];
        taken.into_iter().for_each(|plane| pool.recycle(plane_value(plane)));
        assert_eq!(pool.free_planes(), 2);
        pool.frame_done();
        // Frame 2 takes three (two reused, one new): all three come back.
        let taken = [pool.take(8, 8), pool.take(8, 8), pool.take(8, 8)];
        assert_eq!(pool.free_planes(), 0);
        taken.into_iter().for_each(|plane| pool.recycle(plane_value(plane)));
        pool.frame_done();
        assert_eq!(pool.free_planes(), 3);
        // Frame 3 takes one, and planes the pool did not lend are never kept.
        pool.recycle(plane_value(pool.take(8, 8)));
        pool.recycle(plane_value(Plane::zeros(8, 8)));
        pool.recycle(Value::Image(Arc::new(Image::zeros(4, 16, 3))));
        assert_eq!(pool.free_planes(), 3);
    }

    #[test]
    fn images_and_maps_give_back_every_plane() {
        let pool = PlanePool::new();
        let image = pool.take_image(6, 2, 3);
        assert_eq!((image.size(), image.channels()), ((6, 2), 3));
        let maps = interaxial_core::backward_map::BackwardMaps {
            left: Some(pool.take(6, 2)),
            right: Some(pool.take(2, 6)),
            ..Default::default()
        };
        pool.recycle(Value::Image(Arc::new(image)));
        pool.recycle(Value::BackwardMaps(Arc::new(maps)));
        assert_eq!(pool.free_planes(), 5);
    }
}
