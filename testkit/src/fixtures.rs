//! Fixtures shared by the tests and tools, as wire JSON: the paper's arm, scene and
//! query, the UR5 arm, and seeded configurations.

use serde_json::{Value, json};

use crate::oracle::{Oracle, PI_5DOF};
use crate::rng::Rng;

/// The paper's scene (robot `pi-5dof`, one box) with `samples` roadmap samples, seed 1.
pub fn paper(samples: usize) -> Value {
    json!({
        "robot": "pi-5dof",
        "obstacles": [{"type": "box", "center": [6.5, 15.5, 9.0], "size": [10, 13, 10]}],
        "roadmap": {"samples": samples, "seed": 1}
    })
}

/// The paper's start configuration (`{"joints"}`).
pub fn paper_start() -> Value {
    json!({"joints": PAPER_START})
}

/// The paper's goal configuration (`{"joints"}`).
pub fn paper_goal() -> Value {
    json!({"joints": PAPER_GOAL})
}

/// The paper's start joints.
pub const PAPER_START: [f64; 5] = [1.11, 1.23, -0.13, -4.07, 0.0];
/// The paper's goal joints.
pub const PAPER_GOAL: [f64; 5] = [1.57, 1.02, -1.82, -1.82, 0.0];

/// The UR5 as a standard DH table `(alpha, a, d)` per joint (metres; Universal Robots'
/// published parameters).
pub const UR5_DH: [(f64, f64, f64); 6] = {
    const H: f64 = std::f64::consts::FRAC_PI_2;
    [
        (H, 0.0, 0.089159),
        (0.0, -0.425, 0.0),
        (0.0, -0.39225, 0.0),
        (H, 0.0, 0.10915),
        (-H, 0.0, 0.09465),
        (0.0, 0.0, 0.0823),
    ]
};

/// The UR5 as a wire robot: [`UR5_DH`], every joint in `[-limit, limit]`, one link
/// radius for all links.
pub fn ur5_robot(limit: f64, link_radius: f64) -> Value {
    let joints: Vec<Value> = UR5_DH
        .iter()
        .map(|&(alpha, a, d)| json!({"alpha": alpha, "a": a, "d": d, "min": -limit, "max": limit}))
        .collect();
    json!({"convention": "standard", "joints": joints, "link_radius": link_radius})
}

/// The `pi-5dof` joint limits `(min, max)`.
pub fn pi_5dof_limits() -> Vec<(f64, f64)> {
    PI_5DOF.iter().map(|&(_, _, _, lo, hi)| (lo, hi)).collect()
}

/// A seeded configuration of `oracle`'s robot (DH or URDF), uniform within its limits,
/// with more than `clearance` to every obstacle and (URDF) free of self-collision (by the
/// oracle).
///
/// # Panics
/// When none of 100,000 draws is that clear.
pub fn free_config(oracle: &Oracle, rng: &mut Rng, clearance: f64) -> Vec<f64> {
    let (lo, hi): (Vec<f64>, Vec<f64>) = oracle.arm.limits().into_iter().unzip();
    for _ in 0..100_000 {
        let q = rng.point_in(&lo, &hi);
        if oracle.clearance(&q) > clearance && oracle.self_collision(&q).is_none() {
            return q;
        }
    }
    panic!("no configuration with clearance {clearance} found");
}
