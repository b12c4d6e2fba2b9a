//! Handles given to plugins, and the check that a handle coming back is one we gave out.
//!
//! Every object a plugin can name (property sets, effects, parameter sets, parameters, clips,
//! mutexes) lives in an [`Owned`] box whose address is recorded, with its kind, in a process-wide
//! table until the box is dropped. [`resolve`] turns an incoming pointer back into a reference
//! only if that exact address is live *and* of the expected kind, so a stale, null or garbage
//! handle from a plugin yields `kOfxStatErrBadHandle` instead of undefined behaviour.

use std::collections::HashMap;
use std::ffi::c_void;
use std::ops::Deref;
use std::sync::{LazyLock, RwLock};

/// What a live handle points at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    PropertySet,
    Effect,
    ParamSet,
    Param,
    Clip,
    Mutex,
}

/// A type whose boxed values are handed to plugins as handles.
pub(crate) trait Target: Send + Sync {
    const KIND: Kind;
}

static LIVE: LazyLock<RwLock<HashMap<usize, Kind>>> = LazyLock::new(Default::default);

fn live_table() -> std::sync::RwLockWriteGuard<'static, HashMap<usize, Kind>> {
    LIVE.write().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// A boxed value registered as a live handle while it exists.
#[derive(Debug)]
pub(crate) struct Owned<T: Target> {
    boxed: Box<T>,
}

impl<T: Target> Owned<T> {
    pub(crate) fn new(value: T) -> Self {
        let boxed = Box::new(value);
        live_table().insert(std::ptr::from_ref::<T>(&boxed) as usize, T::KIND);
        Self { boxed }
    }

    /// The handle to give to a plugin.
    pub(crate) fn handle<H>(&self) -> *mut H {
        std::ptr::from_ref::<T>(&self.boxed).cast_mut().cast()
    }
}

impl<T: Target> Drop for Owned<T> {
    fn drop(&mut self) {
        live_table().remove(&(std::ptr::from_ref::<T>(&self.boxed) as usize));
    }
}

impl<T: Target> Deref for Owned<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.boxed
    }
}

/// The object behind `handle`, if it is a live handle of kind `T`.
///
/// # Safety
/// The returned reference must not be kept beyond the plugin call that passed the handle: the
/// host drops objects only between calls into the plugin, so it is valid for that long.
pub(crate) unsafe fn resolve<'a, T: Target>(handle: *const c_void) -> Option<&'a T> {
    if handle.is_null() {
        return None;
    }
    let live = LIVE.read().unwrap_or_else(|poisoned| poisoned.into_inner());
    if live.get(&(handle as usize)) != Some(&T::KIND) {
        return None;
    }
    // SAFETY: the address was registered by `Owned::<T>::new` (the kind tag says so) and is
    // removed before the box is freed, so it points at a live `T`; the caller bounds the lifetime.
    Some(unsafe { &*handle.cast::<T>() })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::props::{Openness, PropertySet};

    #[test]
    fn only_live_handles_of_the_right_kind_resolve() {
        let set = Owned::new(PropertySet::new("test", Openness::Open));
        let handle: *mut c_void = set.handle();
        // SAFETY: the references are used immediately, while `set` is alive.
        unsafe {
            assert!(resolve::<PropertySet>(handle).is_some());
            assert!(resolve::<crate::effect::Clip>(handle).is_none());
            assert!(resolve::<PropertySet>(std::ptr::null()).is_none());
            assert!(resolve::<PropertySet>(handle.cast::<u8>().wrapping_add(8).cast()).is_none());
        }
        drop(set);
        // SAFETY: as above; the handle is stale and must not resolve.
        assert!(unsafe { resolve::<PropertySet>(handle) }.is_none());
    }
}
