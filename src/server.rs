//! The accept loop: HTTP/1.1 connections with timeouts, a cap on open connections, a
//! back-off on accept errors, and graceful shutdown.
//!
//! `axum::serve` gives no control over any of these, so [`run`] drives hyper's HTTP/1
//! connections itself. Each connection is in one of three phases, and each phase but the
//! busy one has a deadline ([`HttpLimits`]):
//!
//! - *idle* (accepted, or its last answer sent, and no byte of a next request received):
//!   closed after `keep_alive`;
//! - *reading a head* (a byte of a request received, the headers not complete): closed
//!   after `header_read` counted from that first byte, however slowly the rest trickles;
//! - *busy* (a request handed to the router, until its answer's body is sent): no
//!   deadline here; the body's read deadline (`body_read`) is the JSON extractor's
//!   ([`crate::extract`]), and handlers bound their own work.
//!
//! In any phase, a write that makes no progress for `write_stall` (the client stopped
//! reading its answers, and the socket's buffers are full) closes the connection, so a
//! client that never reads cannot hold a connection for ever.
//!
//! A connection accepted while `max_connections` are open gets a fixed `503 overloaded`
//! problem and is closed, so a flood of idle sockets can neither exhaust the process's
//! descriptors nor starve the connections already open. An accept error other than a
//! connection's own (most often `EMFILE`: out of descriptors) backs off, 5 ms doubling to
//! 1 s, and is logged at most once per [`ACCEPT_ERROR_LOG_EVERY`] with a count.

use std::convert::Infallible;
use std::future::Future;
use std::io;
use std::pin::{Pin, pin};
use std::sync::{Arc, Mutex};
use std::task::{Context, Poll};
use std::time::Duration;

use armplan_api::{PROBLEM_CONTENT_TYPE, Problem, ProblemCode};
use axum::body::Body;
use http_body_util::BodyExt;
use hyper::body::Incoming;
use hyper_util::rt::TokioIo;
use tokio::io::{AsyncRead, AsyncWrite, AsyncWriteExt, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{Notify, Semaphore, watch};
use tokio::time::Instant;
use tower::ServiceExt;

use crate::config::HttpLimits;

/// Accept errors are logged at most this often (with the count since the last line).
pub const ACCEPT_ERROR_LOG_EVERY: Duration = Duration::from_secs(10);

/// Refusals (the `503` of a connection over the cap) being written at once; past it an
/// over-cap connection is closed without an answer.
const REFUSALS_IN_FLIGHT: usize = 64;

/// How long writing a refusal may take.
const REFUSAL_WRITE: Duration = Duration::from_secs(1);

/// Serves `app` on `listener` under `limits` until `shutdown` resolves; then stops
/// accepting, lets every connection finish the request it is serving (idle ones close at
/// once) and returns when all are closed.
///
/// # Errors
/// None today: accept errors are retried with a back-off (the `io::Result` leaves room
/// for listener errors that cannot be retried).
pub async fn run(
    listener: TcpListener,
    app: axum::Router,
    limits: HttpLimits,
    retry_after_s: u64,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> io::Result<()> {
    let max = limits.max_connections.clamp(1, u32::MAX as usize);
    let open = Arc::new(Semaphore::new(max));
    let refusals = Arc::new(Semaphore::new(REFUSALS_IN_FLIGHT));
    let refusal = Arc::new(refusal_bytes(retry_after_s));
    let (stop_tx, stop_rx) = watch::channel(false);
    let mut shutdown = pin!(shutdown);
    let mut errors = AcceptErrors::default();
    let mut refused = RefusalLog::default();
    loop {
        let accepted = tokio::select! {
            () = &mut shutdown => break,
            accepted = listener.accept() => accepted,
        };
        let stream = match accepted {
            Ok((stream, _)) => {
                errors.recovered();
                stream
            }
            Err(e) if is_connection_error(&e) => continue,
            Err(e) => {
                let pause = errors.failed(&e);
                tokio::select! {
                    () = &mut shutdown => break,
                    () = tokio::time::sleep(pause) => continue,
                }
            }
        };
        match open.clone().try_acquire_owned() {
            Ok(permit) => {
                let app = app.clone();
                let limits = limits.clone();
                let stop = stop_rx.clone();
                tokio::spawn(async move {
                    connection(stream, app, &limits, stop).await;
                    drop(permit);
                });
            }
            Err(_) => {
                refused.refused(max);
                if let Ok(permit) = refusals.clone().try_acquire_owned() {
                    let refusal = refusal.clone();
                    tokio::spawn(async move {
                        refuse(stream, &refusal).await;
                        drop(permit);
                    });
                }
            }
        }
    }
    drop(listener);
    let _ = stop_tx.send(true);
    // Every connection holds a permit until it is closed.
    let _all = open.acquire_many(max as u32).await;
    Ok(())
}

/// Errors that concern one connection only (the peer gave up before the accept).
fn is_connection_error(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::ConnectionRefused
            | io::ErrorKind::ConnectionAborted
            | io::ErrorKind::ConnectionReset
    )
}

/// The back-off and log rate of accept errors.
#[derive(Default)]
struct AcceptErrors {
    pause: Option<Duration>,
    unlogged: u64,
    logged_at: Option<Instant>,
}

impl AcceptErrors {
    /// Counts `e` (logging it when the last line is old enough) and returns how long to
    /// wait before the next accept.
    fn failed(&mut self, e: &io::Error) -> Duration {
        let pause = self.pause.map_or(Duration::from_millis(5), |p| {
            (p * 2).min(Duration::from_secs(1))
        });
        self.pause = Some(pause);
        self.unlogged += 1;
        let now = Instant::now();
        if self
            .logged_at
            .is_none_or(|t| now.duration_since(t) >= ACCEPT_ERROR_LOG_EVERY)
        {
            tracing::warn!(error = %e, errors = self.unlogged, retry_in_ms = pause.as_millis() as u64,
                "cannot accept connections (out of file descriptors? see --max-connections)");
            self.unlogged = 0;
            self.logged_at = Some(now);
        }
        pause
    }

    /// An accept succeeded: the next error starts the back-off afresh.
    fn recovered(&mut self) {
        self.pause = None;
    }
}

/// The log rate of refused connections.
#[derive(Default)]
struct RefusalLog {
    unlogged: u64,
    logged_at: Option<Instant>,
}

impl RefusalLog {
    fn refused(&mut self, max: usize) {
        self.unlogged += 1;
        let now = Instant::now();
        if self
            .logged_at
            .is_none_or(|t| now.duration_since(t) >= ACCEPT_ERROR_LOG_EVERY)
        {
            tracing::warn!(
                refused = self.unlogged,
                max_connections = max,
                "connections refused: too many open (503)"
            );
            self.unlogged = 0;
            self.logged_at = Some(now);
        }
    }
}

/// The whole answer to a connection over the cap: `503 overloaded`, `Connection: close`.
fn refusal_bytes(retry_after_s: u64) -> Vec<u8> {
    let problem = Problem::new(
        ProblemCode::Overloaded,
        "too many open connections; retry later",
    )
    .with_retry_after(retry_after_s);
    let body = serde_json::to_vec(&problem).unwrap_or_default();
    let mut out = format!(
        "HTTP/1.1 503 Service Unavailable\r\ncontent-type: {PROBLEM_CONTENT_TYPE}\r\n\
         retry-after: {retry_after_s}\r\nconnection: close\r\ncontent-length: {}\r\n\r\n",
        body.len()
    )
    .into_bytes();
    out.extend_from_slice(&body);
    out
}

/// Writes the refusal (bounded by [`REFUSAL_WRITE`]) and closes.
async fn refuse(mut stream: TcpStream, refusal: &[u8]) {
    let _ = tokio::time::timeout(REFUSAL_WRITE, async {
        stream.write_all(refusal).await?;
        stream.shutdown().await
    })
    .await;
}

/// Serves one connection until it closes, its phase's deadline passes, or shutdown has
/// begun and its request in progress (if any) is answered.
async fn connection(
    stream: TcpStream,
    app: axum::Router,
    limits: &HttpLimits,
    mut stop: watch::Receiver<bool>,
) {
    let _ = stream.set_nodelay(true);
    let watch = Arc::new(Watch::new());
    let io = TokioIo::new(Tracked {
        stream,
        watch: watch.clone(),
    });
    let service_watch = watch.clone();
    let service = hyper::service::service_fn(move |req: hyper::Request<Incoming>| {
        let busy = Busy::begin(&service_watch);
        let app = app.clone();
        async move {
            let response = app
                .oneshot(req.map(Body::new))
                .await
                .unwrap_or_else(|never: Infallible| match never {});
            // Busy until hyper has sent (and dropped) the whole body.
            Ok::<_, Infallible>(response.map(move |body| {
                Body::new(body.map_frame(move |frame| {
                    let _ = &busy;
                    frame
                }))
            }))
        }
    });
    let mut conn = pin!(
        hyper::server::conn::http1::Builder::new()
            .keep_alive(true)
            .header_read_timeout(None)
            .serve_connection(io, service)
    );
    let mut expired = pin!(watch.expired(limits));
    let mut draining = false;
    loop {
        tokio::select! {
            result = conn.as_mut() => {
                if let Err(e) = result {
                    tracing::debug!(error = %e, "connection ended with an error");
                }
                return;
            }
            why = &mut expired => {
                tracing::debug!(why, "closing a connection");
                return;
            }
            _ = stop.wait_for(|stop| *stop), if !draining => {
                draining = true;
                conn.as_mut().graceful_shutdown();
            }
        }
    }
}

/// A connection's phase (see the module documentation).
#[derive(Clone, Copy, Debug)]
enum Phase {
    /// Idle since.
    Idle(Instant),
    /// The first byte of a request's head arrived at.
    Head(Instant),
    /// Requests in progress (one for HTTP/1.1).
    Busy(usize),
}

/// The phase of one connection, updated by its reads and its requests, watched by its
/// deadline.
struct Watch {
    phase: Mutex<Phase>,
    /// Since when a write of the answer has made no progress (the client's receive
    /// window is full), if it has not.
    stalled: Mutex<Option<Instant>>,
    changed: Notify,
}

impl Watch {
    fn new() -> Self {
        Self {
            phase: Mutex::new(Phase::Idle(Instant::now())),
            stalled: Mutex::new(None),
            changed: Notify::new(),
        }
    }

    fn update(&self, f: impl FnOnce(Phase) -> Phase) {
        let mut phase = self.phase.lock().unwrap_or_else(|e| e.into_inner());
        *phase = f(*phase);
        drop(phase);
        self.changed.notify_one();
    }

    /// Bytes arrived: an idle connection starts reading a head.
    fn read(&self) {
        let idle = matches!(
            *self.phase.lock().unwrap_or_else(|e| e.into_inner()),
            Phase::Idle(_)
        );
        if idle {
            self.update(|p| match p {
                Phase::Idle(_) => Phase::Head(Instant::now()),
                other => other,
            });
        }
    }

    /// A write made progress (`true`) or could not (`false`: the stall starts, if it had
    /// not).
    fn wrote(&self, progressed: bool) {
        let mut stalled = self.stalled.lock().unwrap_or_else(|e| e.into_inner());
        match (progressed, stalled.is_some()) {
            (true, true) => *stalled = None,
            (false, false) => {
                *stalled = Some(Instant::now());
                drop(stalled);
                self.changed.notify_one();
            }
            _ => {}
        }
    }

    /// The current deadline and what it is for: a stalled write's, else the phase's
    /// (none while busy: a request may take its time, only its writes may not stall).
    fn deadline(&self, limits: &HttpLimits) -> Option<(Instant, &'static str)> {
        if let Some(since) = *self.stalled.lock().unwrap_or_else(|e| e.into_inner()) {
            return Some((since + limits.write_stall, "write stall timeout"));
        }
        match *self.phase.lock().unwrap_or_else(|e| e.into_inner()) {
            Phase::Idle(since) => Some((since + limits.keep_alive, "keep-alive idle timeout")),
            Phase::Head(since) => Some((since + limits.header_read, "header read timeout")),
            Phase::Busy(_) => None,
        }
    }

    /// Resolves when the current phase's deadline passes.
    async fn expired(&self, limits: &HttpLimits) -> &'static str {
        loop {
            match self.deadline(limits) {
                Some((at, why)) if at <= Instant::now() => return why,
                Some((at, _)) => {
                    tokio::select! {
                        () = tokio::time::sleep_until(at) => {}
                        () = self.changed.notified() => {}
                    }
                }
                None => self.changed.notified().await,
            }
        }
    }
}

/// A request in progress on a connection: busy from creation to drop.
struct Busy(Arc<Watch>);

impl Busy {
    fn begin(watch: &Arc<Watch>) -> Self {
        watch.update(|p| match p {
            Phase::Busy(n) => Phase::Busy(n + 1),
            _ => Phase::Busy(1),
        });
        Self(watch.clone())
    }
}

impl Drop for Busy {
    fn drop(&mut self) {
        self.0.update(|p| match p {
            Phase::Busy(n) if n > 1 => Phase::Busy(n - 1),
            _ => Phase::Idle(Instant::now()),
        });
    }
}

/// The TCP stream, telling its [`Watch`] when bytes arrive and when writes stall.
struct Tracked {
    stream: TcpStream,
    watch: Arc<Watch>,
}

impl AsyncRead for Tracked {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        let before = buf.filled().len();
        let result = Pin::new(&mut self.stream).poll_read(cx, buf);
        if matches!(result, Poll::Ready(Ok(()))) && buf.filled().len() > before {
            self.watch.read();
        }
        result
    }
}

impl AsyncWrite for Tracked {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        let result = Pin::new(&mut self.stream).poll_write(cx, buf);
        self.watch.wrote(result.is_ready());
        result
    }

    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        let result = Pin::new(&mut self.stream).poll_write_vectored(cx, bufs);
        self.watch.wrote(result.is_ready());
        result
    }

    fn is_write_vectored(&self) -> bool {
        self.stream.is_write_vectored()
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.stream).poll_flush(cx)
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.stream).poll_shutdown(cx)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stalled_write_has_its_deadline_in_any_phase() {
        let limits = HttpLimits {
            write_stall: Duration::from_millis(70),
            ..HttpLimits::default()
        };
        let watch = Arc::new(Watch::new());
        let _busy = Busy::begin(&watch);
        assert!(watch.deadline(&limits).is_none(), "busy: no deadline");
        watch.wrote(false);
        let (at, why) = watch.deadline(&limits).unwrap();
        assert_eq!(why, "write stall timeout");
        assert!(at <= Instant::now() + Duration::from_millis(70));
        // Still stalled: the deadline does not move.
        watch.wrote(false);
        assert_eq!(watch.deadline(&limits).unwrap().0, at);
        watch.wrote(true);
        assert!(watch.deadline(&limits).is_none(), "progress ends the stall");
    }

    #[tokio::test]
    async fn phases_have_their_deadlines() {
        let limits = HttpLimits {
            header_read: Duration::from_millis(40),
            keep_alive: Duration::from_secs(60),
            ..HttpLimits::default()
        };
        let watch = Arc::new(Watch::new());
        let (at, why) = watch.deadline(&limits).unwrap();
        assert_eq!(why, "keep-alive idle timeout");
        assert!(at > Instant::now() + Duration::from_secs(59));
        watch.read();
        let (first, why) = watch.deadline(&limits).unwrap();
        assert_eq!(why, "header read timeout");
        assert!(first <= Instant::now() + limits.header_read);
        // More bytes of the same head do not move the deadline: a trickle cannot hold it.
        tokio::time::sleep(Duration::from_millis(5)).await;
        watch.read();
        assert_eq!(watch.deadline(&limits).unwrap().0, first);
        let busy = Busy::begin(&watch);
        assert_eq!(watch.deadline(&limits), None);
        watch.read();
        assert_eq!(watch.deadline(&limits), None);
        drop(busy);
        let (at, why) = watch.deadline(&limits).unwrap();
        assert_eq!(why, "keep-alive idle timeout");
        assert!(at > Instant::now() + Duration::from_secs(59));
        watch.read();
        let started = Instant::now();
        assert_eq!(watch.expired(&limits).await, "header read timeout");
        assert!(started.elapsed() >= Duration::from_millis(30));
    }

    #[test]
    fn accept_errors_back_off_and_recover() {
        let mut errors = AcceptErrors::default();
        let e = io::Error::from_raw_os_error(24);
        let pauses: Vec<_> = (0..10).map(|_| errors.failed(&e).as_millis()).collect();
        assert_eq!(pauses, [5, 10, 20, 40, 80, 160, 320, 640, 1000, 1000]);
        errors.recovered();
        assert_eq!(errors.failed(&e), Duration::from_millis(5));
    }

    #[test]
    fn the_refusal_is_a_whole_problem_answer() {
        let bytes = refusal_bytes(2);
        let text = String::from_utf8(bytes).unwrap();
        let (head, body) = text.split_once("\r\n\r\n").unwrap();
        assert!(head.starts_with("HTTP/1.1 503 "));
        assert!(head.contains(&format!("content-length: {}", body.len())));
        let p: Problem = serde_json::from_str(body).unwrap();
        assert_eq!(p.code, ProblemCode::Overloaded);
    }
}
