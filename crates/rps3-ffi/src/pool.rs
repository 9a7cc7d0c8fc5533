//! Fixed pools of state addressed by integer handles: what stands in for a
//! heap and for pointers across the C boundary.
//!
//! A handle is a slot index. Every access takes the slot's spin lock with
//! `try_lock`, so a call from a realtime thread never waits: a slot held by
//! another thread answers [`RPS3_E_BUSY`]. In the hosts this library is made
//! for, each handle belongs to one thread and the lock is never contended.
//! Opening claims a free slot by its flag first and never locks a slot in
//! use: another thread's open would otherwise make its owner's call busy.
//!
//! A fixed pool of slots handed out by integer handle; a closed handle is refused:
//!
//! ```
//! use rps3_ffi::pool::Pool;
//! use rps3_ffi::status::{RPS3_E_FULL, RPS3_E_HANDLE, RPS3_OK};
//! static POOL: Pool<u32, 2> = Pool::new();
//! let (a, b) = (POOL.open(7), POOL.open(8));
//! assert_eq!(POOL.open(9), RPS3_E_FULL);
//! assert_eq!(POOL.with(a, |x| *x + 1), Ok(8));
//! assert_eq!(POOL.close(a), RPS3_OK);
//! assert_eq!(POOL.with(a, |x| *x), Err(RPS3_E_HANDLE));
//! # let _ = b;
//! ```

use crate::status::{RPS3_E_BUSY, RPS3_E_FULL, RPS3_E_HANDLE};
use core::sync::atomic::{AtomicBool, Ordering};
use spin::Mutex;

/// `N` slots of `T`.
pub struct Pool<T, const N: usize> {
    slots: [Mutex<Option<T>>; N],
    /// Whether each slot is claimed (set before it is filled, cleared after
    /// it is emptied).
    claimed: [AtomicBool; N],
}

impl<T, const N: usize> Pool<T, N> {
    /// An empty pool (usable in a `static`).
    pub const fn new() -> Self {
        Self {
            slots: [const { Mutex::new(None) }; N],
            claimed: [const { AtomicBool::new(false) }; N],
        }
    }

    /// Put `value` in a free slot; its handle, or [`RPS3_E_FULL`].
    pub fn open(&self, value: T) -> i32 {
        for (i, (slot, claimed)) in self.slots.iter().zip(&self.claimed).enumerate() {
            let free = claimed
                .compare_exchange(false, true, Ordering::AcqRel, Ordering::Acquire)
                .is_ok();
            if !free {
                continue;
            }
            // Claimed and empty: only a call on a stale handle can hold it.
            if let Some(mut s) = slot.try_lock() {
                if s.is_none() {
                    *s = Some(value);
                    return i as i32;
                }
            }
            claimed.store(false, Ordering::Release);
        }
        RPS3_E_FULL
    }

    /// Run `f` on the slot of `handle`; `Err(status)` if there is none or it is busy.
    pub fn with<R>(&self, handle: i32, f: impl FnOnce(&mut T) -> R) -> Result<R, i32> {
        let slot = usize::try_from(handle)
            .ok()
            .and_then(|i| self.slots.get(i))
            .ok_or(RPS3_E_HANDLE)?;
        let mut guard = slot.try_lock().ok_or(RPS3_E_BUSY)?;
        guard.as_mut().map(f).ok_or(RPS3_E_HANDLE)
    }

    /// Free the slot of `handle` (no-op for a handle not open).
    pub fn close(&self, handle: i32) -> i32 {
        let index = usize::try_from(handle).ok();
        let slot = index.and_then(|i| self.slots.get(i).zip(self.claimed.get(i)));
        match slot {
            None => RPS3_E_HANDLE,
            Some((slot, claimed)) => match slot.try_lock() {
                None => RPS3_E_BUSY,
                Some(mut s) => {
                    if s.take().is_some() {
                        drop(s);
                        claimed.store(false, Ordering::Release);
                        crate::status::RPS3_OK
                    } else {
                        RPS3_E_HANDLE
                    }
                }
            },
        }
    }
}

impl<T, const N: usize> Default for Pool<T, N> {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
#[allow(clippy::indexing_slicing)]
mod tests {
    use super::*;

    #[test]
    fn handles_open_fill_and_close() {
        let pool: Pool<u32, 2> = Pool::new();
        let a = pool.open(1);
        let b = pool.open(2);
        assert_eq!((a, b), (0, 1));
        assert_eq!(pool.open(3), RPS3_E_FULL);
        assert_eq!(pool.with(b, |v| *v), Ok(2));
        assert_eq!(pool.with(-1, |v| *v), Err(RPS3_E_HANDLE));
        assert_eq!(pool.with(7, |v| *v), Err(RPS3_E_HANDLE));
        assert_eq!(pool.close(a), 0);
        assert_eq!(pool.with(a, |v| *v), Err(RPS3_E_HANDLE));
        assert_eq!(pool.close(a), RPS3_E_HANDLE);
        assert_eq!(pool.open(4), 0);
    }

    #[test]
    fn a_held_slot_is_busy_not_waited_for() {
        let pool: Pool<u32, 1> = Pool::new();
        let h = pool.open(5);
        let nested = pool.with(h, |_| pool.with(h, |v| *v));
        assert_eq!(nested, Ok(Err(RPS3_E_BUSY)));
    }
}
