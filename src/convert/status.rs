//! Scene states to their wire form.

use armplan_api::{BuildState, SceneStatus};

use crate::error::Error;
use crate::scenes::Lookup;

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
        scene: None,
    }
}
