//! Store write-behind, and its part of the `DELETE` protocol.
//!
//! A built roadmap is published in memory first and written to the store afterwards, on a
//! blocking thread. Each write is registered with [`Writer::begin`] under the same lock
//! that publishes the roadmap, so a `DELETE` sees either no roadmap or a registered write.
//! A `DELETE` during the write marks it ([`Writer::mark_deleted`]) and waits for its end;
//! the writer, when done, deletes what it wrote if it was marked (the `DELETE` may have
//! looked before the files existed). Locks: taken after the registry's, never before it.

use std::collections::HashMap;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use tokio::sync::watch;

/// The writes in progress (see the module documentation).
#[derive(Default)]
pub struct Writer {
    writes: Mutex<HashMap<String, Write>>,
    running: AtomicUsize,
}

struct Write {
    /// Deleted meanwhile: the writer deletes what it wrote.
    deleted: bool,
    /// Becomes `true` (or closed) when the writer is done, files deleted if `deleted`.
    done: watch::Receiver<bool>,
}

/// A registered write, to be carried out by [`Writer::write`].
pub struct Pending {
    id: String,
    done: watch::Sender<bool>,
}

/// The end of a write a `DELETE` waits for.
pub struct Done(watch::Receiver<bool>);

impl Done {
    /// Waits for the write to end (its files deleted, since it was marked).
    pub async fn wait(mut self) {
        // Closed (`Err`) means the writer is gone, which is done too.
        let _ = self.0.wait_for(|d| *d).await;
    }
}

impl Writer {
    fn map(&self) -> std::sync::MutexGuard<'_, HashMap<String, Write>> {
        self.writes.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Registers a write of `id` (call under the lock that publishes its roadmap).
    pub fn begin(&self, id: &str) -> Pending {
        let (done, rx) = watch::channel(false);
        self.map().insert(
            id.to_owned(),
            Write {
                deleted: false,
                done: rx,
            },
        );
        Pending {
            id: id.to_owned(),
            done,
        }
    }

    /// Whether a write of `id` is registered and not finished.
    pub fn is_writing(&self, id: &str) -> bool {
        self.map().contains_key(id)
    }

    /// Marks a registered write of `id` deleted; its end to wait for, if there is one.
    pub fn mark_deleted(&self, id: &str) -> Option<Done> {
        self.map().get_mut(id).map(|w| {
            w.deleted = true;
            Done(w.done.clone())
        })
    }

    /// Carries out `pending` on a blocking thread: `save` writes the files, then, if a
    /// `DELETE` marked the write meanwhile, `remove` deletes them; the `DELETE` waiting
    /// for it wakes after that.
    ///
    /// # Errors
    /// The task's failure (a panic in `save` or `remove`); the write is finished either
    /// way (a waiting `DELETE` wakes).
    pub async fn write(
        self: &std::sync::Arc<Self>,
        pending: Pending,
        save: impl FnOnce() + Send + 'static,
        remove: impl FnOnce() + Send + 'static,
    ) -> Result<(), tokio::task::JoinError> {
        self.running.fetch_add(1, Ordering::Relaxed);
        let writer = self.clone();
        let joined = tokio::task::spawn_blocking(move || {
            // A panic in `save` still finishes the write (then goes on to the join handle).
            let saved = std::panic::catch_unwind(std::panic::AssertUnwindSafe(save));
            let deleted = writer.map().remove(&pending.id).is_some_and(|w| w.deleted);
            if deleted {
                remove();
            }
            pending.done.send_replace(true);
            if let Err(panic) = saved {
                std::panic::resume_unwind(panic);
            }
        })
        .await;
        self.running.fetch_sub(1, Ordering::Relaxed);
        joined
    }

    /// Writes in progress.
    pub fn running(&self) -> usize {
        self.running.load(Ordering::Relaxed)
    }
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::AtomicBool;
    use std::sync::{Arc, Barrier};
    use std::time::Duration;

    use super::*;

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_write_marked_deleted_removes_its_files_before_the_delete_wakes() {
        let writer = Arc::new(Writer::default());
        let pending = writer.begin("a");
        assert!(writer.is_writing("a"));
        let removed = Arc::new(AtomicBool::new(false));
        let in_save = Arc::new(Barrier::new(2));
        let task = {
            let (writer, removed, in_save) = (writer.clone(), removed.clone(), in_save.clone());
            tokio::spawn(async move {
                writer
                    .write(
                        pending,
                        move || {
                            in_save.wait();
                            std::thread::sleep(Duration::from_millis(20));
                        },
                        move || removed.store(true, Ordering::SeqCst),
                    )
                    .await
            })
        };
        tokio::task::spawn_blocking(move || in_save.wait())
            .await
            .unwrap();
        let done = writer.mark_deleted("a").expect("a registered write");
        done.wait().await;
        assert!(
            removed.load(Ordering::SeqCst),
            "files gone before DELETE wakes"
        );
        task.await.unwrap().unwrap();
        assert!(!writer.is_writing("a"));
        assert!(writer.mark_deleted("a").is_none());
    }

    #[tokio::test]
    async fn an_unmarked_write_keeps_its_files() {
        let writer = Arc::new(Writer::default());
        let pending = writer.begin("b");
        let removed = Arc::new(AtomicBool::new(false));
        let r = removed.clone();
        writer
            .write(pending, || {}, move || r.store(true, Ordering::SeqCst))
            .await
            .unwrap();
        assert!(!removed.load(Ordering::SeqCst));
        assert_eq!(writer.running(), 0);
    }
}
