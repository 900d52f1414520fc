//! Cooperative cancellation of long analyses.
//!
//! A long call (a sweep of 10⁵ variants, a Campbell diagram of 10⁵ speeds, a simulation of
//! minutes of machine time) checks its [`Cancel`] between chunks of work and stops with
//! [`Error::Interrupted`] when it is set. The Python binding sets it when Ctrl-C arrives while the
//! call runs with the GIL released; nothing is written to shared state before a call returns, so
//! an interrupted call leaves no partial result behind.
//!
//! A check is one relaxed atomic load; the chunks are sized so that a call answers within tens of
//! milliseconds.

use crate::error::{Error, Result};
use std::sync::atomic::{AtomicBool, Ordering};

/// A cancellation flag borrowed for the duration of one call (or none: [`Cancel::NEVER`]).
#[derive(Clone, Copy, Debug)]
pub struct Cancel<'a> {
    flag: Option<&'a AtomicBool>,
}

impl<'a> Cancel<'a> {
    /// A call that cannot be cancelled.
    pub const NEVER: Cancel<'static> = Cancel { flag: None };

    /// A call cancelled when `flag` becomes true.
    pub fn on(flag: &'a AtomicBool) -> Self {
        Cancel { flag: Some(flag) }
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
