//! Logs and per-request observation.
//!
//! [`init`] installs the `tracing` subscriber (text or JSON lines, filtered by `RUST_LOG`,
//! default `info`). [`observe`] is the middleware every request passes: it takes the
//! client's `x-request-id` (when it is short printable ASCII) or makes one, runs the
//! request inside a span carrying the id, method and route pattern, echoes the id in the
//! response, records the request metrics, and logs one line per request: `request` with
//! `method`, `route` (the pattern, e.g. `/v1/scenes/{scene_id}`, or `unmatched`),
//! `status`, `duration_ms` and `request_id`, at `info` (`warn` for a `5xx`).

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use axum::extract::{MatchedPath, Request, State};
use axum::http::HeaderValue;
use axum::middleware::Next;
use axum::response::Response;
use tracing::Instrument;

use crate::AppState;
use crate::config::LogFormat;

/// The request id header.
pub const REQUEST_ID: &str = "x-request-id";

/// Installs the global subscriber; a second call does nothing.
pub fn init(format: LogFormat) {
    use tracing_subscriber::EnvFilter;
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info"));
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()));
    let _ = match format {
        LogFormat::Json => builder.json().flatten_event(true).try_init(),
        LogFormat::Text => builder.try_init(),
    };
}

fn next_request_id() -> String {
    static PREFIX: std::sync::OnceLock<u32> = std::sync::OnceLock::new();
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let prefix = *PREFIX.get_or_init(|| {
        let t = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        (t as u32) ^ std::process::id().rotate_left(16)
    });
    format!(
        "{prefix:08x}-{:08x}",
        COUNTER.fetch_add(1, Ordering::Relaxed)
    )
}

fn client_id(v: &HeaderValue) -> Option<String> {
    let s = v.to_str().ok()?;
    (!s.is_empty() && s.len() <= 64 && s.bytes().all(|b| b.is_ascii_graphic()))
        .then(|| s.to_owned())
}

/// The per-request middleware (see the module documentation).
pub async fn observe(State(state): State<AppState>, req: Request, next: Next) -> Response {
    let started = Instant::now();
    let id = req
        .headers()
        .get(REQUEST_ID)
        .and_then(client_id)
        .unwrap_or_else(next_request_id);
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map_or("unmatched", |p| p.as_str())
        .to_owned();
    let method = req.method().as_str().to_owned();
    let span = tracing::info_span!("request", id = %id, method = %method, route = %route);
    let mut response = next.run(req).instrument(span).await;
    let elapsed = started.elapsed();
    let status = response.status().as_u16();
    state.metrics().request(&route, &method, status, elapsed);
    // Microsecond resolution, printed in milliseconds (e.g. `12.345`).
    let duration_ms = elapsed.as_micros() as f64 / 1000.0;
    if status >= 500 {
        tracing::warn!(method = %method, route = %route, status, duration_ms, request_id = %id, "request");
    } else {
        tracing::info!(method = %method, route = %route, status, duration_ms, request_id = %id, "request");
    }
    if let Ok(v) = HeaderValue::from_str(&id) {
        response.headers_mut().insert(REQUEST_ID, v);
    }
    response
}
