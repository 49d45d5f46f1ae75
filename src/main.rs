//! `armplan`: the robot-arm motion-planning service.
//!
//! - `armplan serve [FLAGS]`: serve the HTTP API (flags and `ARMPLAN_*` variables: see
//!   `armplan serve --help` and the README).
//! - `armplan healthcheck [--url URL]`: `GET /healthz` of a running server; exit status 0
//!   when it answers `200` (the container's `HEALTHCHECK`, so the image needs no curl).

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream, ToSocketAddrs};
use std::time::Duration;

use anyhow::{Context, bail};
use clap::{Parser, Subcommand};

use armplan::config::ServeArgs;

#[derive(Parser)]
#[command(
    name = "armplan",
    version,
    about = "Robot-arm motion planning over HTTP"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Serve the HTTP API.
    Serve(Box<ServeArgs>),
    /// Check that a server answers `GET /healthz` with 200 (exit status 0) or not (1).
    Healthcheck {
        /// The server's address; an unspecified IP (0.0.0.0) means this host.
        #[arg(long, env = "ARMPLAN_LISTEN", default_value = "127.0.0.1:8080")]
        listen: String,
        /// Give up after this many milliseconds.
        #[arg(long, default_value_t = 3000)]
        timeout_ms: u64,
    },
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Serve(args) => serve(*args),
        Command::Healthcheck { listen, timeout_ms } => {
            healthcheck(&listen, Duration::from_millis(timeout_ms))
        }
    }
}

fn serve(args: ServeArgs) -> anyhow::Result<()> {
    armplan::telemetry::init(args.log_format);
    let config = args.config();
    // Before the store opens (it deletes stale temporary files) and before binding: a
    // second process on the same directory must leave the first one's files alone.
    let _lock = match config.data_dir.as_deref() {
        Some(dir) => armplan::lock::DataDirLock::acquire(dir).inspect_err(|e| {
            tracing::error!(error = %e, "cannot start");
        })?,
        None => None,
    };
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("starting the async runtime")?;
    runtime.block_on(async move {
        let listener = tokio::net::TcpListener::bind(args.listen.as_str())
            .await
            .with_context(|| format!("binding {}", args.listen))?;
        let data_dir = config.data_dir.as_deref().map_or_else(
            || "none (memory only)".to_owned(),
            |d| d.display().to_string(),
        );
        let cache_bytes = config.cache_bytes;
        // Opens the store: its warnings (an unusable data directory) come before the
        // line that says the server is up.
        let state = armplan::AppState::new(config);
        tracing::info!(
            listen = %listener.local_addr()?,
            data_dir = %data_dir,
            cache_bytes,
            "armplan listening"
        );
        armplan::serve(listener, state, armplan::shutdown_signal())
            .await
            .context("serving")
    })
}

fn healthcheck(listen: &str, timeout: Duration) -> anyhow::Result<()> {
    let mut addr: SocketAddr = listen
        .to_socket_addrs()
        .with_context(|| format!("resolving {listen}"))?
        .next()
        .with_context(|| format!("{listen} resolves to no address"))?;
    if addr.ip().is_unspecified() {
        addr.set_ip(if addr.is_ipv4() {
            std::net::Ipv4Addr::LOCALHOST.into()
        } else {
            std::net::Ipv6Addr::LOCALHOST.into()
        });
    }
    let mut stream = TcpStream::connect_timeout(&addr, timeout)
        .with_context(|| format!("connecting to {addr}"))?;
    stream.set_read_timeout(Some(timeout))?;
    stream.set_write_timeout(Some(timeout))?;
    write!(
        stream,
        "GET /healthz HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
    )?;
    let mut head = [0u8; 64];
    let n = stream.read(&mut head)?;
    let line = String::from_utf8_lossy(&head[..n]);
    if line.starts_with("HTTP/1.1 200") || line.starts_with("HTTP/1.0 200") {
        println!("ok");
        Ok(())
    } else {
        bail!("unhealthy: {}", line.lines().next().unwrap_or("no answer"))
    }
}
