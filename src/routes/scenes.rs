//! `/v1/scenes`: list (`GET /v1/scenes`), prepare (`POST`), derive (`PATCH`), inspect
//! (`GET`), evict (`DELETE`) and export
//! (`GET .../roadmap`) roadmaps, and describe a scene's robot (`GET .../robot`).

use std::time::Duration;

use armplan_api::{PatchOp, ProblemCode, RobotModel, Scene, SceneList, SceneStatus};
use axum::extract::rejection::{PathRejection, QueryRejection};
use axum::extract::{Path, Query, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;

use crate::AppState;
use crate::config::Limits;
use crate::convert;
use crate::error::{Error, Result};
use crate::extract::Json;
use crate::scenes::Lookup;

/// Default `limit` of a roadmap export (points).
const DEFAULT_EXPORT_POINTS: usize = 5_000;

fn scene_id(path: std::result::Result<Path<String>, PathRejection>) -> Result<String> {
    path.map(|Path(id)| id)
        .map_err(|e| Error::field(ProblemCode::InvalidRequest, "scene_id", e.body_text()))
}

/// `POST /v1/scenes`: `200 ready` (in memory or in the store), or `202 building` (the
/// build started now, or was running; a scene whose last build failed is built again).
pub(super) async fn create(
    State(state): State<AppState>,
    Json(scene): Json<Scene>,
) -> Result<Response> {
    prepare(&state, &scene).await
}

/// `PATCH /v1/scenes/{scene_id}`: applies a JSON Patch ([`armplan_api::patch`]) to the
/// scene's definition and prepares the result as `POST /v1/scenes` would (the same
/// answers; `Location` names the new scene, whose id is the content hash of the patched
/// definition). The patched scene repairs from the robot layer and the scene layers of
/// the scenes it shares obstacles with.
///
/// # Errors
/// `404 unknown_scene`; `422 invalid_patch` (naming the operation's `path` or `from`) or
/// `409 patch_conflict` (a `test` that failed) when the patch does not apply; the errors
/// of `POST /v1/scenes` for the patched scene, their fields in that scene (e.g.
/// `obstacles[2].radius`).
pub(super) async fn patch(
    State(state): State<AppState>,
    path: std::result::Result<Path<String>, PathRejection>,
    Json(ops): Json<Vec<PatchOp>>,
) -> Result<Response> {
    let id = scene_id(path)?;
    let Some((_, definition)) = state.scenes().lookup(&id).await? else {
        return Err(Error::unknown_scene(&id));
    };
    let mut doc = serde_json::to_value(&*definition).map_err(Error::internal)?;
    crate::patch::apply(&mut doc, &ops)?;
    let bytes = serde_json::to_vec(&doc).map_err(Error::internal)?;
    let scene: Scene = crate::extract::parse(&bytes)?;
    prepare(&state, &scene).await
}

/// Accepts `scene` and starts its preparation (or finds it prepared): the answer of
/// `POST /v1/scenes`.
async fn prepare(state: &AppState, scene: &Scene) -> Result<Response> {
    let input = convert::scene(
        scene,
        "",
        &state.config().limits,
        state.config().cache_bytes,
    )?;
    let id = input.scene.hash().id();
    let robot = convert::robot_info(input.scene.robot());
    // The answer leaves the definition out: the client has just sent it, and a scene
    // (a mesh, a long DH table) can be large.
    let lookup = match state.scenes().lookup(&id).await? {
        Some((l @ (Lookup::Ready(_) | Lookup::Building), _)) => l,
        Some((Lookup::Failed(_), _)) | None => state.scenes().ensure(input)?,
    };
    let status = SceneStatus {
        robot: Some(robot),
        ..convert::scene_status(&id, lookup)
    };
    let code = match status.status {
        armplan_api::BuildState::Building => StatusCode::ACCEPTED,
        _ => StatusCode::OK,
    };
    let mut response = (code, Json(status)).into_response();
    if let Ok(v) = HeaderValue::from_str(&format!("/v1/scenes/{id}")) {
        response.headers_mut().insert(header::LOCATION, v);
    }
    Ok(response)
}

/// `GET /v1/scenes/{scene_id}`: the status, and the scene's definition (canonical), from
/// memory or the store.
pub(super) async fn status(
    State(state): State<AppState>,
    path: std::result::Result<Path<String>, PathRejection>,
) -> Result<Json<SceneStatus>> {
    let id = scene_id(path)?;
    match state.scenes().lookup(&id).await? {
        Some((l, scene)) => Ok(Json(SceneStatus {
            // The robot as this service reads it (a stored scene's robot was valid when
            // it was prepared; were it not now, the answer just leaves `robot` out).
            robot: convert::robot(&scene.robot, "robot", &Limits::unbounded())
                .ok()
                .map(|r| convert::robot_info(&r)),
            scene: Some(Scene::clone(&scene)),
            ..convert::scene_status(&id, l)
        })),
        None => Err(Error::unknown_scene(&id)),
    }
}

/// `DELETE /v1/scenes/{scene_id}`: `204`, or `404` when nothing knew the scene.
pub(super) async fn delete(
    State(state): State<AppState>,
    path: std::result::Result<Path<String>, PathRejection>,
) -> Result<StatusCode> {
    let id = scene_id(path)?;
    if state.scenes().remove(&id).await? {
        Ok(StatusCode::NO_CONTENT)
    } else {
        Err(Error::unknown_scene(&id))
    }
}

/// Default `limit` of a scene listing.
const DEFAULT_LIST_LIMIT: usize = 100;
/// Largest `limit` of a scene listing.
const MAX_LIST_LIMIT: usize = 1000;
/// Longest `after` of a scene listing, in characters (`openapi.yaml`'s `maxLength`; a
/// scene id has 32).
const MAX_LIST_AFTER: usize = 64;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ListQuery {
    limit: Option<usize>,
    after: Option<String>,
}

/// `GET /v1/scenes?limit=N&after=ID`: the scenes known in memory or in the store, by id,
/// a page at a time.
pub(super) async fn list(
    State(state): State<AppState>,
    query: std::result::Result<Query<ListQuery>, QueryRejection>,
) -> Result<Json<SceneList>> {
    let Query(q) = query.map_err(|e| Error::client(ProblemCode::InvalidRequest, e.body_text()))?;
    let limit = q.limit.unwrap_or(DEFAULT_LIST_LIMIT);
    if limit == 0 {
        return Err(Error::field(
            ProblemCode::InvalidParams,
            "limit",
            "limit must be at least 1",
        ));
    }
    convert::within("limit", limit, MAX_LIST_LIMIT, "scenes")?;
    if q.after
        .as_ref()
        .is_some_and(|a| a.chars().count() > MAX_LIST_AFTER)
    {
        return Err(Error::field(
            ProblemCode::InvalidParams,
            "after",
            format!("after is a scene id, at most {MAX_LIST_AFTER} characters"),
        ));
    }
    let scenes = state.scenes().clone();
    // Reads the store's index and sorts every known scene: off the runtime.
    let (page, more) = state
        .plans()
        .run(move || scenes.list(q.after.as_deref(), limit))
        .await?;
    Ok(Json(convert::scene_list(page, more)))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ExportQuery {
    limit: Option<usize>,
    wait_ms: Option<u64>,
}

/// `GET /v1/scenes/{scene_id}/roadmap?limit=N&wait_ms=W`.
pub(super) async fn roadmap(
    State(state): State<AppState>,
    path: std::result::Result<Path<String>, PathRejection>,
    query: std::result::Result<Query<ExportQuery>, QueryRejection>,
) -> Result<Response> {
    let id = scene_id(path)?;
    let Query(q) = query.map_err(|e| Error::client(ProblemCode::InvalidRequest, e.body_text()))?;
    let limits = &state.config().limits;
    let limit = q
        .limit
        .unwrap_or(DEFAULT_EXPORT_POINTS.min(limits.export_points));
    if limit == 0 {
        return Err(Error::field(
            ProblemCode::InvalidParams,
            "limit",
            "limit must be at least 1",
        ));
    }
    convert::within("limit", limit, limits.export_points, "points")?;
    let wait_ms = convert::within("wait_ms", q.wait_ms.unwrap_or(0), limits.wait_ms, "ms")?;
    let (prepared, _) = state
        .scenes()
        .get_id(&id, Duration::from_millis(wait_ms))
        .await?;
    // Thousands of points, nodes and edges: serialise off the runtime.
    let body = state
        .plans()
        .run(move || serde_json::to_vec(&convert::roadmap_export(&id, prepared.roadmap(), limit)))
        .await?
        .map_err(Error::internal)?;
    Ok((
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/json"),
        )],
        body,
    )
        .into_response())
}

/// `GET /v1/scenes/{scene_id}/robot`: the scene's robot model (links, joints, collision
/// shapes; [`armplan_api::robot`]), in any build state (building, ready or failed), from
/// the definition in memory or the store.
///
/// # Errors
/// `404 unknown_scene` when neither memory nor the store knows the scene; `500 internal`
/// if a stored definition's robot no longer converts (a scene is stored only once
/// accepted), and `503 overloaded` when the worker pool is full.
pub(super) async fn robot(
    State(state): State<AppState>,
    path: std::result::Result<Path<String>, PathRejection>,
) -> Result<Json<RobotModel>> {
    let id = scene_id(path)?;
    let Some((_, scene)) = state.scenes().lookup(&id).await? else {
        return Err(Error::unknown_scene(&id));
    };
    // Reading a URDF robot parses its document and samples its self-collision pairs: off
    // the runtime.
    let model = state
        .plans()
        .run(move || {
            convert::robot(&scene.robot, "robot", &Limits::unbounded())
                .map(|r| convert::robot_model(&id, &r))
                .map_err(|e| {
                    Error::internal(format!(
                        "scene {id}: its robot no longer converts: {}",
                        e.problem().detail
                    ))
                })
        })
        .await??;
    Ok(Json(model))
}
