//! Prepared scenes: in memory, keyed by `scene_id`, bounded in bytes, built once, backed
//! by the store.
//!
//! The facade [`Scenes`] answers four questions: [`Scenes::get`] (the prepared scene,
//! waiting for its preparation), [`Scenes::ensure`] (start preparing, never wait),
//! [`Scenes::lookup`] (its state and definition, without loading) and [`Scenes::remove`]
//! (`DELETE`). Its rooms:
//! - [`registry`]: entries (ready, building, failed), LRU use stamps and eviction against
//!   the byte budget, bounded failure memory. No async, no I/O.
//! - [`flight`]: single flight (one preparation, every concurrent request awaits its
//!   result with its own bound) and the tracker that `flush` waits on.
//! - [`pool`]: admission, build slots, the low-priority build threads, fault injection.
//! - [`writer`]: the store write-behind and its part of the `DELETE` protocol.
//! - [`cost`]: a build's estimated cost, which refuses what cannot finish in the budget
//!   and picks the build's lane.
//! - [`error`]: the domain error, mapped to HTTP in `crate::error`.
//!
//! Behaviour:
//! - **Read path.** A hit takes the registry's read lock for one look-up, clones an
//!   `Arc<Prepared>` (no table is copied) and stamps the entry's last use (an atomic). No
//!   lock is ever held across an `.await`.
//! - **Single flight.** The first request for a scene that is not in memory records a
//!   building entry and spawns one preparation task; concurrent requests for the same id
//!   await that task's result, each bounded by its own `wait`: past it the answer is
//!   [`ScenesError::BuildTimeout`] and the build goes on.
//! - **Preparation.** Admission is refused ([`ScenesError::Overloaded`]) when the running
//!   and queued builds fill the pool; an admitted one waits for a build slot, then on a
//!   blocking thread tries the store and, on a miss or a bad file, builds. A built
//!   roadmap is published first and written to the store afterwards.
//! - **Failure.** A failed build is reported to every waiter ([`ScenesError::Failed`]) and
//!   remembered for `GET` and for plans by id, but it does not poison the id: the next
//!   request that sends the scene starts a new build. A cancelled (deleted) or panicked
//!   build leaves no trace.
//! - **Definitions.** Every entry keeps the scene's canonical wire form (shared), which
//!   `GET /v1/scenes/{id}` answers; a scene known only to the store is answered from its
//!   scene file.
//! - **Budget.** Publishing evicts least-recently-used ready scenes until the bytes fit;
//!   the evicted ones stay in the store. A scene whose store write is still running is
//!   not evicted. The store has its own budget: after each write it deletes its least
//!   recently used scenes, never one being prepared or written. (Scenes whose tables alone exceed the budget are refused before any
//!   work, in `convert`.)
//! - **Deletion.** `DELETE` removes the scene from memory (cancelling a build) and marks
//!   a running store write (the writer then deletes what it wrote), waits for that write
//!   to end, deletes the store's files, then drops a roadmap that a concurrent request
//!   loaded from those files meanwhile (a load that publishes later finds the files gone
//!   and is refused). When `DELETE` answers, neither memory nor the store holds the
//!   scene, and nothing read from the store before it can bring it back; a build from a
//!   scene posted while the `DELETE` ran is that request's own and stays. The work runs on
//!   its own task, so a client that hangs up mid-`DELETE` does not leave it half done.
//! - **Shutdown.** [`Scenes::cancel_builds`], then [`Scenes::flush`] waits (without
//!   polling) until no preparation and no store write is left.

pub mod cost;
pub mod error;
pub mod flight;
pub mod layers;
pub mod pool;
pub mod registry;
pub mod writer;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, RwLock};
use std::time::{Duration, Instant};

use armplan_api::{self as wire, CacheOutcome};
use armplan_core::planner::{PrepareError, Prepared};
use armplan_core::roadmap::BuildError;
use armplan_core::termination::Termination;

pub use error::ScenesError;
pub use pool::{BUILD_NICENESS, BuildLimits};
pub use registry::{ListedState, MAX_FAILED, MAX_FAILED_DEFINITION_BYTES};

use crate::config::Limits;
use crate::convert::{self, SceneInput};
use crate::metrics::{CacheEvent, Metrics};
use crate::store::{self, Store};
use flight::{Flight, Missed, Tracker, Waiter};
use pool::{Admission, BuildPool};
use registry::{Entry, Registry};
use writer::Writer;

/// What a preparation produced: the prepared scene and where it came from.
pub type Outcome = Result<(Arc<Prepared>, CacheOutcome), ScenesError>;

type Building = Flight<Outcome>;

/// A scene's state in memory or the store.
pub enum Lookup {
    /// Prepared (in memory, or in the store with these statistics).
    Ready(wire::SceneStats),
    /// Being prepared.
    Building,
    /// The last build failed ([`ScenesError::Failed`]).
    Failed(ScenesError),
}

/// One scene of [`Scenes::list`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Summary {
    /// Its id.
    pub id: String,
    /// Its state (a scene only in the store is ready).
    pub state: ListedState,
    /// Bytes in memory.
    pub memory_bytes: u64,
    /// Bytes in the store.
    pub store_bytes: u64,
    /// Its last use (or failure), ms since the Unix epoch; `None` while it builds.
    pub used_unix_ms: Option<u64>,
}

/// The prepared scenes (see the module documentation).
pub struct Scenes {
    registry: RwLock<Registry<Prepared, Building>>,
    store: Option<Arc<Store>>,
    metrics: Arc<Metrics>,
    pool: BuildPool,
    writer: Arc<Writer>,
    /// Preparations and store writes in progress (what `flush` waits for).
    work: Tracker,
    retry_after_s: u64,
    budget: Duration,
    /// Held before each store write (a debug-build fault; see [`crate::config::Faults`]).
    write_delay: Option<Duration>,
    /// The robot layers every preparation starts from.
    layers: Arc<layers::Layers>,
    /// Set at shutdown: background tables stop.
    stopping: Arc<AtomicBool>,
}

/// How a request's preparation stands once it has been looked up or started.
enum Started {
    Ready(Arc<Prepared>),
    Waiting(Waiter<Outcome>),
}

/// Why a blocking preparation produced nothing.
enum Failure {
    Build(String),
    Cancelled,
    Internal(String),
}

impl Scenes {
    /// No scenes yet: `budget` bytes of memory over `store` (none: memory only).
    pub fn new(
        budget: u64,
        store: Option<Arc<Store>>,
        metrics: Arc<Metrics>,
        limits: BuildLimits,
    ) -> Arc<Self> {
        // The robot layers take their share of the memory budget; the scenes the rest.
        let scene_budget = layers::scene_budget(budget);
        let layer_budget = budget - scene_budget;
        Arc::new(Self {
            registry: RwLock::new(Registry::new(scene_budget)),
            store,
            metrics,
            pool: BuildPool::new(&limits),
            writer: Arc::default(),
            work: Tracker::default(),
            retry_after_s: limits.retry_after_s,
            budget: limits.budget,
            write_delay: limits
                .faults
                .store_write_delay_ms
                .filter(|_| cfg!(debug_assertions))
                .map(Duration::from_millis),
            layers: Arc::new(layers::Layers::new(layers::DEFAULT_CAPACITY, layer_budget)),
            stopping: Arc::default(),
        })
    }

    fn read(&self) -> std::sync::RwLockReadGuard<'_, Registry<Prepared, Building>> {
        self.registry.read().unwrap_or_else(|e| e.into_inner())
    }

    fn write(&self) -> std::sync::RwLockWriteGuard<'_, Registry<Prepared, Building>> {
        self.registry.write().unwrap_or_else(|e| e.into_inner())
    }

    fn hit_counted(&self, prepared: Arc<Prepared>) -> (Arc<Prepared>, CacheOutcome) {
        self.metrics.cache(CacheEvent::Hit);
        (prepared, CacheOutcome::Hit)
    }

    /// The prepared scene `id` if it is ready in memory (a hit, counted), without waiting
    /// or loading.
    pub fn hit(&self, id: &str) -> Option<(Arc<Prepared>, CacheOutcome)> {
        let prepared = self.read().hit(id)?;
        Some(self.hit_counted(prepared))
    }

    /// The prepared scene `id`, from memory, else from the store (loading, or rebuilding
    /// a bad file), waiting at most `wait` for a preparation.
    ///
    /// # Errors
    /// [`ScenesError::Unknown`] when neither memory nor the store knows `id`,
    /// [`ScenesError::Failed`] when its last build failed; otherwise as [`Scenes::get`].
    pub async fn get_id(self: &Arc<Self>, id: &str, wait: Duration) -> Outcome {
        let waiter = {
            let registry = self.read();
            match registry.get(id) {
                Some(Entry::Ready(_)) => {
                    if let Some(p) = registry.hit(id) {
                        return Ok(self.hit_counted(p));
                    }
                    None
                }
                Some(Entry::Building { flight, .. }) => Some(flight.waiter()),
                Some(Entry::Failed { reason, .. }) => {
                    return Err(ScenesError::Failed {
                        id: id.to_owned(),
                        reason: reason.clone(),
                    });
                }
                None => None,
            }
        };
        if let Some(w) = waiter {
            return self.wait(id, w, wait).await;
        }
        match self.stored(id).await? {
            Some((input, _)) => self.get(input, wait).await,
            None => {
                self.metrics.cache(CacheEvent::Miss);
                Err(ScenesError::Unknown { id: id.to_owned() })
            }
        }
    }

    /// The store's scene `id`, validated (read off the runtime).
    async fn stored(
        &self,
        id: &str,
    ) -> Result<Option<(SceneInput, wire::SceneStats)>, ScenesError> {
        let Some(store) = self.store.clone() else {
            return Ok(None);
        };
        if !store::valid_id(id) {
            return Ok(None);
        }
        let id = id.to_owned();
        tokio::task::spawn_blocking(move || {
            let stored = store.scene(&id)?;
            // Limits may have changed since the scene was stored: only the core's own
            // bounds apply to what the store already holds.
            let unbounded = Limits::unbounded();
            match convert::scene(&stored.scene, "", &unbounded, u64::MAX) {
                Ok(input) if input.scene.hash().id() == id => Some((input, stored.stats)),
                Ok(_) => {
                    store.reject(
                        &id,
                        "the scene hashes to another id (written by another version?)",
                    );
                    None
                }
                Err(e) => {
                    store.reject(&id, &format!("the stored scene is invalid: {e}"));
                    None
                }
            }
        })
        .await
        .map_err(|e| ScenesError::Internal(e.to_string()))
    }

    /// The prepared `input` scene: a hit, or a preparation (started by this call or
    /// joined), waited for at most `wait`.
    ///
    /// # Errors
    /// [`ScenesError::Overloaded`] when the build pool is full,
    /// [`ScenesError::BuildTimeout`] past `wait`, [`ScenesError::Failed`] when the build
    /// fails, [`ScenesError::Deleted`] when the scene was deleted during its build.
    pub async fn get(self: &Arc<Self>, input: SceneInput, wait: Duration) -> Outcome {
        let id = input.scene.hash().id();
        if let Some(p) = self.read().hit(&id) {
            return Ok(self.hit_counted(p));
        }
        match self.start(&id, input)? {
            Started::Ready(p) => Ok((p, CacheOutcome::Hit)),
            Started::Waiting(w) => self.wait(&id, w, wait).await,
        }
    }

    /// Starts preparing `input` unless it is ready or being prepared; never waits.
    ///
    /// # Errors
    /// [`ScenesError::Overloaded`] when the build pool is full.
    pub fn ensure(self: &Arc<Self>, input: SceneInput) -> Result<Lookup, ScenesError> {
        let id = input.scene.hash().id();
        match self.start(&id, input)? {
            Started::Ready(p) => Ok(Lookup::Ready(convert::stats(p.roadmap().stats()))),
            Started::Waiting(_) => Ok(Lookup::Building),
        }
    }

    async fn wait(&self, id: &str, waiter: Waiter<Outcome>, wait: Duration) -> Outcome {
        match waiter.wait(wait).await {
            Ok(outcome) => outcome,
            Err(Missed::TimedOut) => Err(ScenesError::BuildTimeout {
                id: id.to_owned(),
                waited_ms: wait.as_millis(),
                retry_after_s: self.retry_after_s,
            }),
            Err(Missed::Abandoned) => Err(ScenesError::Internal(format!(
                "the preparation of {id} ended without a result"
            ))),
        }
    }

    fn start(self: &Arc<Self>, id: &str, input: SceneInput) -> Result<Started, ScenesError> {
        let (flight, admission) = {
            let mut registry = self.write();
            match registry.get(id) {
                Some(Entry::Ready(_)) => {
                    if let Some(p) = registry.hit(id) {
                        self.metrics.cache(CacheEvent::Hit);
                        return Ok(Started::Ready(p));
                    }
                }
                Some(Entry::Building { flight, .. }) => {
                    return Ok(Started::Waiting(flight.waiter()));
                }
                _ => {}
            }
            self.metrics.cache(CacheEvent::Miss);
            let admission = self
                .pool
                .admit()
                .map_err(|capacity| ScenesError::Overloaded {
                    capacity,
                    retry_after_s: self.retry_after_s,
                })?;
            let flight = Arc::new(Building::new());
            registry.start(id, flight.clone(), input.canonical.clone());
            (flight, admission)
        };
        let waiter = flight.waiter();
        let scenes = self.clone();
        let id = id.to_owned();
        let token = self.work.token();
        tokio::spawn(async move {
            scenes.prepare(id, input, flight, admission).await;
            drop(token);
        });
        Ok(Started::Waiting(waiter))
    }

    /// The preparation task of one flight: build (or load), publish, then write.
    async fn prepare(
        self: Arc<Self>,
        id: String,
        input: SceneInput,
        flight: Arc<Building>,
        admission: Admission,
    ) {
        let started = Instant::now();
        let store = self.store.clone();
        let scene = input.scene.clone();
        let cancel = flight.cancel_flag();
        let seed = scene.params().seed;
        let lane = cost::lane(cost::estimate_ms(&input.canonical));
        let budget = self.budget;
        let layers = self.layers.clone();
        let outcome = self
            .pool
            .run(lane, seed, move || {
                prepare_blocking(store.as_deref(), &layers, scene, cancel, budget)
            })
            .await
            .unwrap_or_else(|e| Err(Failure::Internal(e)));
        let elapsed = started.elapsed();
        let (result, pending) = self.publish(&id, &input, &flight, outcome);
        drop(admission);
        let label = match &result {
            Ok((_, CacheOutcome::Loaded)) => "loaded",
            Ok(_) => "built",
            Err(e) => e.build_label(),
        };
        self.metrics.build(label, elapsed);
        match &result {
            Ok((_, how)) => {
                tracing::info!(scene_id = %id, source = ?how, ms = elapsed.as_millis() as u64, "scene prepared");
            }
            Err(e) => tracing::warn!(scene_id = %id, error = %e, "scene preparation failed"),
        }
        let to_save = match (&result, pending, &self.store) {
            (Ok((p, CacheOutcome::Built)), Some(pending), Some(store)) => {
                Some((pending, p.clone(), store.clone()))
            }
            _ => None,
        };
        let untabled = match &result {
            Ok((p, _)) if !p.roadmap().has_tables() => Some(p.clone()),
            _ => None,
        };
        flight.finish(result);
        // The tables, in the background: answers search the graph until they are ready.
        let tabled = match untabled {
            Some(p) => self.tables(&id, p).await,
            None => None,
        };
        let to_save = to_save.map(|(pending, p, store)| (pending, tabled.unwrap_or(p), store));
        if let Some((pending, prepared, store)) = to_save {
            let canonical = input.canonical;
            let (written, gone) = (store.clone(), id.clone());
            let scenes = self.clone();
            let delay = self.write_delay;
            let save = move || {
                if let Some(delay) = delay {
                    std::thread::sleep(delay);
                }
                let id = prepared.scene().hash().id();
                // Without its tables (they failed or were skipped) it is not stored.
                if prepared.roadmap().has_tables() {
                    let stats = convert::stats(prepared.roadmap().stats());
                    written.save(&canonical, prepared.scene(), prepared.roadmap(), &stats);
                }
                // Within the store's budget, sparing this scene and those being prepared
                // (a load racing the deletion would read as a `DELETE`) or written.
                written.evict(|k| k == id || scenes.in_flight(k));
            };
            let remove = move || {
                store.remove(&gone);
            };
            if let Err(e) = self.writer.write(pending, save, remove).await {
                tracing::error!(scene_id = %id, error = %e, "the store write failed");
            }
        }
    }

    /// Computes the tables of `prepared` (scene `id`, published without them) in the
    /// background lane and puts the result in its place; the tabled scene, or `None` when
    /// they were given up (newer scenes queued theirs), stopped (shutdown, build budget) or the
    /// scene left memory meanwhile.
    async fn tables(&self, id: &str, prepared: Arc<Prepared>) -> Option<Arc<Prepared>> {
        let started = Instant::now();
        let term = Termination::never()
            .with_cancel(self.stopping.clone())
            .with_deadline(started + self.budget);
        let work = prepared.clone();
        let outcome = self.pool.run_tables(move || work.with_tables(&term)).await;
        let tabled = match outcome {
            None => {
                self.metrics.build("tables_skipped", started.elapsed());
                tracing::info!(scene_id = %id, "background tables given up: newer scenes queued theirs");
                return None;
            }
            Some(Ok(Ok(p))) => Arc::new(p),
            Some(Ok(Err(e))) => {
                self.metrics.build("tables_stopped", started.elapsed());
                tracing::info!(scene_id = %id, error = %e, "background tables stopped");
                return None;
            }
            Some(Err(e)) => {
                self.metrics.build("tables_stopped", started.elapsed());
                tracing::warn!(scene_id = %id, error = %e, "background tables failed");
                return None;
            }
        };
        let bytes = tabled.bytes() as u64;
        let mut registry = self.write();
        let writer = &self.writer;
        let evicted = registry.upgrade(id, &prepared, tabled.clone(), bytes, |k| {
            k == id || writer.is_writing(k)
        })?;
        for (key, bytes) in evicted {
            self.metrics.cache(CacheEvent::Eviction);
            tracing::info!(scene_id = %key, bytes, "evicted from memory");
        }
        self.metrics
            .cache_size(registry.bytes(), registry.ready_count());
        drop(registry);
        if let Some(scene_layer) = tabled.scene_layer() {
            self.layers.remember(tabled.scene(), scene_layer.clone());
        }
        self.metrics.build("tables", started.elapsed());
        tracing::info!(scene_id = %id, ms = started.elapsed().as_millis() as u64, "tables ready");
        Some(tabled)
    }

    /// Records the end of a preparation in the registry; the result for the waiters, and
    /// the store write to carry out (a roadmap built and published, with a store).
    fn publish(
        &self,
        id: &str,
        input: &SceneInput,
        flight: &Arc<Building>,
        outcome: Result<(Prepared, CacheOutcome), Failure>,
    ) -> (Outcome, Option<writer::Pending>) {
        let mut registry = self.write();
        let ours = registry.is_building_by(id, flight);
        // Loaded from files that a `DELETE` has removed since: deleted, not ready
        // (checked under the lock that `Scenes::forget` takes after the removal; a load
        // needs both files, so a missing scene file now means they went meanwhile).
        let vanished = matches!(&outcome, Ok((_, CacheOutcome::Loaded)))
            && self
                .store
                .as_ref()
                .is_some_and(|s| !s.scene_path(id).exists());
        let deleted = || ScenesError::Deleted { id: id.to_owned() };
        match outcome {
            Ok((prepared, how)) if ours && !vanished => {
                let bytes = prepared.bytes() as u64;
                let prepared = Arc::new(prepared);
                let writer = &self.writer;
                let evicted = registry.publish(
                    id,
                    prepared.clone(),
                    input.canonical.clone(),
                    how == CacheOutcome::Loaded,
                    bytes,
                    // Not while its store write runs: the writer holds its memory anyway,
                    // and until the files are complete a request by id could not find it.
                    |k| writer.is_writing(k),
                );
                for (key, bytes) in evicted {
                    self.metrics.cache(CacheEvent::Eviction);
                    tracing::info!(scene_id = %key, bytes, "evicted from memory");
                }
                self.metrics
                    .cache_size(registry.bytes(), registry.ready_count());
                let pending = (how == CacheOutcome::Built && self.store.is_some())
                    .then(|| self.writer.begin(id));
                (Ok((prepared, how)), pending)
            }
            Ok(_) | Err(Failure::Cancelled) => {
                if ours {
                    registry.remove(id);
                }
                (Err(deleted()), None)
            }
            Err(Failure::Build(reason)) => {
                if ours {
                    registry.fail(id, reason.clone(), input.canonical.clone(), Instant::now());
                }
                let id = id.to_owned();
                (Err(ScenesError::Failed { id, reason }), None)
            }
            Err(Failure::Internal(cause)) => {
                if ours {
                    registry.remove(id);
                }
                (Err(ScenesError::Internal(cause)), None)
            }
        }
    }

    /// The state of scene `id` and its definition (canonical wire form): memory first,
    /// then the store (without loading the roadmap).
    ///
    /// # Errors
    /// [`ScenesError::Internal`] if the store's read task fails.
    pub async fn lookup(
        &self,
        id: &str,
    ) -> Result<Option<(Lookup, Arc<wire::Scene>)>, ScenesError> {
        {
            let registry = self.read();
            match registry.get(id) {
                Some(Entry::Ready(r)) => {
                    let stats = convert::stats(r.prepared.roadmap().stats());
                    return Ok(Some((Lookup::Ready(stats), r.scene.clone())));
                }
                Some(Entry::Building { scene, .. }) => {
                    return Ok(Some((Lookup::Building, scene.clone())));
                }
                Some(Entry::Failed { reason, scene, .. }) => {
                    let failed = ScenesError::Failed {
                        id: id.to_owned(),
                        reason: reason.clone(),
                    };
                    return Ok(Some((Lookup::Failed(failed), scene.clone())));
                }
                None => {}
            }
        }
        Ok(self
            .stored(id)
            .await?
            .map(|(input, stats)| (Lookup::Ready(stats), input.canonical)))
    }

    /// At most `limit` of the scenes known in memory or in the store, by id, starting
    /// after `after`; and whether more follow. A scene in memory reports its state there
    /// (and its store bytes, if stored); one only in the store is ready. `O(n log n)` for
    /// `n` known scenes.
    pub fn list(&self, after: Option<&str>, limit: usize) -> (Vec<Summary>, bool) {
        let mut all: std::collections::BTreeMap<String, Summary> = self
            .store
            .as_ref()
            .map(|s| s.list())
            .unwrap_or_default()
            .into_iter()
            .map(|l| {
                let summary = Summary {
                    id: l.id.clone(),
                    state: ListedState::Ready,
                    memory_bytes: 0,
                    store_bytes: l.bytes,
                    used_unix_ms: Some(l.used_unix_ms),
                };
                (l.id, summary)
            })
            .collect();
        for l in self.read().list() {
            let e = all.entry(l.id.clone()).or_insert(Summary {
                id: l.id,
                state: l.state,
                memory_bytes: 0,
                store_bytes: 0,
                used_unix_ms: None,
            });
            e.state = l.state;
            e.memory_bytes = l.bytes;
            e.used_unix_ms = match (e.used_unix_ms, l.used_unix_ms) {
                (Some(a), Some(b)) => Some(a.max(b)),
                (a, b) => b.or(a).filter(|_| l.state != ListedState::Building),
            };
        }
        let mut page: Vec<Summary> = all
            .into_values()
            .filter(|s| after.is_none_or(|a| s.id.as_str() > a))
            .take(limit.saturating_add(1))
            .collect();
        let more = page.len() > limit;
        page.truncate(limit);
        (page, more)
    }

    /// Evicts `id` from memory (cancelling a build in progress) and deletes it from the
    /// store; whether it was known anywhere. Linearisable with the other requests for
    /// `id` (see the module documentation): when it returns, only a request that started
    /// after it can bring the scene back. Runs on its own task, so it completes even if
    /// the caller's future is dropped.
    ///
    /// # Errors
    /// [`ScenesError::Internal`] if the task fails (a panic in the store's code).
    pub async fn remove(self: &Arc<Self>, id: &str) -> Result<bool, ScenesError> {
        let scenes = self.clone();
        let id = id.to_owned();
        tokio::spawn(async move { scenes.remove_now(&id).await })
            .await
            .map_err(|e| ScenesError::Internal(e.to_string()))?
    }

    async fn remove_now(&self, id: &str) -> Result<bool, ScenesError> {
        let (in_memory, write) = self.forget(id, false);
        if let Some(done) = write {
            done.wait().await;
        }
        let in_store = match self.store.clone() {
            Some(store) if store::valid_id(id) => {
                let id = id.to_owned();
                tokio::task::spawn_blocking(move || store.remove(&id))
                    .await
                    .map_err(|e| ScenesError::Internal(e.to_string()))?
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
    /// whether it was known, and the write's end to wait for. With `loaded_only`, removes
    /// only a ready roadmap that was read from the store, and marks nothing.
    fn forget(&self, id: &str, loaded_only: bool) -> (bool, Option<writer::Done>) {
        let mut registry = self.write();
        if loaded_only && !matches!(registry.get(id), Some(Entry::Ready(r)) if r.loaded) {
            return (false, None);
        }
        let known = match registry.remove(id) {
            Some(Entry::Ready(_)) => {
                self.metrics
                    .cache_size(registry.bytes(), registry.ready_count());
                true
            }
            Some(Entry::Building { flight, .. }) => {
                flight.cancel();
                true
            }
            Some(Entry::Failed { .. }) => true,
            None => false,
        };
        // Its store write still running (in memory or not): the writer deletes what it
        // wrote.
        let write = self.writer.mark_deleted(id);
        (known || write.is_some(), write)
    }

    /// Whether `id` is being prepared or written to the store.
    fn in_flight(&self, id: &str) -> bool {
        matches!(self.read().get(id), Some(Entry::Building { .. })) || self.writer.is_writing(id)
    }

    /// Scenes prepared in memory.
    pub fn ready_count(&self) -> usize {
        self.read().ready_count()
    }

    /// Preparations holding a build slot.
    pub fn builds_running(&self) -> usize {
        self.pool.running()
    }

    /// Preparations admitted and not finished (running or waiting for a build slot).
    pub fn builds_pending(&self) -> usize {
        self.pool.pending()
    }

    /// Roadmaps being written to the store now.
    pub fn store_writes(&self) -> usize {
        self.writer.running()
    }

    /// Bytes of prepared scenes in memory.
    pub fn bytes(&self) -> u64 {
        self.read().bytes()
    }

    /// Cancels every build in progress (shutdown).
    pub fn cancel_builds(&self) {
        self.stopping.store(true, Ordering::Relaxed);
        for f in self.read().flights() {
            f.cancel();
        }
    }

    /// Waits until no preparation and no store write is in progress, or `timeout`
    /// passes; whether it got there.
    pub async fn flush(&self, timeout: Duration) -> bool {
        self.work.idle(timeout).await
    }
}

/// Store first, then the robot layer (cached, else built) and the scene layer over it
/// (blocking; the tables follow in the background), stopped past `budget`.
fn prepare_blocking(
    store: Option<&Store>,
    layers: &layers::Layers,
    scene: armplan_core::scene::Scene,
    cancel: Arc<AtomicBool>,
    budget: Duration,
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
    let started = Instant::now();
    let term = Termination::never()
        .with_cancel(cancel.clone())
        .with_deadline(started + budget);
    let prepared = layers.get(&scene, &term).and_then(|start| {
        let parent = start.parent.as_deref();
        let p = Prepared::from_layer(scene.clone(), start.layer, parent, &term)?;
        if let Some(scene_layer) = p.scene_layer() {
            layers.remember(&scene, scene_layer.clone());
        }
        Ok(p)
    });
    match prepared {
        Ok(p) => Ok((p, CacheOutcome::Built)),
        Err(_) if cancel.load(Ordering::Relaxed) => Err(Failure::Cancelled),
        Err(PrepareError::Build(BuildError::Cancelled)) if started.elapsed() >= budget => {
            Err(Failure::Build(format!(
                "the build ran past this service's build budget of {} ms and was stopped",
                budget.as_millis()
            )))
        }
        Err(PrepareError::Build(BuildError::Cancelled)) => Err(Failure::Cancelled),
        Err(
            e @ PrepareError::Build(
                BuildError::Graph(_) | BuildError::Tables(_) | BuildError::Incomplete,
            ),
        ) => Err(Failure::Internal(e.to_string())),
        Err(e) => Err(Failure::Build(e.to_string())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper scene at `samples` samples, validated (also the layer cache's tests').
    pub(super) fn paper(samples: usize) -> SceneInput {
        let wire: wire::Scene = serde_json::from_value(serde_json::json!({
            "robot": "pi-5dof",
            "obstacles": [{"type": "box", "center": [6.5, 15.5, 9.0], "size": [10, 13, 10]}],
            "roadmap": {"samples": samples, "seed": 1}
        }))
        .unwrap();
        convert::scene(&wire, "", &Limits::default(), u64::MAX).unwrap()
    }

    #[test]
    fn a_build_past_its_budget_is_stopped_and_fails_naming_the_budget() {
        let cancel = Arc::new(AtomicBool::new(false));
        match prepare_blocking(
            None,
            &layers::Layers::new(1, u64::MAX),
            paper(300).scene,
            cancel,
            Duration::ZERO,
        ) {
            Err(Failure::Build(reason)) => {
                assert!(reason.contains("build budget of 0 ms"), "{reason}");
            }
            Err(Failure::Cancelled | Failure::Internal(_)) => panic!("not a budget failure"),
            Ok(_) => panic!("a zero budget let the build finish"),
        }
        let cancel = Arc::new(AtomicBool::new(false));
        let built = prepare_blocking(
            None,
            &layers::Layers::new(1, u64::MAX),
            paper(100).scene,
            cancel,
            Duration::from_secs(600),
        );
        assert!(matches!(built, Ok((_, CacheOutcome::Built))));
    }

    #[test]
    fn a_cancelled_build_is_cancelled_not_failed() {
        let cancel = Arc::new(AtomicBool::new(true));
        let r = prepare_blocking(
            None,
            &layers::Layers::new(1, u64::MAX),
            paper(300).scene,
            cancel,
            Duration::ZERO,
        );
        assert!(matches!(r, Err(Failure::Cancelled)));
    }
}
