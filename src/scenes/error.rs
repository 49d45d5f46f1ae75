//! Why the scenes subsystem cannot hand out a prepared scene. Mapped to HTTP once, in
//! `crate::error`; the build outcome labels of `/metrics` come from here too.

/// Why a prepared scene cannot be had (see [`super::Scenes`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ScenesError {
    /// The build pool is full: `capacity` preparations are running or queued.
    #[error("{capacity} scene builds are running or queued; retry later")]
    Overloaded {
        /// Preparations admitted at most.
        capacity: usize,
        /// Seconds after which a retry may find room.
        retry_after_s: u64,
    },
    /// The wait for a preparation ran out; the preparation goes on.
    #[error("scene {id} is still being prepared after {waited_ms} ms; the build goes on")]
    BuildTimeout {
        /// The scene.
        id: String,
        /// How long the request waited.
        waited_ms: u128,
        /// Seconds after which a retry may find it ready.
        retry_after_s: u64,
    },
    /// The build failed (the scene admits no roadmap: nothing collision-free sampled, ...).
    #[error("{reason}")]
    Failed {
        /// The scene.
        id: String,
        /// Why, for people.
        reason: String,
    },
    /// The scene was deleted while it was being prepared.
    #[error("scene {id} was deleted while it was being prepared")]
    Deleted {
        /// The scene.
        id: String,
    },
    /// Neither memory nor the store knows the scene.
    #[error("no scene {id} is known; post it to /v1/scenes or send it inline")]
    Unknown {
        /// The scene.
        id: String,
    },
    /// A fault of the service (a build task that panicked, a graph the builder could not
    /// make). Logged, not sent.
    #[error("{0}")]
    Internal(String),
}

impl ScenesError {
    /// The `outcome` label of `armplan_builds_total` for a preparation that ended so.
    pub fn build_label(&self) -> &'static str {
        match self {
            Self::Failed { .. } => "failed",
            Self::Deleted { .. } => "cancelled",
            _ => "error",
        }
    }
}
