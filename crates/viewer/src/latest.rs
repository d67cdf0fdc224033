//! A slot holding the latest value, like a watch channel for threads: one writer replaces it,
//! any number of readers wait for a value newer than the one they have. A reader that is slow
//! simply skips the values it missed; the writer never waits for readers.

use std::sync::{Condvar, Mutex, PoisonError};
use std::time::Duration;

/// The latest value and its version number (1 for the first published value).
pub struct Latest<T> {
    slot: Mutex<(u64, T)>,
    changed: Condvar,
}

impl<T: Clone> Latest<T> {
    /// A slot holding `initial` as version 0.
    pub fn new(initial: T) -> Latest<T> {
        Latest {
            slot: Mutex::new((0, initial)),
            changed: Condvar::new(),
        }
    }

    /// Replaces the value and wakes every waiting reader.
    pub fn publish(&self, value: T) {
        let mut slot = self.slot.lock().unwrap_or_else(PoisonError::into_inner);
        slot.0 += 1;
        slot.1 = value;
        drop(slot);
        self.changed.notify_all();
    }

    /// The current version and value.
    pub fn get(&self) -> (u64, T) {
        self.slot
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
    }

    /// Waits up to `timeout` for a version newer than `seen`; `None` if none came.
    pub fn wait_newer(&self, seen: u64, timeout: Duration) -> Option<(u64, T)> {
        let slot = self.slot.lock().unwrap_or_else(PoisonError::into_inner);
        let (slot, _) = self
            .changed
            .wait_timeout_while(slot, timeout, |s| s.0 <= seen)
            .unwrap_or_else(PoisonError::into_inner);
        (slot.0 > seen).then(|| slot.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    #[test]
    fn a_slow_reader_gets_only_the_latest_value() {
        let latest = Arc::new(Latest::new(0u32));
        assert!(latest.wait_newer(0, Duration::from_millis(1)).is_none());
        for v in 1..=5 {
            latest.publish(v);
        }
        assert_eq!(latest.wait_newer(0, Duration::ZERO), Some((5, 5)));
        let writer = Arc::clone(&latest);
        let handle = std::thread::spawn(move || writer.publish(6));
        assert_eq!(latest.wait_newer(5, Duration::from_secs(5)), Some((6, 6)));
        handle.join().unwrap();
    }
}
