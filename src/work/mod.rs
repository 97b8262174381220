//! The work pool: CPU-heavy jobs (site builds and imports, plans, cost maps,
//! exports) run on a fixed set of threads sized to the cores, each owning
//! its search [`Scratch`], fed by a bounded queue.
//!
//! Why not a channel: a session may run at most its share of the workers at
//! once, and a job of a session at its share must let later jobs of other
//! sessions go ahead. A FIFO channel cannot skip, so the queue is a
//! `VecDeque` under a mutex with a condition variable; it is short (its
//! depth is a flag) and locked once per job.
//!
//! A job is cancelled when the future waiting for it is dropped (the request
//! timed out, or its client went away): a job still queued is skipped, and a
//! running one sees its [`Work::stop`] raised (searches look at it every few
//! thousand expansions).

use std::collections::{HashMap, VecDeque};
use std::future::Future;
use std::pin::Pin;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::task::{Context, Poll};

use tokio::sync::oneshot;

use crate::planner::Scratch;
use crate::stop::Stop;

pub mod blocking;
pub mod budget;

/// The `Retry-After` of a refused job, seconds: about one large plan's time,
/// and a pause long enough that retrying clients do not keep the cores busy
/// with refusals.
pub const RETRY_AFTER_SECS: u64 = 1;

/// How the pool is sized.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PoolLimits {
    /// Worker threads.
    pub workers: usize,
    /// Most jobs waiting for a worker; past it a job is refused.
    pub queue_depth: usize,
    /// Most jobs of one session running at once.
    pub session_workers: usize,
}

impl PoolLimits {
    /// `workers` threads (the core count when `None`), a queue of
    /// `queue_depth`, and a session share of `session_workers` (when `None`,
    /// every worker but one, at least one). Every value is at least 1.
    pub fn new(
        workers: Option<usize>,
        queue_depth: usize,
        session_workers: Option<usize>,
    ) -> PoolLimits {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let workers = workers.unwrap_or(cores).max(1);
        let share = session_workers.unwrap_or(workers.saturating_sub(1));
        PoolLimits {
            workers,
            queue_depth: queue_depth.max(1),
            session_workers: share.clamp(1, workers),
        }
    }

    /// Most jobs of one session waiting at once: half the queue (rounded
    /// up), so one session cannot fill it and shut the others out.
    pub fn session_queue(&self) -> usize {
        self.queue_depth.div_ceil(2)
    }
}

/// What a job is given to run with.
pub struct Work<'a> {
    /// The worker's own search scratch, sized to the largest grid it has
    /// searched.
    pub scratch: &'a mut Scratch,
    /// Raised when nobody waits for the answer any more: hand it to every
    /// search, build, import and render the job runs.
    pub stop: &'a Stop,
}

/// A job was refused: the queue, or the session's part of it, is full.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum Overloaded {
    /// Every worker is busy and `depth` jobs wait already.
    #[error("the server is busy: {depth} jobs wait for a worker already")]
    Queue {
        /// The queue's depth.
        depth: usize,
    },
    /// This session has `waiting` jobs waiting already.
    #[error("this session has {waiting} jobs waiting for a worker already")]
    Session {
        /// Its jobs waiting.
        waiting: usize,
    },
    /// The renders in flight hold the memory budget ([`crate::work::budget`]).
    #[error(
        "the renders in flight hold the memory budget; {bytes} bytes did not come free in time"
    )]
    Memory {
        /// The bytes asked for.
        bytes: u64,
    },
}

type Run = Box<dyn FnOnce(&mut Work<'_>) + Send>;

struct Job {
    session: Option<Arc<str>>,
    stop: Stop,
    run: Run,
}

#[derive(Default)]
struct Queue {
    waiting: VecDeque<Job>,
    /// Jobs running, per session.
    running: HashMap<Arc<str>, usize>,
    busy: usize,
    closed: bool,
}

impl Queue {
    fn running_of(&self, session: &Option<Arc<str>>) -> usize {
        session
            .as_ref()
            .map_or(0, |s| self.running.get(s).copied().unwrap_or(0))
    }

    fn waiting_of(&self, session: &Option<Arc<str>>) -> usize {
        match session {
            Some(s) => self
                .waiting
                .iter()
                .filter(|j| j.session.as_ref() == Some(s))
                .count(),
            None => 0,
        }
    }

    /// Drops queued jobs nobody waits for.
    fn purge(&mut self) {
        self.waiting.retain(|j| !j.stop.is_raised());
    }

    /// Takes the queued jobs nobody waits for out of the queue, for the
    /// caller to drop with no lock held (a job may own the last reference
    /// to a twin, or a memory reservation).
    fn take_cancelled(&mut self) -> VecDeque<Job> {
        let (gone, keep) = self.waiting.drain(..).partition(|j| j.stop.is_raised());
        self.waiting = keep;
        gone
    }

    /// The first queued job whose session is under its share.
    fn next(&mut self, share: usize) -> Option<Job> {
        self.purge();
        let at = self
            .waiting
            .iter()
            .position(|j| self.running_of(&j.session) < share)?;
        let job = self.waiting.remove(at)?;
        if let Some(s) = &job.session {
            *self.running.entry(s.clone()).or_default() += 1;
        }
        self.busy += 1;
        Some(job)
    }

    fn done(&mut self, session: &Option<Arc<str>>) {
        self.busy -= 1;
        if let Some(s) = session
            && let Some(n) = self.running.get_mut(s)
        {
            *n -= 1;
            if *n == 0 {
                self.running.remove(s);
            }
        }
    }
}

struct Shared {
    limits: PoolLimits,
    queue: Mutex<Queue>,
    ready: Condvar,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, Queue> {
        // A job's panic is caught outside the lock, so a poisoned queue is
        // still consistent.
        self.queue.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// The pool: its workers stop when it is dropped, after their jobs.
pub struct Pool {
    shared: Arc<Shared>,
}

impl std::fmt::Debug for Pool {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Pool")
            .field("limits", &self.shared.limits)
            .finish()
    }
}

impl Pool {
    /// Starts `limits.workers` threads.
    pub fn new(limits: PoolLimits) -> Pool {
        let shared = Arc::new(Shared {
            limits,
            queue: Mutex::new(Queue::default()),
            ready: Condvar::new(),
        });
        for i in 0..limits.workers {
            let shared = shared.clone();
            std::thread::Builder::new()
                .name(format!("twinpath-work-{i}"))
                .spawn(move || worker(&shared))
                .expect("a worker thread starts");
        }
        Pool { shared }
    }

    /// The pool's limits.
    pub fn limits(&self) -> PoolLimits {
        self.shared.limits
    }

    /// Jobs waiting for a worker, and jobs running.
    pub fn load(&self) -> (usize, usize) {
        let mut q = self.shared.lock();
        q.purge();
        (q.waiting.len(), q.busy)
    }

    /// Queues `f` for `session`'s share of the workers (no session: any
    /// worker) and returns the answer to await, inside the caller's tracing
    /// span. Refused, running nothing, when the queue or the session's half
    /// of it is full. Dropping the [`Ticket`] cancels the job.
    pub fn submit<T: Send + 'static>(
        &self,
        session: Option<&str>,
        f: impl FnOnce(&mut Work<'_>) -> T + Send + 'static,
    ) -> Result<Ticket<T>, Overloaded> {
        let (tx, rx) = oneshot::channel();
        let stop = Stop::new();
        let span = tracing::Span::current();
        let run: Run = Box::new(move |work: &mut Work<'_>| {
            let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                span.in_scope(|| f(work))
            }));
            // The waiter may have gone: then nobody needs the answer.
            let _ = tx.send(out);
        });
        let job = Job {
            session: session.map(Arc::from),
            stop: stop.clone(),
            run,
        };
        let limits = self.shared.limits;
        let mut q = self.shared.lock();
        q.purge();
        if q.waiting.len() >= limits.queue_depth {
            return Err(Overloaded::Queue {
                depth: limits.queue_depth,
            });
        }
        let waiting = q.waiting_of(&job.session);
        if waiting >= limits.session_queue() {
            return Err(Overloaded::Session { waiting });
        }
        q.waiting.push_back(job);
        drop(q);
        // Any idle worker may be the one whose pick this job is.
        self.shared.ready.notify_all();
        Ok(Ticket {
            rx,
            _cancel: CancelOnDrop(stop, Arc::downgrade(&self.shared)),
        })
    }
}

impl Drop for Pool {
    fn drop(&mut self) {
        self.shared.lock().closed = true;
        self.shared.ready.notify_all();
    }
}

fn worker(shared: &Shared) {
    let mut scratch = Scratch::new();
    let share = shared.limits.session_workers;
    loop {
        let job = {
            let mut q = shared.lock();
            loop {
                if let Some(job) = q.next(share) {
                    break job;
                }
                if q.closed {
                    return;
                }
                q = shared.ready.wait(q).unwrap_or_else(|e| e.into_inner());
            }
        };
        let Job { session, stop, run } = job;
        run(&mut Work {
            scratch: &mut scratch,
            stop: &stop,
        });
        shared.lock().done(&session);
        // A session back under its share may unblock a queued job.
        shared.ready.notify_all();
    }
}

/// Raises the flag when dropped.
struct CancelOnDrop(Stop, std::sync::Weak<Shared>);

impl Drop for CancelOnDrop {
    /// Raises the flag (a running job sees it) and drops the job at once if
    /// it is still queued, so what it holds (a render's memory reservation)
    /// is given back now, not when a worker next looks at the queue.
    fn drop(&mut self) {
        self.0.raise();
        if let Some(shared) = self.1.upgrade() {
            let gone = shared.lock().take_cancelled();
            drop(gone);
        }
    }
}

/// A queued job's answer. Dropping it before the answer arrives cancels the
/// job; a panic in the job resumes in the awaiting task.
pub struct Ticket<T> {
    rx: oneshot::Receiver<std::thread::Result<T>>,
    _cancel: CancelOnDrop,
}

impl<T> Future for Ticket<T> {
    type Output = T;

    fn poll(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<T> {
        match Pin::new(&mut self.rx).poll(cx) {
            Poll::Ready(Ok(Ok(value))) => Poll::Ready(value),
            Poll::Ready(Ok(Err(panic))) => std::panic::resume_unwind(panic),
            // Workers never drop a job they took without answering, and a
            // queued job is dropped only once its ticket is.
            Poll::Ready(Err(_)) => panic!("a work job was dropped unanswered"),
            Poll::Pending => Poll::Pending,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::mpsc;

    fn limits(workers: usize, depth: usize, share: usize) -> PoolLimits {
        PoolLimits::new(Some(workers), depth, Some(share))
    }

    /// A job that says it started, then waits for `go`.
    fn held(
        pool: &Pool,
        session: &str,
        started: mpsc::Sender<String>,
        go: Arc<(Mutex<bool>, Condvar)>,
    ) -> Ticket<()> {
        let name = session.to_string();
        pool.submit(Some(session), move |_| {
            started.send(name).unwrap();
            let (lock, cv) = &*go;
            let mut open = lock.lock().unwrap();
            while !*open {
                open = cv.wait(open).unwrap();
            }
        })
        .unwrap()
    }

    fn open(go: &(Mutex<bool>, Condvar)) {
        *go.0.lock().unwrap() = true;
        go.1.notify_all();
    }

    #[tokio::test]
    async fn a_session_at_its_share_lets_another_session_go_ahead() {
        let pool = Pool::new(limits(2, 8, 1));
        let go = Arc::new((Mutex::new(false), Condvar::new()));
        let (tx, rx) = mpsc::channel();
        let a1 = held(&pool, "a", tx.clone(), go.clone());
        let a2 = held(&pool, "a", tx.clone(), go.clone());
        assert_eq!(rx.recv().unwrap(), "a");
        // Two workers, but `a` may run one job: its second waits while `b` runs.
        let b = pool.submit(Some("b"), |_| 7).unwrap();
        assert_eq!(b.await, 7);
        assert!(rx.try_recv().is_err(), "a's second job did not start");
        open(&go);
        a1.await;
        a2.await;
        assert_eq!(rx.recv().unwrap(), "a");
    }

    #[tokio::test]
    async fn a_full_queue_refuses_and_a_dropped_ticket_frees_its_place() {
        let pool = Pool::new(limits(1, 2, 1));
        let go = Arc::new((Mutex::new(false), Condvar::new()));
        let (tx, rx) = mpsc::channel();
        let running = held(&pool, "a", tx.clone(), go.clone());
        rx.recv().unwrap();
        let queued = pool.submit(Some("b"), |_| ()).unwrap();
        // Half the queue (1 of 2) is all `b` may fill.
        assert_eq!(
            pool.submit(Some("b"), |_| ()).err(),
            Some(Overloaded::Session { waiting: 1 })
        );
        let other = pool.submit(Some("c"), |_| ()).unwrap();
        assert_eq!(
            pool.submit(Some("d"), |_| ()).err(),
            Some(Overloaded::Queue { depth: 2 })
        );
        // Its waiter gone, a queued job is skipped and its place is free.
        drop(queued);
        let ran = Arc::new(AtomicBool::new(false));
        let flag = ran.clone();
        let last = pool
            .submit(Some("d"), move |_| flag.store(true, Ordering::SeqCst))
            .unwrap();
        open(&go);
        running.await;
        other.await;
        last.await;
        assert!(ran.load(Ordering::SeqCst));
    }

    #[tokio::test]
    async fn a_dropped_ticket_drops_its_queued_job_at_once() {
        let pool = Pool::new(limits(1, 4, 1));
        let go = Arc::new((Mutex::new(false), Condvar::new()));
        let (tx, rx) = mpsc::channel();
        let running = held(&pool, "a", tx, go.clone());
        rx.recv().unwrap();
        // What the queued job holds (a render's reservation, say) is given
        // back when its waiter goes, while the only worker is still busy.
        let owned = Arc::new(());
        let inside = owned.clone();
        let queued = pool.submit(Some("b"), move |_| drop(inside)).unwrap();
        assert_eq!(Arc::strong_count(&owned), 2);
        drop(queued);
        assert_eq!(Arc::strong_count(&owned), 1);
        open(&go);
        running.await;
    }

    #[tokio::test]
    async fn a_dropped_ticket_raises_the_running_jobs_flag_and_a_panic_resumes() {
        let pool = Pool::new(limits(1, 4, 1));
        let (tx, rx) = mpsc::channel();
        let (seen_tx, seen_rx) = mpsc::channel();
        let ticket = pool
            .submit(None, move |w| {
                tx.send(()).unwrap();
                // Bounded: the test fails rather than hangs if no flag comes.
                let until = std::time::Instant::now() + std::time::Duration::from_secs(10);
                while std::time::Instant::now() < until {
                    if w.stop.is_raised() {
                        seen_tx.send(true).unwrap();
                        return;
                    }
                    std::thread::yield_now();
                }
                seen_tx.send(false).unwrap();
            })
            .unwrap();
        rx.recv().unwrap();
        drop(ticket);
        assert!(seen_rx.recv().unwrap(), "the running job saw its flag");
        let panicked = pool.submit(None, |_| -> u8 { panic!("boom") }).unwrap();
        let caught = tokio::spawn(panicked).await;
        assert!(caught.unwrap_err().is_panic());
        // The worker survived its job's panic.
        assert_eq!(pool.submit(None, |_| 3).unwrap().await, 3);
    }
}
