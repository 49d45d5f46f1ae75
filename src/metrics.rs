//! Prometheus metrics: a small hand-written registry (a few counters and histograms do
//! not need an exporter crate) rendered as the text exposition format at `/metrics`.
//!
//! Request metrics are labelled by the matched route *pattern* (`/v1/scenes/{scene_id}`),
//! never by the raw URI, so the label set stays bounded; unrouted requests share the
//! pattern `unmatched`. Locks are held for a map update only, never across an `.await`.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

/// Upper bounds (seconds) of the request latency buckets (from 10 us: `/healthz` and
/// table-path plans answer in tens of microseconds).
const HTTP_BUCKETS: [f64; 19] = [
    0.00001, 0.000025, 0.00005, 0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05,
    0.1, 0.25, 0.5, 1.0, 2.5, 10.0, 30.0,
];
/// Upper bounds (seconds) of the build duration buckets.
const BUILD_BUCKETS: [f64; 12] = [
    0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0, 60.0, 120.0, 300.0,
];
/// Upper bounds (seconds) of the planning time buckets.
const PLAN_BUCKETS: [f64; 12] = [
    0.00005, 0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005, 0.01, 0.05, 0.1, 1.0, 10.0,
];

#[derive(Clone, Debug)]
struct Histogram {
    bounds: &'static [f64],
    counts: Vec<u64>,
    sum: f64,
    count: u64,
}

impl Histogram {
    fn new(bounds: &'static [f64]) -> Self {
        Self {
            bounds,
            counts: vec![0; bounds.len()],
            sum: 0.0,
            count: 0,
        }
    }

    fn observe(&mut self, v: f64) {
        if let Some(i) = self.bounds.iter().position(|&b| v <= b) {
            self.counts[i] += 1;
        }
        self.sum += v;
        self.count += 1;
    }

    fn render(&self, out: &mut String, name: &str, labels: &str) {
        let sep = if labels.is_empty() { "" } else { "," };
        let mut cumulative = 0;
        for (b, c) in self.bounds.iter().zip(&self.counts) {
            cumulative += c;
            let _ = writeln!(out, "{name}_bucket{{{labels}{sep}le=\"{b}\"}} {cumulative}");
        }
        let _ = writeln!(
            out,
            "{name}_bucket{{{labels}{sep}le=\"+Inf\"}} {}",
            self.count
        );
        let braces = |s: &str| {
            if s.is_empty() {
                String::new()
            } else {
                format!("{{{s}}}")
            }
        };
        let _ = writeln!(out, "{name}_sum{} {}", braces(labels), self.sum);
        let _ = writeln!(out, "{name}_count{} {}", braces(labels), self.count);
    }
}

#[derive(Debug)]
struct RouteStats {
    by_status: BTreeMap<u16, u64>,
    latency: Histogram,
}

/// How a cache look-up was served.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CacheEvent {
    /// In memory.
    Hit,
    /// Not in memory (a load or build follows, or the scene is unknown).
    Miss,
    /// A prepared scene was evicted to stay within the byte budget.
    Eviction,
}

/// The registry. One per service, shared by `Arc`.
#[derive(Debug)]
pub struct Metrics {
    routes: Mutex<BTreeMap<(String, String), RouteStats>>,
    cache_hits: AtomicU64,
    cache_misses: AtomicU64,
    cache_evictions: AtomicU64,
    cache_bytes: AtomicU64,
    cache_scenes: AtomicU64,
    builds: Mutex<BTreeMap<&'static str, u64>>,
    build_seconds: Mutex<Histogram>,
    plans: Mutex<BTreeMap<(&'static str, &'static str), u64>>,
    plan_seconds: Mutex<Histogram>,
    motion_checks: AtomicU64,
    store_errors: AtomicU64,
    store_bytes: AtomicU64,
    store_scenes: AtomicU64,
    store_evictions: AtomicU64,
}

impl Default for Metrics {
    fn default() -> Self {
        Self {
            routes: Mutex::default(),
            cache_hits: AtomicU64::new(0),
            cache_misses: AtomicU64::new(0),
            cache_evictions: AtomicU64::new(0),
            cache_bytes: AtomicU64::new(0),
            cache_scenes: AtomicU64::new(0),
            builds: Mutex::default(),
            build_seconds: Mutex::new(Histogram::new(&BUILD_BUCKETS)),
            plans: Mutex::default(),
            plan_seconds: Mutex::new(Histogram::new(&PLAN_BUCKETS)),
            motion_checks: AtomicU64::new(0),
            store_errors: AtomicU64::new(0),
            store_bytes: AtomicU64::new(0),
            store_scenes: AtomicU64::new(0),
            store_evictions: AtomicU64::new(0),
        }
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    // A panic while holding a metrics lock cannot leave a map half-updated in a way that
    // matters: keep counting.
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// Escapes a label value (backslash, quote, newline).
fn escape(v: &str) -> String {
    v.replace('\\', "\\\\")
        .replace('"', "\\\"")
        .replace('\n', "\\n")
}

impl Metrics {
    /// Counts a finished request of `route` (pattern) and `method` with `status`.
    pub fn request(&self, route: &str, method: &str, status: u16, elapsed: Duration) {
        let mut routes = lock(&self.routes);
        let stats = routes
            .entry((route.to_owned(), method.to_owned()))
            .or_insert_with(|| RouteStats {
                by_status: BTreeMap::new(),
                latency: Histogram::new(&HTTP_BUCKETS),
            });
        *stats.by_status.entry(status).or_default() += 1;
        stats.latency.observe(elapsed.as_secs_f64());
    }

    /// Counts a cache event.
    pub fn cache(&self, event: CacheEvent) {
        let c = match event {
            CacheEvent::Hit => &self.cache_hits,
            CacheEvent::Miss => &self.cache_misses,
            CacheEvent::Eviction => &self.cache_evictions,
        };
        c.fetch_add(1, Ordering::Relaxed);
    }

    /// Sets the cache's size gauges.
    pub fn cache_size(&self, bytes: u64, scenes: usize) {
        self.cache_bytes.store(bytes, Ordering::Relaxed);
        self.cache_scenes.store(scenes as u64, Ordering::Relaxed);
    }

    /// Counts a finished build (`outcome`: `built`, `loaded`, `failed`, `cancelled`) and
    /// its duration.
    pub fn build(&self, outcome: &'static str, elapsed: Duration) {
        *lock(&self.builds).entry(outcome).or_default() += 1;
        if outcome == "built" {
            lock(&self.build_seconds).observe(elapsed.as_secs_f64());
        }
    }

    /// Counts a plan outcome (`status`: `found`, `no_path`, `invalid`) by method, its
    /// planning time and the certified motion checks it ran.
    pub fn plan(
        &self,
        status: &'static str,
        method: &'static str,
        elapsed: Duration,
        motion_checks: u64,
    ) {
        self.motion_checks
            .fetch_add(motion_checks, Ordering::Relaxed);
        *lock(&self.plans).entry((status, method)).or_default() += 1;
        lock(&self.plan_seconds).observe(elapsed.as_secs_f64());
    }

    /// Counts a failed store read or write.
    pub fn store_error(&self) {
        self.store_errors.fetch_add(1, Ordering::Relaxed);
    }

    /// Sets the bytes and the number of scenes in the store.
    pub fn store_size(&self, bytes: u64, scenes: usize) {
        self.store_bytes.store(bytes, Ordering::Relaxed);
        self.store_scenes.store(scenes as u64, Ordering::Relaxed);
    }

    /// Counts a stored scene deleted to keep the store within its budget.
    pub fn store_eviction(&self) {
        self.store_evictions.fetch_add(1, Ordering::Relaxed);
    }

    /// Builds that ran to completion (roadmaps computed, not loads).
    pub fn builds_completed(&self) -> u64 {
        lock(&self.builds).get("built").copied().unwrap_or(0)
    }

    /// The Prometheus text exposition.
    pub fn render(&self) -> String {
        let mut out = String::with_capacity(8192);
        family(
            &mut out,
            "armplan_http_requests_total",
            "counter",
            "Requests by route pattern, method and status.",
        );
        let routes = lock(&self.routes);
        for ((route, method), s) in routes.iter() {
            for (status, n) in &s.by_status {
                let _ = writeln!(
                    out,
                    "armplan_http_requests_total{{route=\"{}\",method=\"{}\",status=\"{status}\"}} {n}",
                    escape(route),
                    escape(method)
                );
            }
        }
        family(
            &mut out,
            "armplan_http_request_duration_seconds",
            "histogram",
            "Request latency by route pattern and method.",
        );
        for ((route, method), s) in routes.iter() {
            let labels = format!("route=\"{}\",method=\"{}\"", escape(route), escape(method));
            s.latency
                .render(&mut out, "armplan_http_request_duration_seconds", &labels);
        }
        drop(routes);
        family(
            &mut out,
            "armplan_scene_cache_total",
            "counter",
            "Scene cache look-ups and evictions.",
        );
        for (outcome, c) in [
            ("hit", &self.cache_hits),
            ("miss", &self.cache_misses),
            ("eviction", &self.cache_evictions),
        ] {
            let _ = writeln!(
                out,
                "armplan_scene_cache_total{{outcome=\"{outcome}\"}} {}",
                c.load(Ordering::Relaxed)
            );
        }
        scalar(
            &mut out,
            "armplan_scene_cache_bytes",
            "gauge",
            "Bytes of prepared roadmaps in memory.",
            &self.cache_bytes,
        );
        scalar(
            &mut out,
            "armplan_scene_cache_scenes",
            "gauge",
            "Prepared roadmaps in memory.",
            &self.cache_scenes,
        );
        family(
            &mut out,
            "armplan_builds_total",
            "counter",
            "Scene preparations by outcome (built, loaded from the store, failed, cancelled).",
        );
        for (outcome, n) in lock(&self.builds).iter() {
            let _ = writeln!(out, "armplan_builds_total{{outcome=\"{outcome}\"}} {n}");
        }
        family(
            &mut out,
            "armplan_build_duration_seconds",
            "histogram",
            "Wall time of completed roadmap builds.",
        );
        lock(&self.build_seconds).render(&mut out, "armplan_build_duration_seconds", "");
        family(
            &mut out,
            "armplan_plans_total",
            "counter",
            "Queries by outcome and method.",
        );
        for ((status, method), n) in lock(&self.plans).iter() {
            let _ = writeln!(
                out,
                "armplan_plans_total{{status=\"{status}\",method=\"{method}\"}} {n}"
            );
        }
        family(
            &mut out,
            "armplan_plan_duration_seconds",
            "histogram",
            "Planning time per query (in the core).",
        );
        lock(&self.plan_seconds).render(&mut out, "armplan_plan_duration_seconds", "");
        scalar(
            &mut out,
            "armplan_plan_motion_checks_total",
            "counter",
            "Certified motion checks run by queries.",
            &self.motion_checks,
        );
        scalar(
            &mut out,
            "armplan_store_errors_total",
            "counter",
            "Failed store reads and writes.",
            &self.store_errors,
        );
        scalar(
            &mut out,
            "armplan_store_bytes",
            "gauge",
            "Bytes of the roadmap store's files.",
            &self.store_bytes,
        );
        scalar(
            &mut out,
            "armplan_store_scenes",
            "gauge",
            "Scenes in the roadmap store.",
            &self.store_scenes,
        );
        scalar(
            &mut out,
            "armplan_store_evictions_total",
            "counter",
            "Stored scenes deleted to keep the store within its byte budget.",
            &self.store_evictions,
        );
        out
    }
}

/// Writes a metric family's `# HELP` and `# TYPE` lines.
fn family(out: &mut String, name: &str, kind: &str, help: &str) {
    let _ = writeln!(out, "# HELP {name} {help}\n# TYPE {name} {kind}");
}

/// Writes a family with one unlabelled sample, `value`.
fn scalar(out: &mut String, name: &str, kind: &str, help: &str, value: &AtomicU64) {
    family(out, name, kind, help);
    let _ = writeln!(out, "{name} {}", value.load(Ordering::Relaxed));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_cumulative_buckets_by_route_pattern() {
        let m = Metrics::default();
        m.request("/v1/plan", "POST", 200, Duration::from_micros(80));
        m.request("/v1/plan", "POST", 200, Duration::from_millis(3));
        m.request("/v1/plan", "POST", 422, Duration::from_millis(1));
        let text = m.render();
        assert!(text.contains(
            "armplan_http_requests_total{route=\"/v1/plan\",method=\"POST\",status=\"200\"} 2"
        ));
        assert!(text.contains(
            "armplan_http_request_duration_seconds_bucket{route=\"/v1/plan\",method=\"POST\",le=\"0.0001\"} 1"
        ));
        assert!(text.contains(
            "armplan_http_request_duration_seconds_bucket{route=\"/v1/plan\",method=\"POST\",le=\"+Inf\"} 3"
        ));
        assert!(text.contains("armplan_build_duration_seconds_count 0"));
    }
}
