//! The service's own bounds and defaults (not the core's rules): what a request may ask
//! for, and the shared wording of the refusals.

use armplan_api::ProblemCode;
use armplan_core as core;
use core::math::Short;

use crate::error::Error;

/// Bytes the all-pairs tables of a scene may take at most: 6 bytes per node pair (f32
/// distance + u16 next hop), [`core::roadmap::max_nodes`] nodes at most.
pub fn estimated_table_bytes(params: &core::roadmap::RoadmapParams) -> u64 {
    let nodes = core::roadmap::max_nodes(params.samples as u64, params.sheets as u64);
    nodes.saturating_mul(nodes).saturating_mul(6)
}

/// Smallest `options.step` (radians). The refined path has a waypoint every `step`
/// radians (per joint), so the step bounds the size of the answer: a path of joint
/// length `L` has at most about `L / step` waypoints. (Found by the fuzz test: a step of
/// 1e-300 made one plan allocate without bound; the core now clamps to the same bound.)
pub const MIN_STEP: f64 = armplan_core::planner::MIN_STEP;

/// Default `options.wait_ms`.
pub const DEFAULT_WAIT_MS: u64 = 30_000;
/// Default `options.timeout_ms`.
pub const DEFAULT_TIMEOUT_MS: u64 = 1_000;

/// `value` of the request's `field`, if within the service's `bound` (in `unit`).
///
/// # Errors
/// `limit_exceeded` naming `field` when `value > bound`.
pub fn within<T: PartialOrd + std::fmt::Display>(
    field: &str,
    value: T,
    bound: T,
    unit: &str,
) -> Result<T, Error> {
    if value > bound {
        let name = field.rsplit('.').next().unwrap_or(field);
        return Err(Error::limit(
            field,
            format!("{name} {value} exceeds this service's bound of {bound} {unit}"),
        ));
    }
    Ok(value)
}

/// `value` of a Cartesian coordinate `field` (`position[1]`, `goal.position[0]`), if finite
/// and within the accepted magnitude ([`core::geometry::MAX_COORDINATE`], the bound of
/// every scene coordinate): the one check, and the one code (`invalid_position`), for
/// `/v1/ik` and for plan endpoints.
///
/// # Errors
/// `invalid_position` naming `field`.
pub fn position(field: &str, value: f64) -> Result<f64, Error> {
    if !value.is_finite() {
        return Err(Error::field(
            ProblemCode::InvalidPosition,
            field,
            format!("{field} is not a finite number"),
        ));
    }
    if value.abs() > core::geometry::MAX_COORDINATE {
        return Err(too_large_position(field, value));
    }
    Ok(value)
}

/// The refusal of a coordinate beyond [`core::geometry::MAX_COORDINATE`].
pub(crate) fn too_large_position(field: &str, value: f64) -> Error {
    Error::field(
        ProblemCode::InvalidPosition,
        field,
        format!(
            "{field} = {} is beyond the accepted magnitude {}",
            Short(value),
            Short(core::geometry::MAX_COORDINATE)
        ),
    )
}
