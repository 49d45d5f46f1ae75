//! The scene layer of a roadmap: which of a robot layer's nodes and edges the obstacles
//! block (docs/design.md, "Robot layer and scene layer").
//!
//! A configuration or motion is valid in a world exactly when the robot alone allows it
//! (the robot layer's verdict) and every obstacle alone does
//! ([`CollisionChecker::obstacle_only`]). So the layer keeps, per obstacle, the nodes and
//! edges that obstacle blocks, and counts per item how many obstacles block it. Each
//! obstacle's list is computed from the robot layer's workspace index: only the items
//! whose balls the obstacle's box reaches are checked, by the certified checks (a node by
//! its state check, an edge blocked when an end node is or its certified motion check
//! against that obstacle fails). An item no ball of which reaches the obstacle is clear of
//! it by construction of the balls, and the one-obstacle checks would pass it too.
//!
//! A derived scene ([`SceneLayer::repair`]) keeps the lists of the obstacles it shares
//! with its parent (matched by canonical encoding, as the scene hash encodes them) and
//! computes only the added ones: removing, adding or moving one obstacle costs the
//! checks near that obstacle. The verdicts are the same, exactly, as those of
//! [`SceneLayer::exhaustive`], which checks every item against every obstacle without
//! the index (the oracle of the tests).

use super::robot_layer::RobotLayer;
use crate::collision::CollisionChecker;
use crate::geometry::Obstacle;
use crate::scene::obstacle_key;
use crate::termination::Termination;
use rayon::prelude::*;
use std::time::Instant;

/// What one obstacle blocks.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
struct Blocks {
    /// The obstacle's canonical encoding.
    key: Vec<u8>,
    /// Nodes it blocks, sorted.
    nodes: Vec<u32>,
    /// Edges (robot-layer indices) it blocks, sorted.
    edges: Vec<u32>,
    /// Edges it may block, not checked yet (a lazy layer, [`SceneLayer::lazy`]), sorted.
    deferred: Vec<u32>,
}

/// The scene layer (see the module documentation).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneLayer {
    /// Per node, how many obstacles block it.
    node_blocks: Vec<u16>,
    /// Per robot-layer edge, how many obstacles block it.
    edge_blocks: Vec<u16>,
    /// Per robot-layer edge, how many obstacles have it deferred (not checked yet).
    edge_deferred: Vec<u16>,
    /// Per obstacle of the scene, in the scene's order.
    obstacles: Vec<Blocks>,
    stats: SceneLayerStats,
}

/// What computing a scene layer did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SceneLayerStats {
    /// Obstacles whose blocks were computed (the rest were kept from the parent).
    pub obstacles_checked: usize,
    /// Obstacles whose blocks were kept from the parent scene.
    pub obstacles_kept: usize,
    /// Nodes checked against one obstacle.
    pub node_checks: usize,
    /// Edges checked against one obstacle (certified motion checks).
    pub edge_checks: usize,
    /// Nodes blocked.
    pub blocked_nodes: usize,
    /// Edges blocked.
    pub blocked_edges: usize,
    /// Wall time, milliseconds.
    pub ms: f64,
}

/// How [`SceneLayer::compute`] finds and checks what an obstacle blocks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    /// Through the index, every reached item checked.
    Indexed,
    /// Through the index, the reached edges deferred.
    Lazy,
    /// Every item checked, no index (the oracle).
    Exhaustive,
}

/// Whether robot-layer edge `e`'s motion passes `single` (a one-obstacle checker).
fn motion_free(single: &CollisionChecker, layer: &RobotLayer, e: u32) -> bool {
    let (a, b, _) = layer.edges[e as usize];
    single.check_motion(layer.node_config(a as usize), layer.node_config(b as usize))
}

/// The scene layer was stopped by its termination condition.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the scene layer was cancelled")]
pub struct Cancelled;

impl SceneLayer {
    /// The layer of `obstacles` (canonical, in the order `checker` was built from) over
    /// `layer`, through the workspace index.
    ///
    /// # Errors
    /// [`Cancelled`] when `term` fires.
    ///
    /// # Complexity
    /// Per obstacle, an index query plus one certified check per item whose balls reach
    /// it.
    pub fn new(
        layer: &RobotLayer,
        checker: &CollisionChecker,
        obstacles: &[Obstacle],
        term: &Termination,
    ) -> Result<Self, Cancelled> {
        Self::compute(layer, checker, obstacles, None, Mode::Indexed, term)
    }

    /// [`Self::new`] or [`Self::repair`] (with `parent`) without the edge checks: each new
    /// obstacle's nodes are checked (and the edges at a blocked node are blocked), the
    /// other edges its box reaches are *deferred*: a caller certifies those it uses
    /// (as the planner's search does, Lazy PRM), and [`Self::complete`] checks them all.
    ///
    /// # Errors
    /// [`Cancelled`] when `term` fires.
    pub fn lazy(
        parent: Option<&SceneLayer>,
        layer: &RobotLayer,
        checker: &CollisionChecker,
        obstacles: &[Obstacle],
        term: &Termination,
    ) -> Result<Self, Cancelled> {
        Self::compute(layer, checker, obstacles, parent, Mode::Lazy, term)
    }

    /// This layer with every deferred edge checked: the layer [`Self::new`] gives.
    ///
    /// # Errors
    /// [`Cancelled`] when `term` fires.
    pub fn complete(
        &self,
        layer: &RobotLayer,
        checker: &CollisionChecker,
        obstacles: &[Obstacle],
        term: &Termination,
    ) -> Result<Self, Cancelled> {
        Self::compute(layer, checker, obstacles, Some(self), Mode::Indexed, term)
    }

    /// Whether some edge is deferred ([`Self::lazy`]).
    pub fn is_lazy(&self) -> bool {
        self.obstacles.iter().any(|b| !b.deferred.is_empty())
    }

    /// Whether robot-layer edge `e` is deferred: an obstacle may block it, unchecked.
    pub fn edge_deferred(&self, e: usize) -> bool {
        self.edge_deferred[e] > 0
    }

    /// The layer of `obstacles` derived from `parent` (a layer over the same robot
    /// layer): the blocks of the obstacles `parent` also has are kept, the others
    /// computed as [`Self::new`] does.
    ///
    /// # Errors
    /// [`Cancelled`] when `term` fires.
    pub fn repair(
        parent: &SceneLayer,
        layer: &RobotLayer,
        checker: &CollisionChecker,
        obstacles: &[Obstacle],
        term: &Termination,
    ) -> Result<Self, Cancelled> {
        Self::compute(layer, checker, obstacles, Some(parent), Mode::Indexed, term)
    }

    /// The layer checking every node and edge against every obstacle, without the index
    /// (the oracle of [`Self::new`] and [`Self::repair`]).
    ///
    /// # Errors
    /// [`Cancelled`] when `term` fires.
    pub fn exhaustive(
        layer: &RobotLayer,
        checker: &CollisionChecker,
        obstacles: &[Obstacle],
        term: &Termination,
    ) -> Result<Self, Cancelled> {
        Self::compute(layer, checker, obstacles, None, Mode::Exhaustive, term)
    }

    fn compute(
        layer: &RobotLayer,
        checker: &CollisionChecker,
        obstacles: &[Obstacle],
        parent: Option<&SceneLayer>,
        mode: Mode,
        term: &Termination,
    ) -> Result<Self, Cancelled> {
        let t = Instant::now();
        let mut stats = SceneLayerStats::default();
        // The balls include the layer's margin: with another, only the exhaustive check
        // is sound.
        let indexed = mode != Mode::Exhaustive && checker.margin() == layer.margin;
        // The parent's lists by key; each used at most once (obstacles form a multiset).
        let mut spare: Vec<Option<&Blocks>> = parent
            .map(|p| p.obstacles.iter().map(Some).collect())
            .unwrap_or_default();
        let mut blocks = Vec::with_capacity(obstacles.len());
        for (k, o) in obstacles.iter().enumerate() {
            let key = obstacle_key(o);
            let kept = spare
                .iter_mut()
                .find(|b| b.is_some_and(|b| b.key == key))
                .and_then(Option::take);
            if let Some(b) = kept {
                stats.obstacles_kept += 1;
                let mut b = b.clone();
                if !b.deferred.is_empty() && mode != Mode::Lazy {
                    // Complete it: check what was deferred.
                    if term.should_stop() {
                        return Err(Cancelled);
                    }
                    let single = checker.obstacle_only(k);
                    stats.edge_checks += b.deferred.len();
                    let newly: Vec<u32> = std::mem::take(&mut b.deferred)
                        .into_par_iter()
                        .filter(|&e| !motion_free(&single, layer, e))
                        .collect();
                    b.edges.extend(newly);
                    b.edges.sort_unstable();
                }
                blocks.push(b);
                continue;
            }
            if term.should_stop() {
                return Err(Cancelled);
            }
            stats.obstacles_checked += 1;
            let single = checker.obstacle_only(k);
            let items = if indexed {
                layer.index.query(checker.obstacle_box(k))
            } else {
                (0..layer.index.items() as u32).collect()
            };
            let n = layer.node_count() as u32;
            let split = items.partition_point(|&i| i < n);
            let (node_items, edge_items) = items.split_at(split);
            stats.node_checks += node_items.len();
            let nodes: Vec<u32> = node_items
                .par_iter()
                .copied()
                .filter(|&i| !single.is_valid(layer.node_config(i as usize)))
                .collect();
            let at_blocked = |e: u32| {
                let (a, b, _) = layer.edges[e as usize];
                nodes.binary_search(&a).is_ok() || nodes.binary_search(&b).is_ok()
            };
            let (edges, deferred): (Vec<u32>, Vec<u32>) = if mode == Mode::Lazy {
                edge_items
                    .iter()
                    .map(|&i| i - n)
                    .partition(|&e| at_blocked(e))
            } else {
                stats.edge_checks += edge_items.len();
                let edges = edge_items
                    .par_iter()
                    .map(|&i| i - n)
                    .filter(|&e| at_blocked(e) || !motion_free(&single, layer, e))
                    .collect();
                (edges, Vec::new())
            };
            blocks.push(Blocks {
                key,
                nodes,
                edges,
                deferred,
            });
        }
        let mut node_blocks = vec![0u16; layer.node_count()];
        let mut edge_blocks = vec![0u16; layer.edge_count()];
        let mut edge_deferred = vec![0u16; layer.edge_count()];
        for b in &blocks {
            for &e in &b.deferred {
                edge_deferred[e as usize] = edge_deferred[e as usize].saturating_add(1);
            }
            for &n in &b.nodes {
                node_blocks[n as usize] = node_blocks[n as usize].saturating_add(1);
            }
            for &e in &b.edges {
                edge_blocks[e as usize] = edge_blocks[e as usize].saturating_add(1);
            }
        }
        stats.blocked_nodes = node_blocks.iter().filter(|&&c| c > 0).count();
        stats.blocked_edges = edge_blocks.iter().filter(|&&c| c > 0).count();
        stats.ms = t.elapsed().as_secs_f64() * 1e3;
        Ok(Self {
            node_blocks,
            edge_blocks,
            edge_deferred,
            obstacles: blocks,
            stats,
        })
    }

    /// How many of `obstacles` (canonical) this layer has the blocks of (a multiset
    /// count): what [`Self::repair`] from it would keep.
    pub fn shared_obstacles(&self, obstacles: &[Obstacle]) -> usize {
        let mut spare: Vec<&[u8]> = self.obstacles.iter().map(|b| &b.key[..]).collect();
        obstacles
            .iter()
            .filter(|o| {
                let key = obstacle_key(o);
                match spare.iter().position(|k| *k == key) {
                    Some(i) => {
                        spare.swap_remove(i);
                        true
                    }
                    None => false,
                }
            })
            .count()
    }

    /// Whether node `n` is blocked by an obstacle.
    pub fn node_blocked(&self, n: usize) -> bool {
        self.node_blocks[n] > 0
    }

    /// Whether robot-layer edge `e` is blocked by an obstacle.
    pub fn edge_blocked(&self, e: usize) -> bool {
        self.edge_blocks[e] > 0
    }

    /// Whether both layers block exactly the same nodes and edges.
    pub fn same_verdicts(&self, other: &SceneLayer) -> bool {
        let blocked = |c: &[u16]| c.iter().map(|&x| x > 0).collect::<Vec<_>>();
        blocked(&self.node_blocks) == blocked(&other.node_blocks)
            && blocked(&self.edge_blocks) == blocked(&other.edge_blocks)
    }

    /// What computing it did.
    pub fn stats(&self) -> &SceneLayerStats {
        &self.stats
    }

    /// Heap bytes held.
    pub fn bytes(&self) -> usize {
        self.node_blocks.len() * 2
            + self.edge_blocks.len() * 2
            + self
                .obstacles
                .iter()
                .map(|b| b.key.len() + 4 * (b.nodes.len() + b.edges.len()))
                .sum::<usize>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::IDENTITY_ROTATION;
    use crate::roadmap::RoadmapParams;
    use crate::robot::Robot;
    use rand::{Rng, RngExt, SeedableRng};

    fn obstacle(rng: &mut impl Rng) -> Obstacle {
        let c = [
            rng.random_range(-25.0..25.0),
            rng.random_range(-25.0..25.0),
            rng.random_range(0.0..30.0),
        ];
        match rng.random_range(0..3) {
            0 => Obstacle::Box {
                center: c,
                size: std::array::from_fn(|_| rng.random_range(1.0..10.0)),
                rotation: IDENTITY_ROTATION,
            },
            1 => Obstacle::Sphere {
                center: c,
                radius: rng.random_range(0.5..5.0),
            },
            _ => Obstacle::Cylinder {
                center: c,
                radius: rng.random_range(0.5..4.0),
                height: rng.random_range(1.0..12.0),
                rotation: [0.9, 0.3, 0.0, 0.316_227_766],
            },
        }
        .validate()
        .unwrap()
    }

    /// 100 seeded scene changes (an obstacle added, moved by a few cm or removed): the
    /// layer repaired from the previous scene's blocks exactly what checking every node and
    /// edge against every obstacle blocks.
    #[test]
    fn repair_equals_the_exhaustive_layer_over_100_scene_changes() {
        let params = RoadmapParams {
            samples: 250,
            ..RoadmapParams::default()
        };
        let robot = CollisionChecker::new(Robot::pi_5dof(), &[], params.margin).unwrap();
        let layer = RobotLayer::build(&robot, &params, &Termination::never()).unwrap();
        let term = Termination::never();
        let mut rng = rand::rngs::StdRng::seed_from_u64(17);
        let mut obstacles: Vec<Obstacle> = (0..3).map(|_| obstacle(&mut rng)).collect();
        let checker = |o: &[Obstacle]| CollisionChecker::new(Robot::pi_5dof(), o, params.margin);
        let mut parent =
            SceneLayer::new(&layer, &checker(&obstacles).unwrap(), &obstacles, &term).unwrap();
        let (mut blocking, mut saved) = (0, 0);
        for _ in 0..100 {
            match rng.random_range(0..3) {
                0 if obstacles.len() < 6 => obstacles.push(obstacle(&mut rng)),
                1 if !obstacles.is_empty() => {
                    let k = rng.random_range(0..obstacles.len());
                    obstacles.remove(k);
                }
                _ if !obstacles.is_empty() => {
                    let k = rng.random_range(0..obstacles.len());
                    let d: [f64; 3] = std::array::from_fn(|_| rng.random_range(-5.0..5.0));
                    obstacles[k] = match obstacles[k].clone() {
                        Obstacle::Box {
                            center,
                            size,
                            rotation,
                        } => Obstacle::Box {
                            center: std::array::from_fn(|i| center[i] + d[i]),
                            size,
                            rotation,
                        },
                        Obstacle::Sphere { center, radius } => Obstacle::Sphere {
                            center: std::array::from_fn(|i| center[i] + d[i]),
                            radius,
                        },
                        _ => obstacle(&mut rng),
                    };
                }
                _ => obstacles.push(obstacle(&mut rng)),
            }
            let world = checker(&obstacles).unwrap();
            let repaired = SceneLayer::repair(&parent, &layer, &world, &obstacles, &term).unwrap();
            let oracle = SceneLayer::exhaustive(&layer, &world, &obstacles, &term).unwrap();
            assert!(repaired.same_verdicts(&oracle), "obstacles {obstacles:?}");
            assert_eq!(repaired.obstacles, oracle.obstacles);
            let lazy = SceneLayer::lazy(Some(&parent), &layer, &world, &obstacles, &term).unwrap();
            let completed = lazy.complete(&layer, &world, &obstacles, &term).unwrap();
            assert!(!completed.is_lazy());
            assert_eq!(completed.obstacles, oracle.obstacles);
            // What a lazy layer blocks, the complete one blocks too.
            for e in 0..layer.edge_count() {
                assert!(!lazy.edge_blocked(e) || oracle.edge_blocked(e));
                assert!(lazy.edge_blocked(e) || lazy.edge_deferred(e) || !oracle.edge_blocked(e));
            }
            blocking += usize::from(repaired.stats().blocked_edges > 0);
            saved += oracle.stats().edge_checks - repaired.stats().edge_checks;
            parent = repaired;
        }
        // The changes were not vacuous, and the index saved work.
        assert!(blocking > 50, "only {blocking} scenes blocked anything");
        assert!(saved > 0);
    }

    /// What the scene layer keeps is valid in the whole world, and a blocked node is
    /// invalid there.
    #[test]
    fn kept_items_are_valid_and_blocked_nodes_invalid_in_the_whole_world() {
        let params = RoadmapParams {
            samples: 250,
            ..RoadmapParams::default()
        };
        let obstacles = vec![crate::scene::paper_box().validate().unwrap()];
        let world = CollisionChecker::new(Robot::pi_5dof(), &obstacles, params.margin).unwrap();
        let term = Termination::never();
        let layer = RobotLayer::build(&world.robot_only(), &params, &term).unwrap();
        let scene = SceneLayer::new(&layer, &world, &obstacles, &term).unwrap();
        assert!(scene.stats().blocked_nodes > 0 && scene.stats().blocked_edges > 0);
        for n in 0..layer.node_count() {
            assert_eq!(scene.node_blocked(n), !world.is_valid(layer.node_config(n)));
        }
        for (e, &(a, b, _)) in layer.edges.iter().enumerate() {
            if !scene.edge_blocked(e) {
                let (qa, qb) = (layer.node_config(a as usize), layer.node_config(b as usize));
                assert!(world.check_motion(qa, qb), "edge {e}");
            }
        }
    }
}
