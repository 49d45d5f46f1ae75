//! The error body: RFC 9457 problem details (`application/problem+json`) with a stable
//! machine-readable `code`.
//!
//! Outcomes such as "no path" are answers, not problems; a problem is a request the
//! service cannot answer (malformed, invalid, unknown, too large, too many) or a fault.

use serde::{Deserialize, Serialize};

/// The media type of a [`Problem`] body.
pub const PROBLEM_CONTENT_TYPE: &str = "application/problem+json";

/// A problem: `{"type", "title", "status", "detail", "code", "field"?, "retry_after_s"?}`.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct Problem {
    /// A URI naming the problem type: `urn:armplan:problem:{code}`.
    #[serde(rename = "type")]
    pub type_uri: String,
    /// A short summary of the problem type (the same for every instance of a code).
    pub title: String,
    /// The HTTP status code of the response (repeated in the body).
    pub status: u16,
    /// What went wrong in this request, for people. Never contains internal causes.
    pub detail: String,
    /// The stable machine-readable code.
    pub code: ProblemCode,
    /// The field at fault as a path into the request body, e.g.
    /// `scene.obstacles[2].size[1]`; absent when no single field is at fault.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
    /// When to retry (seconds), for `503` answers; the same value as the `Retry-After`
    /// header.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub retry_after_s: Option<u64>,
}

impl Problem {
    /// A problem of `code` with its standard type, title and status.
    ///
    /// ```
    /// use armplan_api::{Problem, ProblemCode};
    /// let p = Problem::new(ProblemCode::UnknownScene, "no scene 3f2a").with_field("scene_id");
    /// assert_eq!(p.status, 404);
    /// assert_eq!(p.type_uri, "urn:armplan:problem:unknown_scene");
    /// assert_eq!(p.field.as_deref(), Some("scene_id"));
    /// ```
    pub fn new(code: ProblemCode, detail: impl Into<String>) -> Self {
        Self {
            type_uri: code.type_uri(),
            title: code.title().to_owned(),
            status: code.http_status(),
            detail: detail.into(),
            code,
            field: None,
            retry_after_s: None,
        }
    }

    /// The same problem, naming the field at fault.
    pub fn with_field(mut self, field: impl Into<String>) -> Self {
        self.field = Some(field.into());
        self
    }

    /// The same problem, with a retry hint (seconds).
    pub fn with_retry_after(mut self, seconds: u64) -> Self {
        self.retry_after_s = Some(seconds);
        self
    }
}

/// Stable problem codes. Each has one HTTP status ([`ProblemCode::http_status`]).
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[serde(rename_all = "snake_case")]
pub enum ProblemCode {
    /// 400: the body is not well-formed JSON (syntax error, truncated, not UTF-8).
    MalformedJson,
    /// 422: the body is JSON but not of the expected shape: an unknown field, a missing
    /// one, a wrong type, a wrong array length; or a rule across fields (exactly one of
    /// `scene_id` and `scene`).
    InvalidRequest,
    /// 415: the request's `Content-Type` is not `application/json`.
    UnsupportedMediaType,
    /// 413: the body exceeds the service's size limit (by its `Content-Length`, or as it
    /// arrives).
    BodyTooLarge,
    /// 408: the body did not arrive within the service's body-read timeout.
    RequestTimeout,
    /// 422: the scene is invalid as a whole.
    InvalidScene,
    /// 422: the robot is invalid: unknown preset, bad DH table, limits, radii.
    InvalidRobot,
    /// 422: an obstacle is invalid: non-finite, non-positive size, bad quaternion, flat
    /// hull, bad mesh index.
    InvalidObstacle,
    /// 422: a roadmap parameter or plan option is out of range.
    InvalidParams,
    /// 422: a joint vector has the wrong length, a non-finite value, or one out of limits.
    InvalidJoints,
    /// 422: a position is non-finite or too large.
    InvalidPosition,
    /// 422: the start configuration is in collision (or out of limits).
    StartInvalid,
    /// 422: the goal configuration is in collision (or out of limits).
    GoalInvalid,
    /// 422: a start or goal position has no collision-free IK solution within the limits.
    Unreachable,
    /// 422: a given path (`POST /v1/trajectory`) has a waypoint out of limits or in
    /// collision, or a motion between two waypoints that is not collision-free.
    PathInvalid,
    /// 404: no scene with this `scene_id` is known (in memory or in the store).
    UnknownScene,
    /// 422: the scene's build failed, e.g. no collision-free samples could be drawn.
    SceneFailed,
    /// 422: a bound of this service is exceeded: samples, obstacles, mesh size, batch
    /// size, roadmap export limit.
    LimitExceeded,
    /// 503: too many builds or requests in progress; retry after `retry_after_s`.
    Overloaded,
    /// 503: the scene's build did not finish within `wait_ms`; it goes on, retry after
    /// `retry_after_s`.
    BuildTimeout,
    /// 422: a scene patch cannot be applied: a path that does not exist or is not a JSON
    /// Pointer, an index out of range, a `from` that is a prefix of its `path`, too many
    /// operations.
    InvalidPatch,
    /// 409: a scene patch's `test` operation found another value: the scene is not the
    /// one the patch was written against.
    PatchConflict,
    /// 404: no such route.
    NotFound,
    /// 405: the route does not accept this method.
    MethodNotAllowed,
    /// 500: a fault of the service (logged; the cause is not sent).
    Internal,
}

impl ProblemCode {
    /// Every code, in declaration order.
    pub const ALL: [ProblemCode; 25] = [
        Self::MalformedJson,
        Self::InvalidRequest,
        Self::UnsupportedMediaType,
        Self::BodyTooLarge,
        Self::RequestTimeout,
        Self::InvalidScene,
        Self::InvalidRobot,
        Self::InvalidObstacle,
        Self::InvalidParams,
        Self::InvalidJoints,
        Self::InvalidPosition,
        Self::StartInvalid,
        Self::GoalInvalid,
        Self::Unreachable,
        Self::PathInvalid,
        Self::UnknownScene,
        Self::SceneFailed,
        Self::LimitExceeded,
        Self::Overloaded,
        Self::BuildTimeout,
        Self::InvalidPatch,
        Self::PatchConflict,
        Self::NotFound,
        Self::MethodNotAllowed,
        Self::Internal,
    ];

    /// The code as it appears on the wire, e.g. `"invalid_scene"`.
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::MalformedJson => "malformed_json",
            Self::InvalidRequest => "invalid_request",
            Self::UnsupportedMediaType => "unsupported_media_type",
            Self::BodyTooLarge => "body_too_large",
            Self::RequestTimeout => "request_timeout",
            Self::InvalidScene => "invalid_scene",
            Self::InvalidRobot => "invalid_robot",
            Self::InvalidObstacle => "invalid_obstacle",
            Self::InvalidParams => "invalid_params",
            Self::InvalidJoints => "invalid_joints",
            Self::InvalidPosition => "invalid_position",
            Self::StartInvalid => "start_invalid",
            Self::GoalInvalid => "goal_invalid",
            Self::Unreachable => "unreachable",
            Self::PathInvalid => "path_invalid",
            Self::UnknownScene => "unknown_scene",
            Self::SceneFailed => "scene_failed",
            Self::LimitExceeded => "limit_exceeded",
            Self::Overloaded => "overloaded",
            Self::BuildTimeout => "build_timeout",
            Self::InvalidPatch => "invalid_patch",
            Self::PatchConflict => "patch_conflict",
            Self::NotFound => "not_found",
            Self::MethodNotAllowed => "method_not_allowed",
            Self::Internal => "internal",
        }
    }

    /// The HTTP status that goes with the code.
    pub const fn http_status(self) -> u16 {
        match self {
            Self::MalformedJson => 400,
            Self::UnknownScene | Self::NotFound => 404,
            Self::MethodNotAllowed => 405,
            Self::PatchConflict => 409,
            Self::RequestTimeout => 408,
            Self::BodyTooLarge => 413,
            Self::UnsupportedMediaType => 415,
            Self::InvalidRequest
            | Self::InvalidScene
            | Self::InvalidRobot
            | Self::InvalidObstacle
            | Self::InvalidParams
            | Self::InvalidJoints
            | Self::InvalidPosition
            | Self::StartInvalid
            | Self::GoalInvalid
            | Self::Unreachable
            | Self::PathInvalid
            | Self::SceneFailed
            | Self::InvalidPatch
            | Self::LimitExceeded => 422,
            Self::Internal => 500,
            Self::Overloaded | Self::BuildTimeout => 503,
        }
    }

    /// The problem type's title, e.g. `"Unknown scene"`.
    pub const fn title(self) -> &'static str {
        match self {
            Self::MalformedJson => "Malformed JSON",
            Self::InvalidRequest => "Invalid request",
            Self::UnsupportedMediaType => "Unsupported media type",
            Self::BodyTooLarge => "Body too large",
            Self::RequestTimeout => "Request timeout",
            Self::InvalidScene => "Invalid scene",
            Self::InvalidRobot => "Invalid robot",
            Self::InvalidObstacle => "Invalid obstacle",
            Self::InvalidParams => "Invalid parameters",
            Self::InvalidJoints => "Invalid joint vector",
            Self::InvalidPosition => "Invalid position",
            Self::StartInvalid => "Start configuration invalid",
            Self::GoalInvalid => "Goal configuration invalid",
            Self::Unreachable => "Position unreachable",
            Self::PathInvalid => "Path invalid",
            Self::UnknownScene => "Unknown scene",
            Self::SceneFailed => "Scene build failed",
            Self::LimitExceeded => "Limit exceeded",
            Self::Overloaded => "Overloaded",
            Self::BuildTimeout => "Build timeout",
            Self::InvalidPatch => "Invalid patch",
            Self::PatchConflict => "Patch conflict",
            Self::NotFound => "Not found",
            Self::MethodNotAllowed => "Method not allowed",
            Self::Internal => "Internal error",
        }
    }

    /// The problem type URI, `urn:armplan:problem:{code}`.
    pub fn type_uri(self) -> String {
        format!("urn:armplan:problem:{}", self.as_str())
    }
}

impl std::fmt::Display for ProblemCode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}
