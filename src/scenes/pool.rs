//! The build pool: bounded admission, a few build slots, and low-priority build threads.
//!
//! - **Admission.** At most `concurrency + queue` preparations are admitted (running or
//!   waiting for a slot); past that [`BuildPool::admit`] refuses, which the service
//!   answers `503 overloaded`. An [`Admission`] counts until it is dropped.
//! - **Lanes.** Builds estimated small ([`super::cost`]) run in their own lane with one
//!   slot; the rest share `concurrency` slots. So a large build (minutes) never holds
//!   up a small one (milliseconds) posted after it. Each preparation runs on a blocking
//!   thread that hands the CPU work to the build threads.
//! - **Build threads.** Their own rayon pool, one thread per core, at a lower CPU priority
//!   ([`BUILD_NICENESS`]): they take the CPU that plans leave, so a build in progress does
//!   not stretch the latency of plans on prepared scenes.
//! - **Faults.** Debug builds can be told to panic in a build ([`Faults`]), to test that
//!   a panic is contained.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use tokio::sync::Semaphore;

use super::cost::Lane;
use crate::config::Faults;

/// Niceness of the build threads (Linux; 0 is the default, 19 the lowest).
pub const BUILD_NICENESS: i32 = 10;

/// Sizes of the build pool.
#[derive(Clone, Copy, Debug)]
pub struct BuildLimits {
    /// Large builds running at once (small builds have a lane of their own).
    pub concurrency: usize,
    /// Builds waiting for a slot.
    pub queue: usize,
    /// `Retry-After` of `503` answers (seconds).
    pub retry_after_s: u64,
    /// Injected faults (debug builds only).
    pub faults: Faults,
    /// A build's time budget: it is refused when estimated longer, and stopped when it
    /// runs longer.
    pub budget: std::time::Duration,
}

/// The pool (see the module documentation).
pub struct BuildPool {
    slots: Arc<Semaphore>,
    small_slots: Arc<Semaphore>,
    capacity: usize,
    pending: Arc<AtomicUsize>,
    running: AtomicUsize,
    faults: Faults,
    threads: Option<Arc<rayon::ThreadPool>>,
    /// The background tables: one at a time, on threads of their own at the lowest
    /// priority, at most [`MAX_TABLES_QUEUED`] waiting.
    tables_slot: Arc<Semaphore>,
    tables_queued: Arc<AtomicUsize>,
    /// Tickets handed to background table jobs, in order.
    tables_issued: AtomicUsize,
    tables_threads: Option<Arc<rayon::ThreadPool>>,
}

/// Background table computations that may wait for their slot. The newest win: a job
/// that reaches the slot after more than this many newer jobs were queued gives up (its
/// scene keeps answering by graph search until it is prepared again), so a burst of scene
/// changes computes the tables of the latest ones, not of the first.
pub const MAX_TABLES_QUEUED: usize = 4;

/// Niceness of the background tables' threads: below the builds', so that a scene being
/// prepared (milliseconds, a request waiting) takes the CPU from tables (a second).
pub const TABLES_NICENESS: i32 = 19;

/// One admitted preparation; it stops counting when dropped.
pub struct Admission(Arc<AtomicUsize>);

impl Drop for Admission {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::Relaxed);
    }
}

impl BuildPool {
    /// A pool of `limits`.
    pub fn new(limits: &BuildLimits) -> Self {
        let concurrency = limits.concurrency.max(1);
        Self {
            slots: Arc::new(Semaphore::new(concurrency)),
            small_slots: Arc::new(Semaphore::new(1)),
            capacity: concurrency + limits.queue,
            pending: Arc::default(),
            running: AtomicUsize::new(0),
            faults: limits.faults,
            threads: build_threads(),
            tables_slot: Arc::new(Semaphore::new(1)),
            tables_queued: Arc::default(),
            tables_issued: AtomicUsize::new(0),
            tables_threads: threads("armplan-tables", 0),
        }
    }

    /// Runs `work` (a scene's all-pairs tables) in the background lane: one at a time, on
    /// the tables threads. `None` when it was given up: more than [`MAX_TABLES_QUEUED`]
    /// newer jobs were queued while it waited.
    ///
    /// # Errors
    /// As [`Self::run`].
    pub async fn run_tables<T: Send + 'static>(
        &self,
        work: impl FnOnce() -> T + Send + 'static,
    ) -> Option<Result<T, String>> {
        let ticket = self.tables_issued.fetch_add(1, Ordering::AcqRel);
        self.tables_queued.fetch_add(1, Ordering::AcqRel);
        let slot = self.tables_slot.clone().acquire_owned().await;
        self.tables_queued.fetch_sub(1, Ordering::AcqRel);
        let newer = self.tables_issued.load(Ordering::Acquire) - ticket - 1;
        if newer > MAX_TABLES_QUEUED {
            return None;
        }
        let slot = match slot {
            Ok(slot) => slot,
            Err(e) => return Some(Err(e.to_string())),
        };
        let threads = self.tables_threads.clone();
        let joined = tokio::task::spawn_blocking(move || {
            let _slot = slot;
            match threads {
                Some(pool) => pool.install(work),
                None => work(),
            }
        })
        .await;
        Some(joined.map_err(|e| format!("the tables task failed: {e}")))
    }

    /// Admits one more preparation, or refuses it with the pool's capacity when
    /// `concurrency + queue` are admitted already (whichever lane they run in). Call it under the lock that records
    /// the preparation, so that two admissions cannot both take the last place.
    ///
    /// # Errors
    /// The capacity, when full.
    pub fn admit(&self) -> Result<Admission, usize> {
        if self.pending.load(Ordering::Relaxed) >= self.capacity {
            return Err(self.capacity);
        }
        self.pending.fetch_add(1, Ordering::Relaxed);
        Ok(Admission(self.pending.clone()))
    }

    /// Runs `work` in a build slot of `lane` on the build threads, once a slot is free.
    /// `seed` names the build for fault injection.
    ///
    /// # Errors
    /// Why the work produced nothing: it panicked, or the runtime is shutting down.
    pub async fn run<T: Send + 'static>(
        &self,
        lane: Lane,
        seed: u64,
        work: impl FnOnce() -> T + Send + 'static,
    ) -> Result<T, String> {
        let slots = match lane {
            Lane::Small => &self.small_slots,
            Lane::Large => &self.slots,
        };
        let slot = slots
            .clone()
            .acquire_owned()
            .await
            .map_err(|e| e.to_string())?;
        self.running.fetch_add(1, Ordering::Relaxed);
        let faults = self.faults;
        let threads = self.threads.clone();
        let joined = tokio::task::spawn_blocking(move || {
            let _slot = slot;
            let work = move || {
                if cfg!(debug_assertions) && faults.panic_on_seed == Some(seed) {
                    panic!("injected fault: a build of seed {seed} panics");
                }
                work()
            };
            // On the build threads; a panic there comes back here, and on to the join
            // handle.
            match threads {
                Some(pool) => pool.install(work),
                None => work(),
            }
        })
        .await;
        self.running.fetch_sub(1, Ordering::Relaxed);
        joined.map_err(|e| format!("the build task failed: {e}"))
    }

    /// Preparations holding a build slot.
    pub fn running(&self) -> usize {
        self.running.load(Ordering::Relaxed)
    }

    /// Background table jobs waiting for their slot.
    pub fn tables_waiting(&self) -> usize {
        self.tables_queued.load(Ordering::Relaxed)
    }

    /// Preparations admitted and not finished.
    pub fn pending(&self) -> usize {
        self.pending.load(Ordering::Relaxed)
    }
}

/// The build threads (see [`BUILD_NICENESS`]); `None` (the global pool, normal
/// priority) if they cannot be made.
fn build_threads() -> Option<Arc<rayon::ThreadPool>> {
    threads("armplan-build", 22)
}

/// A pool of one thread per core named `name-i` at crate priority `value` (0..=99, which
/// the crate maps onto niceness 19..=-20: 22 is niceness 10, 0 niceness 19).
fn threads(name: &'static str, value: u8) -> Option<Arc<rayon::ThreadPool>> {
    rayon::ThreadPoolBuilder::new()
        .thread_name(move |i| format!("{name}-{i}"))
        .start_handler(move |_| lower_priority(value))
        .build()
        .map(Arc::new)
        .map_err(
            |e| tracing::warn!(error = %e, pool = name, "no thread pool; its work runs at normal priority"),
        )
        .ok()
}

/// Lowers the calling thread's priority to crate priority `value` (see [`threads`]).
fn lower_priority(value: u8) {
    use thread_priority::{ThreadPriority, ThreadPriorityValue};
    let value = ThreadPriorityValue::try_from(value).expect("the value is in 0..=99");
    if let Err(e) =
        thread_priority::set_current_thread_priority(ThreadPriority::Crossplatform(value))
    {
        tracing::warn!(error = ?e, "could not lower the priority of a build thread");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The niceness of the calling thread, from `/proc` (Linux).
    fn niceness() -> Option<i32> {
        let stat = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
        // Fields after the command name: state is field 3, nice field 19.
        let rest = stat.rsplit_once(") ")?.1;
        rest.split(' ').nth(16)?.parse().ok()
    }

    /// A precondition this test cannot do without: fails under CI (`CI` set), where it
    /// must hold; elsewhere says loudly that the test did not run.
    fn require(holds: bool, what: &str) -> bool {
        if !holds {
            assert!(
                std::env::var_os("CI").is_none(),
                "precondition missing in CI: {what}"
            );
            eprintln!("NOT RUN: {what}");
        }
        holds
    }

    #[test]
    fn builds_run_at_a_lower_priority() {
        let normal = niceness();
        if !require(normal.is_some(), "/proc/thread-self/stat is unreadable") {
            return;
        }
        let normal = normal.unwrap_or_default();
        // Already at the build niceness or lower: nothing could be lowered, the check
        // would be vacuous.
        if !require(
            normal < BUILD_NICENESS,
            "the test runs at niceness >= BUILD_NICENESS already",
        ) {
            return;
        }
        let pool = build_threads().expect("a build pool");
        assert_eq!(pool.current_num_threads(), rayon::current_num_threads());
        let in_pool = pool.install(|| rayon::broadcast(|_| niceness().unwrap()));
        assert!(in_pool.iter().all(|&n| n == BUILD_NICENESS), "{in_pool:?}");
        let tables = threads("armplan-tables", 0).expect("a tables pool");
        let in_tables = tables.install(|| rayon::broadcast(|_| niceness().unwrap()));
        assert!(
            in_tables.iter().all(|&n| n == TABLES_NICENESS),
            "{in_tables:?}"
        );
        assert_eq!(
            niceness(),
            Some(normal),
            "the caller's priority is untouched"
        );
    }

    #[test]
    fn admission_is_bounded_and_released_on_drop() {
        let pool = BuildPool::new(&BuildLimits {
            concurrency: 1,
            queue: 1,
            retry_after_s: 1,
            faults: Faults::default(),
            budget: std::time::Duration::from_secs(1),
        });
        let a = pool.admit().unwrap();
        let _b = pool.admit().unwrap();
        assert_eq!(pool.admit().err(), Some(2));
        assert_eq!(pool.pending(), 2);
        drop(a);
        assert!(pool.admit().is_ok());
    }
}
