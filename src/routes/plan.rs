//! `POST /v1/plan` and `POST /v1/plan/batch`.
//!
//! The scene comes from the cache (a hit, a load from the store, or a build shared with
//! every concurrent request for it, waited for at most `options.wait_ms`). The query runs
//! on the bounded blocking pool under a [`Termination`] made of the planning deadline
//! (`options.timeout_ms`) and a cancel flag that the handler's drop sets, so a client that
//! goes away stops its query.

use std::sync::Arc;
use std::time::Instant;

use armplan_api::{
    BatchItem, BatchRequest, BatchResponse, InvalidQuery, InvalidStatus, PlanRequest, PlanResponse,
    ProblemCode,
};
use armplan_core::planner::Prepared;
use armplan_core::termination::Termination;
use axum::extract::State;

use crate::AppState;
use crate::convert;
use crate::error::{Error, Result};
use crate::exec::CancelOnDrop;
use crate::extract::Json;

pub(super) async fn plan(
    State(state): State<AppState>,
    Json(req): Json<PlanRequest>,
) -> Result<Json<PlanResponse>> {
    let settings = convert::plan_options(&req.options, &state.config().limits)?;
    let scene = convert::scene_ref(&req.scene_id, &req.scene)?;
    let (prepared, cache) = state.prepared(scene, settings.wait).await?;
    let id = prepared.scene().hash().id();
    let started = Instant::now();
    let (start, goal) = (convert::endpoint(&req.start), convert::endpoint(&req.goal));
    let cancel = CancelOnDrop::new();
    let flag = cancel.flag();
    let (options, timeout) = (settings.options, settings.timeout);
    let outcome = state
        .plans()
        .run(move || {
            let term = Termination::after(timeout).with_cancel(flag);
            prepared.plan(&start, &goal, &options, &term)
        })
        .await?;
    let result = convert::outcome(&outcome, timeout);
    state.record_plan(&result, &outcome);
    let mut result = result?;
    result.timing_us.total = started.elapsed().as_micros() as u64;
    drop(cancel);
    Ok(Json(PlanResponse::new(id, cache, result)))
}

pub(super) async fn batch(
    State(state): State<AppState>,
    Json(req): Json<BatchRequest>,
) -> Result<Json<BatchResponse>> {
    let limits = &state.config().limits;
    if req.queries.is_empty() {
        return Err(Error::field(
            ProblemCode::InvalidRequest,
            "queries",
            "a batch needs at least one query",
        ));
    }
    if req.queries.len() > limits.batch {
        return Err(Error::limit(
            "queries",
            format!(
                "{} queries; this service accepts at most {} per batch",
                req.queries.len(),
                limits.batch
            ),
        ));
    }
    let settings = convert::plan_options(&req.options, limits)?;
    let scene = convert::scene_ref(&req.scene_id, &req.scene)?;
    let (prepared, cache) = state.prepared(scene, settings.wait).await?;
    let id = prepared.scene().hash().id();
    let queries: Vec<_> = req
        .queries
        .iter()
        .map(|q| (convert::endpoint(&q.start), convert::endpoint(&q.goal)))
        .collect();
    let cancel = CancelOnDrop::new();
    let flag = cancel.flag();
    let (options, timeout) = (settings.options, settings.timeout);
    let run_state = state.clone();
    let results = state
        .plans()
        .run(move || {
            let prepared: Arc<Prepared> = prepared;
            queries
                .iter()
                .enumerate()
                // A client that went away gets no answer: the queries not started yet
                // are not run at all (each would still resolve its endpoints).
                .take_while(|_| !flag.load(std::sync::atomic::Ordering::Relaxed))
                .map(|(i, (start, goal))| {
                    let started = Instant::now();
                    let term = Termination::after(timeout).with_cancel(flag.clone());
                    let outcome = prepared.plan(start, goal, &options, &term);
                    let result = convert::outcome(&outcome, timeout);
                    run_state.record_plan(&result, &outcome);
                    match result {
                        Ok(mut r) => {
                            r.timing_us.total = started.elapsed().as_micros() as u64;
                            BatchItem::Plan(r)
                        }
                        Err(e) => BatchItem::Invalid(InvalidQuery {
                            status: InvalidStatus::Invalid,
                            error: e.prefixed(&format!("queries[{i}]")).problem(),
                        }),
                    }
                })
                .collect()
        })
        .await?;
    drop(cancel);
    Ok(Json(BatchResponse {
        scene_id: id,
        cache,
        results,
    }))
}
