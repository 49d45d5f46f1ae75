//! One server process per data directory.
//!
//! The store assumes it is alone in its directory: at start it deletes the temporary
//! files of interrupted writes, which would be another live process's writes in progress.
//! [`DataDirLock::acquire`] takes an exclusive advisory lock (`flock`) on
//! `<data_dir>/.lock` before the store is opened and holds it for the life of the
//! process; the operating system releases it when the process ends, however it ends
//! (`kill -9` included), so a stale lock file never blocks a restart.

use std::fs::{File, OpenOptions, TryLockError};
use std::path::{Path, PathBuf};

/// The lock file's name inside the data directory.
pub const LOCK_FILE: &str = ".lock";

/// Why the data directory could not be locked.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// Another process holds the lock: it serves this directory.
    #[error(
        "another armplan process is serving the data directory {dir} (it holds {lock}); \
         stop it, or give this one another --data-dir (or --no-store)"
    )]
    Held {
        /// The data directory.
        dir: PathBuf,
        /// The lock file.
        lock: PathBuf,
    },
    /// The lock file could not be locked for another reason.
    #[error("cannot lock {lock}: {source}")]
    Io {
        /// The lock file.
        lock: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// The held lock of a data directory; released when dropped (or when the process ends).
#[derive(Debug)]
pub struct DataDirLock {
    _file: File,
}

impl DataDirLock {
    /// Locks `dir` (creating it if missing). Returns `Ok(None)` where there is nothing to
    /// protect and no way to lock: the directory cannot be created, or it is read-only
    /// and holds no lock file (a read-only store writes and deletes nothing).
    ///
    /// Does not block: O(1) system calls.
    ///
    /// # Errors
    /// [`LockError::Held`] while another process holds the lock, [`LockError::Io`] when
    /// the lock call itself fails.
    pub fn acquire(dir: &Path) -> Result<Option<Self>, LockError> {
        let _ = std::fs::create_dir_all(dir);
        let lock = dir.join(LOCK_FILE);
        // Created if missing, then held through a read-only descriptor: flock does not
        // need write access, and a descriptor open for writing would make the file system
        // busy (a tmpfs or volume could not be remounted read-only under the server).
        let _ = OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&lock);
        let file = match File::open(&lock) {
            Ok(f) => f,
            // A read-only directory without a lock file: nothing to protect (a read-only
            // store writes and deletes nothing), and nothing to lock.
            Err(_) => return Ok(None),
        };
        match file.try_lock() {
            Ok(()) => Ok(Some(Self { _file: file })),
            Err(TryLockError::WouldBlock) => Err(LockError::Held {
                dir: dir.to_owned(),
                lock,
            }),
            Err(TryLockError::Error(source)) => Err(LockError::Io { lock, source }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_on_the_same_directory_is_refused_until_the_first_is_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let data = dir.path().join("data");
        let first = DataDirLock::acquire(&data).unwrap().expect("locked");
        let err = DataDirLock::acquire(&data).unwrap_err();
        assert!(matches!(err, LockError::Held { .. }), "{err}");
        assert!(err.to_string().contains("another armplan process"), "{err}");
        drop(first);
        assert!(DataDirLock::acquire(&data).unwrap().is_some());
    }

    /// The lock is held through a read-only descriptor: one open for writing keeps its
    /// file system busy, and a remount read-only under the server (the EROFS fault test)
    /// failed with `EBUSY`.
    #[test]
    fn the_lock_holds_no_descriptor_open_for_writing() {
        let dir = tempfile::tempdir().unwrap();
        let held = DataDirLock::acquire(dir.path()).unwrap().expect("locked");
        use std::os::fd::AsRawFd;
        let fd = held._file.as_raw_fd();
        let flags = std::fs::read_to_string(format!("/proc/self/fdinfo/{fd}")).unwrap();
        let flags = flags
            .lines()
            .find_map(|l| l.strip_prefix("flags:"))
            .map(|v| u32::from_str_radix(v.trim(), 8).unwrap())
            .unwrap();
        assert_eq!(flags & 0o3, 0, "O_RDONLY, not {flags:o}");
    }
}
