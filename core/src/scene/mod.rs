//! Scenes: the robot, its obstacles and the roadmap parameters that together determine a
//! prepared roadmap.

mod hash;

use std::sync::{Arc, OnceLock};

pub use crate::geometry::{
    IDENTITY_ROTATION, MAX_COORDINATE, MAX_MESH_TRIANGLES, MAX_MESH_VERTICES, Obstacle,
    ObstacleError, PAPER_BOX_CENTER, paper_box,
};
pub(crate) use hash::encode_obstacle as obstacle_key;
pub use hash::{ALGORITHM_VERSION, SceneHash};

use crate::collision::{CollisionChecker, CollisionError};
use crate::roadmap::{ParamsError, RoadmapParams};
use crate::robot::Robot;

/// A validated scene: what a prepared roadmap is built from and keyed by.
///
/// Cheap to clone (the collision world is shared). Validation ([`Scene::new`]) checks
/// everything but parry3d's acceptance of hulls and meshes and computes the hash;
/// [`Scene::checker`] builds the collision world once, on first use, and every clone of
/// the scene (and every [`crate::planner::Prepared`] made from it) shares that one world.
/// So a caller that only needs the hash (a cache look-up) never pays for the world.
#[derive(Clone, Debug)]
pub struct Scene {
    robot: Robot,
    obstacles: Vec<Obstacle>,
    /// The obstacles' names (labels of the wire's scene diffs), one per obstacle, or
    /// empty when none has one. Hashed, never used by the build.
    names: Vec<Option<String>>,
    params: RoadmapParams,
    hash: SceneHash,
    checker: Arc<OnceLock<Result<Arc<CollisionChecker>, CollisionError>>>,
}

/// Why a scene was rejected.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SceneError {
    /// An obstacle is invalid.
    #[error("obstacles[{index}]: {source}")]
    Obstacle {
        /// Its index.
        index: usize,
        /// What is wrong.
        source: ObstacleError,
    },
    /// A roadmap parameter is out of range.
    #[error(transparent)]
    Params(#[from] ParamsError),
    /// The collision world could not be built (e.g. parry3d rejected a mesh).
    #[error(transparent)]
    Collision(#[from] CollisionError),
}

impl Scene {
    /// Validates obstacles (into canonical form) and parameters and computes the hash.
    ///
    /// # Errors
    /// [`SceneError`] naming what is at fault.
    ///
    /// ```
    /// use armplan_core::{robot::Robot, roadmap::RoadmapParams, scene::{self, Scene}};
    /// let a = Scene::new(Robot::pi_5dof(), vec![scene::paper_box()], RoadmapParams::default()).unwrap();
    /// let b = Scene::new(Robot::pi_5dof(), vec![scene::paper_box()], RoadmapParams { seed: 2, ..Default::default() }).unwrap();
    /// assert_ne!(a.hash(), b.hash());
    /// assert_eq!(a.hash().id().len(), 32);
    /// ```
    pub fn new(
        robot: Robot,
        obstacles: Vec<Obstacle>,
        params: RoadmapParams,
    ) -> Result<Self, SceneError> {
        params.validate()?;
        let obstacles = obstacles
            .iter()
            .enumerate()
            .map(|(index, o)| {
                o.validate()
                    .map_err(|source| SceneError::Obstacle { index, source })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let hash = hash::scene_hash(&robot, &obstacles, &[], &params);
        Ok(Self {
            robot,
            obstacles,
            names: Vec::new(),
            params,
            hash,
            checker: Arc::default(),
        })
    }

    /// [`Scene::new`], then [`Scene::checker`]: a scene whose collision world is built and
    /// accepted (parry3d's hull and mesh checks included).
    ///
    /// # Errors
    /// As [`Scene::new`], and [`SceneError::Collision`] if parry3d rejects a shape.
    pub fn checked(
        robot: Robot,
        obstacles: Vec<Obstacle>,
        params: RoadmapParams,
    ) -> Result<Self, SceneError> {
        let scene = Self::new(robot, obstacles, params)?;
        scene.checker()?;
        Ok(scene)
    }

    /// This scene with its obstacles named: `names[i]` labels obstacle `i`. Names are
    /// part of the scene's identity (its hash: the service answers a scene's definition
    /// by its id, names included) but never of its roadmap: two scenes that differ only
    /// in names share every obstacle's scene-layer blocks. All `None` is no names (the
    /// hash of [`Scene::new`]).
    ///
    /// # Panics
    /// If `names` does not have one entry per obstacle (a caller's bug).
    pub fn with_names(mut self, names: Vec<Option<String>>) -> Self {
        assert_eq!(names.len(), self.obstacles.len(), "one name per obstacle");
        if names.iter().all(Option::is_none) && self.names.is_empty() {
            // No names, as before: the hash stands.
            return self;
        }
        self.names = if names.iter().any(Option::is_some) {
            names
        } else {
            Vec::new()
        };
        self.hash = hash::scene_hash(&self.robot, &self.obstacles, &self.names, &self.params);
        self
    }

    /// The obstacles' names, index for index, or empty when none is named.
    pub fn names(&self) -> &[Option<String>] {
        &self.names
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The obstacles, in canonical form.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// The roadmap parameters.
    pub fn params(&self) -> &RoadmapParams {
        &self.params
    }

    /// The canonical hash.
    pub fn hash(&self) -> SceneHash {
        self.hash
    }

    /// The key of this scene's robot layer ([`crate::roadmap::RobotLayer`]): a hash of the
    /// robot and the roadmap parameters, the obstacles left out. Scenes that differ only
    /// in their obstacles share it.
    pub fn layer_key(&self) -> SceneHash {
        hash::layer_hash(&self.robot, &self.params)
    }

    /// The collision checker of this scene (robot, obstacles, margin): built on the first
    /// call (by any clone of the scene), then shared; later calls cost an `Arc` clone.
    ///
    /// # Errors
    /// [`CollisionError`] if parry3d rejects a shape (the same error on every call).
    ///
    /// # Complexity
    /// First call: the parry3d world, `O(triangles log triangles)` for meshes and
    /// `O(points log points)` for hulls. Later calls `O(1)`.
    pub fn checker(&self) -> Result<Arc<CollisionChecker>, CollisionError> {
        self.checker
            .get_or_init(|| {
                CollisionChecker::from_canonical(
                    self.robot.clone(),
                    &self.obstacles,
                    self.params.margin,
                )
                .map(Arc::new)
            })
            .clone()
    }

    /// Whether the collision world has been built (by [`Scene::checker`]).
    pub fn has_checker(&self) -> bool {
        self.checker.get().is_some()
    }

    /// The paper's scene: `pi-5dof`, [`paper_box`], the given parameters.
    pub fn paper(params: RoadmapParams) -> Self {
        Self::new(Robot::pi_5dof(), vec![paper_box()], params).expect("the paper scene is valid")
    }
}

/// A table-top workcell of the MotionBenchMaker kind (metres, robot base at the origin):
/// the table (0.9 x 1.4 m, top at z = 0), and 14 boxes and cylinders of 4-12 cm drawn
/// from `seed` on and above it within an arm's reach, rotated about z: 15 obstacles. The
/// benchmark scene of the real-arm benches and the coverage tool (the same seed gives
/// the same obstacles).
pub fn workcell(seed: u64) -> Vec<Obstacle> {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut out = vec![Obstacle::Box {
        center: [0.55, 0.0, -0.02],
        size: [0.9, 1.4, 0.04],
        rotation: IDENTITY_ROTATION,
    }];
    for k in 0..14 {
        let center = [
            rng.random_range(0.3..0.8),
            rng.random_range(-0.6..0.6),
            rng.random_range(0.05..0.6),
        ];
        let yaw: crate::math::Real = rng.random_range(-3.1..3.1);
        let rotation = [(yaw / 2.0).cos(), 0.0, 0.0, (yaw / 2.0).sin()];
        out.push(if k % 2 == 0 {
            Obstacle::Box {
                center,
                size: [
                    rng.random_range(0.04..0.12),
                    rng.random_range(0.04..0.12),
                    rng.random_range(0.04..0.12),
                ],
                rotation,
            }
        } else {
            Obstacle::Cylinder {
                center,
                radius: rng.random_range(0.02..0.06),
                height: rng.random_range(0.04..0.12),
                rotation,
            }
        });
    }
    out
}

/// The paper's start configuration (t5 = 0).
pub const PAPER_START: [crate::math::Real; 5] = [1.11, 1.23, -0.13, -4.07, 0.0];
/// The paper's goal configuration (t5 = 0).
pub const PAPER_GOAL: [crate::math::Real; 5] = [1.57, 1.02, -1.82, -1.82, 0.0];

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 12.2: validating and hashing a scene builds no collision world; the first
    /// `checker()` builds it once, and every clone (what a cache entry, a build and a
    /// `Prepared` hold) shares that one world.
    #[test]
    fn the_collision_world_is_built_once_on_demand_and_shared() {
        let scene = Scene::new(
            Robot::pi_5dof(),
            vec![paper_box()],
            RoadmapParams::default(),
        )
        .unwrap();
        let copy = scene.clone();
        assert!(!scene.has_checker() && !copy.has_checker());
        let a = copy.checker().unwrap();
        assert!(scene.has_checker());
        let b = scene.checker().unwrap();
        assert!(Arc::ptr_eq(&a, &b));
    }
}
