//! Bounded planning: about one planner job per core, a bounded wait for a slot, and a job
//! cancelled once its asker has gone.
//!
//! **Gone** means the asker has stopped waiting for the reply: its deadline (the `wait_ms` it
//! sends, [`kb_client::client::ASKER_WAIT_PARAM`], else kb-store's plan timeout) has passed, or kb-store dropped
//! the query's task (it is stopping). Zenoh 1.x gives a queryable neither the querier's
//! timeout nor word that it left, so the asker says how long it waits.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use tokio::sync::{OwnedSemaphorePermit, Semaphore};
use tokio::time::Instant;

use crate::plans::PlanFailure;

/// Plan requests that may wait for a slot by default; past them the asker is told "busy".
pub const DEFAULT_QUEUE: usize = 16;

/// One planner slot per core, as `available_parallelism` counts them.
pub fn default_slots() -> usize {
    std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
}

/// Called in a plan job's thread before the planner runs; tests hold jobs with it.
#[derive(Clone)]
pub struct SolveHook(pub Arc<dyn Fn() + Send + Sync>);

impl std::fmt::Debug for SolveHook {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("SolveHook")
    }
}

/// The planner's slots and the queue before them.
#[derive(Debug)]
pub struct PlanJobs {
    permits: Arc<Semaphore>,
    slots: usize,
    queue: usize,
    waiting: AtomicUsize,
    hook: Option<SolveHook>,
}

/// Sets the flag when dropped: a job whose query task is dropped is cancelled with it.
struct CancelOnDrop(Arc<AtomicBool>);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

/// Takes a place in the queue back when dropped, however the wait ends.
struct Waiting<'a>(&'a AtomicUsize);

impl Drop for Waiting<'_> {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::Relaxed);
    }
}

impl PlanJobs {
    /// `slots` jobs at once (at least one), `queue` more waiting.
    pub fn new(slots: usize, queue: usize, hook: Option<SolveHook>) -> PlanJobs {
        let slots = slots.max(1);
        PlanJobs {
            permits: Arc::new(Semaphore::new(slots)),
            slots,
            queue,
            waiting: AtomicUsize::new(0),
            hook,
        }
    }

    /// Jobs running and waiting now.
    pub fn load(&self) -> (usize, usize) {
        let running = self.slots - self.permits.available_permits();
        (running, self.waiting.load(Ordering::Relaxed))
    }

    /// A slot, at once or after a wait in the queue until `deadline`; busy when the queue is
    /// full, gone when the deadline passes first.
    async fn admit(&self, deadline: Instant) -> Result<OwnedSemaphorePermit, PlanFailure> {
        if let Ok(permit) = Arc::clone(&self.permits).try_acquire_owned() {
            return Ok(permit);
        }
        let queued = self
            .waiting
            .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |w| {
                (w < self.queue).then_some(w + 1)
            });
        if queued.is_err() {
            let (running, waiting) = self.load();
            return Err(PlanFailure::Busy { running, waiting });
        }
        let _waiting = Waiting(&self.waiting);
        let acquire = Arc::clone(&self.permits).acquire_owned();
        match tokio::time::timeout_at(deadline, acquire).await {
            Ok(Ok(permit)) => Ok(permit),
            Ok(Err(_closed)) => Err(PlanFailure::Planner("the planner slots are closed".into())),
            Err(_) => Err(PlanFailure::Gone("while waiting for a planner slot")),
        }
    }

    /// Run `job` on a blocking thread in a slot, handing it a cancel flag that is set once
    /// `deadline` passes or this future is dropped.
    pub async fn run<T, F>(&self, deadline: Instant, job: F) -> Result<T, PlanFailure>
    where
        T: Send + 'static,
        F: FnOnce(Arc<AtomicBool>) -> T + Send + 'static,
    {
        let permit = self.admit(deadline).await?;
        let cancel = Arc::new(AtomicBool::new(false));
        let _cancel_on_drop = CancelOnDrop(Arc::clone(&cancel));
        let flag = Arc::clone(&cancel);
        let hook = self.hook.clone();
        let mut handle = tokio::task::spawn_blocking(move || {
            // The slot is held until the thread is done, even if the asker is not waiting.
            let _permit = permit;
            if let Some(hook) = hook {
                (hook.0)();
            }
            job(flag)
        });
        let joined = tokio::select! {
            joined = &mut handle => joined,
            () = tokio::time::sleep_until(deadline) => {
                cancel.store(true, Ordering::Relaxed);
                handle.await
            }
        };
        joined.map_err(|e| PlanFailure::Planner(format!("planner task failed: {e}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[tokio::test]
    async fn past_the_slots_and_the_queue_the_asker_is_told_busy() {
        let jobs = Arc::new(PlanJobs::new(1, 1, None));
        let (release, held) = std::sync::mpsc::channel::<()>();
        let deadline = Instant::now() + Duration::from_secs(60);
        let first = {
            let jobs = Arc::clone(&jobs);
            tokio::spawn(async move { jobs.run(deadline, move |_| held.recv().is_ok()).await })
        };
        while jobs.load().0 < 1 {
            tokio::task::yield_now().await;
        }
        let second = {
            let jobs = Arc::clone(&jobs);
            tokio::spawn(async move { jobs.run(deadline, |_| true).await })
        };
        while jobs.load().1 < 1 {
            tokio::task::yield_now().await;
        }
        let third = jobs.run(deadline, |_| true).await.unwrap_err();
        assert_eq!(
            third.to_string(),
            "busy: 1 plan jobs running, 1 waiting; try again"
        );
        release.send(()).unwrap();
        assert!(first.await.unwrap().unwrap());
        assert!(second.await.unwrap().unwrap());
    }

    #[tokio::test]
    async fn a_job_past_its_deadline_sees_its_cancel_flag() {
        let jobs = PlanJobs::new(1, 0, None);
        let deadline = Instant::now() + Duration::from_millis(50);
        let saw = jobs
            .run(deadline, |cancel| {
                while !cancel.load(Ordering::Relaxed) {
                    std::thread::sleep(Duration::from_millis(5));
                }
                true
            })
            .await
            .unwrap();
        assert!(saw);
        assert_eq!(jobs.load(), (0, 0), "the slot is free again");
    }
}
