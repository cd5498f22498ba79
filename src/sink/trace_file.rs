//! The CSV trace ([`crate::trace`]) as an [`Output`].

use std::path::{Path, PathBuf};

use super::{EpisodeStartRecord, Output, PartialOutput, Sink};
use crate::error::{Error, Result};
use crate::files::{partial_path, Existing};
use crate::replay::SubstepRecord;
use crate::trace::TraceWriter;

/// A trace file to be written by a run: its [`TraceWriter`] is made when
/// the episode starts (the target columns are known then), every substep
/// is a row, and the file is put in place when the run ends well.
///
/// One `TraceFile` holds one episode: a second
/// [`episode_start`](Sink::episode_start) is an error.
#[derive(Debug)]
pub struct TraceFile {
    path: PathBuf,
    existing: Existing,
    writer: Option<TraceWriter>,
}

impl TraceFile {
    /// The trace to be written at `path` (as `path.partial` until
    /// finished), replacing what [`Existing`] allows there. Nothing is
    /// created yet.
    pub fn new(path: impl Into<PathBuf>, existing: Existing) -> TraceFile {
        TraceFile {
            path: path.into(),
            existing,
            writer: None,
        }
    }

    /// Rows written so far (not counting the header).
    pub fn rows(&self) -> usize {
        self.writer.as_ref().map_or(0, TraceWriter::rows)
    }
}

impl Sink for TraceFile {
    fn episode_start(&mut self, start: &EpisodeStartRecord<'_>) -> Result<()> {
        if self.writer.is_some() {
            return Err(Error::InvalidLoop {
                reason: format!(
                    "the trace {} holds one episode and has one already",
                    self.path.display()
                ),
            });
        }
        let writer = TraceWriter::create(&self.path, start.sim, start.cmd_columns, self.existing)?;
        self.writer = Some(writer);
        Ok(())
    }

    fn substep(&mut self, record: &SubstepRecord<'_>) -> Result<()> {
        match &mut self.writer {
            Some(writer) => writer.record(record),
            None => Err(Error::InvalidLoop {
                reason: format!(
                    "the trace {} was given a substep before its episode started",
                    self.path.display()
                ),
            }),
        }
    }
}

impl Output for TraceFile {
    fn path(&self) -> &Path {
        &self.path
    }

    fn finish(self) -> std::result::Result<PathBuf, (Error, PartialOutput)> {
        match self.writer {
            Some(writer) => writer.finish_or_keep(),
            None => {
                let error = Error::InvalidLoop {
                    reason: format!(
                        "the trace {} was finished before its episode started",
                        self.path.display()
                    ),
                };
                Err((error, nothing_kept(&self.path)))
            }
        }
    }

    fn abandon(self) -> PartialOutput {
        match self.writer {
            Some(writer) => writer.abandon(),
            None => nothing_kept(&self.path),
        }
    }
}

/// What a trace that was never started keeps: nothing.
fn nothing_kept(path: &Path) -> PartialOutput {
    PartialOutput {
        path: partial_path(path),
        rows: 0,
        exists: false,
    }
}
