//! The service's one error type and its one mapping to HTTP.
//!
//! Every handler returns `Result<_, Error>`; [`Error`]'s `IntoResponse` is the only place
//! that turns a failure into a response: an `application/problem+json` body
//! ([`armplan_api::Problem`]) with the stable `code`, the `field` at fault where there is
//! one, and `Retry-After` for `503`s. Internal causes are logged with the request's span
//! and never sent.

use armplan_api::{PROBLEM_CONTENT_TYPE, Problem, ProblemCode};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};

/// Why a request cannot be answered.
#[derive(Debug, Clone, thiserror::Error)]
pub enum Error {
    /// The request is at fault (4xx): malformed, invalid, unknown, too large.
    #[error("{code}: {detail}")]
    Client {
        /// The stable code (it fixes the status).
        code: ProblemCode,
        /// What is wrong, for people.
        detail: String,
        /// The field at fault, a path into the request body.
        field: Option<String>,
    },
    /// The service cannot answer now (503): overloaded, or a build still running.
    #[error("{code}: {detail}")]
    Unavailable {
        /// `overloaded` or `build_timeout`.
        code: ProblemCode,
        /// What is going on.
        detail: String,
        /// Seconds to wait before retrying.
        retry_after_s: u64,
    },
    /// A fault of the service (500). The text is logged, not sent.
    #[error("internal: {0}")]
    Internal(String),
}

impl Error {
    /// A client error of `code` without a field.
    pub fn client(code: ProblemCode, detail: impl Into<String>) -> Self {
        Self::Client {
            code,
            detail: detail.into(),
            field: None,
        }
    }

    /// A client error of `code` naming the field at fault.
    pub fn field(code: ProblemCode, field: impl Into<String>, detail: impl Into<String>) -> Self {
        Self::Client {
            code,
            detail: detail.into(),
            field: Some(field.into()),
        }
    }

    /// `422 limit_exceeded` for `field`.
    pub fn limit(field: impl Into<String>, detail: impl Into<String>) -> Self {
        Self::field(ProblemCode::LimitExceeded, field, detail)
    }

    /// `503 overloaded`.
    pub fn overloaded(detail: impl Into<String>, retry_after_s: u64) -> Self {
        Self::Unavailable {
            code: ProblemCode::Overloaded,
            detail: detail.into(),
            retry_after_s,
        }
    }

    /// `404 unknown_scene` for `id`.
    pub fn unknown_scene(id: &str) -> Self {
        Self::field(
            ProblemCode::UnknownScene,
            "scene_id",
            format!("no scene {id} is known; post it to /v1/scenes or send it inline"),
        )
    }

    /// A fault, logged as `cause` (not sent).
    pub fn internal(cause: impl std::fmt::Display) -> Self {
        Self::Internal(cause.to_string())
    }

    /// The same client error with its field (if any) prefixed by `prefix`, e.g. a batch
    /// query's `start.joints[3]` becoming `queries[2].start.joints[3]`.
    pub fn prefixed(self, prefix: &str) -> Self {
        match self {
            Self::Client {
                code,
                detail,
                field,
            } => Self::Client {
                code,
                detail,
                field: Some(match field {
                    Some(f) if f.starts_with('[') => format!("{prefix}{f}"),
                    Some(f) => format!("{prefix}.{f}"),
                    None => prefix.to_owned(),
                }),
            },
            other => other,
        }
    }

    /// The problem code.
    pub fn code(&self) -> ProblemCode {
        match self {
            Self::Client { code, .. } | Self::Unavailable { code, .. } => *code,
            Self::Internal(_) => ProblemCode::Internal,
        }
    }

    /// The body sent for this error. Internal causes are replaced by a generic text.
    pub fn problem(&self) -> Problem {
        match self {
            Self::Client {
                code,
                detail,
                field,
            } => {
                let p = Problem::new(*code, detail.clone());
                match field {
                    Some(f) => p.with_field(f.clone()),
                    None => p,
                }
            }
            Self::Unavailable {
                code,
                detail,
                retry_after_s,
            } => Problem::new(*code, detail.clone()).with_retry_after(*retry_after_s),
            Self::Internal(_) => Problem::new(
                ProblemCode::Internal,
                "the service failed to answer this request; the fault is logged",
            ),
        }
    }
}

impl IntoResponse for Error {
    fn into_response(self) -> Response {
        if let Self::Internal(cause) = &self {
            tracing::error!(%cause, "internal error");
        }
        let problem = self.problem();
        let status =
            StatusCode::from_u16(problem.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
        let body = serde_json::to_vec(&problem).unwrap_or_default();
        let mut response = (status, body).into_response();
        let headers = response.headers_mut();
        headers.insert(
            header::CONTENT_TYPE,
            HeaderValue::from_static(PROBLEM_CONTENT_TYPE),
        );
        if let Some(s) = problem.retry_after_s {
            headers.insert(header::RETRY_AFTER, HeaderValue::from(s));
        }
        response
    }
}

impl From<crate::scenes::ScenesError> for Error {
    fn from(e: crate::scenes::ScenesError) -> Self {
        use crate::scenes::ScenesError as S;
        let detail = e.to_string();
        match e {
            S::Overloaded { retry_after_s, .. } => Self::overloaded(detail, retry_after_s),
            S::BuildTimeout { retry_after_s, .. } => Self::Unavailable {
                code: ProblemCode::BuildTimeout,
                detail,
                retry_after_s,
            },
            S::Failed { .. } => Self::client(ProblemCode::SceneFailed, detail),
            S::Deleted { .. } | S::Unknown { .. } => {
                Self::field(ProblemCode::UnknownScene, "scene_id", detail)
            }
            S::Internal(cause) => Self::Internal(cause),
        }
    }
}

impl From<crate::patch::PatchError> for Error {
    fn from(e: crate::patch::PatchError) -> Self {
        use crate::patch::PatchError as P;
        let detail = e.to_string();
        match (&e, e.field()) {
            (P::Conflict { .. }, Some(f)) => Self::field(ProblemCode::PatchConflict, f, detail),
            (P::TooLong(_), _) => Self::client(ProblemCode::LimitExceeded, detail),
            (_, Some(f)) => Self::field(ProblemCode::InvalidPatch, f, detail),
            (_, None) => Self::client(ProblemCode::InvalidPatch, detail),
        }
    }
}

/// A handler's result.
pub type Result<T, E = Error> = std::result::Result<T, E>;
