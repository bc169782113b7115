//! Stopping a run from outside: a token the caller hands in and sets (the command line from
//! SIGTERM, SIGINT or SIGUSR1; an embedding program from its own events). The driver polls it
//! between chunks and CPU slices and ends at the next safe point, the rows done so far kept.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

/// A cancellation token: cheap to clone, every clone the same token.
#[derive(Clone, Debug, Default)]
pub struct Cancel(Arc<AtomicUsize>);

impl Cancel {
    pub fn new() -> Cancel {
        Cancel::default()
    }

    /// Asks the run to stop; `reason` (not 0) says why, in the canceller's own numbering (the
    /// command line uses the signal's number).
    pub fn cancel(&self, reason: usize) {
        debug_assert_ne!(reason, 0, "0 means not cancelled");
        self.0.store(reason, Ordering::Relaxed);
    }

    /// The reason given, if the run was asked to stop.
    pub fn requested(&self) -> Option<usize> {
        match self.0.load(Ordering::Relaxed) {
            0 => None,
            r => Some(r),
        }
    }

    /// The flag itself, for a handler that can only store a number (a signal handler).
    pub fn flag(&self) -> Arc<AtomicUsize> {
        Arc::clone(&self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_clone_sees_the_cancel() {
        let a = Cancel::new();
        let b = a.clone();
        assert_eq!(b.requested(), None);
        a.cancel(15);
        assert_eq!(b.requested(), Some(15));
        b.flag().store(2, Ordering::Relaxed);
        assert_eq!(a.requested(), Some(2));
    }
}
