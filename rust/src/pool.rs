//! The thread pool of the Python bindings: one rayon pool per process, and the one way a
//! binding runs a kernel ([`run_interruptible`]).
//!
//! Fork safety: `fork()` copies a process with only the forking thread, so a pool made
//! before it has no threads in the child and every job handed to it waits for ever (rayon's
//! global pool cannot be replaced). The pool here is tagged with the process id that made
//! it; a child sees a foreign id and makes its own, never touching the parent's (whose locks
//! may have been copied mid-use by a kernel running in another thread). The lookup takes no
//! lock, so a fork at any moment leaves the child able to make its pool.
//!
//! The pool's size is rayon's default (RAYON_NUM_THREADS, else the logical cores); kernels
//! split work by image size only, so results do not depend on it.

use crate::cancel::{self, Token};
use rayon::{ThreadPool, ThreadPoolBuilder};
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::ptr;
use std::sync::atomic::{AtomicPtr, Ordering};
use std::sync::mpsc::{sync_channel, RecvTimeoutError};
use std::time::Duration;

/// How often the calling thread asks whether the call should stop (Ctrl-C): often enough
/// for a prompt KeyboardInterrupt, rarely enough to cost nothing next to a kernel.
pub const POLL_INTERVAL: Duration = Duration::from_millis(20);

/// Stack of a pool thread: kernels that ran on the calling thread (8 MiB on Linux) run
/// there now.
const STACK_BYTES: usize = 8 << 20;

struct ProcessPool {
    pid: u32,
    pool: ThreadPool,
}

/// The pool of the process that made it. Every pointer stored here comes from
/// `Box::into_raw` and is never freed: a replaced pool belongs to a parent process.
static POOL: AtomicPtr<ProcessPool> = AtomicPtr::new(ptr::null_mut());

/// This process's pool, made on first use (in a forked child: made anew).
pub fn pool() -> Result<&'static ThreadPool, String> {
    let pid = std::process::id();
    loop {
        let current = POOL.load(Ordering::Acquire);
        // SAFETY: a non-null pointer in POOL came from Box::into_raw below and is never
        // freed or written through, so it is valid for reads for the rest of the process.
        if let Some(p) = unsafe { current.as_ref() } {
            if p.pid == pid {
                return Ok(&p.pool);
            }
        }
        let pool = ThreadPoolBuilder::new()
            .thread_name(|i| format!("stereors-{i}"))
            .stack_size(STACK_BYTES)
            .build()
            .map_err(|e| format!("could not start the kernel threads: {e}"))?;
        let fresh = Box::into_raw(Box::new(ProcessPool { pid, pool }));
        match POOL.compare_exchange(current, fresh, Ordering::AcqRel, Ordering::Acquire) {
            // The pool replaced (if any) is a parent's, with no threads here: leaked.
            // SAFETY: `fresh` is now stored in POOL and never freed (see above).
            Ok(_) => return Ok(&unsafe { &*fresh }.pool),
            Err(_) => {
                // Another thread of this process stored its pool first: use that one.
                // SAFETY: `fresh` was never shared; this is its only owner.
                drop(unsafe { Box::from_raw(fresh) });
            }
        }
    }
}

/// Why [`run_interruptible`] returned without the job's result.
#[derive(Debug)]
pub enum Stopped<E> {
    /// `poll` reported `E`; the job was cancelled (or had just finished).
    Interrupted(E),
    /// The pool could not be started.
    NoThreads(String),
}

/// Runs `job` on this process's pool with a fresh cancel [`Token`] and, while it runs,
/// calls `poll` on the calling thread every [`POLL_INTERVAL`]. When `poll` returns an error
/// the token is raised, the job stops at its next check, and the error is returned (also
/// if the job finished first: the error reports an event that must not be lost). A panic of
/// the job is resumed on the calling thread.
pub fn run_interruptible<R, E, J, P>(job: J, mut poll: P) -> Result<R, Stopped<E>>
where
    R: Send,
    J: FnOnce() -> R + Send,
    P: FnMut() -> Option<E>,
{
    let pool = pool().map_err(Stopped::NoThreads)?;
    if pool.current_thread_index().is_some() {
        // Already inside a kernel of this pool: no second poller.
        return Ok(job());
    }
    let token = Token::new();
    let mut interrupt = None;
    let outcome = pool.in_place_scope(|s| {
        let (tx, rx) = sync_channel(1);
        let t = &token;
        s.spawn(move |_| {
            let r = catch_unwind(AssertUnwindSafe(|| cancel::with_token(t, job)));
            // The receiver waits until it has this message.
            let _ = tx.send(r);
        });
        loop {
            match rx.recv_timeout(POLL_INTERVAL) {
                Ok(r) => return r,
                Err(RecvTimeoutError::Timeout) => {
                    if interrupt.is_none() {
                        interrupt = poll();
                        if interrupt.is_some() {
                            token.cancel();
                        }
                    }
                }
                // The job always sends (its panics are caught), so this does not happen;
                // waiting on is the scope's job.
                Err(RecvTimeoutError::Disconnected) => return Err(Box::new(cancel::Cancelled)),
            }
        }
    });
    match (outcome, interrupt) {
        (_, Some(e)) => Err(Stopped::Interrupted(e)),
        (Ok(r), None) => Ok(r),
        (Err(payload), None) => resume_unwind(payload),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Instant;

    #[test]
    fn the_pool_is_made_once_per_process() {
        let a = pool().unwrap() as *const ThreadPool;
        let b = pool().unwrap() as *const ThreadPool;
        assert_eq!(a, b);
    }

    #[test]
    fn a_job_runs_on_the_pool_and_returns_its_value() {
        let r: Result<usize, Stopped<()>> =
            run_interruptible(|| rayon::current_thread_index().map_or(0, |_| 7), || None);
        assert_eq!(r.unwrap(), 7);
    }

    #[test]
    fn an_interrupt_stops_a_checking_job_promptly() {
        let start = Instant::now();
        let mut polls = 0;
        let r: Result<(), Stopped<&str>> = run_interruptible(
            || {
                let stop = cancel::token();
                loop {
                    stop.check();
                    std::thread::sleep(Duration::from_millis(1));
                }
            },
            || {
                polls += 1;
                (polls == 3).then_some("interrupted")
            },
        );
        assert!(matches!(r, Err(Stopped::Interrupted("interrupted"))));
        assert!(start.elapsed() < Duration::from_secs(2));
    }

    #[test]
    fn a_panic_of_the_job_reaches_the_caller() {
        let r = catch_unwind(|| run_interruptible::<(), (), _, _>(|| panic!("boom"), || None));
        let payload = r.expect_err("the panic is resumed");
        assert_eq!(payload.downcast_ref::<&str>(), Some(&"boom"));
    }
}
