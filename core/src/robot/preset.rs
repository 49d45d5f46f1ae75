//! The built-in robots: the paper's arm (`"pi-5dof"`, a DH table in cm) and two real
//! arms from their URDF sphere models with SRDF self-collision exclusions, embedded in the
//! binary (`robots/` of the repository, Apache-2.0):
//!
//! - `"panda"`: Franka Emika Panda, 7 revolute joints `panda_joint1..7`, 59 collision
//!   spheres including the hand and fingers; base `panda_link0`, tip `panda_link7` (the
//!   default tip: the end of the movable chain; the flange, hand and fingers hang below
//!   it by fixed joints and move with it). Metres.
//! - `"ur5"`: Universal Robots UR5 on a table mount (root `offset_link`; the arm's
//!   `base_link` is 0.9144 m above it) with a force-torque sensor and a Robotiq 85
//!   gripper (all gripper joints fixed), 6 revolute joints, 40 spheres; tip
//!   `wrist_3_link`. Metres.
//!
//! Each URDF preset is parsed once per process and then cloned (its geometry is shared).

use super::Robot;
use super::urdf::{UrdfModel, parse_srdf};
use std::collections::BTreeMap;
use std::sync::OnceLock;

/// Name of the Panda preset.
pub const PANDA: &str = "panda";
/// Name of the UR5 preset.
pub const UR5: &str = "ur5";

/// The Panda's URDF (sphere model), as embedded.
pub const PANDA_URDF: &str = include_str!("../../../robots/panda/panda_spherized.urdf");
/// The Panda's SRDF.
pub const PANDA_SRDF: &str = include_str!("../../../robots/panda/panda.srdf");
/// The UR5's URDF (sphere model), as embedded.
pub const UR5_URDF: &str = include_str!("../../../robots/ur5/ur5_spherized.urdf");
/// The UR5's SRDF.
pub const UR5_SRDF: &str = include_str!("../../../robots/ur5/ur5.srdf");

/// Names of every built-in robot.
pub const NAMES: [&str; 3] = [super::PI_5DOF, PANDA, UR5];

/// A built-in robot by name, or `None` for an unknown name.
///
/// ```
/// let panda = armplan_core::robot::preset("panda").unwrap();
/// assert_eq!(panda.dof(), 7);
/// assert_eq!(panda.body().shapes().len(), 59);
/// assert!(armplan_core::robot::preset("kuka").is_none());
/// ```
pub fn preset(name: &str) -> Option<Robot> {
    static PANDA_ROBOT: OnceLock<Robot> = OnceLock::new();
    static UR5_ROBOT: OnceLock<Robot> = OnceLock::new();
    match name {
        PANDA => Some(
            PANDA_ROBOT
                .get_or_init(|| from_documents(PANDA_URDF, PANDA_SRDF))
                .clone(),
        ),
        UR5 => Some(
            UR5_ROBOT
                .get_or_init(|| from_documents(UR5_URDF, UR5_SRDF))
                .clone(),
        ),
        super::PI_5DOF => Some(Robot::pi_5dof()),
        _ => None,
    }
}

/// The URDF and SRDF of a URDF preset (`None` for other names).
pub fn documents(name: &str) -> Option<(&'static str, &'static str)> {
    match name {
        PANDA => Some((PANDA_URDF, PANDA_SRDF)),
        UR5 => Some((UR5_URDF, UR5_SRDF)),
        _ => None,
    }
}

fn from_documents(urdf: &str, srdf: &str) -> Robot {
    let model = UrdfModel::parse(urdf).expect("the embedded URDF parses");
    let disabled = parse_srdf(srdf, &model).expect("the embedded SRDF parses");
    let chain = model
        .select(None, None)
        .expect("the embedded URDF has one chain");
    Robot::from_urdf(chain, &disabled, &BTreeMap::new()).expect("the embedded robot is valid")
}
