//! The small suites: memory, multithread, message v1/v2, progress v1/v2 and timeline.

use std::alloc::Layout;
use std::cell::Cell;
use std::collections::HashMap;
use std::ffi::{c_char, c_double, c_int, c_uint, c_void};
use std::sync::{Condvar, LazyLock, Mutex, OnceLock};
use std::thread::ThreadId;

use interaxial_ofx_abi::*;

use super::guarded;
use crate::effect::{Effect, lock};
use crate::handles::{Kind, Owned, Target, resolve};

// ---------------------------------------------------------------------------------------------
// Memory

pub(crate) static MEMORY: OfxMemorySuiteV1 =
    OfxMemorySuiteV1 { memoryAlloc: Some(memory_alloc), memoryFree: Some(memory_free) };

/// Live allocations and their layouts, so `memoryFree` of a garbage pointer is refused.
static ALLOCATIONS: LazyLock<Mutex<HashMap<usize, Layout>>> = LazyLock::new(Default::default);

unsafe extern "C" fn memory_alloc(_handle: *mut c_void, bytes: usize, out: *mut *mut c_void) -> OfxStatus {
    guarded(|| {
        if out.is_null() {
            return kOfxStatErrValue;
        }
        let Ok(layout) = Layout::from_size_align(bytes.max(1), 16) else { return kOfxStatErrMemory };
        // SAFETY: the layout has a non-zero size.
        let block = unsafe { std::alloc::alloc(layout) };
        if block.is_null() {
            return kOfxStatErrMemory;
        }
        lock(&ALLOCATIONS).insert(block as usize, layout);
        // SAFETY: `out` is non-null, the plugin's output pointer.
        unsafe { out.write(block.cast()) };
        kOfxStatOK
    })
}

unsafe extern "C" fn memory_free(block: *mut c_void) -> OfxStatus {
    guarded(|| match lock(&ALLOCATIONS).remove(&(block as usize)) {
        // SAFETY: allocated by `memory_alloc` with exactly this layout, and removed from the
        // table so it is freed once.
        Some(layout) => {
            unsafe { std::alloc::dealloc(block.cast(), layout) };
            kOfxStatOK
        }
        None => {
            crate::report::note(format!("memoryFree: {block:p} was not allocated by memoryAlloc"));
            kOfxStatErrBadHandle
        }
    })
}

// ---------------------------------------------------------------------------------------------
// Multithread

pub(crate) static MULTI_THREAD: OfxMultiThreadSuiteV1 = OfxMultiThreadSuiteV1 {
    multiThread: Some(multi_thread),
    multiThreadNumCPUs: Some(num_cpus),
    multiThreadIndex: Some(thread_index),
    multiThreadIsSpawnedThread: Some(is_spawned_thread),
    mutexCreate: Some(mutex_create),
    mutexDestroy: Some(mutex_destroy),
    mutexLock: Some(mutex_lock),
    mutexUnLock: Some(mutex_unlock),
    mutexTryLock: Some(mutex_try_lock),
};

thread_local! {
    static THREAD_INDEX: Cell<Option<c_uint>> = const { Cell::new(None) };
}

fn cpu_count() -> c_uint {
    std::thread::available_parallelism().map_or(1, |n| n.get() as c_uint)
}

/// Most threads one `multiThread` call may start.
const MAX_THREADS: c_uint = 64;

unsafe extern "C" fn multi_thread(
    function: Option<OfxThreadFunctionV1>,
    threads: c_uint,
    arg: *mut c_void,
) -> OfxStatus {
    guarded(|| {
        let Some(function) = function else { return kOfxStatErrValue };
        let threads = threads.clamp(1, MAX_THREADS);
        let arg = arg as usize;
        // Nested calls, and single-thread calls, run on the calling thread.
        if threads == 1 || THREAD_INDEX.get().is_some() {
            for index in 0..threads {
                // SAFETY: the plugin's thread function, called with the arguments it expects.
                unsafe { function(index, threads, arg as *mut c_void) };
            }
            return kOfxStatOK;
        }
        std::thread::scope(|scope| {
            for index in 0..threads {
                scope.spawn(move || {
                    THREAD_INDEX.set(Some(index));
                    // SAFETY: as above; the scope joins every thread before `multiThread` returns,
                    // so `arg` outlives them as the API promises the plugin.
                    unsafe { function(index, threads, arg as *mut c_void) };
                });
            }
        });
        kOfxStatOK
    })
}

unsafe extern "C" fn num_cpus(out: *mut c_uint) -> OfxStatus {
    // SAFETY: the plugin's output pointer, null-checked.
    guarded(|| if unsafe { super::write_out(out, cpu_count()) } { kOfxStatOK } else { kOfxStatErrValue })
}

unsafe extern "C" fn thread_index(out: *mut c_uint) -> OfxStatus {
    let index = THREAD_INDEX.get().unwrap_or(0);
    // SAFETY: the plugin's output pointer, null-checked.
    guarded(|| if unsafe { super::write_out(out, index) } { kOfxStatOK } else { kOfxStatErrValue })
}

unsafe extern "C" fn is_spawned_thread() -> c_int {
    c_int::from(THREAD_INDEX.get().is_some())
}

/// A recursive mutex that can be locked and unlocked by separate calls.
#[derive(Debug, Default)]
pub(crate) struct HostMutex {
    state: Mutex<(Option<ThreadId>, usize)>,
    released: Condvar,
}

impl Target for HostMutex {
    const KIND: Kind = Kind::Mutex;
}

static MUTEXES: LazyLock<Mutex<HashMap<usize, Owned<HostMutex>>>> = LazyLock::new(Default::default);

/// # Safety
/// The reference must not outlive the current plugin call (the plugin may not destroy a mutex
/// it is using).
unsafe fn host_mutex<'a>(handle: OfxMutexHandle) -> Option<&'a HostMutex> {
    // SAFETY: forwarded contract.
    unsafe { resolve::<HostMutex>(handle.cast_const().cast()) }
}

unsafe extern "C" fn mutex_create(out: *mut OfxMutexHandle, lock_count: c_int) -> OfxStatus {
    guarded(|| {
        if out.is_null() {
            return kOfxStatErrValue;
        }
        let count = usize::try_from(lock_count).unwrap_or(0);
        let owner = (count > 0).then(|| std::thread::current().id());
        let mutex = Owned::new(HostMutex { state: Mutex::new((owner, count)), released: Condvar::new() });
        let handle: OfxMutexHandle = mutex.handle();
        lock(&MUTEXES).insert(handle as usize, mutex);
        // SAFETY: non-null output pointer.
        unsafe { out.write(handle) };
        kOfxStatOK
    })
}

unsafe extern "C" fn mutex_destroy(handle: OfxMutexHandle) -> OfxStatus {
    guarded(|| {
        if lock(&MUTEXES).remove(&(handle as usize)).is_some() { kOfxStatOK } else { kOfxStatErrBadHandle }
    })
}

fn acquire(mutex: &HostMutex, wait: bool) -> OfxStatus {
    let me = std::thread::current().id();
    let mut state = lock(&mutex.state);
    loop {
        match state.0 {
            None => {
                *state = (Some(me), 1);
                return kOfxStatOK;
            }
            Some(owner) if owner == me => {
                state.1 += 1;
                return kOfxStatOK;
            }
            Some(_) if !wait => return kOfxStatFailed,
            Some(_) => state = mutex.released.wait(state).unwrap_or_else(|poisoned| poisoned.into_inner()),
        }
    }
}

unsafe extern "C" fn mutex_lock(handle: OfxMutexHandle) -> OfxStatus {
    // SAFETY: used only during this call.
    guarded(|| unsafe { host_mutex(handle) }.map_or(kOfxStatErrBadHandle, |m| acquire(m, true)))
}

unsafe extern "C" fn mutex_try_lock(handle: OfxMutexHandle) -> OfxStatus {
    // SAFETY: used only during this call.
    guarded(|| unsafe { host_mutex(handle) }.map_or(kOfxStatErrBadHandle, |m| acquire(m, false)))
}

unsafe extern "C" fn mutex_unlock(handle: OfxMutexHandle) -> OfxStatus {
    guarded(|| {
        // SAFETY: used only during this call.
        let Some(mutex) = (unsafe { host_mutex(handle) }) else { return kOfxStatErrBadHandle };
        let mut state = lock(&mutex.state);
        if state.0 != Some(std::thread::current().id()) {
            crate::report::note("mutexUnLock by a thread that does not hold the mutex".into());
            return kOfxStatErrValue;
        }
        state.1 -= 1;
        if state.1 == 0 {
            state.0 = None;
            mutex.released.notify_one();
        }
        kOfxStatOK
    })
}

// ---------------------------------------------------------------------------------------------
// Messages

/// Message suite v1.
pub(crate) fn message_v1() -> &'static OfxMessageSuiteV1 {
    static SUITE: OnceLock<OfxMessageSuiteV1> = OnceLock::new();
    SUITE.get_or_init(|| OfxMessageSuiteV1 { message: Some(crate::variadic::entries().message) })
}

/// Message suite v2.
pub(crate) fn message_v2() -> &'static OfxMessageSuiteV2 {
    static SUITE: OnceLock<OfxMessageSuiteV2> = OnceLock::new();
    SUITE.get_or_init(|| {
        let entries = crate::variadic::entries();
        OfxMessageSuiteV2 {
            message: Some(entries.message),
            setPersistentMessage: Some(entries.set_persistent_message),
            clearPersistentMessage: Some(clear_persistent_message),
        }
    })
}

/// Records a message (already formatted by the C shim) on its effect, or in the host log.
/// Questions are answered "no": this host runs unattended.
pub(crate) fn post_message(handle: *mut c_void, kind: &str, text: &str, persistent: bool) -> OfxStatus {
    // SAFETY: used only during this call.
    match unsafe { resolve::<Effect>(handle.cast_const()) } {
        Some(effect) => lock(&effect.messages).push((kind.to_owned(), text.to_owned())),
        None => crate::report::note(format!("message without effect ({kind}): {text}")),
    }
    let _ = persistent;
    if kind == "OfxMessageQuestion" { kOfxStatReplyNo } else { kOfxStatOK }
}

unsafe extern "C" fn clear_persistent_message(_handle: *mut c_void) -> OfxStatus {
    kOfxStatOK
}

// ---------------------------------------------------------------------------------------------
// Progress and timeline (an unattended host: progress is accepted and ignored)

pub(crate) static PROGRESS_V1: OfxProgressSuiteV1 = OfxProgressSuiteV1 {
    progressStart: Some(progress_start_v1),
    progressUpdate: Some(progress_update),
    progressEnd: Some(progress_end),
};

pub(crate) static PROGRESS_V2: OfxProgressSuiteV2 = OfxProgressSuiteV2 {
    progressStart: Some(progress_start_v2),
    progressUpdate: Some(progress_update),
    progressEnd: Some(progress_end),
};

unsafe extern "C" fn progress_start_v1(_handle: *mut c_void, _label: *const c_char) -> OfxStatus {
    kOfxStatOK
}

unsafe extern "C" fn progress_start_v2(
    _handle: *mut c_void,
    _message: *const c_char,
    _id: *const c_char,
) -> OfxStatus {
    kOfxStatOK
}

unsafe extern "C" fn progress_update(_handle: *mut c_void, _progress: c_double) -> OfxStatus {
    kOfxStatOK
}

unsafe extern "C" fn progress_end(_handle: *mut c_void) -> OfxStatus {
    kOfxStatOK
}

pub(crate) static TIME_LINE: OfxTimeLineSuiteV1 = OfxTimeLineSuiteV1 {
    getTime: Some(get_time),
    gotoTime: Some(goto_time),
    getTimeBounds: Some(get_time_bounds),
};

thread_local! {
    /// The frame being rendered on this thread (for the timeline suite).
    pub(crate) static CURRENT_TIME: Cell<f64> = const { Cell::new(0.0) };
}

unsafe extern "C" fn get_time(_handle: *mut c_void, out: *mut c_double) -> OfxStatus {
    // SAFETY: the plugin's output pointer, null-checked.
    guarded(
        || if unsafe { super::write_out(out, CURRENT_TIME.get()) } { kOfxStatOK } else { kOfxStatErrValue },
    )
}

unsafe extern "C" fn goto_time(_handle: *mut c_void, _time: c_double) -> OfxStatus {
    kOfxStatOK
}

unsafe extern "C" fn get_time_bounds(
    _handle: *mut c_void,
    first: *mut c_double,
    last: *mut c_double,
) -> OfxStatus {
    let time = CURRENT_TIME.get();
    guarded(|| {
        // SAFETY: the plugin's output pointers, null-checked.
        let ok = unsafe { super::write_out(first, time) && super::write_out(last, time) };
        if ok { kOfxStatOK } else { kOfxStatErrValue }
    })
}
