//! The robot layers: one per robot and roadmap parameters (the scene's `layer_key`),
//! built once and shared by every scene over them, in a cache of their own.
//!
//! - **Single flight.** A layer is built under its slot's lock: a second preparation that
//!   needs the same layer blocks on that lock (it runs on a build thread, never a request
//!   thread) and then finds the layer built. A build that fails or is cancelled leaves the
//!   slot empty for the next one to try.
//! - **Not evicted by scenes.** Scenes are evicted by their own byte budget; the robot
//!   layers have a budget of their own (a share of the memory budget, [`LAYER_SHARE`]), so
//!   a flood of distinct scenes over one robot cannot evict the layer they all need. The
//!   cache holds at most `capacity` layers and `budget` bytes of them and evicts the least
//!   recently used past either (never the layer just built, so one layer larger than the
//!   budget is still kept); a flood of distinct robots or parameters evicts robot layers,
//!   which are rebuilt on their next use.
//! - **The parent of a repair.** Each slot remembers the last [`PARENTS`] scene layers
//!   computed over it: the next scene with that robot repairs from the one that shares
//!   the most obstacles with it (keeping their blocks,
//!   [`armplan_core::roadmap::SceneLayer::repair`]).

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use armplan_core::planner::PrepareError;
use armplan_core::roadmap::{RobotLayer, SceneLayer};
use armplan_core::scene::{Scene, SceneHash};
use armplan_core::termination::Termination;

/// Robot layers kept at most.
pub const DEFAULT_CAPACITY: usize = 8;

/// The robot layers' share of the memory budget (`--cache-bytes`): one part in
/// `LAYER_SHARE`; the scenes have the rest.
pub const LAYER_SHARE: u64 = 4;

/// The scenes' part of a memory budget of `total` bytes (the rest is the robot layers').
pub fn scene_budget(total: u64) -> u64 {
    total - total / LAYER_SHARE
}

/// Scene layers remembered per robot layer, as parents for repairs.
pub const PARENTS: usize = 8;

#[derive(Default)]
struct Slot {
    layer: Option<Arc<RobotLayer>>,
    /// The latest scene layers computed over it, newest last.
    parents: std::collections::VecDeque<Arc<SceneLayer>>,
}

struct Held {
    slot: Arc<Mutex<Slot>>,
    used: u64,
    /// The layer's bytes once built (0 before).
    bytes: u64,
}

/// The robot-layer cache (see the module documentation).
pub struct Layers {
    slots: Mutex<(HashMap<SceneHash, Held>, u64)>,
    capacity: usize,
    budget: u64,
}

/// What a preparation starts from: its robot layer and the parent of its repair.
pub struct Start {
    /// The robot layer.
    pub layer: Arc<RobotLayer>,
    /// The remembered scene layer sharing the most obstacles with the scene, if any.
    pub parent: Option<Arc<SceneLayer>>,
    /// Whether this call built the robot layer (it was not cached).
    pub built: bool,
}

impl Layers {
    /// An empty cache of at most `capacity` layers (at least one) and `budget` bytes.
    pub fn new(capacity: usize, budget: u64) -> Self {
        Self {
            slots: Mutex::default(),
            capacity: capacity.max(1),
            budget,
        }
    }

    /// Records that `key`'s layer of `bytes` is built, then evicts the least recently used
    /// other layers while the built ones exceed the budget.
    fn built(&self, key: SceneHash, bytes: u64) {
        let mut guard = self.slots.lock().unwrap_or_else(|e| e.into_inner());
        let slots = &mut guard.0;
        if let Some(h) = slots.get_mut(&key) {
            h.bytes = bytes;
        }
        while slots.values().map(|h| h.bytes).sum::<u64>() > self.budget {
            let victim = slots
                .iter()
                .filter(|(k, h)| **k != key && h.bytes > 0)
                .min_by_key(|(_, h)| h.used)
                .map(|(k, _)| *k);
            let Some(victim) = victim else { break };
            slots.remove(&victim);
        }
    }

    fn slot(&self, key: SceneHash) -> Arc<Mutex<Slot>> {
        let mut guard = self.slots.lock().unwrap_or_else(|e| e.into_inner());
        let (slots, tick) = &mut *guard;
        *tick += 1;
        let now = *tick;
        if let Some(h) = slots.get_mut(&key) {
            h.used = now;
            return h.slot.clone();
        }
        while slots.len() >= self.capacity {
            let Some(victim) = slots.iter().min_by_key(|(_, h)| h.used).map(|(k, _)| *k) else {
                break;
            };
            slots.remove(&victim);
        }
        let slot = Arc::new(Mutex::new(Slot::default()));
        slots.insert(
            key,
            Held {
                slot: slot.clone(),
                used: now,
                bytes: 0,
            },
        );
        slot
    }

    /// The robot layer of `scene` (built now, blocking, if not cached) and, of the scene
    /// layers remembered over it, the one sharing the most obstacles with `scene` (the
    /// parent for a repair; none when none shares one).
    ///
    /// # Errors
    /// The scene's collision world or the build's error, as [`PrepareError`] (the slot
    /// stays empty).
    pub fn get(&self, scene: &Scene, term: &Termination) -> Result<Start, PrepareError> {
        let slot = self.slot(scene.layer_key());
        let mut held = slot.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(layer) = &held.layer {
            let obstacles = scene.obstacles();
            let parent = held
                .parents
                .iter()
                .rev()
                .map(|p| (p.shared_obstacles(obstacles), p))
                .filter(|(n, _)| *n > 0)
                .max_by_key(|(n, _)| *n)
                .map(|(_, p)| p.clone());
            return Ok(Start {
                layer: layer.clone(),
                parent,
                built: false,
            });
        }
        let checker = scene.checker()?.robot_only();
        let layer = Arc::new(RobotLayer::build(&checker, scene.params(), term)?);
        held.layer = Some(layer.clone());
        drop(held);
        self.built(scene.layer_key(), layer.bytes() as u64);
        Ok(Start {
            layer,
            parent: None,
            built: true,
        })
    }

    /// Records `scene_layer` as the latest computed over `scene`'s robot layer.
    pub fn remember(&self, scene: &Scene, scene_layer: Arc<SceneLayer>) {
        let slot = self.slot(scene.layer_key());
        let mut held = slot.lock().unwrap_or_else(|e| e.into_inner());
        if held.layer.is_some() {
            if held.parents.len() >= PARENTS {
                held.parents.pop_front();
            }
            held.parents.push_back(scene_layer);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Paper scenes whose sample counts differ have robot layers of their own.
    fn scene(samples: usize) -> Scene {
        super::super::tests::paper(samples).scene
    }

    #[test]
    fn layers_over_the_byte_budget_are_evicted_least_recently_used_first() {
        let term = Termination::never();
        let (a, b) = (scene(200), scene(201));
        let probe = Layers::new(8, u64::MAX);
        let bytes = probe.get(&a, &term).unwrap().layer.bytes() as u64;
        assert!(bytes > 0);

        // Room for one layer: building b evicts a, and a is then built again.
        let one = Layers::new(8, bytes + bytes / 2);
        assert!(one.get(&a, &term).unwrap().built);
        assert!(!one.get(&a, &term).unwrap().built);
        assert!(one.get(&b, &term).unwrap().built);
        assert!(!one.get(&b, &term).unwrap().built);
        assert!(one.get(&a, &term).unwrap().built);

        // A budget smaller than one layer still keeps the layer just built.
        let none = Layers::new(8, 1);
        assert!(none.get(&a, &term).unwrap().built);
        assert!(!none.get(&a, &term).unwrap().built);

        // Room for both: neither is evicted.
        let two = Layers::new(8, 4 * bytes);
        assert!(two.get(&a, &term).unwrap().built);
        assert!(two.get(&b, &term).unwrap().built);
        assert!(!two.get(&a, &term).unwrap().built);
        assert!(!two.get(&b, &term).unwrap().built);
    }
}
