//! The worker pool under [`Batch`](crate::batch::Batch) and the episode
//! pool ([`run_pool`](crate::episodes::run_pool)): threads started once,
//! each running one handler on whatever work it is handed.
//!
//! [`Pool::run`] hands piece `k` of the work (owned: a batch's block of
//! environments, an episode worker's sim) to thread `k` through a mutex
//! and condition variable, runs the caller's own part on the calling
//! thread meanwhile, and takes every piece back; a waiting thread polls
//! for 100 µs before it sleeps. After the start nothing allocates (rayon
//! was measured for the batch and not used: as fast there, but entering
//! its pool from outside allocates about once every 63 calls).
//!
//! The panic policy's last line: the handlers catch a controller's panic
//! themselves (it fails its own environment or episode); a panic that
//! escapes a handler, or the caller's part, is resumed on the calling
//! thread once every piece is back, so no work is lost in a thread.
//!
//! A pool's threads are plain threads ([`Pool::start`], for a pool that
//! outlives the call, as a batch's) or scoped ones
//! ([`Pool::start_scoped`], whose handler may borrow the caller's data, as
//! the episode pool's).

use std::any::Any;
use std::panic::{self, AssertUnwindSafe};
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError};
use std::thread::{Builder, JoinHandle, Scope};
use std::time::{Duration, Instant};

/// A panic's payload, carried back to the calling thread.
type Payload = Box<dyn Any + Send>;

/// What every thread of a pool runs on each piece of work: `handler(k,
/// &mut piece)`, `k` the thread's index.
type Handler<'a, W> = Arc<dyn Fn(usize, &mut W) + Send + Sync + 'a>;

/// A thread that could not be started: its index and the operating
/// system's error. The threads started before it are stopped.
pub(crate) type StartError = (usize, std::io::Error);

/// Threads that each run one handler on the work they are handed; see the
/// [module docs](self).
pub(crate) struct Pool<W> {
    workers: Vec<Worker<W>>,
}

impl<W: Send + 'static> Pool<W> {
    /// Starts `threads` threads named `name-k`, running `handler`.
    pub(crate) fn start(
        threads: usize,
        name: &str,
        handler: impl Fn(usize, &mut W) + Send + Sync + 'static,
    ) -> Result<Pool<W>, StartError> {
        Self::start_with(threads, name, Arc::new(handler), |builder, run| {
            builder.spawn(run).map(Some)
        })
    }
}

impl<W: Send> Pool<W> {
    /// [`start`](Self::start) with threads of `scope`, so that `handler`
    /// may borrow what outlives the scope. Drop the pool inside the scope
    /// (the scope waits for its threads, which end when the pool is
    /// dropped).
    pub(crate) fn start_scoped<'scope, 'env>(
        scope: &'scope Scope<'scope, 'env>,
        threads: usize,
        name: &str,
        handler: impl Fn(usize, &mut W) + Send + Sync + 'scope,
    ) -> Result<Pool<W>, StartError>
    where
        W: 'scope,
    {
        Self::start_with(threads, name, Arc::new(handler), |builder, run| {
            builder.spawn_scoped(scope, run).map(|_| None)
        })
    }

    fn start_with<'a>(
        threads: usize,
        name: &str,
        handler: Handler<'a, W>,
        mut spawn: impl FnMut(
            Builder,
            Box<dyn FnOnce() + Send + 'a>,
        ) -> std::io::Result<Option<JoinHandle<()>>>,
    ) -> Result<Pool<W>, StartError>
    where
        W: 'a,
    {
        let mut workers = Vec::with_capacity(threads);
        for k in 0..threads {
            let mailbox = Arc::new(Mailbox {
                slot: Mutex::new(Slot::Empty),
                changed: Condvar::new(),
            });
            let (theirs, handler) = (Arc::clone(&mailbox), Arc::clone(&handler));
            let run = Box::new(move || loop {
                let job = theirs.wait_for(|slot| match slot {
                    Slot::Job(work) => Ok(Some(work)),
                    Slot::Stop => Ok(None),
                    other => Err(other),
                });
                let Some(mut work) = job else { return };
                let panicked =
                    panic::catch_unwind(AssertUnwindSafe(|| handler(k, &mut work))).err();
                theirs.put(Slot::Done(work, panicked));
            });
            // Dropping `workers` on an error stops the threads started.
            let thread = spawn(Builder::new().name(format!("{name}-{k}")), run)
                .map_err(|error| (k, error))?;
            workers.push(Worker { mailbox, thread });
        }
        Ok(Pool { workers })
    }

    /// The number of threads.
    pub(crate) fn len(&self) -> usize {
        self.workers.len()
    }

    /// Hands `work[k]` to thread `k` (`work` has [`len`](Self::len)
    /// pieces), runs `here` on the calling thread meanwhile, and puts every
    /// piece back where it was. A panic on a thread or in `here` is
    /// resumed once every piece is back.
    pub(crate) fn run<R>(&self, work: &mut [W], here: impl FnOnce() -> R) -> R
    where
        W: Default,
    {
        debug_assert_eq!(work.len(), self.workers.len());
        for (piece, worker) in work.iter_mut().zip(&self.workers) {
            worker.mailbox.put(Slot::Job(std::mem::take(piece)));
        }
        let result = panic::catch_unwind(AssertUnwindSafe(here));
        let mut payload = None;
        for (piece, worker) in work.iter_mut().zip(&self.workers) {
            let (back, theirs) = worker.mailbox.wait_for(|slot| match slot {
                Slot::Done(work, payload) => Ok((work, payload)),
                other => Err(other),
            });
            *piece = back;
            payload = payload.or(theirs);
        }
        match (result, payload) {
            (Err(mine), _) => panic::resume_unwind(mine),
            (Ok(_), Some(theirs)) => panic::resume_unwind(theirs),
            (Ok(result), None) => result,
        }
    }
}

/// `make(0..n)` on up to `threads` threads at once, each making a
/// contiguous run of indexes (the calling thread the first), in index
/// order: the sims of a batch, whose `mj_makeData` (the arena's pages
/// touched by its reset) is most of a batch's start-up on a robosuite
/// scene. A panic in `make` is resumed on the calling thread; a thread
/// that cannot be started leaves its run to the calling thread.
pub(crate) fn make_in_parallel<T: Send>(
    n: usize,
    threads: usize,
    make: impl Fn(usize) -> T + Sync,
) -> Vec<T> {
    let threads = threads.clamp(1, n.max(1));
    let (base, extra) = (n / threads, n % threads);
    let runs: Vec<std::ops::Range<usize>> = (0..threads)
        .scan(0, |start, k| {
            let len = base + usize::from(k < extra);
            let run = *start..*start + len;
            *start += len;
            Some(run)
        })
        .collect();
    let make = &make;
    std::thread::scope(|scope| {
        let spawned: Vec<_> = runs[1..]
            .iter()
            .map(|run| {
                let mine = run.clone();
                let spawn = Builder::new()
                    .name("mjcontrol-make".to_owned())
                    .spawn_scoped(scope, move || mine.map(make).collect::<Vec<T>>());
                (run.clone(), spawn)
            })
            .collect();
        let mut made: Vec<T> = runs[0].clone().map(make).collect();
        for (run, spawn) in spawned {
            match spawn {
                Ok(handle) => match handle.join() {
                    Ok(part) => made.extend(part),
                    Err(payload) => panic::resume_unwind(payload),
                },
                Err(_) => made.extend(run.map(make)),
            }
        }
        made
    })
}

/// Where a piece of work is between the calling thread and a worker.
enum Slot<W> {
    Empty,
    Job(W),
    Done(W, Option<Payload>),
    Stop,
}

/// How long a thread waiting for a hand-over polls before it sleeps: a
/// sleeping thread takes tens of microseconds to wake, and the scheduler
/// may wake it on the busy core.
const SPIN: Duration = Duration::from_micros(100);

/// The hand-over between the calling thread and one worker thread.
struct Mailbox<W> {
    slot: Mutex<Slot<W>>,
    changed: Condvar,
}

impl<W> Mailbox<W> {
    fn lock(&self) -> MutexGuard<'_, Slot<W>> {
        // Nobody panics while holding it; a poisoned lock is still sound.
        self.slot.lock().unwrap_or_else(PoisonError::into_inner)
    }

    fn put(&self, slot: Slot<W>) {
        *self.lock() = slot;
        self.changed.notify_all();
    }

    /// Waits until `take` accepts the slot's content, and takes it:
    /// polling for up to [`SPIN`], then asleep on the condition variable.
    fn wait_for<T>(&self, mut take: impl FnMut(Slot<W>) -> Result<T, Slot<W>>) -> T {
        let spin_until = Instant::now() + SPIN;
        let mut slot = self.lock();
        loop {
            match take(std::mem::replace(&mut *slot, Slot::Empty)) {
                Ok(taken) => return taken,
                Err(other) => *slot = other,
            }
            if Instant::now() < spin_until {
                drop(slot);
                std::hint::spin_loop();
                slot = self.lock();
            } else {
                slot = (self.changed.wait(slot)).unwrap_or_else(PoisonError::into_inner);
            }
        }
    }
}

/// One thread of a pool: its mailbox, and its handle to join (a scoped
/// thread's scope joins it).
struct Worker<W> {
    mailbox: Arc<Mailbox<W>>,
    thread: Option<JoinHandle<()>>,
}

impl<W> Drop for Worker<W> {
    fn drop(&mut self) {
        self.mailbox.put(Slot::Stop);
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}
