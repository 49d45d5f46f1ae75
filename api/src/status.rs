//! Liveness and readiness: `GET /healthz` and `GET /readyz`.

use serde::{Deserialize, Serialize};

/// Answer of `GET /healthz`: `{"status": "ok"}` whenever the process serves requests.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Health {
    /// Always `ok`.
    pub status: HealthStatus,
}

/// The single liveness value.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[serde(rename_all = "snake_case")]
pub enum HealthStatus {
    /// The process is alive.
    #[default]
    Ok,
}

/// Answer of `GET /readyz` (`200` when ready, `503` when not).
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Readiness {
    /// Whether the service accepts traffic.
    pub status: ReadyStatus,
    /// Scenes whose roadmap is prepared in memory.
    pub scenes_ready: usize,
    /// Roadmap builds in progress.
    pub builds_running: usize,
}

/// Readiness values.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[serde(rename_all = "snake_case")]
pub enum ReadyStatus {
    /// Accepting traffic.
    Ready,
    /// Starting up or shutting down.
    NotReady,
}
