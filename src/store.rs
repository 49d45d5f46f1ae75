//! The roadmap store under `--data-dir`: prepared roadmaps on disk, so a restart serves
//! known scenes without rebuilding them.
//!
//! Each scene has two files, named by its `scene_id`:
//! - `{id}.roadmap`: the roadmap in the core's storage format
//!   ([`armplan_core::roadmap::storage`]: versioned header with the full scene hash and
//!   checksums), written atomically (temporary file, fsync, rename).
//! - `{id}.scene.json`: the scene as the client sent it with every roadmap default written
//!   out, and its build statistics; written atomically *after* the roadmap, so its
//!   presence marks a complete entry. It is what lets a request that names the scene only
//!   by id rebuild the `Scene` after a restart.
//!
//! The files may take `--store-bytes` together: after each write the least recently
//! used scenes (by the store's own reads and writes; at start by modification time) are
//! deleted until they fit ([`Store::evict`]).
//!
//! Every read failure is a miss, never a crash: a missing, truncated, corrupt, foreign
//! (another scene's) or old-format file is skipped with a warning, and the caller rebuilds
//! (the rebuild overwrites it). A write failure (full disk, read-only directory) logs a
//! warning; a directory that refuses writes switches the store to read-only, so the
//! service runs on from memory. All methods do blocking I/O: call them off the runtime.

use std::collections::HashMap;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use armplan_api as wire;
use armplan_core::roadmap::{Roadmap, storage};
use armplan_core::scene::Scene;
use serde::{Deserialize, Serialize};

use crate::metrics::Metrics;

/// Version of the `.scene.json` layout.
const SCENE_FORMAT: u32 = 1;

#[derive(Serialize, Deserialize)]
struct SceneFile {
    format: u32,
    scene_id: String,
    scene: wire::Scene,
    stats: wire::SceneStats,
}

/// A scene known to the store.
pub struct StoredScene {
    /// The scene in its canonical wire form, as written (not validated here).
    pub scene: wire::Scene,
    /// Statistics of its stored roadmap.
    pub stats: wire::SceneStats,
}

/// The store. Cheap to share (`Arc`); every method is thread-safe.
#[derive(Debug)]
pub struct Store {
    dir: PathBuf,
    writable: AtomicBool,
    metrics: Arc<Metrics>,
    budget: u64,
    index: Mutex<Index>,
}

/// The files of the store by scene, with their bytes and last use: what the budget is
/// kept by. Built from the directory at open (last use from the files' modification
/// times), then kept by the store's own reads, writes and deletions.
#[derive(Debug, Default)]
struct Index {
    scenes: HashMap<String, Entry>,
    bytes: u64,
    tick: u64,
}

#[derive(Debug, Clone, Copy)]
struct Entry {
    bytes: u64,
    last_used: u64,
    used_unix_ms: u64,
}

/// One scene of [`Store::list`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Listed {
    /// Its id.
    pub id: String,
    /// Bytes of its files.
    pub bytes: u64,
    /// Its last use by the store (or its files' modification time), ms since the Unix
    /// epoch.
    pub used_unix_ms: u64,
}

impl Index {
    fn touch(&mut self, id: &str) {
        self.tick += 1;
        if let Some(e) = self.scenes.get_mut(id) {
            e.last_used = self.tick;
            e.used_unix_ms = unix_ms();
        }
    }

    fn insert(&mut self, id: &str, bytes: u64, used_unix_ms: u64) {
        self.tick += 1;
        let new = Entry {
            bytes,
            last_used: self.tick,
            used_unix_ms,
        };
        if let Some(old) = self.scenes.insert(id.to_owned(), new) {
            self.bytes -= old.bytes;
        }
        self.bytes += bytes;
    }

    fn remove(&mut self, id: &str) {
        if let Some(old) = self.scenes.remove(id) {
            self.bytes -= old.bytes;
        }
    }
}

/// Whether `id` looks like a scene id (32 lowercase hex digits): the only names the store
/// builds paths from.
pub fn valid_id(id: &str) -> bool {
    id.len() == 32
        && id
            .bytes()
            .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
}

impl Store {
    /// Opens (creating) the store directory, whose files may take `budget` bytes (see
    /// [`Store::evict`]). If it cannot be created or written to, the store is opened
    /// read-only (or not at all, when it does not exist) with a warning. Reads the
    /// directory once to index its files: `O(f log f)` for `f` files.
    pub fn open(dir: &Path, budget: u64, metrics: Arc<Metrics>) -> Option<Self> {
        if let Err(e) = std::fs::create_dir_all(dir) {
            tracing::warn!(dir = %dir.display(), error = %e,
                "cannot create the data directory; prepared roadmaps stay in memory only");
            if !dir.is_dir() {
                return None;
            }
        }
        let probe = dir.join(".armplan-write-probe");
        let writable = std::fs::write(&probe, b"ok").is_ok();
        let _ = std::fs::remove_file(&probe);
        if writable {
            remove_stale_temporaries(dir);
        } else {
            tracing::warn!(dir = %dir.display(),
                "the data directory is not writable; stored roadmaps are read, new ones stay in memory only");
        }
        let index = index_directory(dir);
        metrics.store_size(index.bytes, index.scenes.len());
        Some(Self {
            dir: dir.to_owned(),
            writable: AtomicBool::new(writable),
            metrics,
            budget,
            index: Mutex::new(index),
        })
    }

    fn index(&self) -> std::sync::MutexGuard<'_, Index> {
        self.index.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn publish_size(&self, index: &Index) {
        self.metrics.store_size(index.bytes, index.scenes.len());
    }

    /// Every stored scene, by id.
    pub fn list(&self) -> Vec<Listed> {
        let mut all: Vec<Listed> = self
            .index()
            .scenes
            .iter()
            .map(|(id, e)| Listed {
                id: id.clone(),
                bytes: e.bytes,
                used_unix_ms: e.used_unix_ms,
            })
            .collect();
        all.sort_by(|a, b| a.id.cmp(&b.id));
        all
    }

    /// Bytes of the store's files, as indexed.
    pub fn bytes(&self) -> u64 {
        self.index().bytes
    }

    /// Deletes the least recently used scenes' files until the store fits its budget,
    /// sparing every scene for which `keep` is true (one being prepared or written, the
    /// one just written); the ids deleted. `O(n log n)` for `n` stored scenes, when over
    /// the budget; `O(1)` otherwise. Call it off the runtime, without holding a lock
    /// that `keep` takes.
    pub fn evict(&self, keep: impl Fn(&str) -> bool) -> Vec<String> {
        let candidates: Vec<(u64, String)> = {
            let index = self.index();
            if index.bytes <= self.budget {
                return Vec::new();
            }
            let mut c: Vec<_> = index
                .scenes
                .iter()
                .map(|(id, e)| (e.last_used, id.clone()))
                .collect();
            c.sort();
            c
        };
        let mut evicted = Vec::new();
        for (_, id) in candidates {
            if self.index().bytes <= self.budget {
                break;
            }
            if keep(&id) {
                continue;
            }
            self.remove(&id);
            self.metrics.store_eviction();
            tracing::info!(scene_id = %id, "deleted from the store to keep it within its budget");
            evicted.push(id);
        }
        evicted
    }

    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Path of a scene's roadmap file.
    pub fn roadmap_path(&self, id: &str) -> PathBuf {
        self.dir.join(format!("{id}.roadmap"))
    }

    /// Path of a scene's `.scene.json` file.
    pub fn scene_path(&self, id: &str) -> PathBuf {
        self.dir.join(format!("{id}.scene.json"))
    }

    /// The stored scene `id` as written, if its `.scene.json` is present and parses as
    /// this format and this id. A corrupt or foreign file is a miss with a warning. The
    /// caller validates the scene (and rejects it with [`Store::reject`]).
    pub fn scene(&self, id: &str) -> Option<StoredScene> {
        if !valid_id(id) {
            return None;
        }
        let path = self.scene_path(id);
        let bytes = match std::fs::read(&path) {
            Ok(b) => b,
            Err(e) if e.kind() == io::ErrorKind::NotFound => return None,
            Err(e) => {
                self.warn_read(&path, &e.to_string());
                return None;
            }
        };
        let file: SceneFile = match serde_json::from_slice(&bytes) {
            Ok(f) => f,
            Err(e) => {
                self.warn_read(&path, &format!("not a scene file: {e}"));
                return None;
            }
        };
        if file.format != SCENE_FORMAT || file.scene_id != id {
            self.warn_read(&path, "another format version or another scene");
            return None;
        }
        self.index().touch(id);
        Some(StoredScene {
            scene: file.scene,
            stats: file.stats,
        })
    }

    /// Counts and logs a stored scene `id` that its reader found unusable (it will be
    /// rebuilt).
    pub fn reject(&self, id: &str, why: &str) {
        self.warn_read(&self.scene_path(id), why);
    }

    /// The stored roadmap of `scene`, if the entry is whole (the roadmap file and, written
    /// after it, the scene file) and the roadmap sound (format version, hash, checksums).
    /// A roadmap without its scene file (a crash between the two writes) or a bad file is
    /// a miss; the caller rebuilds, and the rebuild's save completes the entry.
    pub fn load(&self, scene: &Scene) -> Option<Roadmap> {
        let id = scene.hash().id();
        if !self.scene_path(&id).exists() {
            return None;
        }
        let path = self.roadmap_path(&id);
        match storage::load(&path, Some(&scene.hash().0)) {
            Ok((roadmap, _)) => {
                self.index().touch(&id);
                Some(roadmap)
            }
            Err(storage::StorageError::Io(e)) if e.kind() == io::ErrorKind::NotFound => None,
            Err(e) => {
                self.warn_read(&path, &e.to_string());
                None
            }
        }
    }

    fn warn_read(&self, path: &Path, why: &str) {
        self.metrics.store_error();
        tracing::warn!(file = %path.display(), reason = why,
            "skipping a stored roadmap file; the scene will be rebuilt");
    }

    /// Writes a prepared roadmap and its scene file (the scene in canonical wire form,
    /// with the roadmap's statistics). Failures are logged, not returned: the roadmap
    /// stays served from memory.
    pub fn save(
        &self,
        input: &wire::Scene,
        scene: &Scene,
        roadmap: &Roadmap,
        stats: &wire::SceneStats,
    ) {
        if !self.writable.load(Ordering::Relaxed) {
            return;
        }
        let id = scene.hash().id();
        let result = storage::save_atomic(&self.roadmap_path(&id), roadmap, &scene.hash().0)
            .and_then(|()| {
                let file = SceneFile {
                    format: SCENE_FORMAT,
                    scene_id: id.clone(),
                    scene: input.clone(),
                    stats: stats.clone(),
                };
                let json = serde_json::to_vec_pretty(&file).map_err(io::Error::other)?;
                write_atomic(&self.scene_path(&id), &json)
            });
        match &result {
            Ok(()) => {
                let bytes = [self.roadmap_path(&id), self.scene_path(&id)]
                    .iter()
                    .filter_map(|p| std::fs::metadata(p).ok())
                    .map(|m| m.len())
                    .sum();
                let mut index = self.index();
                index.insert(&id, bytes, unix_ms());
                self.publish_size(&index);
            }
            Err(_) => self.metrics.store_error(),
        }
        if let Err(e) = result {
            let read_only = matches!(
                e.kind(),
                io::ErrorKind::PermissionDenied | io::ErrorKind::ReadOnlyFilesystem
            );
            if read_only {
                self.writable.store(false, Ordering::Relaxed);
            }
            tracing::warn!(scene_id = %id, error = %e, read_only,
                "could not store the roadmap; it is served from memory only");
        }
    }

    /// Deletes a scene's files; whether there were any.
    pub fn remove(&self, id: &str) -> bool {
        if !valid_id(id) {
            return false;
        }
        {
            let mut index = self.index();
            index.remove(id);
            self.publish_size(&index);
        }
        let mut any = false;
        for path in [self.scene_path(id), self.roadmap_path(id)] {
            match std::fs::remove_file(&path) {
                Ok(()) => any = true,
                Err(e) if e.kind() == io::ErrorKind::NotFound => {}
                Err(e) => {
                    self.metrics.store_error();
                    tracing::warn!(file = %path.display(), error = %e, "could not delete a stored file");
                }
            }
        }
        any
    }
}

/// Milliseconds since the Unix epoch, now.
fn unix_ms() -> u64 {
    let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH);
    now.map_or(0, |d| d.as_millis() as u64)
}

/// The index of the store files in `dir`: each scene's `.roadmap` and `.scene.json` bytes
/// together, ordered by their latest modification time (a roadmap left without its scene
/// file is indexed too, so its bytes count and it can be evicted).
fn index_directory(dir: &Path) -> Index {
    let mut found: HashMap<String, (u64, std::time::SystemTime)> = HashMap::new();
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let name = entry.file_name();
        let Some(name) = name.to_str() else { continue };
        let Some(id) = name
            .strip_suffix(".roadmap")
            .or_else(|| name.strip_suffix(".scene.json"))
        else {
            continue;
        };
        if !valid_id(id) {
            continue;
        }
        let Ok(meta) = entry.metadata() else { continue };
        let modified = meta.modified().unwrap_or(std::time::UNIX_EPOCH);
        let e = found
            .entry(id.to_owned())
            .or_insert((0, std::time::UNIX_EPOCH));
        e.0 += meta.len();
        e.1 = e.1.max(modified);
    }
    let mut by_age: Vec<_> = found.into_iter().collect();
    by_age.sort_by_key(|(id, (_, modified))| (*modified, id.clone()));
    let mut index = Index::default();
    for (id, (bytes, modified)) in by_age {
        let ms = modified
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_millis() as u64);
        index.insert(&id, bytes, ms);
    }
    index
}

/// Whether `name` is a temporary file of an atomic write (`.{file}.tmp-{pid}-{n}`):
/// never read as a roadmap or scene, and left behind only by a process that died during
/// the write.
pub fn is_temporary(name: &str) -> bool {
    name.starts_with('.') && name.contains(".tmp-")
}

/// Deletes the temporary files of writes cut short (a crash, `kill -9`, power loss) by an
/// earlier process. A data directory belongs to one server process at a time, so at
/// start none of them is being written.
fn remove_stale_temporaries(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(name) = name.to_str() else { continue };
        if is_temporary(name) {
            match std::fs::remove_file(entry.path()) {
                Ok(()) => tracing::info!(
                    file = name,
                    "removed the temporary file of an interrupted store write"
                ),
                Err(e) => {
                    tracing::warn!(file = name, error = %e, "could not remove a stale temporary file")
                }
            }
        }
    }
}

/// Writes `bytes` to `path` atomically: a temporary file in the same directory, synced,
/// then renamed over `path`.
fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("file");
    // Unique per call (see `storage::save_atomic`).
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    let tmp = dir.join(format!(".{name}.tmp-{}-{n}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporaries_are_told_apart_from_store_files() {
        assert!(is_temporary(".0123.roadmap.tmp-41-0"));
        assert!(is_temporary(".0123.scene.json.tmp-41-7"));
        assert!(!is_temporary("0123456789abcdef0123456789abcdef.roadmap"));
        assert!(!is_temporary(".armplan-write-probe"));
    }

    #[test]
    fn over_its_budget_the_store_deletes_the_least_recently_used_scenes() {
        let dir = tempfile::tempdir().unwrap();
        let id = |i: u32| format!("{i:032x}");
        let t0 = std::time::SystemTime::now() - std::time::Duration::from_secs(1000);
        for i in 0..4u32 {
            for (suffix, len) in [(".roadmap", 900), (".scene.json", 100)] {
                let path = dir.path().join(format!("{}{suffix}", id(i)));
                let f = std::fs::File::create(&path).unwrap();
                f.set_len(len).unwrap();
                // Scene 2 is the oldest, then 0, 1, 3.
                let age = [1u64, 2, 0, 3][i as usize];
                f.set_modified(t0 + std::time::Duration::from_secs(age))
                    .unwrap();
            }
        }
        std::fs::write(dir.path().join("unrelated.txt"), b"x").unwrap();
        let metrics = Arc::new(Metrics::default());
        let store = Store::open(dir.path(), 2_500, metrics.clone()).unwrap();
        assert_eq!(store.bytes(), 4_000);
        // A read makes scene 0 the most recently used.
        store.index().touch(&id(0));
        // Scene 1 is pinned: 2 goes, then 3 (1 spared), then it fits.
        assert_eq!(store.evict(|k| k == id(1)), vec![id(2), id(3)]);
        assert_eq!(store.bytes(), 2_000);
        for i in [2, 3] {
            assert!(!store.roadmap_path(&id(i)).exists());
            assert!(!store.scene_path(&id(i)).exists());
        }
        assert!(store.scene_path(&id(0)).exists() && store.scene_path(&id(1)).exists());
        assert!(store.evict(|_| false).is_empty(), "within the budget");
        let text = metrics.render();
        assert!(text.contains("armplan_store_evictions_total 2"), "{text}");
        assert!(text.contains("armplan_store_bytes 2000"));
    }

    #[test]
    fn only_hex_ids_name_files() {
        assert!(valid_id("0123456789abcdef0123456789abcdef"));
        assert!(!valid_id("../../etc/passwd"));
        assert!(!valid_id("0123456789ABCDEF0123456789ABCDEF"));
        assert!(!valid_id("0123"));
    }
}
