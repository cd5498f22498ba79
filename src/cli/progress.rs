//! Progress on stderr: rollout's report (a bar on a terminal, plain lines
//! otherwise) and render's frame bar.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use crate::episodes::PoolProgress;

/// Plain progress lines (stderr not a terminal): one every this often.
const PLAIN_EVERY: Duration = Duration::from_secs(2);
/// How often the progress bar is redrawn.
const BAR_EVERY: Duration = Duration::from_millis(200);
/// After this long without a substep run, the time-left estimate (whose
/// rate would only fall) gives way to how long nothing moved.
const STALLED: Duration = Duration::from_secs(10);

/// A rollout's progress on stderr: a bar when it is a terminal, otherwise
/// a plain line every [`PLAIN_EVERY`].
pub struct RolloutReport {
    bar: Option<indicatif::ProgressBar>,
    total: usize,
    start: Instant,
    last: Instant,
    /// How often to update.
    pub every: Duration,
    /// The substeps seen at the last update, and when they last grew.
    seen: u64,
    moved_at: Instant,
}

/// `, about 5 s left`, or `, no progress for 12 s` once `stalled` (seconds
/// since the substeps last grew) reaches [`STALLED`].
fn time_left(left: f64, stalled: f64) -> String {
    if stalled >= STALLED.as_secs_f64() {
        return format!(", no progress for {stalled:.0} s");
    }
    match left {
        s if s < 120.0 => format!(", about {s:.0} s left"),
        s if s < 7200.0 => format!(", about {:.0} min left", s / 60.0),
        s => format!(", about {:.1} h left", s / 3600.0),
    }
}

impl RolloutReport {
    pub fn new(total: usize) -> RolloutReport {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = indicatif::ProgressBar::new(total as u64);
            let style = indicatif::ProgressStyle::with_template(
                "rollout {bar:30} {pos}/{len} episodes, {msg}",
            )
            .expect("a valid template")
            .progress_chars("=> ");
            bar.set_style(style);
            bar
        });
        let now = Instant::now();
        RolloutReport {
            every: if bar.is_some() {
                BAR_EVERY
            } else {
                PLAIN_EVERY
            },
            bar,
            total,
            start: now,
            last: now,
            seen: 0,
            moved_at: now,
        }
    }

    /// The pool's counts now: `done` succeeded, the others failed or were
    /// stopped.
    pub fn update(&mut self, progress: &PoolProgress) {
        let (done, not_done) = (progress.done, progress.failed + progress.stopped);
        let now = Instant::now();
        let failed = match not_done {
            0 => String::new(),
            n => format!(", {n} failed or stopped"),
        };
        let rates = self.rates(progress);
        match &self.bar {
            Some(bar) => {
                bar.set_position(done as u64);
                bar.set_message(format!("{rates}{failed}"));
            }
            None if now.duration_since(self.last) >= PLAIN_EVERY
                && done + not_done < self.total =>
            {
                self.last = now;
                eprintln!(
                    "rollout: {done}/{} episodes done{failed}, {rates}",
                    self.total
                );
            }
            None => {}
        }
    }

    /// Substeps per second so far, and the time left: the substeps still
    /// to run (the episodes not yet read taken as long as the mean of
    /// those read) at that rate.
    fn rates(&mut self, progress: &PoolProgress) -> String {
        let seconds = self.start.elapsed().as_secs_f64();
        let now_substeps = progress.substeps;
        if now_substeps > self.seen {
            (self.seen, self.moved_at) = (now_substeps, Instant::now());
        }
        let substeps = now_substeps as f64;
        let rate = substeps / seconds.max(1e-9);
        let read = progress.read;
        let planned = progress.planned_substeps as f64;
        let mut said = format!("{rate:.1e} substeps/s");
        if read > 0 && rate > 0.0 {
            let total = planned / read as f64 * self.total as f64;
            let left = ((total - substeps) / rate).max(0.0);
            said += &time_left(left, self.moved_at.elapsed().as_secs_f64());
        }
        said
    }

    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// The progress bar of `render` on a terminal (nothing otherwise: a
/// render is short beside a rollout).
pub struct FrameBar(Option<indicatif::ProgressBar>);

impl FrameBar {
    pub fn new() -> FrameBar {
        FrameBar(std::io::stderr().is_terminal().then(|| {
            let bar = indicatif::ProgressBar::new(0);
            let style = indicatif::ProgressStyle::with_template(
                "render {bar:30} {pos}/{len} frames, {per_sec}, {eta} left",
            )
            .expect("a valid template")
            .progress_chars("=> ");
            bar.set_style(style);
            bar
        }))
    }

    pub fn update(&self, done: usize, total: usize) {
        if let Some(bar) = &self.0 {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
        }
    }

    pub fn finish(&self) {
        if let Some(bar) = &self.0 {
            bar.finish_and_clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stalled_rollout_says_so_instead_of_a_growing_estimate() {
        assert_eq!(time_left(42.0, 0.0), ", about 42 s left");
        assert_eq!(time_left(600.0, 3.0), ", about 10 min left");
        assert_eq!(time_left(9000.0, 9.9), ", about 2.5 h left");
        assert_eq!(time_left(9000.0, 12.0), ", no progress for 12 s");
    }
}
