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
//! Every read failure is a miss, never a crash: a missing, truncated, corrupt, foreign
//! (another scene's) or old-format file is skipped with a warning, and the caller rebuilds
//! (the rebuild overwrites it). A write failure (full disk, read-only directory) logs a
//! warning; a directory that refuses writes switches the store to read-only, so the
//! service runs on from memory. All methods do blocking I/O: call them off the runtime.

use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use armplan_api as wire;
use armplan_core::roadmap::{Roadmap, storage};
use armplan_core::scene::Scene;
use serde::{Deserialize, Serialize};

use crate::config::Limits;
use crate::convert::{self, SceneInput};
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
    /// The scene, validated again (and its hash checked against the file name).
    pub input: SceneInput,
    /// Statistics of its stored roadmap.
    pub stats: wire::SceneStats,
}

/// The store. Cheap to share (`Arc`); every method is thread-safe.
#[derive(Debug)]
pub struct Store {
    dir: PathBuf,
    writable: AtomicBool,
    metrics: Arc<Metrics>,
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
    /// Opens (creating) the store directory. If it cannot be created or written to, the
    /// store is opened read-only (or not at all, when it does not exist) with a warning.
    pub fn open(dir: &Path, metrics: Arc<Metrics>) -> Option<Self> {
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
        Some(Self {
            dir: dir.to_owned(),
            writable: AtomicBool::new(writable),
            metrics,
        })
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

    /// The stored scene `id`, if its `.scene.json` is present and sound. A corrupt or
    /// foreign file is a miss with a warning.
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
        // Limits may have changed since the scene was stored: only the core's own bounds
        // apply to what the store already holds.
        let unbounded = Limits {
            samples: usize::MAX,
            obstacles: usize::MAX,
            mesh_triangles: usize::MAX,
            ..Limits::default()
        };
        match convert::scene(&file.scene, "", &unbounded, u64::MAX) {
            Ok(input) if input.scene.hash().id() == id => Some(StoredScene {
                input,
                stats: file.stats,
            }),
            Ok(_) => {
                self.warn_read(
                    &path,
                    "the scene hashes to another id (written by another version?)",
                );
                None
            }
            Err(e) => {
                self.warn_read(&path, &format!("the stored scene is invalid: {e}"));
                None
            }
        }
    }

    /// The stored roadmap of `scene`, if its file is present and sound (format version,
    /// hash, checksums). A bad file is a miss with a warning.
    pub fn load(&self, scene: &Scene) -> Option<Roadmap> {
        let id = scene.hash().id();
        let path = self.roadmap_path(&id);
        match storage::load(&path, Some(&scene.hash().0)) {
            Ok((roadmap, _)) => Some(roadmap),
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

    /// Writes a prepared roadmap and its scene file. Failures are logged, not returned:
    /// the roadmap stays served from memory.
    pub fn save(&self, input: &wire::Scene, scene: &Scene, roadmap: &Roadmap) {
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
                    stats: convert::stats(roadmap.stats()),
                };
                let json = serde_json::to_vec_pretty(&file).map_err(io::Error::other)?;
                write_atomic(&self.scene_path(&id), &json)
            });
        if let Err(e) = result {
            self.metrics.store_error();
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
    fn only_hex_ids_name_files() {
        assert!(valid_id("0123456789abcdef0123456789abcdef"));
        assert!(!valid_id("../../etc/passwd"));
        assert!(!valid_id("0123456789ABCDEF0123456789ABCDEF"));
        assert!(!valid_id("0123"));
    }
}
