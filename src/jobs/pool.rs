//! The compute pool of a process: the jobs' threads, and apart from them the requests' threads,
//! shared out by permits so that interactive requests start at once however busy the jobs keep
//! their threads, and no one requester holds more than its share.

use super::Jobs;
use prometheus_client::metrics::counter::Counter;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use tokio::sync::oneshot;

/// Requests computing at once by default: half of `threads`, at least one.
pub(super) fn default_request_computations(threads: usize) -> usize {
    (threads / 2).max(1)
}

tokio::task_local! {
    /// Who the current request computes for (set by the HTTP guard for the request's whole life):
    /// `address:<ip>` for a request with a valid token, `anonymous` for every other request
    /// together. A computation outside any request (a test, the command line) has none.
    pub static REQUESTER: Arc<str>;
}

/// The request permits one requester may hold at once: half of them, at least one. Its next
/// computation waits for its own earlier ones, so that three slow anonymous replays queued ahead of
/// a Fig. 4 simulation hold at most this many permits and the simulation takes the next free one.
pub fn requester_share(permits: usize) -> usize {
    (permits / 2).max(1)
}

/// Most requesters whose shares are kept between their requests (idle ones beyond are dropped).
const SHARES_KEPT: usize = 4096;

/// A pool of `threads` request compute threads.
pub(super) fn request_pool(threads: usize) -> anyhow::Result<rayon::ThreadPool> {
    Ok(rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("grasplab-request-{i}"))
        .panic_handler(|_| tracing::error!("a request's computation panicked"))
        .build()?)
}

impl Jobs {
    /// Lets `n` requests compute at once (0: half the compute threads, at least one). Call it before
    /// the pool is shared.
    pub fn with_request_computations(mut self, n: usize) -> anyhow::Result<Self> {
        let n = if n == 0 { default_request_computations(self.threads()) } else { n };
        let inner = Arc::get_mut(&mut self.inner).expect("configured before it is shared");
        inner.requests = Arc::new(tokio::sync::Semaphore::new(n));
        inner.request_permits = n;
        inner.request_pool = request_pool(n)?;
        Ok(self)
    }

    /// The share of the request permits of the current request's requester, if it has one.
    fn share(&self) -> Option<Arc<tokio::sync::Semaphore>> {
        let who = REQUESTER.try_with(Arc::clone).ok()?;
        let mut shares = self.inner.shares.lock().expect("request shares");
        if shares.len() >= SHARES_KEPT {
            shares.retain(|_, s| Arc::strong_count(s) > 1);
        }
        let share = requester_share(self.inner.request_permits);
        Some(shares.entry(who).or_insert_with(|| Arc::new(tokio::sync::Semaphore::new(share))).clone())
    }

    /// Requests that may compute at once.
    pub fn request_computations(&self) -> usize {
        self.inner.requests.available_permits()
    }

    /// Runs CPU work on the compute pool and awaits its result.
    pub async fn compute<T: Send + 'static>(&self, work: impl FnOnce() -> T + Send + 'static) -> anyhow::Result<T> {
        let (tx, rx) = oneshot::channel();
        self.inner.pool.spawn(move || {
            let _ = tx.send(work());
        });
        rx.await.map_err(|_| anyhow::anyhow!("the computation panicked"))
    }

    /// Runs a request's CPU work on the compute pool, handing it a flag that turns true as soon as
    /// the returned future is dropped: when the request timed out or its client disconnected. Work
    /// not started by then is skipped; work that checks the flag (between batches, or through a
    /// recording observer) stops early. Either way it is counted in `cancelled_counter`.
    pub async fn compute_cancellable<T: Send + 'static>(
        &self,
        work: impl FnOnce(&AtomicBool) -> T + Send + 'static,
    ) -> anyhow::Result<T> {
        /// Sets the flag when dropped, so that the work learns its request has gone; counts the
        /// request as cancelled if it went while still waiting for a permit.
        struct CancelOnDrop(Arc<AtomicBool>, Option<Counter>);
        impl Drop for CancelOnDrop {
            fn drop(&mut self) {
                self.0.store(true, Ordering::Relaxed);
                if let Some(waiting) = self.1.take() {
                    waiting.inc();
                }
            }
        }
        let flag = Arc::new(AtomicBool::new(false));
        let cancelled = self.inner.cancelled.clone();
        let mut cancel_on_drop = CancelOnDrop(flag.clone(), Some(cancelled.clone()));
        // Waiting for a permit ends with the request (its future is dropped, at its deadline at the
        // latest); the permits are held until the work ends, even when the request has gone, so the
        // bound holds for CPU, not only for requests. The requester's share first, so that its own
        // computations queue behind each other and not ahead of other requesters'.
        let share = match self.share() {
            Some(s) => Some(s.acquire_owned().await.expect("the semaphore is never closed")),
            None => None,
        };
        let permit = self.inner.requests.clone().acquire_owned().await.expect("the semaphore is never closed");
        let (tx, rx) = oneshot::channel();
        cancel_on_drop.1 = None;
        self.inner.request_pool.spawn(move || {
            let _permits = (permit, share);
            if flag.load(Ordering::Relaxed) {
                cancelled.inc();
                return;
            }
            let out = work(&flag);
            if flag.load(Ordering::Relaxed) {
                cancelled.inc();
            } else {
                let _ = tx.send(out);
            }
        });
        rx.await.map_err(|_| anyhow::anyhow!("the computation panicked"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn requests_compute_within_their_permits_and_leave_the_other_threads_to_jobs() {
        // Regression: anonymous reads that each compute an R_g could take every compute thread.
        let jobs = Jobs::new(2).unwrap();
        assert_eq!(jobs.request_computations(), 1, "half of two threads");
        let (started_tx, started_rx) = std::sync::mpsc::channel();
        let (release_tx, release_rx) = std::sync::mpsc::channel::<()>();
        let first = {
            let jobs = jobs.clone();
            tokio::spawn(async move {
                jobs.compute_cancellable(move |_| {
                    let _ = started_tx.send(());
                    let _ = release_rx.recv_timeout(Duration::from_secs(30));
                })
                .await
            })
        };
        tokio::task::spawn_blocking(move || started_rx.recv_timeout(Duration::from_secs(30))).await.unwrap().unwrap();
        // A second request waits for the permit although a thread is free ...
        let second = jobs.compute_cancellable(|_| 2);
        tokio::pin!(second);
        assert!(tokio::time::timeout(Duration::from_millis(100), &mut second).await.is_err());
        // ... which a job's unit gets at once.
        let unit = tokio::time::timeout(Duration::from_secs(10), jobs.compute(|| 3)).await;
        assert_eq!(unit.expect("a job's unit is not starved").unwrap(), 3);
        release_tx.send(()).unwrap();
        first.await.unwrap().unwrap();
        assert_eq!(tokio::time::timeout(Duration::from_secs(10), second).await.unwrap().unwrap(), 2);
        assert_eq!(jobs.cancelled_counter().get(), 0);
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_dropped_request_skips_its_queued_work_and_flags_its_running_work() {
        // A 408 (or a client that went away) left its computation running to the end.
        let jobs = Jobs::new(1).unwrap();
        let (started_tx, started_rx) = std::sync::mpsc::channel::<()>();
        let (saw_tx, saw_rx) = std::sync::mpsc::channel::<bool>();
        let running = {
            let jobs = jobs.clone();
            tokio::spawn(async move {
                jobs.compute_cancellable(move |cancel| {
                    let _ = started_tx.send(());
                    let until = std::time::Instant::now() + Duration::from_secs(30);
                    while !cancel.load(Ordering::Relaxed) && std::time::Instant::now() < until {
                        std::thread::yield_now();
                    }
                    let _ = saw_tx.send(cancel.load(Ordering::Relaxed));
                })
                .await
            })
        };
        started_rx.recv_timeout(Duration::from_secs(30)).expect("the first computation starts");
        let ran = Arc::new(AtomicBool::new(false));
        let queued = {
            let ran = ran.clone();
            jobs.compute_cancellable(move |_| ran.store(true, Ordering::Relaxed))
        };
        // The only compute thread is busy: the second computation waits, and its request times out.
        assert!(tokio::time::timeout(Duration::from_millis(50), queued).await.is_err());
        running.abort();
        let saw = tokio::task::spawn_blocking(move || saw_rx.recv_timeout(Duration::from_secs(30))).await.unwrap();
        assert_eq!(saw, Ok(true), "the running computation saw its request go");
        // The pool is free again: a new computation runs; the dropped one never did.
        assert_eq!(jobs.compute_cancellable(|_| 7).await.unwrap(), 7);
        assert!(!ran.load(Ordering::Relaxed), "queued work of a dropped request is skipped");
        assert_eq!(jobs.cancelled_counter().get(), 2);
    }
}
