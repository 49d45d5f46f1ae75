//! # armplan: the HTTP service
//!
//! A thin edge over `armplan-core`: requests are parsed into the wire types of
//! `armplan-api`, converted into validated core types in one place, answered from
//! prepared roadmaps, and every failure leaves through one error type as
//! `application/problem+json`. CPU-heavy work (builds, plans, IK, exports) runs on tokio's
//! blocking threads behind bounded pools, so the runtime only parses, routes and
//! serialises.
//!
//! Modules, one concept each:
//! - [`config`]: flags, environment and limits.
//! - [`routes`]: the router, one module per resource.
//! - [`extract`]: the JSON extractor whose rejections are our problems.
//! - [`error`]: the one error type and its one `IntoResponse`.
//! - [`convert`]: wire types to validated core types (and back).
//! - [`scenes`]: prepared scenes: registry (byte budget, LRU, failures), single-flight
//!   builds, the build pool, store write-behind and the `DELETE` protocol.
//! - [`store`]: prepared roadmaps on disk under the data directory.
//! - [`exec`]: bounded blocking pools and cancel-on-drop.
//! - [`metrics`]: the Prometheus registry.
//! - [`telemetry`]: logs, request ids, per-request observation.
//! - [`server`]: the accept loop: connection timeouts, connection cap, shutdown.
//! - [`lock`]: one server process per data directory.
//!
//! ```no_run
//! # async fn run() -> std::io::Result<()> {
//! let state = armplan::AppState::new(armplan::config::Config::default());
//! let listener = tokio::net::TcpListener::bind("127.0.0.1:8080").await?;
//! armplan::serve(listener, state, async { let _ = tokio::signal::ctrl_c().await; }).await
//! # }
//! ```
#![warn(missing_docs)]

pub mod config;
pub mod convert;
pub mod error;
pub mod exec;
pub mod extract;
pub mod lock;
pub mod metrics;
pub mod patch;
pub mod routes;
pub mod scenes;
pub mod server;
pub mod store;
pub mod telemetry;

use std::future::Future;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use armplan_api::CacheOutcome;
use armplan_core::planner::{PlanOutcome, Prepared};

use crate::config::Config;
use crate::convert::SceneRef;
use crate::error::Error;
use crate::exec::Pool;
use crate::metrics::Metrics;
use crate::scenes::{BuildLimits, Scenes};
use crate::store::Store;

/// How long shutdown waits for builds and store writes in progress.
pub const SHUTDOWN_FLUSH: Duration = Duration::from_secs(30);

struct Shared {
    config: Config,
    metrics: Arc<Metrics>,
    scenes: Arc<Scenes>,
    plans: Pool,
    shutting_down: AtomicBool,
}

/// The service's state, shared by every request (cheap to clone).
#[derive(Clone)]
pub struct AppState(Arc<Shared>);

impl AppState {
    /// A service with `config`: opens the store (creating the data directory; an
    /// unusable one degrades to memory-only with a warning) and an empty cache.
    pub fn new(config: Config) -> Self {
        let metrics = Arc::new(Metrics::default());
        let store = config
            .data_dir
            .as_deref()
            .and_then(|dir| Store::open(dir, config.store_bytes, metrics.clone()))
            .map(Arc::new);
        let scenes = Scenes::new(
            config.cache_bytes,
            store,
            metrics.clone(),
            BuildLimits {
                concurrency: config.build_concurrency,
                queue: config.build_queue,
                retry_after_s: config.retry_after_s,
                faults: config.faults,
                budget: Duration::from_millis(config.limits.build_ms),
            },
        );
        let plans = Pool::new(
            "plan",
            config.plan_concurrency,
            config.plan_queue,
            config.retry_after_s,
        );
        Self(Arc::new(Shared {
            config,
            metrics,
            scenes,
            plans,
            shutting_down: AtomicBool::new(false),
        }))
    }

    /// The configuration.
    pub fn config(&self) -> &Config {
        &self.0.config
    }

    /// The metrics registry.
    pub fn metrics(&self) -> &Metrics {
        &self.0.metrics
    }

    /// The prepared scenes.
    pub fn scenes(&self) -> &Arc<Scenes> {
        &self.0.scenes
    }

    /// The pool that runs plans, IK and exports.
    pub fn plans(&self) -> &Pool {
        &self.0.plans
    }

    /// Roadmap builds completed since start (loads from the store not counted).
    pub fn builds_completed(&self) -> u64 {
        self.0.metrics.builds_completed()
    }

    /// Whether shutdown has begun (`/readyz` answers `503`).
    pub fn shutting_down(&self) -> bool {
        self.0.shutting_down.load(Ordering::Relaxed)
    }

    /// Marks the start of shutdown.
    pub fn begin_shutdown(&self) {
        self.0.shutting_down.store(true, Ordering::Relaxed);
    }

    /// The prepared scene a request names (by id or inline), waiting at most `wait`.
    ///
    /// # Errors
    /// The scene's validation errors (fields under `scene.`), `404 unknown_scene`, and
    /// the cache's `503`s and `422 scene_failed`.
    pub async fn prepared(
        &self,
        scene: SceneRef<'_>,
        wait: Duration,
    ) -> Result<(Arc<Prepared>, CacheOutcome), Error> {
        match scene {
            SceneRef::Id(id) => Ok(self.0.scenes.get_id(id, wait).await?),
            SceneRef::Inline(s) => {
                // Validate and hash first; the collision world is built only for a scene
                // that is not ready in memory (one that is was accepted when it entered,
                // and acceptance depends on nothing the hash does not cover), so a hit
                // builds no parry world on this runtime thread.
                let limits = &self.0.config.limits;
                let budget = scenes::layers::scene_budget(self.0.config.cache_bytes);
                let input = convert::scene_hashed(s, "scene", limits, budget)?;
                if let Some(hit) = self.0.scenes.hit(&input.scene.hash().id()) {
                    return Ok(hit);
                }
                convert::accept(&input, "scene")?;
                Ok(self.0.scenes.get(input, wait).await?)
            }
        }
    }

    /// Counts a query's outcome in the metrics.
    pub fn record_plan<T>(&self, result: &Result<T, Error>, outcome: &PlanOutcome) {
        // One source of truth: the outcome names both (a query whose answer is an error
        // is `invalid` with no method, whatever the planner said).
        let (status, method) = match result {
            Err(_) => ("invalid", "none"),
            Ok(_) => (
                outcome.status.name(),
                outcome.method().map_or("none", |m| m.name()),
            ),
        };
        self.0.metrics.plan(
            status,
            method,
            Duration::from_secs_f64(outcome.timing.total.max(0.0) / 1e6),
            u64::from(outcome.stats.motion_checks),
        );
    }
}

/// The service's router over `state` (drive it with `tower::ServiceExt::oneshot` in
/// tests, or serve it with [`serve`]).
pub fn app(state: AppState) -> axum::Router {
    routes::router(state)
}

/// Serves `state` on `listener` until `shutdown` resolves, then stops accepting
/// connections, lets in-flight requests finish, cancels builds nobody waits for any more
/// and waits (at most [`SHUTDOWN_FLUSH`]) for store writes.
///
/// Connections are held to the configuration's [`config::HttpLimits`]: header-read and
/// keep-alive idle timeouts, a body-read deadline, and a cap on open connections (past it
/// a new connection is answered `503 overloaded` and closed); see [`server`].
///
/// # Errors
/// I/O errors of the listener.
pub async fn serve(
    listener: tokio::net::TcpListener,
    state: AppState,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let signal_state = state.clone();
    let app = app(state.clone());
    server::run(
        listener,
        app,
        state.config().http.clone(),
        state.config().retry_after_s,
        async move {
            shutdown.await;
            signal_state.begin_shutdown();
            tracing::info!("shutting down: finishing requests in flight");
        },
    )
    .await?;
    state.scenes().cancel_builds();
    if !state.scenes().flush(SHUTDOWN_FLUSH).await {
        tracing::warn!("builds or store writes were still running at shutdown");
    }
    tracing::info!("stopped");
    Ok(())
}

/// Resolves on ctrl-c or SIGTERM.
pub async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        () = ctrl_c => {},
        () = term => {},
    }
}
