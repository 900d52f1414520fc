//! Cooperative cancellation of long analyses.
//!
//! A long call (a sweep of 10⁵ variants, a Campbell diagram of 10⁵ speeds, a simulation of
//! minutes of machine time) checks its [`Cancel`] between chunks of work and stops with
//! [`Error::Interrupted`] when it is set. The Python binding sets it when Ctrl-C arrives while the
//! call runs with the GIL released; nothing is written to shared state before a call returns, so
//! an interrupted call leaves no partial result behind.
//!
//! A check is one relaxed atomic load; the chunks are sized so that a call answers within tens of
//! milliseconds. The same handle can carry a progress counter: the analyses add the units of work
//! they finish (variants of a sweep, speeds of a Campbell diagram), which the binding reads to draw
//! a progress bar while the call runs.

use crate::error::{Error, Result};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// A cancellation flag and an optional progress counter borrowed for the duration of one call (or
/// neither: [`Cancel::NEVER`]).
#[derive(Clone, Copy, Debug)]
pub struct Cancel<'a> {
    flag: Option<&'a AtomicBool>,
    done: Option<&'a AtomicU64>,
}

impl<'a> Cancel<'a> {
    /// A call that cannot be cancelled and reports no progress.
    pub const NEVER: Cancel<'static> = Cancel { flag: None, done: None };

    /// A call cancelled when `flag` becomes true.
    pub fn on(flag: &'a AtomicBool) -> Self {
        Cancel { flag: Some(flag), done: None }
    }

    /// A call cancelled when `flag` becomes true that counts its finished units of work in `done`.
    pub fn with_progress(flag: &'a AtomicBool, done: &'a AtomicU64) -> Self {
        Cancel { flag: Some(flag), done: Some(done) }
    }

    /// Records `n` more finished units of work (a relaxed atomic add; nothing without a counter).
    #[inline]
    pub fn advance(&self, n: u64) {
        if let Some(d) = self.done {
            d.fetch_add(n, Ordering::Relaxed);
        }
    }

    /// Whether cancellation was asked for.
    #[inline]
    pub fn is_set(&self) -> bool {
        self.flag.is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// `Err(Error::Interrupted)` once cancellation was asked for.
    #[inline]
    pub fn check(&self) -> Result<()> {
        if self.is_set() {
            Err(Error::Interrupted)
        } else {
            Ok(())
        }
    }
}
