//! Where a replay's actions come from: [`Actions`], one row a policy step,
//! from rows in memory or from an actions file read as the replay runs
//! ([`ActionsFile`](crate::files::ActionsFile)).

use crate::error::Result;

/// The actions of a replay, handed out a row at a time, one row a policy
/// step (robosuite: the actions its playback steps through). Rows in
/// memory are [`Rows`]; an actions file read as it runs is an
/// [`ActionStream`](crate::files::ActionStream), which holds one row at a
/// time. Any type that hands out rows can be one.
pub trait Actions {
    /// The next row, `None` after the last. An error stops the replay at
    /// the policy step that would have taken the row.
    fn next_action(&mut self) -> Option<Result<&[f64]>>;
}

/// What [`Replay::run`](super::Replay::run) and the functions built on it
/// take: anything that becomes [`Actions`], every `IntoIterator` of rows
/// (`Vec<Vec<f64>>`, `&[[f64; 7]]`, `vec![[0.1; 7]; 20]`, ...) and an
/// [`ActionStream`](crate::files::ActionStream).
pub trait IntoActions {
    /// The actions it becomes.
    type Actions: Actions;
    /// It, as [`Actions`].
    fn into_actions(self) -> Self::Actions;
}

/// Rows of an iterator as [`Actions`]: each row is kept while the policy
/// step that takes it runs.
#[derive(Debug)]
pub struct Rows<I: Iterator> {
    rows: I,
    current: Option<I::Item>,
}

impl<I: Iterator> Actions for Rows<I>
where
    I::Item: AsRef<[f64]>,
{
    fn next_action(&mut self) -> Option<Result<&[f64]>> {
        self.current = self.rows.next();
        self.current.as_ref().map(|row| Ok(row.as_ref()))
    }
}

impl<T: IntoIterator> IntoActions for T
where
    T::Item: AsRef<[f64]>,
{
    type Actions = Rows<T::IntoIter>;
    fn into_actions(self) -> Self::Actions {
        Rows {
            rows: self.into_iter(),
            current: None,
        }
    }
}

/// Actions that end early once `stop` says so (asked of each row there
/// is, before it is handed out):
/// whether they did is [`stopped`](Self::stopped).
pub(crate) struct Stopping<'s, A> {
    actions: A,
    stop: Option<&'s dyn Fn() -> bool>,
    stopped: bool,
}

impl<'s, A: Actions> Stopping<'s, A> {
    pub(crate) fn new(actions: A, stop: Option<&'s dyn Fn() -> bool>) -> Self {
        Stopping {
            actions,
            stop,
            stopped: false,
        }
    }

    /// Whether `stop` ended the actions.
    pub(crate) fn stopped(&self) -> bool {
        self.stopped
    }
}

impl<A: Actions> Actions for Stopping<'_, A> {
    fn next_action(&mut self) -> Option<Result<&[f64]>> {
        let action = self.actions.next_action()?;
        if self.stop.is_some_and(|stop| stop()) {
            self.stopped = true;
            return None;
        }
        Some(action)
    }
}
