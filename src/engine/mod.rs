//! What the runners share (replay, the episode pool and [`Batch`]): the
//! worker pool ([`pool`]), the start states and the reset by snapshot
//! ([`start`]), and the panic policy.
//!
//! A panic in a controller, a sink or a hook of yours fails the run it
//! happened in, as an [`Error::Panicked`], and nothing else: the other
//! environments of a batch step on, the other episodes of a pool run, and
//! a replay's output keeps its rows so far (its `.partial`), as for any
//! other failure. The sim it happened on may be left in the middle of a
//! step: it needs a reset (the episode pool resets before every episode;
//! a batch marks the environment failed).
//!
//! [`Batch`]: crate::batch::Batch
#![forbid(unsafe_code)]

use std::any::Any;
use std::panic::{self, AssertUnwindSafe};

use crate::error::{Error, Result};

pub(crate) mod pool;
pub(crate) mod start;

/// Runs `f`, a panic in it becoming [`Error::Panicked`] naming `what`.
pub(crate) fn catch_panic<T>(what: &str, f: impl FnOnce() -> Result<T>) -> Result<T> {
    panic::catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|payload| {
        Err(Error::Panicked {
            what: what.to_owned(),
            message: panic_message(payload.as_ref()),
        })
    })
}

/// The text of a panic's payload (a `&str` or `String` message).
pub(crate) fn panic_message(payload: &(dyn Any + Send)) -> String {
    match (
        payload.downcast_ref::<&str>(),
        payload.downcast_ref::<String>(),
    ) {
        (Some(s), _) => (*s).to_owned(),
        (_, Some(s)) => s.clone(),
        _ => "(no message)".to_owned(),
    }
}
