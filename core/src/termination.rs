//! Termination conditions passed into every long-running operation.
//!
//! A [`Termination`] combines an optional deadline with an optional shared cancel flag
//! (set, for example, when the HTTP request that asked for the work is dropped). Long loops
//! (sampling, roadmap build, all-pairs tables, planning) call [`Termination::should_stop`]
//! every few hundred iterations; checking costs one relaxed atomic load and, when a deadline
//! is set, one monotonic clock read.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// When a long operation must stop early.
#[derive(Clone, Debug, Default)]
pub struct Termination {
    deadline: Option<Instant>,
    cancel: Option<Arc<AtomicBool>>,
}

impl Termination {
    /// Never stops.
    pub fn never() -> Self {
        Self::default()
    }

    /// Stops once `timeout` has passed from now.
    pub fn after(timeout: Duration) -> Self {
        Self {
            deadline: Instant::now().checked_add(timeout),
            cancel: None,
        }
    }

    /// Adds a shared cancel flag: once it is `true`, [`Self::should_stop`] answers `true`.
    pub fn with_cancel(mut self, flag: Arc<AtomicBool>) -> Self {
        self.cancel = Some(flag);
        self
    }

    /// Adds (or tightens) a deadline.
    pub fn with_deadline(mut self, deadline: Instant) -> Self {
        self.deadline = Some(match self.deadline {
            Some(d) => d.min(deadline),
            None => deadline,
        });
        self
    }

    /// The deadline, if any.
    pub fn deadline(&self) -> Option<Instant> {
        self.deadline
    }

    /// Whether the operation must stop now.
    ///
    /// ```
    /// use armplan_core::termination::Termination;
    /// use std::sync::{Arc, atomic::{AtomicBool, Ordering}};
    /// let flag = Arc::new(AtomicBool::new(false));
    /// let t = Termination::never().with_cancel(flag.clone());
    /// assert!(!t.should_stop());
    /// flag.store(true, Ordering::Relaxed);
    /// assert!(t.should_stop());
    /// assert!(Termination::after(std::time::Duration::ZERO).should_stop());
    /// ```
    pub fn should_stop(&self) -> bool {
        if let Some(flag) = &self.cancel
            && flag.load(Ordering::Relaxed)
        {
            return true;
        }
        match self.deadline {
            Some(d) => Instant::now() >= d,
            None => false,
        }
    }
}
