//! Single flight: one computation whose result every concurrent caller awaits.
//!
//! A [`Flight`] is created by the caller that starts the work; every caller (the starter
//! included) takes a [`Waiter`] and awaits the one result with its own time bound. A
//! waiter that gives up does not stop the work; the flight's [`Flight::cancel`] flag asks
//! it to stop (the work polls it). Generic over the result `T` (cloned to each waiter).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use tokio::sync::watch;

/// One computation in flight (see the module documentation).
pub struct Flight<T> {
    result: watch::Sender<Option<T>>,
    cancel: Arc<AtomicBool>,
}

/// Why [`Waiter::wait`] has no result.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Missed {
    /// The time bound passed first; the work goes on.
    TimedOut,
    /// The flight was dropped without a result (its task died).
    Abandoned,
}

/// A caller's wait for a [`Flight`]'s result.
pub struct Waiter<T>(watch::Receiver<Option<T>>);

impl<T: Clone> Default for Flight<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Clone> Flight<T> {
    /// A flight with no result yet.
    pub fn new() -> Self {
        Self {
            result: watch::channel(None).0,
            cancel: Arc::new(AtomicBool::new(false)),
        }
    }

    /// A wait for the result (already there if the flight has finished).
    pub fn waiter(&self) -> Waiter<T> {
        Waiter(self.result.subscribe())
    }

    /// Delivers the result to every waiter, present and future.
    pub fn finish(&self, result: T) {
        self.result.send_replace(Some(result));
    }

    /// Asks the work to stop.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// The flag the work polls ([`Flight::cancel`] sets it).
    pub fn cancel_flag(&self) -> Arc<AtomicBool> {
        self.cancel.clone()
    }
}

impl<T: Clone> Waiter<T> {
    /// The flight's result, waiting at most `bound`.
    ///
    /// # Errors
    /// [`Missed::TimedOut`] past `bound`, [`Missed::Abandoned`] if the flight ended
    /// without a result.
    pub async fn wait(mut self, bound: Duration) -> Result<T, Missed> {
        match tokio::time::timeout(bound, self.0.wait_for(Option::is_some)).await {
            Ok(Ok(r)) => r.clone().ok_or(Missed::Abandoned),
            Ok(Err(_)) => Err(Missed::Abandoned),
            Err(_) => Err(Missed::TimedOut),
        }
    }
}

/// Counts work in progress so that [`Tracker::idle`] can wait for none, without polling.
/// Each piece of work holds a [`Token`]; dropping the last one wakes the waiters.
#[derive(Clone)]
pub struct Tracker(Arc<watch::Sender<usize>>);

/// One piece of tracked work (see [`Tracker`]).
pub struct Token(Arc<watch::Sender<usize>>);

impl Default for Tracker {
    fn default() -> Self {
        Self(Arc::new(watch::channel(0).0))
    }
}

impl Tracker {
    /// A token for one more piece of work.
    pub fn token(&self) -> Token {
        self.0.send_modify(|n| *n += 1);
        Token(self.0.clone())
    }

    /// Pieces of work in progress.
    pub fn count(&self) -> usize {
        *self.0.borrow()
    }

    /// Waits until no work is in progress, or `bound` passes; whether it got there.
    pub async fn idle(&self, bound: Duration) -> bool {
        let mut rx = self.0.subscribe();
        matches!(
            tokio::time::timeout(bound, rx.wait_for(|n| *n == 0)).await,
            Ok(Ok(_))
        )
    }
}

impl Drop for Token {
    fn drop(&mut self) {
        self.0.send_modify(|n| *n -= 1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn every_waiter_gets_the_one_result() {
        let f = Arc::new(Flight::<u32>::new());
        let early = f.waiter();
        let late_start = f.clone();
        let task = tokio::spawn(async move { early.wait(Duration::from_secs(5)).await });
        late_start.finish(7);
        assert_eq!(task.await.unwrap(), Ok(7));
        assert_eq!(
            f.waiter().wait(Duration::ZERO).await,
            Ok(7),
            "after the end too"
        );
    }

    #[tokio::test]
    async fn a_waiter_times_out_and_a_dropped_flight_is_abandoned() {
        let f = Flight::<u32>::new();
        assert_eq!(
            f.waiter().wait(Duration::from_millis(10)).await,
            Err(Missed::TimedOut)
        );
        let w = f.waiter();
        drop(f);
        assert_eq!(w.wait(Duration::from_secs(5)).await, Err(Missed::Abandoned));
    }

    #[tokio::test]
    async fn the_tracker_wakes_when_the_last_token_goes() {
        let t = Tracker::default();
        assert!(t.idle(Duration::ZERO).await);
        let a = t.token();
        let b = t.token();
        assert_eq!(t.count(), 2);
        assert!(!t.idle(Duration::from_millis(10)).await);
        drop(a);
        let waiting = {
            let t = t.clone();
            tokio::spawn(async move { t.idle(Duration::from_secs(5)).await })
        };
        drop(b);
        assert!(waiting.await.unwrap());
    }
}
