//! The registry: which scenes are in memory and in what state, bounded in bytes.
//!
//! Plain data under the caller's lock, with no I/O, no async and no clock but
//! [`Instant`] stamps of failures: a map from `scene_id` to [`Entry`] (ready, building or
//! failed), the bytes of the ready roadmaps against a budget with least-recently-used
//! eviction, and a bounded memory of failures. Generic over the prepared value `P` and
//! the in-flight handle `F`, so it is unit-tested without building a roadmap.
//!
//! Complexity: look-ups and updates are `O(1)` expected; [`Registry::publish`] evicts in
//! `O(n)` per victim (a scan for the least recently used of `n` entries), and
//! [`Registry::fail`] forgets old failures in `O(f log f)` for `f` remembered failures,
//! only when over a bound.

use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use armplan_api as wire;

/// Failed builds remembered for status reports.
pub const MAX_FAILED: usize = 1024;

/// Bytes of scene definitions (estimated by [`definition_bytes`]) that the remembered
/// failures may hold together: a failure keeps its scene for `GET /v1/scenes/{id}`, and a
/// failed scene, unlike a ready one, is not bounded by the memory budget.
pub const MAX_FAILED_DEFINITION_BYTES: u64 = 64 << 20;

/// A prepared scene in memory.
pub struct Ready<P> {
    /// The prepared value (shared with the requests using it).
    pub prepared: Arc<P>,
    /// The scene's canonical wire form (its definition for `GET`).
    pub scene: Arc<wire::Scene>,
    /// Read from the store (not built): what a `DELETE` that raced the read drops.
    pub loaded: bool,
    /// Bytes it counts against the budget.
    pub bytes: u64,
    last_used: AtomicU64,
    /// Wall-clock time of the last use (ms since the Unix epoch), for listings.
    used_unix_ms: AtomicU64,
}

/// What the registry knows of one scene.
pub enum Entry<P, F> {
    /// Prepared.
    Ready(Arc<Ready<P>>),
    /// Being prepared by the flight `F`.
    Building {
        /// The preparation's handle.
        flight: Arc<F>,
        /// The scene's canonical wire form.
        scene: Arc<wire::Scene>,
    },
    /// The last build failed.
    Failed {
        /// Why, for people.
        reason: String,
        /// When it was recorded (oldest failures are forgotten first).
        at: Instant,
        /// The scene's canonical wire form.
        scene: Arc<wire::Scene>,
        /// Its estimated size ([`definition_bytes`]).
        bytes: u64,
        /// Wall-clock time of the failure (ms since the Unix epoch), for listings.
        at_unix_ms: u64,
    },
}

/// One scene of [`Registry::list`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Listed {
    /// Its id.
    pub id: String,
    /// Its state.
    pub state: ListedState,
    /// Bytes in memory (ready roadmaps; 0 otherwise).
    pub bytes: u64,
    /// Its use counter value at the last use (larger is more recent).
    pub last_used: u64,
    /// Wall-clock time of the last use (or of the failure), ms since the Unix epoch;
    /// `None` while it builds.
    pub used_unix_ms: Option<u64>,
}

/// The state of a [`Listed`] scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ListedState {
    /// Prepared in memory.
    Ready,
    /// Being prepared.
    Building,
    /// The last build failed.
    Failed,
}

/// The registry (see the module documentation).
pub struct Registry<P, F> {
    entries: HashMap<String, Entry<P, F>>,
    bytes: u64,
    ready: usize,
    budget: u64,
    tick: AtomicU64,
}

impl<P, F> Registry<P, F> {
    /// An empty registry whose ready roadmaps may take `budget` bytes.
    pub fn new(budget: u64) -> Self {
        Self {
            entries: HashMap::new(),
            bytes: 0,
            ready: 0,
            budget,
            tick: AtomicU64::new(0),
        }
    }

    /// The entry of `id`.
    pub fn get(&self, id: &str) -> Option<&Entry<P, F>> {
        self.entries.get(id)
    }

    /// The prepared value of `id` if it is ready, marked as just used. Takes `&self`
    /// (the use stamp is atomic), so it runs under a shared lock.
    pub fn hit(&self, id: &str) -> Option<Arc<P>> {
        match self.entries.get(id) {
            Some(Entry::Ready(r)) => Some(self.touch(r)),
            _ => None,
        }
    }

    fn touch(&self, r: &Ready<P>) -> Arc<P> {
        r.last_used.store(self.next_tick(), Ordering::Relaxed);
        r.used_unix_ms.store(unix_ms(), Ordering::Relaxed);
        r.prepared.clone()
    }

    fn next_tick(&self) -> u64 {
        self.tick.fetch_add(1, Ordering::Relaxed)
    }

    /// Whether `id` is being prepared by exactly `flight`.
    pub fn is_building_by(&self, id: &str, flight: &Arc<F>) -> bool {
        matches!(self.entries.get(id), Some(Entry::Building { flight: f, .. }) if Arc::ptr_eq(f, flight))
    }

    /// Records that `flight` prepares `id` (replacing a failure, if any).
    pub fn start(&mut self, id: &str, flight: Arc<F>, scene: Arc<wire::Scene>) {
        if let Some(old) = self
            .entries
            .insert(id.to_owned(), Entry::Building { flight, scene })
        {
            self.account_removed(&old);
        }
    }

    /// Publishes `prepared` as ready under `id`, then evicts least-recently-used ready
    /// scenes (never `id`, nor one for which `pinned` is true) until the bytes fit the
    /// budget. Returns the evicted ids with their bytes.
    pub fn publish(
        &mut self,
        id: &str,
        prepared: Arc<P>,
        scene: Arc<wire::Scene>,
        loaded: bool,
        bytes: u64,
        pinned: impl Fn(&str) -> bool,
    ) -> Vec<(String, u64)> {
        let ready = Arc::new(Ready {
            prepared,
            scene,
            loaded,
            bytes,
            last_used: AtomicU64::new(self.next_tick()),
            used_unix_ms: AtomicU64::new(unix_ms()),
        });
        if let Some(old) = self.entries.insert(id.to_owned(), Entry::Ready(ready)) {
            self.account_removed(&old);
        }
        self.bytes += bytes;
        self.ready += 1;
        let mut evicted = Vec::new();
        while self.bytes > self.budget {
            let victim = self
                .entries
                .iter()
                .filter(|(k, _)| k.as_str() != id && !pinned(k))
                .filter_map(|(k, e)| match e {
                    Entry::Ready(r) => Some((r.last_used.load(Ordering::Relaxed), k.clone())),
                    _ => None,
                })
                .min();
            let Some((_, key)) = victim else { break };
            if let Some(e) = self.entries.remove(&key) {
                let bytes = self.account_removed(&e);
                evicted.push((key, bytes));
            }
        }
        evicted
    }

    /// Records that the last build of `id` failed for `reason`, then forgets the oldest
    /// failures while more than [`MAX_FAILED`] are remembered or their definitions take
    /// more than [`MAX_FAILED_DEFINITION_BYTES`] (so the newest is forgotten only if it
    /// Replaces the ready `old` of `id` by `new` (the same scene, its tables computed),
    /// keeping its definition and use stamps' order; `None` (nothing changed) unless `id`
    /// is ready with `old` itself (a scene deleted, evicted or prepared again meanwhile is
    /// left alone). Evicts as [`Self::publish`] does.
    pub fn upgrade(
        &mut self,
        id: &str,
        old: &Arc<P>,
        new: Arc<P>,
        bytes: u64,
        pinned: impl Fn(&str) -> bool,
    ) -> Option<Vec<(String, u64)>> {
        let (scene, loaded) = match self.entries.get(id) {
            Some(Entry::Ready(r)) if Arc::ptr_eq(&r.prepared, old) => (r.scene.clone(), r.loaded),
            _ => return None,
        };
        Some(self.publish(id, new, scene, loaded, bytes, pinned))
    }

    /// alone is over the bound).
    pub fn fail(&mut self, id: &str, reason: String, scene: Arc<wire::Scene>, at: Instant) {
        let bytes = definition_bytes(&scene);
        let failed = Entry::Failed {
            reason,
            at,
            scene,
            bytes,
            at_unix_ms: unix_ms(),
        };
        if let Some(old) = self.entries.insert(id.to_owned(), failed) {
            self.account_removed(&old);
        }
        self.forget_old_failures();
    }

    fn forget_old_failures(&mut self) {
        let mut failed: Vec<(Instant, String, u64)> = self
            .entries
            .iter()
            .filter_map(|(k, e)| match e {
                Entry::Failed { at, bytes, .. } => Some((*at, k.clone(), *bytes)),
                _ => None,
            })
            .collect();
        let mut count = failed.len();
        let mut bytes: u64 = failed.iter().map(|f| f.2).sum();
        if count <= MAX_FAILED && bytes <= MAX_FAILED_DEFINITION_BYTES {
            return;
        }
        failed.sort();
        for (_, key, b) in failed {
            if count <= MAX_FAILED && bytes <= MAX_FAILED_DEFINITION_BYTES {
                break;
            }
            self.entries.remove(&key);
            count -= 1;
            bytes -= b;
        }
    }

    /// Removes `id`, whatever its state; the entry it had.
    pub fn remove(&mut self, id: &str) -> Option<Entry<P, F>> {
        let e = self.entries.remove(id)?;
        self.account_removed(&e);
        Some(e)
    }

    /// Bytes of a removed entry taken off the totals.
    fn account_removed(&mut self, e: &Entry<P, F>) -> u64 {
        match e {
            Entry::Ready(r) => {
                self.bytes -= r.bytes;
                self.ready -= 1;
                r.bytes
            }
            _ => 0,
        }
    }

    /// The flights in progress.
    pub fn flights(&self) -> impl Iterator<Item = &Arc<F>> {
        self.entries.values().filter_map(|e| match e {
            Entry::Building { flight, .. } => Some(flight),
            _ => None,
        })
    }

    /// Every scene the registry knows, most recently used first (building and failed
    /// scenes sort by when they started or failed, as far as the counter knows: last).
    pub fn list(&self) -> Vec<Listed> {
        let mut all: Vec<Listed> = self
            .entries
            .iter()
            .map(|(id, e)| match e {
                Entry::Ready(r) => Listed {
                    id: id.clone(),
                    state: ListedState::Ready,
                    bytes: r.bytes,
                    last_used: r.last_used.load(Ordering::Relaxed),
                    used_unix_ms: Some(r.used_unix_ms.load(Ordering::Relaxed)),
                },
                Entry::Building { .. } => Listed {
                    id: id.clone(),
                    state: ListedState::Building,
                    bytes: 0,
                    last_used: 0,
                    used_unix_ms: None,
                },
                Entry::Failed { at_unix_ms, .. } => Listed {
                    id: id.clone(),
                    state: ListedState::Failed,
                    bytes: 0,
                    last_used: 0,
                    used_unix_ms: Some(*at_unix_ms),
                },
            })
            .collect();
        all.sort_by(|a, b| b.last_used.cmp(&a.last_used).then_with(|| a.id.cmp(&b.id)));
        all
    }

    /// Bytes of ready roadmaps.
    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    /// Ready scenes.
    pub fn ready_count(&self) -> usize {
        self.ready
    }
}

/// Milliseconds since the Unix epoch, now (0 if the clock is before it).
pub fn unix_ms() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as u64)
}

/// Heap bytes a wire scene takes, roughly (its obstacles' points and triangles, its DH
/// rows): what bounds the definitions that remembered failures hold.
pub fn definition_bytes(scene: &wire::Scene) -> u64 {
    use std::mem::size_of;
    let robot = match &scene.robot {
        wire::Robot::Preset(name) => name.len(),
        wire::Robot::Urdf(u) => {
            u.urdf.len()
                + u.srdf.as_ref().map_or(0, String::len)
                + u.meshes
                    .iter()
                    .map(|(k, v)| k.len() + v.len())
                    .sum::<usize>()
        }
        wire::Robot::Dh(dh) => {
            dh.joints.len() * size_of::<wire::DhJoint>()
                + match &dh.link_radius {
                    wire::LinkRadius::Uniform(_) => 0,
                    wire::LinkRadius::PerLink(r) => r.len() * size_of::<f64>(),
                }
        }
    };
    let obstacles: usize = scene
        .obstacles
        .iter()
        .map(|o| {
            size_of::<wire::Obstacle>()
                + match o {
                    wire::Obstacle::Convex { points, .. } => {
                        points.len() * size_of::<wire::Point>()
                    }
                    wire::Obstacle::Mesh {
                        vertices,
                        triangles,
                        ..
                    } => {
                        vertices.len() * size_of::<wire::Point>()
                            + triangles.len() * size_of::<[u32; 3]>()
                    }
                    _ => 0,
                }
                + o.name().map_or(0, str::len)
        })
        .sum();
    (size_of::<wire::Scene>() + robot + obstacles) as u64
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use super::*;

    fn scene() -> Arc<wire::Scene> {
        Arc::new(wire::Scene {
            robot: wire::Robot::Preset(wire::PI_5DOF.to_owned()),
            obstacles: Vec::new(),
            roadmap: wire::RoadmapParams::default(),
        })
    }

    fn never(_: &str) -> bool {
        false
    }

    type Reg = Registry<u32, ()>;

    #[test]
    fn publishing_over_the_budget_evicts_the_least_recently_used() {
        let mut r = Reg::new(100);
        assert!(
            r.publish("a", Arc::new(1), scene(), false, 40, never)
                .is_empty()
        );
        assert!(
            r.publish("b", Arc::new(2), scene(), false, 40, never)
                .is_empty()
        );
        // `a` used after `b`: `b` is the least recently used.
        assert_eq!(r.hit("a").as_deref(), Some(&1));
        let evicted = r.publish("c", Arc::new(3), scene(), false, 40, never);
        assert_eq!(evicted, vec![("b".to_owned(), 40)]);
        assert_eq!((r.bytes(), r.ready_count()), (80, 2));
        assert!(r.hit("b").is_none());
        let listed = r.list();
        let ids: Vec<_> = listed.iter().map(|l| l.id.as_str()).collect();
        assert_eq!(ids, ["c", "a"], "most recently used first");
        assert!(listed.iter().all(|l| l.used_unix_ms.is_some_and(|t| t > 0)));
    }

    #[test]
    fn pinned_scenes_and_the_new_one_are_never_evicted() {
        let mut r = Reg::new(50);
        r.publish("a", Arc::new(1), scene(), false, 40, never);
        // Pinned `a` (its store write runs): nothing can go, the budget is exceeded.
        let evicted = r.publish("b", Arc::new(2), scene(), false, 40, |k| k == "a");
        assert!(evicted.is_empty());
        assert_eq!(r.bytes(), 80);
        // A roadmap larger than the budget alone stays (it was admitted before any work).
        let evicted = r.publish("big", Arc::new(3), scene(), false, 500, never);
        assert_eq!(evicted.len(), 2);
        assert_eq!((r.bytes(), r.ready_count()), (500, 1));
    }

    #[test]
    fn replacing_and_removing_keep_the_totals() {
        let mut r = Reg::new(1000);
        r.publish("a", Arc::new(1), scene(), false, 40, never);
        r.publish("a", Arc::new(2), scene(), true, 60, never);
        assert_eq!((r.bytes(), r.ready_count()), (60, 1));
        let flight = Arc::new(());
        r.start("a", flight.clone(), scene());
        assert_eq!((r.bytes(), r.ready_count()), (0, 0));
        assert!(r.is_building_by("a", &flight));
        assert!(!r.is_building_by("a", &Arc::new(())));
        assert_eq!(r.flights().count(), 1);
        r.fail("a", "no samples".into(), scene(), Instant::now());
        assert!(matches!(r.get("a"), Some(Entry::Failed { reason, .. }) if reason == "no samples"));
        assert!(r.remove("a").is_some());
        assert!(r.remove("a").is_none());
        assert!(r.list().is_empty());
    }

    #[test]
    fn failures_are_forgotten_oldest_first_by_count_and_by_definition_bytes() {
        let t0 = Instant::now();
        let mut r = Reg::new(0);
        for i in 0..=MAX_FAILED as u64 {
            r.fail(
                &i.to_string(),
                "f".into(),
                scene(),
                t0 + Duration::from_millis(i),
            );
        }
        assert_eq!(r.list().len(), MAX_FAILED);
        assert!(r.get("0").is_none(), "the oldest went first");
        // One large definition: older failures go until the bytes fit again (room for
        // ten small ones beside it).
        let small = definition_bytes(&scene());
        let mesh = |triangles: usize| {
            Arc::new(wire::Scene {
                obstacles: vec![wire::Obstacle::Mesh {
                    vertices: Vec::new(),
                    triangles: vec![[0, 1, 2]; triangles],
                    name: None,
                }],
                ..wire::Scene::clone(&scene())
            })
        };
        let base = definition_bytes(&mesh(0));
        let triangles = (MAX_FAILED_DEFINITION_BYTES - base - 10 * small) / 12;
        r.fail(
            "big",
            "f".into(),
            mesh(triangles as usize),
            t0 + Duration::from_secs(100),
        );
        assert_eq!(r.list().len(), 11, "10 small failures and the big one");
        assert!(r.get("big").is_some() && r.get(&MAX_FAILED.to_string()).is_some());
        assert!(r.get(&(MAX_FAILED - 10).to_string()).is_none());
        // A definition over the bound alone is not remembered (nor, first, any older one).
        let huge = mesh(triangles as usize + 1_000_000);
        r.fail("huge", "f".into(), huge, t0 + Duration::from_secs(200));
        assert!(r.list().is_empty());
    }

    #[test]
    fn definition_bytes_grow_with_the_obstacles() {
        let mut s = wire::Scene::clone(&scene());
        let empty = definition_bytes(&s);
        s.obstacles.push(wire::Obstacle::Mesh {
            vertices: vec![[0.0; 3]; 1000],
            triangles: vec![[0, 1, 2]; 1000],
            name: None,
        });
        assert!(definition_bytes(&s) >= empty + 1000 * (24 + 12));
    }
}
