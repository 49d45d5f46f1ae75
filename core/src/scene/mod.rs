//! Scenes: the robot, its obstacles and the roadmap parameters that together determine a
//! prepared roadmap.

mod hash;
mod obstacle;

pub use hash::{ALGORITHM_VERSION, SceneHash};
pub use obstacle::{
    IDENTITY_ROTATION, MAX_COORDINATE, MAX_MESH_TRIANGLES, MAX_MESH_VERTICES, Obstacle,
    ObstacleError,
};

use crate::collision::{CollisionChecker, CollisionError};
use crate::roadmap::{ParamsError, RoadmapParams};
use crate::robot::Robot;

/// A validated scene: what a prepared roadmap is built from and keyed by.
#[derive(Clone, Debug)]
pub struct Scene {
    robot: Robot,
    obstacles: Vec<Obstacle>,
    params: RoadmapParams,
    hash: SceneHash,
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
        let mut scene = Self {
            robot,
            obstacles,
            params,
            hash: SceneHash([0; 32]),
        };
        scene.hash = hash::scene_hash(&scene);
        Ok(scene)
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

    /// The collision checker of this scene (robot, obstacles, margin).
    ///
    /// # Errors
    /// [`CollisionError`] if parry3d rejects a shape.
    pub fn checker(&self) -> Result<CollisionChecker, CollisionError> {
        CollisionChecker::new(self.robot.clone(), &self.obstacles, self.params.margin)
    }

    /// The paper's scene: `pi-5dof`, [`paper_box`], the given parameters.
    pub fn paper(params: RoadmapParams) -> Self {
        Self::new(Robot::pi_5dof(), vec![paper_box()], params).expect("the paper scene is valid")
    }
}

/// The paper's obstacle: a 10 x 13 x 10 cm box, placed (the paper gives no position) so
/// that it blocks the straight end-effector line from the paper's start (5, 10, 20) to its
/// goal (0, 20, 0) while the start and goal configurations
/// `(1.11, 1.23, -0.13, -4.07, 0)` and `(1.57, 1.02, -1.82, -1.82, 0)` stay clear of it.
pub fn paper_box() -> Obstacle {
    Obstacle::Box {
        center: PAPER_BOX_CENTER,
        size: [10.0, 13.0, 10.0],
        rotation: IDENTITY_ROTATION,
    }
}

/// Centre of [`paper_box`]: the box spans x in [1.5, 11.5], y in [9, 22], z in [4, 14].
pub const PAPER_BOX_CENTER: [crate::math::Real; 3] = [6.5, 15.5, 9.0];
/// The paper's start configuration (t5 = 0).
pub const PAPER_START: [crate::math::Real; 5] = [1.11, 1.23, -0.13, -4.07, 0.0];
/// The paper's goal configuration (t5 = 0).
pub const PAPER_GOAL: [crate::math::Real; 5] = [1.57, 1.02, -1.82, -1.82, 0.0];
