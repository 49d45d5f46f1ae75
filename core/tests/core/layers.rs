//! Robot layer and scene layer: a scene prepared from a shared robot layer answers before
//! its tables exist (a graph search) as it does with them, and its paths pass the test
//! kit's independent dense re-check.

use crate::planner::{prepared, random_valid, waypoints};
use crate::roadmap::paper;
use armplan_core::math::Real;
use armplan_core::planner::{Endpoint, PlanOptions, Prepared};
use armplan_core::roadmap::RobotLayer;
use armplan_core::scene::{self, Obstacle, Scene};
use armplan_core::termination::Termination;
use armplan_testkit::{fixtures, oracle::Oracle};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

/// The searched answer (no tables) and the table answer agree on every query: the same
/// status and, for the roadmap's part of the path, the same length to float rounding (the
/// search sums in f32 along another order); both sets of paths pass the dense re-check.
#[test]
fn answers_before_the_tables_equal_the_answers_from_them() {
    let whole = prepared(1);
    let scene = paper(1, 2000);
    let term = Termination::never();
    let layer = Arc::new(
        RobotLayer::build(
            &scene.checker().unwrap().robot_only(),
            scene.params(),
            &term,
        )
        .unwrap(),
    );
    let pending = Prepared::from_layer(scene.clone(), layer, None, &term).unwrap();
    assert!(!pending.roadmap().has_tables());
    assert_eq!(pending.roadmap().node_count(), whole.roadmap().node_count());
    let tabled = pending.with_tables(&term).unwrap();
    assert!(tabled.roadmap().has_tables());
    let mut oracle = Oracle::new(&fixtures::paper(2000)).unwrap().with_step(1e-3);
    oracle.margin = whole.checker().margin();
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let options = PlanOptions {
        optimize: false,
        ..PlanOptions::default()
    };
    let mut roadmap_answers = 0;
    for _ in 0..60 {
        let (a, b) = (random_valid(whole, &mut rng), random_valid(whole, &mut rng));
        let (s, g) = (Endpoint::Joints(a), Endpoint::Joints(b));
        let searched = pending.plan(&s, &g, &options, &term);
        let read = tabled.plan(&s, &g, &options, &term);
        assert_eq!(searched.status.name(), read.status.name());
        assert_eq!(searched.method(), read.method());
        let (Some(p), Some(q)) = (searched.path(), read.path()) else {
            continue;
        };
        roadmap_answers +=
            usize::from(read.method() == Some(armplan_core::planner::Method::Roadmap));
        let rel = (p.cartesian_length - q.cartesian_length).abs() / q.cartesian_length.max(1e-9);
        assert!(
            rel < 1e-3,
            "{} vs {}",
            p.cartesian_length,
            q.cartesian_length
        );
        for path in [p, q] {
            oracle.verify_joints(&waypoints(path)).unwrap();
        }
    }
    assert!(
        roadmap_answers > 20,
        "only {roadmap_answers} roadmap answers"
    );
}

/// A derived scene (the box moved, a ball added) prepared from the parent's scene layer
/// (lazily, then completed for its tables) has exactly the graph of a whole build of that
/// scene.
#[test]
fn a_repaired_scene_has_the_graph_of_a_whole_build() {
    let params = *paper(2, 600).params();
    let term = Termination::never();
    let parent_scene = paper(2, 600);
    let layer = Arc::new(
        RobotLayer::build(
            &parent_scene.checker().unwrap().robot_only(),
            &params,
            &term,
        )
        .unwrap(),
    );
    let parent = Prepared::from_layer(parent_scene, layer.clone(), None, &term).unwrap();
    let Obstacle::Box {
        center,
        size,
        rotation,
    } = scene::paper_box()
    else {
        unreachable!()
    };
    let moved: [Real; 3] = [center[0] + 2.0, center[1] - 3.0, center[2] + 1.0];
    let child = Scene::new(
        armplan_core::robot::Robot::pi_5dof(),
        vec![
            Obstacle::Box {
                center: moved,
                size,
                rotation,
            },
            Obstacle::Sphere {
                center: [-15.0, 5.0, 20.0],
                radius: 3.0,
            },
        ],
        params,
    )
    .unwrap();
    let parent_layer = parent.scene_layer().unwrap().clone();
    let repaired = Prepared::from_layer(child.clone(), layer, Some(&parent_layer), &term)
        .unwrap()
        .with_tables(&term)
        .unwrap();
    let whole = Prepared::build(child, &term).unwrap();
    let (r, w) = (repaired.roadmap(), whole.roadmap());
    assert_eq!(r.node_configs(), w.node_configs());
    assert_eq!(r.edges(), w.edges());
    assert!(r.stats().blocked_nodes > 0);
}
