//! Cooperative cancellation of a running kernel (Ctrl-C while it runs without the GIL).
//!
//! A call started by [`crate::pool::run_interruptible`] carries a [`Token`]; long kernels take
//! it once on their entry thread with [`token`] and call [`Token::check`] between rows or
//! iterations, on whatever thread runs them (the token is a value, so it travels into
//! parallel closures). A raised token makes `check` unwind with a [`Cancelled`] payload
//! (without the panic hook, so nothing is printed), which `run_interruptible` catches: the
//! kernels need no error plumbing for it, as salsa's `Cancelled::throw` works. Outside such
//! a call (plain Rust use, `cargo test`) the token is never raised and `check` costs a load.

use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// The payload a cancelled kernel unwinds with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cancelled;

/// The cancel flag of one call (or none: never cancelled).
#[derive(Debug, Clone, Default)]
pub struct Token(Option<Arc<AtomicBool>>);

impl Token {
    /// A token that [`Token::cancel`] raises.
    pub fn new() -> Self {
        Token(Some(Arc::new(AtomicBool::new(false))))
    }

    /// Asks the kernels holding this token to stop at their next check.
    pub fn cancel(&self) {
        if let Some(flag) = &self.0 {
            flag.store(true, Ordering::Relaxed);
        }
    }

    pub fn is_cancelled(&self) -> bool {
        self.0.as_ref().is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// Unwinds with [`Cancelled`] if the call was cancelled.
    #[inline]
    pub fn check(&self) {
        if self.is_cancelled() {
            throw();
        }
    }
}

/// Unwinds with [`Cancelled`] (no panic message: `resume_unwind` skips the hook).
pub fn throw() -> ! {
    std::panic::resume_unwind(Box::new(Cancelled))
}

thread_local! {
    static CURRENT: RefCell<Token> = RefCell::new(Token::default());
}

/// The token of the call running on this thread (a never-raised one outside any call).
/// Take it on the kernel's entry thread, before handing work to other threads.
pub fn token() -> Token {
    CURRENT.with(|c| c.borrow().clone())
}

/// Runs `f` with `t` as this thread's token, restoring the previous one afterwards (a pool
/// thread waiting inside one call may run a piece of another).
pub fn with_token<R>(t: &Token, f: impl FnOnce() -> R) -> R {
    struct Restore(Option<Token>);
    impl Drop for Restore {
        fn drop(&mut self) {
            if let Some(t) = self.0.take() {
                CURRENT.with(|c| *c.borrow_mut() = t);
            }
        }
    }
    let previous = CURRENT.with(|c| std::mem::replace(&mut *c.borrow_mut(), t.clone()));
    let _restore = Restore(Some(previous));
    f()
}

/// True if a caught panic payload is a cancellation.
pub fn is_cancelled_payload(payload: &(dyn std::any::Any + Send)) -> bool {
    payload.is::<Cancelled>()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outside_a_call_the_token_is_never_raised() {
        let t = token();
        t.cancel();
        t.check();
        assert!(!t.is_cancelled());
    }

    #[test]
    fn a_raised_token_unwinds_with_cancelled_and_the_old_token_comes_back() {
        let t = Token::new();
        let r = std::panic::catch_unwind(|| {
            with_token(&t, || {
                let mine = token();
                t.cancel();
                mine.check();
            })
        });
        let payload = r.expect_err("the check unwinds");
        assert!(is_cancelled_payload(&*payload));
        assert!(!token().is_cancelled());
    }
}
