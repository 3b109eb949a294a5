//! A pass over the rows of an image in which row i depends on row i-1 only through the
//! columns it has finished (the semi-global paths from the previous row). Row i runs on
//! thread i % T; it publishes how far it has got, and waits only until the previous row
//! has got far enough for the columns it is about to compute. Which thread computes a
//! row never changes what is computed, so results do not depend on the thread count.
//!
//! The participants must run at the same time (a row waits for another), which a
//! work-stealing pool cannot promise while it is busy with other calls (a waiting job
//! could sit in front of the job it waits for). A pass therefore runs on scoped OS
//! threads, as many as rayon's pool has (RAYON_NUM_THREADS stays the one setting), the
//! calling thread being one of them.

use crate::cancel;
use std::marker::PhantomData;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex, MutexGuard};

/// The payload of a row that stopped because another row of its pass failed.
struct PassAbandoned;

/// One row's published progress, alone on its cache line (rows of different threads
/// would otherwise invalidate each other's line at every publish).
#[repr(align(128))]
struct Mark(AtomicUsize);

/// How long a wait spins before the waiting thread sleeps: the previous row is normally
/// a block ahead (a few microseconds of work), so most waits end within it; a longer wait
/// means that thread is off its core (another process has it), and spinning would only
/// take the core it needs.
const SPIN: std::time::Duration = std::time::Duration::from_micros(20);

/// The progress marks of one pass. A mark only grows; its meaning is the caller's
/// (e.g. 1 = cost row ready, 1 + n = n columns done).
pub struct Progress {
    marks: Vec<Mark>,
    failed: AtomicBool,
    /// Threads asleep (or about to sleep) in [`Progress::wait`].
    sleepers: AtomicUsize,
    lock: Mutex<()>,
    wake: Condvar,
}

impl Progress {
    fn new(rows: usize) -> Self {
        Progress {
            marks: (0..rows).map(|_| Mark(AtomicUsize::new(0))).collect(),
            failed: AtomicBool::new(false),
            sleepers: AtomicUsize::new(0),
            lock: Mutex::new(()),
            wake: Condvar::new(),
        }
    }

    fn guard(&self) -> MutexGuard<'_, ()> {
        // the lock guards no data, so a poisoned one is as good as any
        self.lock.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Row `i` has reached `value`: everything it wrote before is visible to a thread
    /// that sees the mark.
    pub fn publish(&self, i: usize, value: usize) {
        // SeqCst store, then SeqCst load of `sleepers` (and the reverse in `wait`): either
        // the sleeper sees the mark before it sleeps or this thread sees the sleeper.
        self.marks[i].0.store(value, Ordering::SeqCst);
        if self.sleepers.load(Ordering::SeqCst) > 0 {
            drop(self.guard());
            self.wake.notify_all();
        }
    }

    /// Waits until row `i` has reached `value`: spins briefly, then sleeps until a
    /// publish wakes it (never spins for long: the thread it waits for may need the core).
    pub fn wait(&self, i: usize, value: usize) {
        let mark = &self.marks[i].0;
        let mut since: Option<std::time::Instant> = None;
        for k in 0u32.. {
            if mark.load(Ordering::Acquire) >= value {
                return;
            }
            if self.failed.load(Ordering::Relaxed) {
                // Another thread of the pass panicked or was cancelled: its payload (or
                // the cancellation) is what the pass reports, so this one says nothing.
                resume_unwind(Box::new(PassAbandoned));
            }
            std::hint::spin_loop();
            // (the clock is read once per 16 spins, and not at all for the short waits)
            if k % 16 == 15 {
                let t0 = *since.get_or_insert_with(std::time::Instant::now);
                if t0.elapsed() >= SPIN {
                    break;
                }
            }
        }
        self.sleepers.fetch_add(1, Ordering::SeqCst);
        let mut g = self.guard();
        // the publisher takes the lock before it notifies, so no wake falls between the
        // check and the sleep
        let failed = loop {
            if self.failed.load(Ordering::SeqCst) {
                break true;
            }
            if mark.load(Ordering::SeqCst) >= value {
                break false;
            }
            g = self.wake.wait(g).unwrap_or_else(|e| e.into_inner());
        };
        drop(g);
        self.sleepers.fetch_sub(1, Ordering::SeqCst);
        if failed {
            resume_unwind(Box::new(PassAbandoned));
        }
    }

    /// A pass thread panicked or was cancelled: rows waiting for it stop instead of waiting for ever.
    fn fail(&self) {
        self.failed.store(true, Ordering::SeqCst);
        drop(self.guard());
        self.wake.notify_all();
    }
}

/// Threads of a pass over `rows` rows: rayon's pool size, at most one per row.
pub fn threads(rows: usize) -> usize {
    rayon::current_num_threads().clamp(1, rows.max(1))
}

/// Runs `row(state, i, sync)` for i in 0..rows, row i on thread i % T with T from
/// [`threads`]; each thread makes its `state` with `init` and keeps it for its rows.
pub fn run<S, I, F>(rows: usize, init: I, row: F)
where
    I: Fn() -> S + Sync,
    F: Fn(&mut S, usize, &Progress) + Sync,
{
    let t = threads(rows);
    let sync = Progress::new(rows);
    let stop = cancel::token();
    let worker = |k: usize| {
        let result = catch_unwind(AssertUnwindSafe(|| {
            let mut state = init();
            for i in (k..rows).step_by(t) {
                if stop.is_cancelled() {
                    // Rows waiting for this thread's rows stop too (see Progress::wait).
                    sync.fail();
                    break;
                }
                row(&mut state, i, &sync);
            }
        }));
        if let Err(e) = result {
            sync.fail();
            resume_unwind(e);
        }
    };
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        if t == 1 {
            return worker(0);
        }
        std::thread::scope(|s| {
            let helpers: Vec<_> = (1..t).map(|k| s.spawn(move || worker(k))).collect();
            let mine = catch_unwind(AssertUnwindSafe(|| worker(0)));
            // The first real panic, not a row that gave up because of it.
            let mut first = mine.err().filter(|e| !e.is::<PassAbandoned>());
            for h in helpers {
                if let Err(e) = h.join() {
                    first = first.or(Some(e).filter(|e| !e.is::<PassAbandoned>()));
                }
            }
            if let Some(e) = first {
                resume_unwind(e);
            }
        })
    }));
    // A cancelled pass stopped part-way: its rows are not to be used.
    stop.check();
    if let Err(e) = outcome {
        resume_unwind(e);
    }
}

/// A buffer of rows that several threads of a pass read and write, each part at a time
/// when no other thread writes it (the marks of [`Progress`] order those times).
pub struct SharedRows<'a> {
    ptr: *mut i16,
    row_len: usize,
    /// Values from one row's start to the next's (at least `row_len`).
    stride: usize,
    rows: usize,
    _buf: PhantomData<&'a mut [i16]>,
}

// SAFETY: the pointer comes from an exclusive borrow held for 'a; access to its elements
// is only through the unsafe accessors, whose callers guarantee that no element is
// written by one thread while another thread reads or writes it.
unsafe impl Sync for SharedRows<'_> {}
// SAFETY: as for Sync; the borrow it stands for may move to another thread.
unsafe impl Send for SharedRows<'_> {}

impl<'a> SharedRows<'a> {
    pub fn new(buf: &'a mut [i16], row_len: usize) -> Self {
        Self::with_stride(buf, row_len, row_len)
    }

    /// Rows of `row_len` values, `stride >= row_len` values apart.
    pub fn with_stride(buf: &'a mut [i16], row_len: usize, stride: usize) -> Self {
        let stride = stride.max(row_len).max(1);
        let rows = if buf.len() >= row_len {
            (buf.len() - row_len) / stride + 1
        } else {
            0
        };
        SharedRows {
            ptr: buf.as_mut_ptr(),
            row_len,
            stride,
            rows,
            _buf: PhantomData,
        }
    }

    fn check(&self, row: usize, range: &std::ops::Range<usize>) {
        assert!(
            row < self.rows && range.start <= range.end && range.end <= self.row_len,
            "shared row access out of bounds"
        );
    }

    /// Elements `range` of row `row`.
    ///
    /// # Safety
    /// No thread writes these elements while the returned slice is alive.
    pub unsafe fn get(&self, row: usize, range: std::ops::Range<usize>) -> &[i16] {
        self.check(row, &range);
        // SAFETY: in bounds (checked); no concurrent writer (the caller's promise).
        unsafe { std::slice::from_raw_parts(self.ptr.add(row * self.stride + range.start), range.len()) }
    }

    /// Elements `range` of row `row`, to write.
    ///
    /// # Safety
    /// No other thread reads or writes these elements while the returned slice is alive.
    #[allow(clippy::mut_from_ref)]
    pub unsafe fn get_mut(&self, row: usize, range: std::ops::Range<usize>) -> &mut [i16] {
        self.check(row, &range);
        // SAFETY: in bounds (checked); exclusive for its lifetime (the caller's promise).
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(row * self.stride + range.start), range.len()) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_row_runs_once_after_its_predecessor() {
        let rows = 50;
        let order: Vec<AtomicUsize> = (0..rows).map(|_| AtomicUsize::new(0)).collect();
        let clock = AtomicUsize::new(0);
        run(
            rows,
            || (),
            |_, i, sync| {
                if i > 0 {
                    sync.wait(i - 1, 1);
                }
                order[i].store(clock.fetch_add(1, Ordering::SeqCst) + 1, Ordering::SeqCst);
                sync.publish(i, 1);
            },
        );
        let t: Vec<usize> = order.iter().map(|a| a.load(Ordering::SeqCst)).collect();
        assert!(t.windows(2).all(|w| w[0] < w[1]), "{t:?}");
    }

    #[test]
    fn a_long_wait_sleeps_and_is_woken_by_the_publish() {
        // Row 1 waits far longer than the spin for row 0, which publishes late: the waiter
        // must sleep (not spin: its CPU time stays small) and wake on the publish.
        let sync = Progress::new(2);
        let woke = std::thread::scope(|s| {
            let waiter = s.spawn(|| {
                let cpu0 = thread_cpu_time();
                sync.wait(0, 3);
                thread_cpu_time().map(|t| t - cpu0.unwrap_or(t))
            });
            std::thread::sleep(std::time::Duration::from_millis(200));
            sync.publish(0, 2);
            sync.publish(0, 3);
            waiter.join().expect("waiter")
        });
        if let Some(cpu) = woke {
            assert!(cpu < std::time::Duration::from_millis(100), "waiter spun for {cpu:?}");
        }
    }

    /// CPU time of the calling thread (Linux), to tell sleeping from spinning.
    fn thread_cpu_time() -> Option<std::time::Duration> {
        let stat = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
        let fields: Vec<&str> = stat.rsplit(')').next()?.split_whitespace().collect();
        let ticks: u64 = fields.get(11)?.parse::<u64>().ok()? + fields.get(12)?.parse::<u64>().ok()?;
        Some(std::time::Duration::from_millis(ticks * 10))
    }

    #[test]
    fn a_panicking_row_does_not_hang_the_others() {
        let r = std::panic::catch_unwind(|| {
            run(
                8,
                || (),
                |_, i, sync| {
                    if i == 3 {
                        panic!("row 3");
                    }
                    if i > 0 {
                        sync.wait(i - 1, 1);
                    }
                    sync.publish(i, 1);
                },
            )
        });
        assert!(r.is_err());
    }
}
