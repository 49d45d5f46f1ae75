//! Service configuration: the `armplan serve` flags (each also read from an `ARMPLAN_*`
//! environment variable) and the request limits they set.
//!
//! [`Config::default`] is what `armplan serve` runs with when nothing is given, so tests and
//! the binary share one set of defaults.

use std::path::PathBuf;
use std::time::Duration;

use clap::builder::BoolishValueParser;
use clap::{ArgAction, Args, ValueEnum};

/// One GiB.
const GIB: u64 = 1 << 30;

/// Default byte budget of the store ([`Config::store_bytes`]).
pub const DEFAULT_STORE_BYTES: u64 = 20 * GIB;

/// Bounds on what one request may ask for. Each exceeded bound is a `422 limit_exceeded`
/// (or `413 body_too_large` for the body) naming the field at fault.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Largest request body (bytes).
    pub body_bytes: usize,
    /// Most `roadmap.samples` a scene may ask for.
    pub samples: usize,
    /// Most obstacles in a scene.
    pub obstacles: usize,
    /// Most triangles of a mesh obstacle, and most vertices of a mesh or points of a
    /// convex obstacle.
    pub mesh_triangles: usize,
    /// Most queries in a batch.
    pub batch: usize,
    /// Largest `options.wait_ms` (and `wait_ms` query parameter).
    pub wait_ms: u64,
    /// Largest `options.timeout_ms`.
    pub timeout_ms: u64,
    /// Largest `limit` of a roadmap export (points).
    pub export_points: usize,
    /// A build's time budget (ms): a scene whose build is estimated longer is refused
    /// before any work (`422 limit_exceeded`), and a build that runs longer is stopped
    /// (`422 scene_failed`).
    pub build_ms: u64,
    /// Largest URDF document (bytes), and largest mesh file of a URDF robot.
    pub urdf_bytes: usize,
    /// Most links (and most joints) of a URDF document.
    pub robot_links: usize,
    /// Most collision geometries of a URDF robot (at most the core's `MAX_SHAPES`).
    pub robot_shapes: usize,
    /// Most triangles (and vertices) of a URDF robot's mesh file.
    pub robot_mesh_triangles: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            body_bytes: 4 << 20,
            samples: 10_000,
            obstacles: 256,
            mesh_triangles: 20_000,
            batch: 256,
            wait_ms: 120_000,
            timeout_ms: 10_000,
            export_points: 30_000,
            build_ms: 120_000,
            urdf_bytes: 4 << 20,
            robot_links: 256,
            robot_shapes: armplan_core::robot::MAX_SHAPES,
            robot_mesh_triangles: 200_000,
        }
    }
}

impl Limits {
    /// No bound of this service, only the core's own: for definitions accepted before
    /// (a stored scene, a prepared scene's robot), which limits set since must not
    /// refuse.
    pub fn unbounded() -> Self {
        Self {
            samples: usize::MAX,
            obstacles: usize::MAX,
            mesh_triangles: usize::MAX,
            build_ms: u64::MAX,
            urdf_bytes: usize::MAX,
            robot_links: usize::MAX,
            robot_shapes: armplan_core::robot::MAX_SHAPES,
            robot_mesh_triangles: usize::MAX,
            ..Self::default()
        }
    }
}

/// Log line format.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum LogFormat {
    /// Human-readable lines.
    #[default]
    Text,
    /// One JSON object per line (for log shippers).
    Json,
}

/// Faults injected on purpose, for the reliability tests (`docs/reliability.md`). Only
/// debug builds act on them: a release build ignores them (and `armplan serve` reads
/// them from the environment only in debug builds).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Faults {
    /// A build of a scene whose `roadmap.seed` is this value panics (environment
    /// `ARMPLAN_FAULT_PANIC_SEED`, debug builds only).
    pub panic_on_seed: Option<u64>,
    /// Every store write waits this many milliseconds before it writes its first file
    /// (environment `ARMPLAN_FAULT_STORE_WRITE_DELAY_MS`, debug builds only): it holds the
    /// write open so a test can `DELETE` the scene in the middle of it, every run.
    pub store_write_delay_ms: Option<u64>,
}

impl Faults {
    /// The faults named by the environment (always none in a release build).
    pub fn from_env() -> Self {
        if !cfg!(debug_assertions) {
            return Self::default();
        }
        Self {
            panic_on_seed: std::env::var("ARMPLAN_FAULT_PANIC_SEED")
                .ok()
                .and_then(|v| v.parse().ok()),
            store_write_delay_ms: std::env::var("ARMPLAN_FAULT_STORE_WRITE_DELAY_MS")
                .ok()
                .and_then(|v| v.parse().ok()),
        }
    }
}

/// How long a connection may take over each part of an exchange, and how many may be
/// open at once (the accept loop of [`crate::serve`] enforces them).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct HttpLimits {
    /// From the first byte of a request to the end of its headers; past it the
    /// connection is closed.
    pub header_read: Duration,
    /// How long a connection may sit idle (no request in progress, no byte of the next
    /// one received) before it is closed; counted from the accept or from the end of the
    /// last answer.
    pub keep_alive: Duration,
    /// From the end of the headers to the last byte of a JSON body; past it the answer
    /// is `408 request_timeout` and the connection is closed.
    pub body_read: Duration,
    /// How long a write of an answer may make no progress (a client that does not read
    /// what it asked for); past it the connection is closed.
    pub write_stall: Duration,
    /// Open connections at most; one accepted past it is answered `503 overloaded` and
    /// closed at once.
    pub max_connections: usize,
}

impl Default for HttpLimits {
    fn default() -> Self {
        Self {
            header_read: Duration::from_secs(10),
            keep_alive: Duration::from_secs(60),
            body_read: Duration::from_secs(30),
            write_stall: Duration::from_secs(30),
            max_connections: 1024,
        }
    }
}

/// Everything the service needs to run.
#[derive(Clone, Debug)]
pub struct Config {
    /// Where prepared roadmaps are stored; `None` keeps them in memory only.
    pub data_dir: Option<PathBuf>,
    /// Byte budget of the in-memory roadmap cache.
    pub cache_bytes: u64,
    /// Byte budget of the store's files: past it, the least recently used stored scenes
    /// are deleted.
    pub store_bytes: u64,
    /// Request bounds.
    pub limits: Limits,
    /// Roadmap builds (and store loads) running at once.
    pub build_concurrency: usize,
    /// Builds allowed to wait for a build slot; past it new builds get `503 overloaded`.
    pub build_queue: usize,
    /// Plan requests (single or batch) computing at once.
    pub plan_concurrency: usize,
    /// Plan requests allowed to wait for a slot; past it `503 overloaded`.
    pub plan_queue: usize,
    /// The `Retry-After` hint of `503` answers (seconds).
    pub retry_after_s: u64,
    /// Injected faults (tests only; ignored by release builds).
    pub faults: Faults,
    /// Connection timeouts and cap.
    pub http: HttpLimits,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            data_dir: None,
            cache_bytes: 4 * GIB,
            store_bytes: DEFAULT_STORE_BYTES,
            limits: Limits::default(),
            build_concurrency: 1,
            build_queue: 16,
            plan_concurrency: default_parallelism() * 2,
            plan_queue: 256,
            retry_after_s: 2,
            faults: Faults::default(),
            http: HttpLimits::default(),
        }
    }
}

fn default_parallelism() -> usize {
    std::thread::available_parallelism().map_or(2, |n| n.get())
}

/// The flags of `armplan serve`. Every flag may also be given by its environment
/// variable; a flag wins over the variable.
#[derive(Args, Clone, Debug)]
pub struct ServeArgs {
    /// Address to listen on: `IP:PORT` or `HOST:PORT` (a host name is resolved; the
    /// first address that binds is used).
    #[arg(long, env = "ARMPLAN_LISTEN", default_value = "127.0.0.1:8080", value_parser = parse_listen)]
    pub listen: String,
    /// Directory of the roadmap store (created if missing). An unwritable directory
    /// degrades the service to memory-only, with a warning.
    #[arg(long, env = "ARMPLAN_DATA_DIR", default_value = "./data")]
    pub data_dir: PathBuf,
    /// Keep prepared roadmaps in memory only (no store). The variable takes `1`/`0`,
    /// `true`/`false`, `yes`/`no`, `on`/`off` (any case).
    #[arg(long, env = "ARMPLAN_NO_STORE", action = ArgAction::SetTrue, value_parser = BoolishValueParser::new())]
    pub no_store: bool,
    /// Byte budget of the in-memory roadmap cache: three quarters for prepared scenes, one
    /// quarter for the robot layers they share (`scenes::layers`). The default, 4 GiB,
    /// holds about twenty-eight paper-size roadmaps (2,000 samples: ~108 MB of tables
    /// each) and leaves most of a 24 GiB machine to builds in flight (a build holds its
    /// tables before they are cached) and to the page cache. A scene whose tables alone
    /// would exceed the scenes' part is refused before any work.
    #[arg(long, env = "ARMPLAN_CACHE_BYTES", default_value_t = 4 * GIB)]
    pub cache_bytes: u64,
    /// Byte budget of the roadmap store on disk. The default, 20 GiB, holds about two
    /// hundred paper-size roadmaps (~96 MB each); past it the least recently used stored
    /// scenes are deleted (a scene also in memory keeps being served from there, and a
    /// scene being prepared or written is never deleted). Deleted scenes are rebuilt when
    /// they are sent again; by id they are unknown.
    #[arg(long, env = "ARMPLAN_STORE_BYTES", default_value_t = DEFAULT_STORE_BYTES)]
    pub store_bytes: u64,
    /// Largest request body (bytes).
    #[arg(long, env = "ARMPLAN_MAX_BODY_BYTES", default_value_t = Limits::default().body_bytes)]
    pub max_body_bytes: usize,
    /// Most roadmap samples per scene.
    #[arg(long, env = "ARMPLAN_MAX_SAMPLES", default_value_t = Limits::default().samples)]
    pub max_samples: usize,
    /// Most obstacles per scene.
    #[arg(long, env = "ARMPLAN_MAX_OBSTACLES", default_value_t = Limits::default().obstacles)]
    pub max_obstacles: usize,
    /// Most triangles (and vertices, or convex points) per mesh obstacle.
    #[arg(long, env = "ARMPLAN_MAX_MESH_TRIANGLES", default_value_t = Limits::default().mesh_triangles)]
    pub max_mesh_triangles: usize,
    /// Most queries per batch.
    #[arg(long, env = "ARMPLAN_MAX_BATCH", default_value_t = Limits::default().batch)]
    pub max_batch: usize,
    /// Largest `wait_ms` a request may ask for (milliseconds).
    #[arg(long, env = "ARMPLAN_MAX_WAIT_MS", default_value_t = Limits::default().wait_ms)]
    pub max_wait_ms: u64,
    /// Largest planning `timeout_ms` a request may ask for (milliseconds).
    #[arg(long, env = "ARMPLAN_MAX_TIMEOUT_MS", default_value_t = Limits::default().timeout_ms)]
    pub max_timeout_ms: u64,
    /// Largest roadmap export `limit` (points).
    #[arg(long, env = "ARMPLAN_MAX_EXPORT_POINTS", default_value_t = Limits::default().export_points)]
    pub max_export_points: usize,
    /// Largest URDF document, and largest mesh file of a URDF robot (bytes).
    #[arg(long, env = "ARMPLAN_MAX_URDF_BYTES", default_value_t = Limits::default().urdf_bytes)]
    pub max_urdf_bytes: usize,
    /// Most links (and joints) of a URDF robot.
    #[arg(long, env = "ARMPLAN_MAX_ROBOT_LINKS", default_value_t = Limits::default().robot_links)]
    pub max_robot_links: usize,
    /// Most collision geometries of a URDF robot (spheres, boxes, cylinders, meshes; at
    /// most 1024).
    #[arg(long, env = "ARMPLAN_MAX_ROBOT_SHAPES", default_value_t = Limits::default().robot_shapes)]
    pub max_robot_shapes: usize,
    /// Most triangles (and vertices) of a URDF robot's mesh file.
    #[arg(long, env = "ARMPLAN_MAX_ROBOT_MESH_TRIANGLES", default_value_t = Limits::default().robot_mesh_triangles)]
    pub max_robot_mesh_triangles: usize,
    /// A build's time budget (milliseconds): a scene whose build is estimated to take
    /// longer is refused before any work (422 limit_exceeded, naming the estimate), and a
    /// build that runs longer is stopped (422 scene_failed).
    #[arg(long, env = "ARMPLAN_MAX_BUILD_MS", default_value_t = Limits::default().build_ms)]
    pub max_build_ms: u64,
    /// Roadmap builds running at once (each build is itself parallel over all cores).
    #[arg(long, env = "ARMPLAN_BUILD_CONCURRENCY", default_value_t = 1)]
    pub build_concurrency: usize,
    /// Builds that may wait for a build slot before new ones are refused (503).
    #[arg(long, env = "ARMPLAN_BUILD_QUEUE", default_value_t = 16)]
    pub build_queue: usize,
    /// Plan requests computing at once (default: twice the cores).
    #[arg(long, env = "ARMPLAN_PLAN_CONCURRENCY")]
    pub plan_concurrency: Option<usize>,
    /// Plan requests that may wait for a slot before new ones are refused (503).
    #[arg(long, env = "ARMPLAN_PLAN_QUEUE", default_value_t = 256)]
    pub plan_queue: usize,
    /// Longest time from a request's first byte to the end of its headers (milliseconds);
    /// past it the connection is closed.
    #[arg(long, env = "ARMPLAN_HEADER_TIMEOUT_MS", default_value_t = millis(HttpLimits::default().header_read))]
    pub header_timeout_ms: u64,
    /// Longest idle time of a connection between requests (milliseconds); past it the
    /// connection is closed.
    #[arg(long, env = "ARMPLAN_KEEP_ALIVE_MS", default_value_t = millis(HttpLimits::default().keep_alive))]
    pub keep_alive_ms: u64,
    /// Longest time to receive a request body (milliseconds); past it the answer is
    /// `408 request_timeout`.
    #[arg(long, env = "ARMPLAN_BODY_TIMEOUT_MS", default_value_t = millis(HttpLimits::default().body_read))]
    pub body_timeout_ms: u64,
    /// Longest time a write of an answer may make no progress (milliseconds): a client
    /// that stops reading its answers is disconnected after it.
    #[arg(long, env = "ARMPLAN_WRITE_TIMEOUT_MS", default_value_t = millis(HttpLimits::default().write_stall))]
    pub write_timeout_ms: u64,
    /// Most open connections; past it a new one is answered `503 overloaded` and closed.
    /// Keep it under the process's open-file limit (`ulimit -n`), which also covers the
    /// store's files.
    #[arg(long, env = "ARMPLAN_MAX_CONNECTIONS", default_value_t = HttpLimits::default().max_connections)]
    pub max_connections: usize,
    /// Log line format.
    #[arg(long, env = "ARMPLAN_LOG_FORMAT", value_enum, default_value_t = LogFormat::Text)]
    pub log_format: LogFormat,
}

impl ServeArgs {
    /// The service configuration these flags describe (zero concurrencies, timeouts and
    /// connection caps count as the smallest value, 1).
    pub fn config(&self) -> Config {
        let d = Config::default();
        Config {
            data_dir: (!self.no_store).then(|| self.data_dir.clone()),
            cache_bytes: self.cache_bytes,
            store_bytes: self.store_bytes,
            limits: Limits {
                body_bytes: self.max_body_bytes,
                samples: self.max_samples,
                obstacles: self.max_obstacles,
                mesh_triangles: self.max_mesh_triangles,
                batch: self.max_batch,
                wait_ms: self.max_wait_ms,
                timeout_ms: self.max_timeout_ms,
                export_points: self.max_export_points,
                build_ms: self.max_build_ms,
                urdf_bytes: self.max_urdf_bytes,
                robot_links: self.max_robot_links,
                robot_shapes: self.max_robot_shapes.min(armplan_core::robot::MAX_SHAPES),
                robot_mesh_triangles: self.max_robot_mesh_triangles,
            },
            build_concurrency: self.build_concurrency.max(1),
            build_queue: self.build_queue,
            plan_concurrency: self.plan_concurrency.unwrap_or(d.plan_concurrency).max(1),
            plan_queue: self.plan_queue,
            retry_after_s: d.retry_after_s,
            faults: Faults::from_env(),
            http: HttpLimits {
                header_read: Duration::from_millis(self.header_timeout_ms.max(1)),
                keep_alive: Duration::from_millis(self.keep_alive_ms.max(1)),
                body_read: Duration::from_millis(self.body_timeout_ms.max(1)),
                write_stall: Duration::from_millis(self.write_timeout_ms.max(1)),
                max_connections: self.max_connections.clamp(1, u32::MAX as usize),
            },
        }
    }
}

const fn millis(d: Duration) -> u64 {
    d.as_secs() * 1000 + d.subsec_millis() as u64
}

/// `--listen`: `IP:PORT`, `[IPv6]:PORT` or `HOST:PORT` with a numeric port. Host names are
/// resolved when the server binds, not here.
///
/// # Errors
/// A message naming the expected form.
fn parse_listen(s: &str) -> Result<String, String> {
    if s.parse::<std::net::SocketAddr>().is_ok() {
        return Ok(s.to_owned());
    }
    let bad =
        || format!("`{s}` is not HOST:PORT (e.g. 127.0.0.1:8080, [::1]:8080, localhost:8080)");
    let (host, port) = s.rsplit_once(':').ok_or_else(bad)?;
    let plain_host = !host.is_empty()
        && host
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'.' || b == b'_');
    if plain_host && port.parse::<u16>().is_ok() {
        Ok(s.to_owned())
    } else {
        Err(bad())
    }
}
