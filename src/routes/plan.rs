//! `POST /v1/plan` and `POST /v1/plan/batch`.
//!
//! The scene comes from the cache (a hit, a load from the store, or a build shared with
//! every concurrent request for it, waited for at most `options.wait_ms`). The query runs
//! under a [`Termination`] made of the planning deadline (`options.timeout_ms`) and a
//! cancel flag that the handler's drop sets, so a client that goes away stops its query.
//!
//! Where it runs depends on what it may cost:
//! - **Inline, on the runtime**: the first part of a table-path query (`optimize: false`,
//!   both endpoints joint vectors, no trajectory asked for): endpoint checks, the table look-up, at most one
//!   certified connection per candidate node and the direct motion. That is tens of
//!   microseconds, and bounded; [`INLINE_BUDGET`] bounds it in time as well (past it, the
//!   query starts again on the pool). A hand-off to a blocking thread and back would cost
//!   more than the query, in latency (two thread wake-ups) and in CPU.
//! - **On the bounded blocking pool**: everything whose cost is not small or not bounded
//!   by the request itself: the local planner when the roadmap and the direct motion give
//!   nothing (it continues from the inline part's state), Cartesian endpoints (IK over a
//!   grid of approach angles), optimised plans (post-processing), trajectories (timing
//!   the path and certifying its blends, after the plan in the same task) and batches.
//!
//! Both give the same answers ([`Prepared::plan_first`] is the first part of
//! [`Prepared::plan`]).

use std::sync::Arc;
use std::time::{Duration, Instant};

use armplan_api::{
    BatchItem, BatchRequest, BatchResponse, InvalidQuery, InvalidStatus, PlanRequest, PlanResponse,
    ProblemCode, QueryResult, TablesState,
};
use armplan_core::planner::{Endpoint, FirstPart, PlanOutcome, Prepared, Timed};
use armplan_core::robot::Robot;
use armplan_core::termination::Termination;
use axum::extract::State;

use crate::AppState;
use crate::convert;
use crate::error::{Error, Result};
use crate::exec::CancelOnDrop;
use crate::extract::Json;

/// Longest a query's first part may run inline on the runtime before it is handed to the
/// pool (see the module documentation). The first part takes tens of microseconds; this
/// bound is for the rare query that would keep a runtime thread from other connections.
pub const INLINE_BUDGET: Duration = Duration::from_millis(1);

pub(super) async fn plan(
    State(state): State<AppState>,
    Json(req): Json<PlanRequest>,
) -> Result<Json<PlanResponse>> {
    let settings = convert::plan_options(&req.options, &state.config().limits)?;
    let scene = convert::scene_ref(&req.scene_id, &req.scene)?;
    let (prepared, cache) = state.prepared(scene, settings.wait).await?;
    let tables = tables_state(&prepared);
    let id = prepared.scene().hash().id();
    let started = Instant::now();
    let (start, goal) = (convert::endpoint(&req.start), convert::endpoint(&req.goal));
    let cancel = CancelOnDrop::new();
    let flag = cancel.flag();
    let (options, timeout) = (settings.options, settings.timeout);
    let traj = match &settings.trajectory {
        Some(ask) => Some((
            ask.clone(),
            convert::trajectory::limits(ask, prepared.scene().robot())?,
        )),
        None => None,
    };
    // A trajectory is computed on the pool, with the plan.
    let inline = traj.is_none()
        && !options.optimize
        && matches!(start, Endpoint::Joints(_))
        && matches!(goal, Endpoint::Joints(_));
    let robot = prepared.scene().robot().clone();
    let (outcome, timed) = if inline {
        let term = Termination::after(timeout).with_cancel(flag.clone());
        let budget = term.clone().with_deadline(started + INLINE_BUDGET);
        let outcome = match prepared.plan_first(&start, &goal, &options, &term, &budget) {
            FirstPart::Done(outcome) => outcome,
            FirstPart::Rest(rest) => {
                // The deadline keeps counting from the start of the inline part.
                let left = timeout.saturating_sub(started.elapsed());
                on_pool(&state, left, flag, move |term| {
                    rest.finish(&prepared, &options, term)
                })
                .await?
            }
            FirstPart::OverBudget => {
                let left = timeout.saturating_sub(started.elapsed());
                on_pool(&state, left, flag, move |term| {
                    prepared.plan(&start, &goal, &options, term)
                })
                .await?
            }
        };
        (outcome, None)
    } else {
        let wanted = traj.clone();
        on_pool(&state, timeout, flag, move |term| {
            let outcome = prepared.plan(&start, &goal, &options, term);
            let timed = wanted.and_then(|(ask, limits)| time(&prepared, &outcome, &ask, &limits));
            (outcome, timed)
        })
        .await?
    };
    let result = convert::outcome(&outcome, timeout);
    state.record_plan(&result, &outcome);
    let mut result = result?;
    attach(&mut result, timed, &robot, traj.as_ref())?;
    result.timing_us.close(started.elapsed().as_micros() as u64);
    drop(cancel);
    Ok(Json(PlanResponse::new(id, cache, tables, result)))
}

/// Whether `prepared` answers from its tables.
fn tables_state(prepared: &Prepared) -> TablesState {
    if prepared.roadmap().has_tables() {
        TablesState::Ready
    } else {
        TablesState::Pending
    }
}

/// The trajectory asked for, with its limits.
type Wanted = (convert::trajectory::TrajectoryAsk, (Vec<f64>, Vec<f64>));
/// A path's timing (or the problem with it) and what it took (us).
type TimedPath = (std::result::Result<Timed, Error>, f64);

/// Times the path of `outcome` (none without a path), certifying its blends.
fn time(
    prepared: &Prepared,
    outcome: &PlanOutcome,
    ask: &convert::trajectory::TrajectoryAsk,
    limits: &(Vec<f64>, Vec<f64>),
) -> Option<TimedPath> {
    let path = outcome.path()?;
    let waypoints: Vec<Vec<f64>> = (0..path.len()).map(|i| path.waypoint(i).to_vec()).collect();
    Some(super::trajectory::time_waypoints(
        prepared.checker(),
        &waypoints,
        ask,
        limits,
    ))
}

/// Puts the trajectory (when one was made) into `result`, with its time.
///
/// # Errors
/// The problem with timing the path ([`convert::trajectory::error`]).
fn attach(
    result: &mut QueryResult,
    timed: Option<TimedPath>,
    robot: &Robot,
    wanted: Option<&Wanted>,
) -> Result<()> {
    if let (Some((timed, us)), Some((_, limits))) = (timed, wanted) {
        let timed = timed?;
        result.trajectory = Some(convert::trajectory::timed(&timed, robot, limits));
        result.timing_us.trajectory = us.round() as u64;
    }
    Ok(())
}

/// `work` on the plan pool, under `timeout` (and the request's cancel `flag`) from when
/// it starts there: the whole query, or the rest of one begun inline.
async fn on_pool<F, T>(
    state: &AppState,
    timeout: Duration,
    flag: Arc<std::sync::atomic::AtomicBool>,
    work: F,
) -> Result<T>
where
    F: FnOnce(&Termination) -> T + Send + 'static,
    T: Send + 'static,
{
    state
        .plans()
        .run(move || work(&Termination::after(timeout).with_cancel(flag)))
        .await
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
    let tables = tables_state(&prepared);
    let id = prepared.scene().hash().id();
    let queries: Vec<_> = req
        .queries
        .iter()
        .map(|q| (convert::endpoint(&q.start), convert::endpoint(&q.goal)))
        .collect();
    let cancel = CancelOnDrop::new();
    let flag = cancel.flag();
    let (options, timeout) = (settings.options, settings.timeout);
    let traj = match &settings.trajectory {
        Some(ask) => Some((
            ask.clone(),
            convert::trajectory::limits(ask, prepared.scene().robot())?,
        )),
        None => None,
    };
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
                    let timed = traj
                        .as_ref()
                        .and_then(|(ask, limits)| time(&prepared, &outcome, ask, limits));
                    let result = convert::outcome(&outcome, timeout);
                    run_state.record_plan(&result, &outcome);
                    let robot = prepared.scene().robot();
                    match result
                        .and_then(|mut r| attach(&mut r, timed, robot, traj.as_ref()).map(|()| r))
                    {
                        Ok(mut r) => {
                            r.timing_us.close(started.elapsed().as_micros() as u64);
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
        tables,
        results,
    }))
}
