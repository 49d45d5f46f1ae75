//! Wire types (`armplan-api`) to validated core types (`armplan-core`) and back: the only
//! place where the two meet. Wire mapping only: the planning, IK and validation rules live
//! in the core; the service's own bounds live in [`policy`].
//!
//! Split by resource as `routes/` is: [`scene`] (scenes, robots, obstacles, roadmap
//! parameters), [`plan`] (endpoints, options, outcomes, paths), [`kinematics`] (`/v1/fk`,
//! `/v1/ik`), [`roadmap`] (build statistics, exports), [`robot`] (a scene's robot model),
//! [`status`] (scene states and listings), [`trajectory`] (`options.trajectory` and the
//! timed trajectory). Everything is re-exported here, so
//! `crate::convert::{scene, stats, SceneInput, SceneRef, ...}` name the same items as before
//! the split.
//!
//! Every rejection names the field at fault as a path into the request body, e.g.
//! `scene.obstacles[2].size[1]`, `scene.robot.joints[0].min` or `start.joints`. Functions
//! that read a scene take the `prefix` under which the scene sits in the body (`"scene"`
//! in plan requests, `""` when the scene is the body).

pub mod kinematics;
pub mod plan;
pub mod policy;
pub mod roadmap;
pub mod robot;
pub mod scene;
pub mod status;
pub mod trajectory;

pub use kinematics::{fk, ik};
pub use plan::{
    PlanSettings, SceneRef, endpoint, endpoint_error, outcome, path, plan_options, scene_ref,
};
pub use policy::{DEFAULT_TIMEOUT_MS, DEFAULT_WAIT_MS, MIN_STEP, estimated_table_bytes, within};
pub use roadmap::{roadmap_export, stats};
pub use robot::robot_model;
pub use scene::{SceneInput, accept, roadmap_params, robot, robot_info, scene, scene_hashed};
pub use status::{scene_list, scene_status};

/// `prefix.rest`, or `rest` for an empty prefix.
pub fn join(prefix: &str, rest: &str) -> String {
    if prefix.is_empty() {
        rest.to_owned()
    } else if rest.starts_with('[') {
        format!("{prefix}{rest}")
    } else {
        format!("{prefix}.{rest}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_join_under_their_prefix() {
        assert_eq!(join("", "robot"), "robot");
        assert_eq!(join("scene", "robot"), "scene.robot");
        assert_eq!(join("queries", "[2]"), "queries[2]");
    }

    #[test]
    fn the_estimate_is_six_bytes_per_node_pair() {
        let p = armplan_core::roadmap::RoadmapParams::default();
        // 2,000 points on 2 sheets plus the sampled layer (one point in four).
        assert_eq!(estimated_table_bytes(&p), 6 * 4500 * 4500);
    }
}
