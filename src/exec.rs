//! Running CPU-heavy work off the async runtime, bounded.
//!
//! A [`Pool`] runs closures on tokio's blocking threads (`spawn_blocking`), at most
//! `concurrency` at once, with at most `queue` more waiting; a request past that is
//! refused at once with `503 overloaded` and `Retry-After` rather than queued without
//! bound. The runtime's worker threads only parse, route and serialise, so `/healthz`
//! answers while builds and plans run.
//!
//! [`CancelOnDrop`] ties a cancel flag to a request's future: when the client goes away,
//! hyper drops the handler's future, the guard sets the flag, and the core's
//! [`armplan_core::termination::Termination`] stops the work at its next check.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use tokio::sync::Semaphore;

use crate::error::Error;

/// A bounded pool of blocking work (see the module documentation).
#[derive(Debug)]
pub struct Pool {
    name: &'static str,
    admit: Arc<Semaphore>,
    run: Arc<Semaphore>,
    capacity: usize,
    retry_after_s: u64,
}

impl Pool {
    /// A pool running `concurrency` closures at once with `queue` more waiting.
    pub fn new(name: &'static str, concurrency: usize, queue: usize, retry_after_s: u64) -> Self {
        let concurrency = concurrency.max(1);
        Self {
            name,
            admit: Arc::new(Semaphore::new(concurrency + queue)),
            run: Arc::new(Semaphore::new(concurrency)),
            capacity: concurrency + queue,
            retry_after_s,
        }
    }

    /// Work admitted and not finished: running, or waiting for a slot. Work whose request
    /// has gone away counts until it has noticed its cancel flag and returned (the
    /// `armplan_pool_in_flight` gauge).
    pub fn in_flight(&self) -> usize {
        self.capacity.saturating_sub(self.admit.available_permits())
    }

    /// Runs `f` on a blocking thread once a slot is free.
    ///
    /// # Errors
    /// `503 overloaded` when the pool and its queue are full; `500 internal` if `f`
    /// panics.
    pub async fn run<T, F>(&self, f: F) -> Result<T, Error>
    where
        F: FnOnce() -> T + Send + 'static,
        T: Send + 'static,
    {
        let admitted = self.admit.clone().try_acquire_owned().map_err(|_| {
            Error::overloaded(
                format!("too many {} requests in progress; retry later", self.name),
                self.retry_after_s,
            )
        })?;
        let running = self
            .run
            .clone()
            .acquire_owned()
            .await
            .map_err(Error::internal)?;
        // The permits move into the closure: a request dropped mid-way keeps its slot
        // until the work has noticed its cancel flag and returned.
        tokio::task::spawn_blocking(move || {
            let _slots = (admitted, running);
            f()
        })
        .await
        .map_err(|e| Error::internal(format!("{} task failed: {e}", self.name)))
    }
}

/// Sets its flag when dropped: the cancel flag of work done for one request.
#[derive(Debug, Default)]
pub struct CancelOnDrop(pub Arc<AtomicBool>);

impl CancelOnDrop {
    /// A fresh, unset flag.
    pub fn new() -> Self {
        Self::default()
    }

    /// The shared flag, for a [`armplan_core::termination::Termination`].
    pub fn flag(&self) -> Arc<AtomicBool> {
        self.0.clone()
    }
}

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dropping_the_guard_sets_the_flag() {
        let guard = CancelOnDrop::new();
        let flag = guard.flag();
        assert!(!flag.load(Ordering::Relaxed));
        drop(guard);
        assert!(flag.load(Ordering::Relaxed));
    }

    #[tokio::test]
    async fn a_full_pool_refuses_at_once() {
        let pool = Arc::new(Pool::new("test", 1, 0, 3));
        let (tx, rx) = std::sync::mpsc::channel::<()>();
        let busy = {
            let pool = pool.clone();
            tokio::spawn(async move { pool.run(move || rx.recv().ok()).await })
        };
        while pool.admit.available_permits() > 0 {
            tokio::task::yield_now().await;
        }
        let refused = pool.run(|| ()).await.unwrap_err();
        assert_eq!(refused.code(), armplan_api::ProblemCode::Overloaded);
        assert_eq!(refused.problem().retry_after_s, Some(3));
        tx.send(()).unwrap();
        assert!(busy.await.unwrap().is_ok());
        assert!(pool.run(|| 1).await.is_ok());
    }
}
