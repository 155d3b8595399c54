//! The output schedule: which rows the observer gets ([`Output`]), the
//! requested times still to come ([`Schedule`]), and their emission from
//! the step ends or the dense output ([`emit_scheduled`]).

use super::dense::Dense;
use super::error::{IntegrateError, first_non_finite};

#[derive(Clone, Debug, PartialEq)]
pub enum Output {
    /// Every accepted step: the first row at `t0`, the last at `t_end` (or
    /// at the terminal event's time).
    Steps,
    /// Only the requested times (non-decreasing, within `[t0, t_end]`),
    /// from the dense output (a time equal to a step end gets the step's
    /// state exactly). If a terminal event stops the integration, only the
    /// requested times strictly before the event are emitted, and no row is
    /// emitted at the event time itself (it is in [`Outcome`](super::Outcome)).
    At(Vec<f64>),
    /// The fixed grid `t0, t0 + dt, t0 + 2 dt, ...` (points strictly below
    /// `t_end - 1e-9 dt`) plus `t_end`, from the dense output. With a
    /// terminal event, like [`Output::At`]: only grid times strictly before
    /// the event, and no row at the event.
    Grid(f64),
}

/// Requested output times not yet emitted.
pub(crate) enum Schedule<'a> {
    /// [`Output::Steps`]: nothing scheduled (every step end is a row).
    Steps,
    /// [`Output::At`]: `times[next..]` are still to come.
    At {
        /// The requested times.
        times: &'a [f64],
        /// Index of the next one.
        next: usize,
    },
    /// [`Output::Grid`]: `t0 + k dt` (or `t_end`) is the next, unless `done`.
    Grid {
        /// Start of the grid.
        t0: f64,
        /// Spacing.
        dt: f64,
        /// End time, the grid's last point.
        t_end: f64,
        /// Index of the next grid point.
        k: usize,
        /// `t_end` has been emitted.
        done: bool,
    },
}

impl<'a> Schedule<'a> {
    /// The schedule of `output` over `[t0, t_end]`.
    pub(crate) fn new(output: &'a Output, t0: f64, t_end: f64) -> Self {
        match output {
            Output::Steps => Schedule::Steps,
            Output::At(times) => Schedule::At { times, next: 0 },
            Output::Grid(dt) => Schedule::Grid {
                t0,
                dt: *dt,
                t_end,
                k: 0,
                done: false,
            },
        }
    }

    /// The next scheduled time, if any.
    pub(crate) fn peek(&self) -> Option<f64> {
        match *self {
            Schedule::Steps => None,
            Schedule::At { times, next } => times.get(next).copied(),
            Schedule::Grid {
                t0,
                dt,
                t_end,
                k,
                done,
            } => {
                if done {
                    None
                } else {
                    let g = t0 + k as f64 * dt;
                    Some(if g >= t_end - 1e-9 * dt { t_end } else { g })
                }
            }
        }
    }

    /// Marks the time [`Self::peek`] gave as emitted.
    pub(crate) fn advance(&mut self) {
        match self {
            Schedule::Steps => {}
            Schedule::At { next, .. } => *next += 1,
            Schedule::Grid {
                t0,
                dt,
                t_end,
                k,
                done,
            } => {
                if *t0 + *k as f64 * *dt >= *t_end - 1e-9 * *dt {
                    *done = true;
                } else {
                    *k += 1;
                }
            }
        }
    }
}

/// Emit scheduled times up to `upto` (inclusive or not); a time equal to
/// `t_new` gets `x_new`, others the dense output. Inlined where the
/// loop called it before it moved into [`Rows`].
#[inline(always)]
pub(crate) fn emit_scheduled<const N: usize>(
    schedule: &mut Schedule<'_>,
    upto: f64,
    inclusive: bool,
    t_new: f64,
    x_new: &[f64; N],
    dense: Option<&Dense<N>>,
    observer: &mut dyn FnMut(f64, &[f64; N]),
) -> Result<(), IntegrateError> {
    while let Some(tau) = schedule.peek() {
        if tau > upto || (!inclusive && tau >= upto) {
            break;
        }
        let x = if tau == t_new {
            *x_new
        } else {
            match dense {
                Some(d) => d.eval(tau),
                // unreachable by construction: without dense output only the
                // step end itself can be emitted
                None => break,
            }
        };
        if let Some(i) = first_non_finite(&x) {
            return Err(IntegrateError::NonFinite {
                t: tau,
                x: x.to_vec(),
                what: format!("interpolated state component {i} is {}", x[i]),
            });
        }
        observer(tau, &x);
        schedule.advance();
    }
    Ok(())
}

/// The rows a run hands to the observer: every step end under
/// [`Output::Steps`], the scheduled times otherwise.
pub(crate) struct Rows<'a, 'o, const N: usize> {
    /// The scheduled times still to come.
    schedule: Schedule<'a>,
    /// [`Output::Steps`].
    steps: bool,
    /// Receives the rows.
    observer: &'o mut dyn FnMut(f64, &[f64; N]),
}

impl<'a, 'o, const N: usize> Rows<'a, 'o, N> {
    /// The rows of `output` over `[t0, t_end]` for `observer`.
    pub(crate) fn new(
        output: &'a Output,
        t0: f64,
        t_end: f64,
        observer: &'o mut dyn FnMut(f64, &[f64; N]),
    ) -> Self {
        Self {
            schedule: Schedule::new(output, t0, t_end),
            steps: matches!(output, Output::Steps),
            observer,
        }
    }

    /// The rows at `t0`: `(t0, x0)` under [`Output::Steps`], and the
    /// scheduled times equal to `t0`.
    pub(crate) fn start(&mut self, t0: f64, x0: &[f64; N]) -> Result<(), IntegrateError> {
        if self.steps {
            (self.observer)(t0, x0);
        }
        emit_scheduled(&mut self.schedule, t0, true, t0, x0, None, self.observer)
    }

    /// Whether a scheduled time lies strictly before the end `t_new` of
    /// the current step (so the step needs its dense output).
    #[inline(always)]
    pub(crate) fn inside(&self, t_new: f64) -> bool {
        !self.steps && self.schedule.peek().is_some_and(|tau| tau < t_new)
    }

    /// The rows of an accepted step ending at `(t_new, x_new)`. Inlined
    /// into the step loop, where the observer call was before the loop's
    /// parts had names (out of line it cost 0.1-0.3% more instructions).
    #[inline(always)]
    pub(crate) fn step(
        &mut self,
        t_new: f64,
        x_new: &[f64; N],
        dense: Option<&Dense<N>>,
    ) -> Result<(), IntegrateError> {
        if self.steps {
            (self.observer)(t_new, x_new);
        }
        emit_scheduled(
            &mut self.schedule,
            t_new,
            true,
            t_new,
            x_new,
            dense,
            self.observer,
        )
    }

    /// The rows of a step ending at `(t_new, x_new)` that a terminal event
    /// at `(te, xe)` cuts short: the scheduled times strictly before `te`,
    /// and under [`Output::Steps`] a last row at the event.
    pub(crate) fn until_event(
        &mut self,
        te: f64,
        xe: &[f64; N],
        t_new: f64,
        x_new: &[f64; N],
        dense: Option<&Dense<N>>,
    ) -> Result<(), IntegrateError> {
        emit_scheduled(
            &mut self.schedule,
            te,
            false,
            t_new,
            x_new,
            dense,
            self.observer,
        )?;
        if self.steps {
            (self.observer)(te, xe);
        }
        Ok(())
    }
}
