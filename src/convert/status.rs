//! Scene states to their wire form.

use armplan_api::{BuildState, SceneList, SceneListing, SceneStatus};

use crate::error::Error;
use crate::scenes::{ListedState, Lookup, Summary};

/// The wire status of scene `id` in state `lookup`, without its definition
/// (`scene: None`); a failure carries its problem (`scene_failed`).
pub fn scene_status(id: &str, lookup: Lookup) -> SceneStatus {
    let (status, stats, error) = match lookup {
        Lookup::Ready(stats) => (BuildState::Ready, Some(stats), None),
        Lookup::Building => (BuildState::Building, None, None),
        Lookup::Failed(e) => (BuildState::Failed, None, Some(Error::from(e).problem())),
    };
    SceneStatus {
        scene_id: id.to_owned(),
        status,
        stats,
        error,
        robot: None,
        scene: None,
    }
}

/// A page of the scene listing in its wire form; `more` when scenes follow it.
pub fn scene_list(page: Vec<Summary>, more: bool) -> SceneList {
    let next_after = if more {
        page.last().map(|s| s.id.clone())
    } else {
        None
    };
    let scenes = page
        .into_iter()
        .map(|s| SceneListing {
            scene_id: s.id,
            status: match s.state {
                ListedState::Ready => BuildState::Ready,
                ListedState::Building => BuildState::Building,
                ListedState::Failed => BuildState::Failed,
            },
            memory_bytes: s.memory_bytes,
            store_bytes: s.store_bytes,
            last_used_ms: s.used_unix_ms,
        })
        .collect();
    SceneList { scenes, next_after }
}
