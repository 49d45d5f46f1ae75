//! Prepared scenes in memory, keyed by `scene_id`, bounded in bytes, backed by the store.
//!
//! - **Read path.** A hit takes the map's read lock for one look-up, clones an
//!   `Arc<Prepared>` (no table is copied) and bumps the entry's last-use tick (an atomic).
//!   No lock is ever held across an `.await`.
//! - **Single flight.** The first request for a scene that is not in memory inserts a
//!   `Building` entry and spawns one preparation task; every concurrent request for the
//!   same id subscribes to that task's result (a `watch` channel) and waits for it,
//!   bounded by its own `wait`: past it the answer is `503 build_timeout` with
//!   `Retry-After` and the build goes on.
//! - **Preparation.** The task takes a slot of the build pool (bounded concurrency;
//!   admission is refused with `503 overloaded` when the running and queued builds reach
//!   `build_concurrency + build_queue`), then on a blocking thread tries the store and, on
//!   a miss or a bad file, builds. A built roadmap is published first and written to the
//!   store afterwards ([`Cache::flush`] waits for those writes).
//! - **Failure.** A failed build is reported to every waiter (`422 scene_failed`) and
//!   kept for `GET /v1/scenes/{id}`, but it does not poison the id: the next request for
//!   the scene starts a new build. A cancelled (deleted) or panicked build leaves no trace.
//!   At most [`MAX_FAILED`] failures are remembered, holding at most
//!   [`MAX_FAILED_DEFINITION_BYTES`] of scene definitions; the oldest are forgotten first.
//! - **Definitions.** Every entry (building, ready, failed) keeps the scene's canonical
//!   wire form (`SceneInput::canonical`, shared), which `GET /v1/scenes/{id}` answers;
//!   a scene known only to the store is answered from its `.scene.json`.
//! - **Budget.** Publishing a roadmap evicts least-recently-used ready scenes until the
//!   prepared bytes fit the budget; the evicted ones stay in the store. A scene whose
//!   store write is still running is not evicted (the writer holds its memory anyway).
//!   (Scenes whose tables alone exceed the budget are refused before any work, in
//!   `convert`.)
//! - **Deletion.** `DELETE` removes the scene from memory and marks a running store write
//!   (the writer then deletes what it wrote), waits for that write to end, deletes the
//!   store's files, then drops a roadmap that a concurrent request loaded from those
//!   files meanwhile (a load that publishes later finds the files gone and is refused).
//!   When `DELETE` answers, neither memory nor the store holds the scene, and nothing
//!   read from the store before it can bring it back; a build from a scene posted while
//!   the `DELETE` ran is that request's own and stays. The work runs on its own task, so a
//!   client that hangs up mid-`DELETE` does not leave it half done.
//! - **Build threads.** Builds run on their own rayon pool at a lower CPU priority
//!   ([`BUILD_NICENESS`]).

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, RwLock};
use std::time::{Duration, Instant};

use armplan_api::{self as wire, BuildState, CacheOutcome, ProblemCode, SceneStatus};
use armplan_core::planner::{PrepareError, Prepared};
use armplan_core::roadmap::BuildError;
use armplan_core::termination::Termination;
use tokio::sync::{Semaphore, watch};

use crate::convert::{self, SceneInput};
use crate::error::Error;
use crate::metrics::{CacheEvent, Metrics};
use crate::store::{self, Store};

/// Failed builds remembered for status reports.
pub const MAX_FAILED: usize = 1024;

/// Bytes of scene definitions (estimated by [`definition_bytes`]) that the remembered
/// failures may hold together: a failure keeps its scene for `GET /v1/scenes/{id}`, and a
/// failed scene, unlike a ready one, is not bounded by the cache budget.
pub const MAX_FAILED_DEFINITION_BYTES: u64 = 64 << 20;

/// Niceness of the build threads (Linux; 0 is the default, 19 the lowest). Builds run on
/// their own thread pool, one thread per core, at this lower priority: they take the CPU
/// that plans leave, so a build in progress does not stretch the latency of plans on
/// prepared scenes (the soak's criterion: p99 within 3x of the unloaded value).
pub const BUILD_NICENESS: i32 = 10;

/// The pool that runs builds (see [`BUILD_NICENESS`]); `None` (the global pool, normal
/// priority) if it cannot be made.
fn build_pool() -> Option<Arc<rayon::ThreadPool>> {
    rayon::ThreadPoolBuilder::new()
        .thread_name(|i| format!("armplan-build-{i}"))
        .start_handler(|_| lower_priority())
        .build()
        .map(Arc::new)
        .map_err(
            |e| tracing::warn!(error = %e, "no build thread pool; builds run at normal priority"),
        )
        .ok()
}

/// Lowers the calling thread's priority to [`BUILD_NICENESS`].
fn lower_priority() {
    use thread_priority::{ThreadPriority, ThreadPriorityValue};
    // The crate maps its 0..=99 onto niceness 19..=-20: 22 is niceness 10.
    let value = ThreadPriorityValue::try_from(22u8).expect("22 is in 0..=99");
    if let Err(e) =
        thread_priority::set_current_thread_priority(ThreadPriority::Crossplatform(value))
    {
        tracing::warn!(error = ?e, "could not lower the priority of a build thread");
    }
}

/// What a preparation produced: the prepared scene and where it came from.
type Outcome = Result<(Arc<Prepared>, CacheOutcome), Error>;

struct Ready {
    prepared: Arc<Prepared>,
    /// The scene's canonical wire form (its definition for `GET`).
    scene: Arc<wire::Scene>,
    /// Read from the store (not built): what a `DELETE` that raced the read drops.
    loaded: bool,
    bytes: u64,
    last_used: AtomicU64,
}

struct Flight {
    result: watch::Sender<Option<Outcome>>,
    cancel: Arc<AtomicBool>,
    /// The scene's canonical wire form.
    scene: Arc<wire::Scene>,
}

enum Entry {
    Ready(Arc<Ready>),
    Building(Arc<Flight>),
    Failed {
        problem: wire::Problem,
        at: Instant,
        /// The scene's canonical wire form, and its estimated size.
        scene: Arc<wire::Scene>,
        bytes: u64,
    },
}

#[derive(Default)]
struct Inner {
    entries: HashMap<String, Entry>,
    bytes: u64,
    ready: usize,
}

/// Sizes of the build pool.
#[derive(Clone, Copy, Debug)]
pub struct BuildLimits {
    /// Builds running at once.
    pub concurrency: usize,
    /// Builds waiting for a slot.
    pub queue: usize,
    /// `Retry-After` of `503` answers (seconds).
    pub retry_after_s: u64,
    /// Injected faults (debug builds only).
    pub faults: crate::config::Faults,
}

/// The cache (see the module documentation).
pub struct Cache {
    inner: RwLock<Inner>,
    budget: u64,
    store: Option<Arc<Store>>,
    metrics: Arc<Metrics>,
    limits: BuildLimits,
    slots: Arc<Semaphore>,
    tick: AtomicU64,
    /// Preparations admitted and not finished (queued or running).
    pending: AtomicUsize,
    /// Preparations holding a build slot.
    running: AtomicUsize,
    /// Store writes in progress.
    saving: AtomicUsize,
    /// Scenes whose store write is in progress. Entered under the `inner` write lock
    /// that publishes the roadmap, so a `DELETE` sees either no roadmap or this entry.
    writes: Mutex<HashMap<String, Write>>,
    /// The build threads.
    pool: Option<Arc<rayon::ThreadPool>>,
}

/// A store write in progress.
struct Write {
    /// Deleted meanwhile: the writer deletes what it wrote.
    deleted: bool,
    /// Becomes `true` (or closed) when the writer is done, files deleted if `deleted`.
    done: watch::Receiver<bool>,
}

/// A scene's state in the cache or the store.
pub enum Lookup {
    /// Prepared (in memory, or in the store with these statistics).
    Ready(wire::SceneStats),
    /// Being prepared.
    Building,
    /// The last build failed.
    Failed(wire::Problem),
}

impl Cache {
    /// An empty cache of `budget` bytes over `store` (none: memory only).
    pub fn new(
        budget: u64,
        store: Option<Arc<Store>>,
        metrics: Arc<Metrics>,
        limits: BuildLimits,
    ) -> Arc<Self> {
        Arc::new(Self {
            inner: RwLock::default(),
            budget,
            store,
            metrics,
            slots: Arc::new(Semaphore::new(limits.concurrency.max(1))),
            limits,
            tick: AtomicU64::new(0),
            pending: AtomicUsize::new(0),
            running: AtomicUsize::new(0),
            saving: AtomicUsize::new(0),
            writes: Mutex::default(),
            pool: build_pool(),
        })
    }

    fn read(&self) -> std::sync::RwLockReadGuard<'_, Inner> {
        self.inner.read().unwrap_or_else(|e| e.into_inner())
    }

    fn write(&self) -> std::sync::RwLockWriteGuard<'_, Inner> {
        self.inner.write().unwrap_or_else(|e| e.into_inner())
    }

    fn touch(&self, r: &Ready) -> Arc<Prepared> {
        r.last_used
            .store(self.tick.fetch_add(1, Ordering::Relaxed), Ordering::Relaxed);
        r.prepared.clone()
    }

    /// The prepared scene `id`, from memory, else from the store (loading, or rebuilding
    /// a bad file), waiting at most `wait` for a preparation.
    ///
    /// # Errors
    /// `404 unknown_scene` when neither memory nor the store knows `id`; otherwise as
    /// [`Cache::get`].
    pub async fn get_id(
        self: &Arc<Self>,
        id: &str,
        wait: Duration,
    ) -> Result<(Arc<Prepared>, CacheOutcome), Error> {
        let waiting = {
            let inner = self.read();
            match inner.entries.get(id) {
                Some(Entry::Ready(r)) => {
                    self.metrics.cache(CacheEvent::Hit);
                    return Ok((self.touch(r), CacheOutcome::Hit));
                }
                Some(Entry::Building(f)) => Some(f.result.subscribe()),
                _ => None,
            }
        };
        if let Some(rx) = waiting {
            return self.wait(id, rx, wait).await;
        }
        let stored = self.stored(id).await?;
        match stored {
            Some(s) => self.get(s.input, wait).await,
            None => {
                self.metrics.cache(CacheEvent::Miss);
                Err(Error::unknown_scene(id))
            }
        }
    }

    /// The store's scene `id` (read off the runtime).
    async fn stored(&self, id: &str) -> Result<Option<store::StoredScene>, Error> {
        let Some(store) = self.store.clone() else {
            return Ok(None);
        };
        if !store::valid_id(id) {
            return Ok(None);
        }
        let id = id.to_owned();
        tokio::task::spawn_blocking(move || store.scene(&id))
            .await
            .map_err(Error::internal)
    }

    /// The prepared `input` scene: a hit, or a preparation (started by this call or
    /// joined), waited for at most `wait`.
    ///
    /// # Errors
    /// `503 overloaded` when the build pool is full, `503 build_timeout` past `wait`,
    /// `422 scene_failed` when the build fails, `404 unknown_scene` when the scene was
    /// deleted during its build.
    pub async fn get(
        self: &Arc<Self>,
        input: SceneInput,
        wait: Duration,
    ) -> Result<(Arc<Prepared>, CacheOutcome), Error> {
        let id = input.scene.hash().id();
        {
            let inner = self.read();
            if let Some(Entry::Ready(r)) = inner.entries.get(&id) {
                self.metrics.cache(CacheEvent::Hit);
                return Ok((self.touch(r), CacheOutcome::Hit));
            }
        }
        let rx = match self.start(&id, input)? {
            Started::Ready(p) => return Ok((p, CacheOutcome::Hit)),
            Started::Waiting(rx) => rx,
        };
        self.wait(&id, rx, wait).await
    }

    /// Starts preparing `input` unless it is ready or being prepared; never waits.
    ///
    /// # Errors
    /// `503 overloaded` when the build pool is full.
    pub fn ensure(self: &Arc<Self>, input: SceneInput) -> Result<Lookup, Error> {
        let id = input.scene.hash().id();
        match self.start(&id, input)? {
            Started::Ready(p) => Ok(Lookup::Ready(convert::stats(p.roadmap().stats()))),
            Started::Waiting(_) => Ok(Lookup::Building),
        }
    }

    async fn wait(
        &self,
        id: &str,
        mut rx: watch::Receiver<Option<Outcome>>,
        wait: Duration,
    ) -> Result<(Arc<Prepared>, CacheOutcome), Error> {
        let done = tokio::time::timeout(wait, rx.wait_for(Option::is_some)).await;
        match done {
            Ok(Ok(outcome)) => outcome
                .clone()
                .unwrap_or_else(|| Err(Error::internal("empty build result"))),
            Ok(Err(_)) => Err(Error::internal(format!(
                "the preparation of {id} ended without a result"
            ))),
            Err(_) => Err(Error::Unavailable {
                code: ProblemCode::BuildTimeout,
                detail: format!(
                    "scene {id} is still being prepared after {} ms; the build goes on",
                    wait.as_millis()
                ),
                retry_after_s: self.limits.retry_after_s,
            }),
        }
    }

    fn start(self: &Arc<Self>, id: &str, input: SceneInput) -> Result<Started, Error> {
        let flight = {
            let mut inner = self.write();
            match inner.entries.get(id) {
                Some(Entry::Ready(r)) => {
                    self.metrics.cache(CacheEvent::Hit);
                    return Ok(Started::Ready(self.touch(r)));
                }
                Some(Entry::Building(f)) => return Ok(Started::Waiting(f.result.subscribe())),
                _ => {}
            }
            self.metrics.cache(CacheEvent::Miss);
            let capacity = self.limits.concurrency.max(1) + self.limits.queue;
            if self.pending.load(Ordering::Relaxed) >= capacity {
                return Err(Error::overloaded(
                    format!("{capacity} scene builds are running or queued; retry later"),
                    self.limits.retry_after_s,
                ));
            }
            self.pending.fetch_add(1, Ordering::Relaxed);
            let (tx, _) = watch::channel(None);
            let flight = Arc::new(Flight {
                result: tx,
                cancel: Arc::new(AtomicBool::new(false)),
                scene: input.canonical.clone(),
            });
            inner
                .entries
                .insert(id.to_owned(), Entry::Building(flight.clone()));
            flight
        };
        let rx = flight.result.subscribe();
        let cache = self.clone();
        let id = id.to_owned();
        tokio::spawn(async move { cache.prepare(id, input, flight).await });
        Ok(Started::Waiting(rx))
    }

    /// The preparation task of one flight.
    async fn prepare(self: Arc<Self>, id: String, input: SceneInput, flight: Arc<Flight>) {
        let started = Instant::now();
        let outcome = match self.slots.clone().acquire_owned().await {
            Ok(slot) => {
                self.running.fetch_add(1, Ordering::Relaxed);
                let store = self.store.clone();
                let scene = input.scene.clone();
                let cancel = flight.cancel.clone();
                let faults = self.limits.faults;
                let pool = self.pool.clone();
                let joined = tokio::task::spawn_blocking(move || {
                    let _slot = slot;
                    let work = move || {
                        if cfg!(debug_assertions)
                            && faults.panic_on_seed == Some(scene.params().seed)
                        {
                            panic!(
                                "injected fault: a build of seed {} panics",
                                scene.params().seed
                            );
                        }
                        prepare_blocking(store.as_deref(), scene, cancel)
                    };
                    // On the build pool; a panic there comes back here, and on to the
                    // join handle.
                    match pool {
                        Some(pool) => pool.install(work),
                        None => work(),
                    }
                })
                .await;
                self.running.fetch_sub(1, Ordering::Relaxed);
                joined.unwrap_or_else(|e| {
                    Err(Failure::Internal(format!("the build task failed: {e}")))
                })
            }
            Err(e) => Err(Failure::Internal(e.to_string())),
        };
        let elapsed = started.elapsed();
        let mut write_done = None;
        let result: Outcome = {
            let mut inner = self.write();
            let ours = matches!(inner.entries.get(&id),
                Some(Entry::Building(f)) if Arc::ptr_eq(f, &flight));
            // Loaded from files that a `DELETE` has removed since: deleted, not ready
            // (checked under the lock that `Cache::forget` takes after the removal).
            let vanished = matches!(&outcome, Ok((_, CacheOutcome::Loaded)))
                && self
                    .store
                    .as_ref()
                    .is_some_and(|s| !s.scene_path(&id).exists());
            match outcome {
                Ok((prepared, how)) if ours && !vanished => {
                    let bytes = prepared.bytes() as u64;
                    let prepared = Arc::new(prepared);
                    inner.entries.insert(
                        id.clone(),
                        Entry::Ready(Arc::new(Ready {
                            prepared: prepared.clone(),
                            scene: flight.scene.clone(),
                            loaded: how == CacheOutcome::Loaded,
                            bytes,
                            last_used: AtomicU64::new(self.tick.fetch_add(1, Ordering::Relaxed)),
                        })),
                    );
                    inner.bytes += bytes;
                    inner.ready += 1;
                    self.evict(&mut inner, &id);
                    self.metrics.cache_size(inner.bytes, inner.ready);
                    if how == CacheOutcome::Built && self.store.is_some() {
                        let (tx, done) = watch::channel(false);
                        write_done = Some(tx);
                        lock(&self.writes).insert(
                            id.clone(),
                            Write {
                                deleted: false,
                                done,
                            },
                        );
                    }
                    Ok((prepared, how))
                }
                Ok(_) | Err(Failure::Cancelled) => {
                    if ours {
                        inner.entries.remove(&id);
                    }
                    Err(Error::field(
                        ProblemCode::UnknownScene,
                        "scene_id",
                        format!("scene {id} was deleted while it was being prepared"),
                    ))
                }
                Err(Failure::Build(detail)) => {
                    let error = Error::client(ProblemCode::SceneFailed, detail);
                    if ours {
                        inner.entries.insert(
                            id.clone(),
                            Entry::Failed {
                                problem: error.problem(),
                                at: Instant::now(),
                                bytes: definition_bytes(&flight.scene),
                                scene: flight.scene.clone(),
                            },
                        );
                        forget_old_failures(&mut inner);
                    }
                    Err(error)
                }
                Err(Failure::Internal(cause)) => {
                    if ours {
                        inner.entries.remove(&id);
                    }
                    Err(Error::internal(cause))
                }
            }
        };
        // Counted as saving before it stops counting as pending, so `flush` sees no gap.
        let to_save = match &result {
            Ok((p, CacheOutcome::Built)) => self.store.clone().map(|s| (s, p.clone())),
            _ => None,
        };
        if to_save.is_some() {
            self.saving.fetch_add(1, Ordering::Relaxed);
        }
        self.pending.fetch_sub(1, Ordering::Relaxed);
        let label = match &result {
            Ok((_, CacheOutcome::Loaded)) => "loaded",
            Ok(_) => "built",
            Err(e) if e.code() == ProblemCode::SceneFailed => "failed",
            Err(e) if e.code() == ProblemCode::UnknownScene => "cancelled",
            Err(_) => "error",
        };
        self.metrics.build(label, elapsed);
        match &result {
            Ok((_, how)) => {
                tracing::info!(scene_id = %id, source = ?how, ms = elapsed.as_millis() as u64, "scene prepared");
            }
            Err(e) => tracing::warn!(scene_id = %id, error = %e, "scene preparation failed"),
        }
        flight.result.send_replace(Some(result));
        if let Some((store, prepared)) = to_save {
            let canonical = input.canonical;
            let cache = self.clone();
            let written = id.clone();
            let joined = tokio::task::spawn_blocking(move || {
                store.save(&canonical, prepared.scene(), prepared.roadmap());
                // Deleted while we wrote: the DELETE may have found no file yet.
                let deleted = lock(&cache.writes)
                    .remove(&written)
                    .is_some_and(|w| w.deleted);
                if deleted {
                    store.remove(&written);
                }
                // Wakes a DELETE waiting for this write (dropping it would too).
                if let Some(tx) = write_done {
                    tx.send_replace(true);
                }
            })
            .await;
            if let Err(e) = joined {
                tracing::error!(scene_id = %id, error = %e, "the store write failed");
            }
            self.saving.fetch_sub(1, Ordering::Relaxed);
        }
    }

    fn evict(&self, inner: &mut Inner, keep: &str) {
        let writing = lock(&self.writes);
        while inner.bytes > self.budget {
            let victim = inner
                .entries
                .iter()
                .filter(|(k, _)| k.as_str() != keep)
                // Not while its store write runs: the writer holds its memory anyway, and
                // until the files are complete a request by id could not find it.
                .filter(|(k, _)| !writing.contains_key(k.as_str()))
                .filter_map(|(k, e)| match e {
                    Entry::Ready(r) => Some((r.last_used.load(Ordering::Relaxed), k.clone())),
                    _ => None,
                })
                .min();
            let Some((_, key)) = victim else { break };
            if let Some(Entry::Ready(r)) = inner.entries.remove(&key) {
                inner.bytes -= r.bytes;
                inner.ready -= 1;
                self.metrics.cache(CacheEvent::Eviction);
                tracing::info!(scene_id = %key, bytes = r.bytes, "evicted from memory");
            }
        }
    }

    /// The state of scene `id` and its definition (canonical wire form): memory first,
    /// then the store (without loading the roadmap).
    pub async fn lookup(&self, id: &str) -> Result<Option<(Lookup, Arc<wire::Scene>)>, Error> {
        {
            let inner = self.read();
            match inner.entries.get(id) {
                Some(Entry::Ready(r)) => {
                    return Ok(Some((
                        Lookup::Ready(convert::stats(r.prepared.roadmap().stats())),
                        r.scene.clone(),
                    )));
                }
                Some(Entry::Building(f)) => {
                    return Ok(Some((Lookup::Building, f.scene.clone())));
                }
                Some(Entry::Failed { problem, scene, .. }) => {
                    return Ok(Some((Lookup::Failed(problem.clone()), scene.clone())));
                }
                None => {}
            }
        }
        Ok(self
            .stored(id)
            .await?
            .map(|s| (Lookup::Ready(s.stats), s.input.canonical)))
    }

    /// Evicts `id` from memory (cancelling a build in progress) and deletes it from the
    /// store; whether it was known anywhere. Linearisable with the other requests for
    /// `id` (see the module documentation): when it returns, only a request that started
    /// after it can bring the scene back. Runs on its own task, so it completes even if
    /// the caller's future is dropped.
    ///
    /// # Errors
    /// `500 internal` if the task fails (a panic in the store's code).
    pub async fn remove(self: &Arc<Self>, id: &str) -> Result<bool, Error> {
        let cache = self.clone();
        let id = id.to_owned();
        tokio::spawn(async move { cache.remove_now(&id).await })
            .await
            .map_err(Error::internal)?
    }

    async fn remove_now(&self, id: &str) -> Result<bool, Error> {
        let (in_memory, write) = self.forget(id, false);
        if let Some(mut done) = write {
            // Closed (`Err`) means the writer is gone, which is done too.
            let _ = done.wait_for(|d| *d).await;
        }
        let in_store = match self.store.clone() {
            Some(store) if store::valid_id(id) => {
                let id = id.to_owned();
                tokio::task::spawn_blocking(move || store.remove(&id))
                    .await
                    .map_err(Error::internal)?
            }
            _ => false,
        };
        // A request that read the files before they went may have published what it
        // loaded: drop it. (One that publishes later sees the files gone.) A roadmap
        // built from a request's own scene since the first look stays: that request
        // came after this DELETE began.
        let (again, _) = self.forget(id, true);
        Ok(in_memory || in_store || again)
    }

    /// Removes `id` from memory (cancelling a build) and marks its store write deleted;
    /// whether it was known, and the write's completion to wait for. With `loaded_only`,
    /// removes only a ready roadmap that was read from the store, and marks nothing.
    fn forget(&self, id: &str, loaded_only: bool) -> (bool, Option<watch::Receiver<bool>>) {
        let mut inner = self.write();
        if loaded_only && !matches!(inner.entries.get(id), Some(Entry::Ready(r)) if r.loaded) {
            return (false, None);
        }
        let known = match inner.entries.remove(id) {
            Some(Entry::Ready(r)) => {
                inner.bytes -= r.bytes;
                inner.ready -= 1;
                self.metrics.cache_size(inner.bytes, inner.ready);
                true
            }
            Some(Entry::Building(f)) => {
                f.cancel.store(true, Ordering::Relaxed);
                true
            }
            Some(Entry::Failed { .. }) => true,
            None => false,
        };
        // Its store write still running (in memory or not): the writer deletes what it
        // wrote.
        let write = lock(&self.writes).get_mut(id).map(|w| {
            w.deleted = true;
            w.done.clone()
        });
        (known || write.is_some(), write)
    }

    /// Scenes prepared in memory.
    pub fn ready_count(&self) -> usize {
        self.read().ready
    }

    /// Preparations holding a build slot.
    pub fn builds_running(&self) -> usize {
        self.running.load(Ordering::Relaxed)
    }

    /// Preparations admitted and not finished (running or waiting for a build slot).
    pub fn builds_pending(&self) -> usize {
        self.pending.load(Ordering::Relaxed)
    }

    /// Roadmaps being written to the store now.
    pub fn store_writes(&self) -> usize {
        self.saving.load(Ordering::Relaxed)
    }

    /// Bytes of prepared scenes in memory.
    pub fn bytes(&self) -> u64 {
        self.read().bytes
    }

    /// Cancels every build in progress (shutdown).
    pub fn cancel_builds(&self) {
        for e in self.read().entries.values() {
            if let Entry::Building(f) = e {
                f.cancel.store(true, Ordering::Relaxed);
            }
        }
    }

    /// Waits until no preparation is pending and no store write is in progress, or
    /// `timeout` passes; whether it got there. (Polls every 10 ms: it serves shutdown and
    /// tests, not the request path.)
    pub async fn flush(&self, timeout: Duration) -> bool {
        let deadline = Instant::now() + timeout;
        loop {
            if self.pending.load(Ordering::Relaxed) == 0 && self.saving.load(Ordering::Relaxed) == 0
            {
                return true;
            }
            if Instant::now() >= deadline {
                return false;
            }
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

enum Started {
    Ready(Arc<Prepared>),
    Waiting(watch::Receiver<Option<Outcome>>),
}

enum Failure {
    Build(String),
    Cancelled,
    Internal(String),
}

/// Forgets the oldest failures while more than [`MAX_FAILED`] are remembered or their
/// definitions take more than [`MAX_FAILED_DEFINITION_BYTES`]. (Runs after a failure is
/// recorded, so the newest one is forgotten only if it alone is over the bound.)
fn forget_old_failures(inner: &mut Inner) {
    let mut failed: Vec<(Instant, String, u64)> = inner
        .entries
        .iter()
        .filter_map(|(k, e)| match e {
            Entry::Failed { at, bytes, .. } => Some((*at, k.clone(), *bytes)),
            _ => None,
        })
        .collect();
    let mut count = failed.len();
    let mut bytes: u64 = failed.iter().map(|f| f.2).sum();
    if count <= MAX_FAILED && bytes <= MAX_FAILED_DEFINITION_BYTES {
        return;
    }
    failed.sort();
    for (_, key, b) in failed {
        if count <= MAX_FAILED && bytes <= MAX_FAILED_DEFINITION_BYTES {
            break;
        }
        inner.entries.remove(&key);
        count -= 1;
        bytes -= b;
    }
}

/// Heap bytes a wire scene takes, roughly (its obstacles' points and triangles, its DH
/// rows): what bounds the definitions that remembered failures hold.
pub fn definition_bytes(scene: &wire::Scene) -> u64 {
    use std::mem::size_of;
    let robot = match &scene.robot {
        wire::Robot::Preset(name) => name.len(),
        wire::Robot::Dh(dh) => {
            dh.joints.len() * size_of::<wire::DhJoint>()
                + match &dh.link_radius {
                    wire::LinkRadius::Uniform(_) => 0,
                    wire::LinkRadius::PerLink(r) => r.len() * size_of::<f64>(),
                }
        }
    };
    let obstacles: usize = scene
        .obstacles
        .iter()
        .map(|o| {
            size_of::<wire::Obstacle>()
                + match o {
                    wire::Obstacle::Convex { points } => points.len() * size_of::<wire::Point>(),
                    wire::Obstacle::Mesh {
                        vertices,
                        triangles,
                    } => {
                        vertices.len() * size_of::<wire::Point>()
                            + triangles.len() * size_of::<[u32; 3]>()
                    }
                    _ => 0,
                }
        })
        .sum();
    (size_of::<wire::Scene>() + robot + obstacles) as u64
}

/// Store first, then build (blocking).
fn prepare_blocking(
    store: Option<&Store>,
    scene: armplan_core::scene::Scene,
    cancel: Arc<AtomicBool>,
) -> Result<(Prepared, CacheOutcome), Failure> {
    if let Some(store) = store
        && let Some(roadmap) = store.load(&scene)
    {
        match Prepared::from_roadmap(scene.clone(), roadmap) {
            Ok(p) => return Ok((p, CacheOutcome::Loaded)),
            Err(e) => tracing::warn!(scene_id = %scene.hash().id(), error = %e,
                "the stored roadmap does not fit its scene; rebuilding"),
        }
    }
    let term = Termination::never().with_cancel(cancel.clone());
    match Prepared::build(scene, &term) {
        Ok(p) => Ok((p, CacheOutcome::Built)),
        Err(_) if cancel.load(Ordering::Relaxed) => Err(Failure::Cancelled),
        Err(PrepareError::Build(BuildError::Cancelled)) => Err(Failure::Cancelled),
        Err(e @ PrepareError::Build(BuildError::Graph(_) | BuildError::Tables(_))) => {
            Err(Failure::Internal(e.to_string()))
        }
        Err(e) => Err(Failure::Build(e.to_string())),
    }
}

/// The wire status of `id` in `state`, without its definition (`scene: None`).
pub fn status(id: &str, lookup: Lookup) -> SceneStatus {
    match lookup {
        Lookup::Ready(stats) => SceneStatus {
            scene_id: id.to_owned(),
            status: BuildState::Ready,
            stats: Some(stats),
            error: None,
            scene: None,
        },
        Lookup::Building => SceneStatus {
            scene_id: id.to_owned(),
            status: BuildState::Building,
            stats: None,
            error: None,
            scene: None,
        },
        Lookup::Failed(problem) => SceneStatus {
            scene_id: id.to_owned(),
            status: BuildState::Failed,
            stats: None,
            error: Some(problem),
            scene: None,
        },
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

    #[test]
    fn failures_are_forgotten_oldest_first_by_count_and_by_definition_bytes() {
        let scene = Arc::new(wire::Scene {
            robot: wire::Robot::Preset(wire::PI_5DOF.to_owned()),
            obstacles: Vec::new(),
            roadmap: wire::RoadmapParams::default(),
        });
        let t0 = Instant::now();
        let failed = |ms: u64, bytes: u64| Entry::Failed {
            problem: Error::client(ProblemCode::SceneFailed, "no samples").problem(),
            at: t0 + Duration::from_millis(ms),
            scene: scene.clone(),
            bytes,
        };
        let mut inner = Inner::default();
        for i in 0..=MAX_FAILED as u64 {
            inner.entries.insert(i.to_string(), failed(i, 1));
            forget_old_failures(&mut inner);
        }
        assert_eq!(inner.entries.len(), MAX_FAILED);
        assert!(!inner.entries.contains_key("0"), "the oldest went first");
        // One large definition: older failures go until the bytes fit again.
        inner.entries.insert(
            "big".into(),
            failed(10_000, MAX_FAILED_DEFINITION_BYTES - 10),
        );
        forget_old_failures(&mut inner);
        assert_eq!(
            inner.entries.len(),
            11,
            "10 one-byte failures and the big one"
        );
        assert!(inner.entries.contains_key("big") && inner.entries.contains_key("1015"));
        assert!(!inner.entries.contains_key("1014"));
        // A definition over the bound alone is not remembered (nor, first, any older one).
        inner.entries.insert(
            "huge".into(),
            failed(20_000, MAX_FAILED_DEFINITION_BYTES + 1),
        );
        forget_old_failures(&mut inner);
        assert!(inner.entries.is_empty());
    }

    #[test]
    fn definition_bytes_grow_with_the_obstacles() {
        let mut scene = wire::Scene {
            robot: wire::Robot::Preset(wire::PI_5DOF.to_owned()),
            obstacles: Vec::new(),
            roadmap: wire::RoadmapParams::default(),
        };
        let empty = definition_bytes(&scene);
        scene.obstacles.push(wire::Obstacle::Mesh {
            vertices: vec![[0.0; 3]; 1000],
            triangles: vec![[0, 1, 2]; 1000],
        });
        assert!(definition_bytes(&scene) >= empty + 1000 * (24 + 12));
    }

    #[test]
    fn builds_run_at_a_lower_priority() {
        let Some(normal) = niceness() else {
            return; // not Linux
        };
        let pool = build_pool().expect("a build pool");
        assert_eq!(pool.current_num_threads(), rayon::current_num_threads());
        let in_pool = pool.install(|| rayon::broadcast(|_| niceness().unwrap()));
        assert!(
            in_pool.iter().all(|&n| n == BUILD_NICENESS.max(normal)),
            "{in_pool:?}"
        );
        assert_eq!(
            niceness(),
            Some(normal),
            "the caller's priority is untouched"
        );
    }
}
