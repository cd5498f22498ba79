//! SIGINT, SIGTERM and SIGHUP stop a run at its next boundary (a policy
//! step, a frame, an episode), and the run's error says what was kept.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use crate::replay::{TraceRunError, TracedRun};
use anyhow::{Context, Result};

/// A run stopped by a signal: the message and the exit status (128 + the
/// signal's number, as a shell reports it).
#[derive(Debug)]
pub struct Interrupted {
    pub signal: &'static str,
    pub code: i32,
    pub what: String,
}

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "interrupted by {}: {}", self.signal, self.what)
    }
}

impl std::error::Error for Interrupted {}

/// SIGXFSZ (a file-size limit, `ulimit -f`) caught, so that a write past
/// the limit fails as an ordinary write error (EFBIG) instead of killing
/// the process and leaving its `.partial` file; for commands that catch no
/// other signal (adapt).
pub fn catch_file_size_limit() -> Result<()> {
    signal_hook::flag::register(
        signal_hook::consts::SIGXFSZ,
        Arc::new(AtomicBool::new(false)),
    )
    .context("cannot catch SIGXFSZ")?;
    Ok(())
}

/// SIGINT, SIGTERM and SIGHUP, caught for a run: the first sets a flag
/// that the run checks at each boundary (a policy step, a frame); a second
/// one ends the process at once with the same status. A signal the process
/// was started with ignored (a background job's SIGINT, `nohup`'s SIGHUP)
/// stays ignored. SIGXFSZ (a file-size limit) is caught too, so that a
/// write past the limit fails as an ordinary write error instead of
/// killing the process.
pub struct Signals {
    caught: Vec<(&'static str, i32, Arc<AtomicBool>)>,
}

impl Signals {
    pub fn catch() -> Result<Signals> {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        let ignored = inherited_ignored_signals();
        let mut signals = Signals { caught: Vec::new() };
        for (signal, name, code) in [
            (SIGINT, "SIGINT", 130),
            (SIGTERM, "SIGTERM", 143),
            (SIGHUP, "SIGHUP", 129),
        ] {
            if ignored & (1 << (signal - 1)) != 0 {
                continue;
            }
            let flag = Arc::new(AtomicBool::new(false));
            // The shutdown first: it fires only once the flag is set.
            signal_hook::flag::register_conditional_shutdown(signal, code, flag.clone())
                .and_then(|_| signal_hook::flag::register(signal, flag.clone()))
                .with_context(|| format!("cannot catch {name}"))?;
            signals.caught.push((name, code, flag));
        }
        catch_file_size_limit()?;
        Ok(signals)
    }

    /// The signal caught, if any: its name and exit status.
    pub fn caught(&self) -> Option<(&'static str, i32)> {
        self.caught
            .iter()
            .find(|(_, _, flag)| flag.load(Ordering::SeqCst))
            .map(|&(name, code, _)| (name, code))
    }

    /// Whether a long library call goes on past this boundary.
    pub fn at_boundary(&self) -> std::ops::ControlFlow<()> {
        match self.caught() {
            Some(_) => std::ops::ControlFlow::Break(()),
            None => std::ops::ControlFlow::Continue(()),
        }
    }

    /// `result`, with a stop that [`at_boundary`](Self::at_boundary) asked
    /// for as the [`Interrupted`] error of the signal.
    pub fn stopped<T>(&self, result: crate::Result<T>) -> Result<T> {
        if let Err(crate::Error::Stopped { what }) = &result {
            self.interrupted(|| what.clone())?;
        }
        Ok(result?)
    }

    /// A traced run's result, a stop by a signal as the [`Interrupted`]
    /// error of the signal.
    #[allow(clippy::result_large_err)]
    pub fn traced(
        &self,
        result: std::result::Result<TracedRun, TraceRunError>,
    ) -> Result<TracedRun> {
        match result {
            Ok(run) => Ok(run),
            Err(e @ TraceRunError::Interrupted { .. }) => {
                self.interrupted(|| e.to_string())?;
                Err(e.into())
            }
            Err(e) => Err(e.into()),
        }
    }

    /// An [`Interrupted`] error saying `what`, if a signal was caught.
    pub fn interrupted(&self, what: impl FnOnce() -> String) -> Result<()> {
        match self.caught() {
            Some((signal, code)) => Err(Interrupted {
                signal,
                code,
                what: what(),
            }
            .into()),
            None => Ok(()),
        }
    }
}

/// The signals this process was started with ignored, as a mask (bit
/// `n - 1` for signal `n`), from Linux's `/proc/self/status`; none where
/// it cannot be read.
fn inherited_ignored_signals() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|line| line.strip_prefix("SigIgn:"))
        .and_then(|mask| u64::from_str_radix(mask.trim(), 16).ok())
        .unwrap_or(0)
}
