//! What a successful integration returns: why it stopped ([`Stop`]), where
//! ([`Outcome`]), and the work it took ([`Stats`]).

use crate::events::EventHit;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps (all of them, including those before the first
    /// accepted step).
    pub rejected: usize,
    /// Calls of [`super::OdeSystem::rhs`].
    pub evaluations: usize,
}

/// Why the integration stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stop<const N: usize> {
    /// `t_end` was reached.
    Finished,
    /// A terminal event occurred.
    Event {
        /// Index of the event in the slice given to [`super::integrate`].
        index: usize,
        /// Located event time.
        t: f64,
        /// State at the event time.
        x: [f64; N],
    },
}

/// Result of a successful integration.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome<const N: usize> {
    /// Why it stopped.
    pub stop: Stop<N>,
    /// Final time: `t_end`, or the terminal event's time.
    pub t: f64,
    /// State at `t`.
    pub x: [f64; N],
    /// Work counters.
    pub stats: Stats,
    /// Every located event crossing, in time order, including the terminal
    /// one (last) if any.
    pub events: Vec<EventHit<N>>,
}
