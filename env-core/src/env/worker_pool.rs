//! A fork–join pool for the batch env: persistent workers that wait for the next call by spinning
//! briefly, then parking, while the calling thread takes part in every call.
//!
//! Why not rayon's pool (which the renderer uses): the batch env is stepped back to back from Python
//! with only a few to a few hundred microseconds between calls. Rayon's workers park within tens of
//! microseconds of running out of work, and a caller outside the pool waits for a scope by sleeping on
//! a condition variable, so every call paid two thread wake-ups — about 35 µs each on the 2-core VM
//! this project is measured on (a 150 + 150 µs split took 222 µs instead of 150; with this pool
//! 150.4 µs while the gap between calls stays under the spin window). Crates with a spin-then-park
//! policy exist (`fork_union` builds C++ through FFI and its workers never sleep; `micropool` has one
//! global pool, not one per batch), so this stays a small pool of our own.
//!
//! Protocol: the caller publishes a job (a borrowed closure, its lifetime erased), sets `pending` to the
//! number of workers and bumps `epoch`; each worker runs the job once per epoch and decrements
//! `pending`; the caller runs the job too and returns only once `pending` is zero, so the borrow
//! outlives every use. Waiting threads poll in short bursts of spinning with a yield between them, so
//! that with more threads than free cores the ones with work get the cores (pure spinning made 4
//! threads on 2 cores half as fast as one; with the yields they are as fast as 2). A worker that has
//! seen no new epoch for [`SPIN_BEFORE_PARK`] parks, after flagging itself asleep so that the caller
//! unparks it. Panics in the job are caught on every thread and re-raised on the caller after all have
//! finished. In a forked child process (where the workers do not exist) the caller runs the job alone.

use std::cell::UnsafeCell;
use std::panic::{self, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

/// How long an idle worker spins for the next call before it parks: longer than the Python-side gap
/// between two batch steps of a vector env (tens of µs) or an SB3 rollout's policy call at small N
/// (~0.1–0.3 ms), short enough that an idle batch env costs no CPU.
pub const SPIN_BEFORE_PARK: Duration = Duration::from_micros(300);

/// Spins between two clock reads or yields (a clock read costs ~25 ns; a spin hint a few).
const SPINS_PER_CLOCK_READ: u32 = 64;

/// A job as the workers see it: `'static` only while published (see the module docs).
type Job = dyn Fn() + Sync + 'static;

/// State shared by the caller and the workers.
struct Shared {
    /// Bumped by the caller once per call (and once to stop).
    epoch: AtomicU64,
    /// Workers that have not finished the current call's job.
    pending: AtomicUsize,
    /// Set with the last epoch bump: the workers exit.
    stop: AtomicBool,
    /// Set by a worker's job that panicked.
    panicked: AtomicBool,
    /// Per worker: parked, or about to park (the caller must unpark it).
    asleep: Vec<AtomicBool>,
    /// The current call's job. Written by the caller only while no worker runs a job (before the
    /// epoch bump that publishes it, after `pending` reached zero for the previous call); read by a
    /// worker only after it saw that bump (Acquire), until it decrements `pending` (Release).
    job: UnsafeCell<Option<*const Job>>,
}

// SAFETY: `job` is accessed only under the protocol documented on it (the epoch's Release/Acquire
// orders the write before every read, `pending` orders every read before the next write); the
// closure it points to is `Sync`.
unsafe impl Sync for Shared {}
// SAFETY: as above; the raw pointer is only dereferenced under that protocol.
unsafe impl Send for Shared {}

/// `workers` persistent threads that, with the caller, run each job of [`WorkerPool::run`].
pub struct WorkerPool {
    shared: Arc<Shared>,
    handles: Vec<JoinHandle<()>>,
    /// The process that started the workers (a forked child has none of them).
    owner_pid: u32,
}

impl std::fmt::Debug for WorkerPool {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WorkerPool")
            .field("workers", &self.handles.len())
            .finish()
    }
}

impl WorkerPool {
    /// Starts `workers` threads named `{name}-{i}`.
    ///
    /// # Errors
    /// The operating system's error if a thread cannot be started (the ones started are stopped).
    pub fn new(workers: usize, name: &str) -> std::io::Result<Self> {
        let shared = Arc::new(Shared {
            epoch: AtomicU64::new(0),
            pending: AtomicUsize::new(0),
            stop: AtomicBool::new(false),
            panicked: AtomicBool::new(false),
            asleep: (0..workers).map(|_| AtomicBool::new(false)).collect(),
            job: UnsafeCell::new(None),
        });
        let mut pool = Self {
            shared,
            handles: Vec::with_capacity(workers),
            owner_pid: std::process::id(),
        };
        for index in 0..workers {
            let shared = Arc::clone(&pool.shared);
            let handle = thread::Builder::new()
                .name(format!("{name}-{index}"))
                .spawn(move || worker_loop(&shared, index))?;
            pool.handles.push(handle);
        }
        Ok(pool)
    }

    /// Threads that run each job: the workers and the caller.
    pub fn threads(&self) -> usize {
        self.handles.len() + 1
    }

    /// Runs `job` once on every worker and once on the calling thread, and returns when all have
    /// finished. The job decides what each run does (typically: claim items from a shared counter).
    ///
    /// # Panics
    /// Re-raises a panic of the job (on any thread) after every run has finished.
    pub fn run(&mut self, job: &(dyn Fn() + Sync)) {
        if self.handles.is_empty() || std::process::id() != self.owner_pid {
            job();
            return;
        }
        let shared = &*self.shared;
        // SAFETY: erases the borrow's lifetime while the job is published; `run` does not return
        // (nor unwind) before `pending` is zero, i.e. before every worker has finished with it.
        let erased: *const Job = unsafe { std::mem::transmute(job as *const (dyn Fn() + Sync)) };
        // SAFETY: no worker runs a job now (the previous call waited for `pending == 0`).
        unsafe { *shared.job.get() = Some(erased) };
        shared.pending.store(self.handles.len(), Ordering::Relaxed);
        shared.epoch.fetch_add(1, Ordering::SeqCst);
        self.wake_sleepers();
        let mine = panic::catch_unwind(AssertUnwindSafe(job));
        wait_for_workers(shared);
        // SAFETY: every worker has finished with the job.
        unsafe { *shared.job.get() = None };
        let theirs = shared.panicked.swap(false, Ordering::Relaxed);
        if let Err(payload) = mine {
            panic::resume_unwind(payload);
        }
        if theirs {
            panic!("a batch worker thread panicked");
        }
    }

    /// Unparks every worker that is (about to be) parked. SeqCst on both sides: a worker that flags
    /// itself asleep then re-reads the epoch, the caller bumps the epoch then reads the flags, so at
    /// least one of them sees the other.
    fn wake_sleepers(&self) {
        for (flag, handle) in self.shared.asleep.iter().zip(&self.handles) {
            if flag.load(Ordering::SeqCst) {
                handle.thread().unpark();
            }
        }
    }
}

impl Drop for WorkerPool {
    fn drop(&mut self) {
        if std::process::id() != self.owner_pid {
            // A forked child: its copies of the handles name threads of the parent.
            std::mem::forget(std::mem::take(&mut self.handles));
            return;
        }
        self.shared.stop.store(true, Ordering::SeqCst);
        self.shared.epoch.fetch_add(1, Ordering::SeqCst);
        for handle in &self.handles {
            handle.thread().unpark();
        }
        for handle in self.handles.drain(..) {
            let _ = handle.join();
        }
    }
}

/// A worker: wait for a new epoch (spin, then park), run its job, report, repeat until stopped.
fn worker_loop(shared: &Shared, index: usize) {
    let mut seen = 0u64;
    loop {
        seen = wait_for_epoch(shared, index, seen);
        if shared.stop.load(Ordering::SeqCst) {
            return;
        }
        // SAFETY: the epoch we saw (Acquire) was bumped after the job was written; the caller keeps
        // it alive until we decrement `pending` below.
        let job = unsafe { *shared.job.get() };
        if let Some(job) = job {
            // SAFETY: as above.
            let job = unsafe { &*job };
            if panic::catch_unwind(AssertUnwindSafe(job)).is_err() {
                shared.panicked.store(true, Ordering::Relaxed);
            }
        }
        shared.pending.fetch_sub(1, Ordering::Release);
    }
}

/// Returns the first epoch after `seen`: polls for [`SPIN_BEFORE_PARK`], then parks until unparked.
/// Between short bursts of spinning it yields, so that with more threads than free cores the threads
/// that have work get the cores (pure spinning made 4 threads on 2 cores 2× slower than one thread).
fn wait_for_epoch(shared: &Shared, index: usize, seen: u64) -> u64 {
    let start = Instant::now();
    loop {
        for _ in 0..SPINS_PER_CLOCK_READ {
            let epoch = shared.epoch.load(Ordering::Acquire);
            if epoch != seen {
                return epoch;
            }
            std::hint::spin_loop();
        }
        if start.elapsed() >= SPIN_BEFORE_PARK {
            break;
        }
        thread::yield_now();
    }
    let flag = &shared.asleep[index];
    loop {
        flag.store(true, Ordering::SeqCst);
        let epoch = shared.epoch.load(Ordering::SeqCst);
        if epoch != seen {
            flag.store(false, Ordering::Relaxed);
            return epoch;
        }
        thread::park();
        flag.store(false, Ordering::Relaxed);
        let epoch = shared.epoch.load(Ordering::Acquire);
        if epoch != seen {
            return epoch;
        }
    }
}

/// Waits until every worker has finished the current job: short bursts of spinning, each followed by
/// a yield (a descheduled worker may need the very core the caller waits on).
fn wait_for_workers(shared: &Shared) {
    loop {
        for _ in 0..SPINS_PER_CLOCK_READ {
            if shared.pending.load(Ordering::Acquire) == 0 {
                return;
            }
            std::hint::spin_loop();
        }
        thread::yield_now();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    #[test]
    fn every_thread_runs_each_job_once() {
        for workers in [0, 1, 3] {
            let mut pool = WorkerPool::new(workers, "test").unwrap();
            assert_eq!(pool.threads(), workers + 1);
            for call in 0..2000 {
                let runs = AtomicUsize::new(0);
                pool.run(&|| {
                    runs.fetch_add(1, Ordering::Relaxed);
                });
                assert_eq!(runs.into_inner(), workers + 1, "call {call}");
            }
        }
    }

    #[test]
    fn parked_workers_wake_for_the_next_call() {
        let mut pool = WorkerPool::new(2, "test").unwrap();
        for _ in 0..5 {
            thread::sleep(SPIN_BEFORE_PARK * 4);
            let threads = Mutex::new(Vec::new());
            pool.run(&|| threads.lock().unwrap().push(thread::current().id()));
            let mut ids = threads.into_inner().unwrap();
            ids.sort_by_key(|id| format!("{id:?}"));
            ids.dedup();
            assert_eq!(ids.len(), 3);
        }
    }

    #[test]
    fn a_panic_on_any_thread_reaches_the_caller_and_the_pool_survives() {
        let mut pool = WorkerPool::new(1, "test").unwrap();
        let caller = thread::current().id();
        for panic_on_caller in [true, false] {
            let result = panic::catch_unwind(AssertUnwindSafe(|| {
                pool.run(&|| {
                    if (thread::current().id() == caller) == panic_on_caller {
                        panic!("boom");
                    }
                })
            }));
            assert!(result.is_err());
        }
        let runs = AtomicUsize::new(0);
        pool.run(&|| {
            runs.fetch_add(1, Ordering::Relaxed);
        });
        assert_eq!(runs.into_inner(), 2);
    }
}
