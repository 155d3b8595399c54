//! The one simulation driver: segments with modes and restarts, events
//! identified by value, rows to a sink.
//!
//! A [`Problem`] says what is integrated in each *mode* (a discrete state
//! fixed during a segment: inside or outside the top's torque band, rolling
//! or sliding), which events are watched in that mode (each identified by a
//! value of the problem's own `Event` type, terminal or not, with a
//! direction), and what a terminal event does: stop the run or switch to
//! another mode, where integration restarts from the located state. The
//! driver ([`drive`]) runs segment after segment with the integrators of
//! [`crate::ode`], hands every output row and every located event to a
//! sink while the segment's mode is in force, and returns how the run ended.
//!
//! [`simulate_system`] is the driver applied to any [`System`]: parameters,
//! inputs as a function of time and state, user events by index, rows of
//! the state followed by the system's outputs. The top's
//! [`crate::simulate`] is another client, with its torque band as modes.
//!
//! Cancellation: every [`drive`] inside [`with_cancel`] checks a shared flag
//! before each evaluation of the right-hand side and ends with
//! [`IntegrateError::Interrupted`] once it is set, the rows before it
//! already handed to the sink (what an interactive caller needs for Ctrl-C:
//! the Python package sets the flag from its signal check).

use crate::events::{ClosureEvent, Direction, EventFn};
use crate::ode::{Config, IntegrateError, Method, Output, Stats, Stop, Tolerances, integrate};
use crate::system::System;
use std::cell::RefCell;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

thread_local! {
    /// The cancellation flag of the runs on this thread ([`with_cancel`]).
    static CANCEL: RefCell<Option<Arc<AtomicBool>>> = const { RefCell::new(None) };
}

/// Runs `f` with `flag` as the cancellation flag of every [`drive`] (and so
/// every simulation built on it: [`simulate_system`], the top's
/// [`crate::simulate`], the Coulomb top) that `f` starts on this thread:
/// once `flag` is set, a run stops at its next evaluation of the right-hand
/// side with [`IntegrateError::Interrupted`]. The previous flag (if any) is
/// restored afterwards, also when `f` panics.
pub fn with_cancel<R>(flag: &Arc<AtomicBool>, f: impl FnOnce() -> R) -> R {
    struct Restore(Option<Arc<AtomicBool>>);
    impl Drop for Restore {
        fn drop(&mut self) {
            let prev = self.0.take();
            CANCEL.with(|c| *c.borrow_mut() = prev);
        }
    }
    let _restore = Restore(CANCEL.with(|c| c.replace(Some(flag.clone()))));
    f()
}

/// What follows a terminal event.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Transition<M> {
    /// The run ends.
    Stop,
    /// Integration restarts from the event in this mode.
    Switch(M),
}

/// An event watched during a segment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EventDef<E> {
    /// Which event.
    pub id: E,
    /// Which crossings of zero count.
    pub direction: Direction,
    /// Whether it ends the segment.
    pub terminal: bool,
}

/// A simulation problem; see the module documentation.
pub trait Problem<const N: usize> {
    /// The discrete state fixed during a segment.
    type Mode: Copy + PartialEq + std::fmt::Debug;
    /// Event identifiers.
    type Event: Copy + PartialEq + std::fmt::Debug;
    /// The mode at the start of the run.
    fn initial_mode(&self, t: f64, x: &[f64; N]) -> Self::Mode;
    /// Called before each segment (to reset caches that depend on the mode).
    fn begin_segment(&self, _mode: Self::Mode) {}
    /// ẋ in `mode`; Err(cause) where the model cannot be evaluated.
    fn rhs(&self, mode: Self::Mode, t: f64, x: &[f64; N]) -> Result<[f64; N], String>;
    /// The events watched in `mode`, in priority order (of two crossings
    /// located at the same time, the first listed wins).
    fn events(&self, mode: Self::Mode) -> Vec<EventDef<Self::Event>>;
    /// The value of event `id` at (t, x) in `mode`.
    fn event_value(&self, mode: Self::Mode, id: Self::Event, t: f64, x: &[f64; N]) -> f64;
    /// Maps the state at a switch from mode `from` to mode `to` (called
    /// after [`Problem::transition`] chose `to`, before the next segment):
    /// where the modes read the state differently, e.g. a contact that
    /// turns from rolling to sliding fills speeds the rolling mode derived.
    /// The default leaves the state as it is.
    fn remap(&self, _from: Self::Mode, _to: Self::Mode, _t: f64, _x: &mut [f64; N]) {}
    /// What a terminal event `id` at (t, x) does.
    fn transition(
        &self,
        mode: Self::Mode,
        id: Self::Event,
        t: f64,
        x: &[f64; N],
    ) -> Transition<Self::Mode>;
}

/// Integrator settings of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct DriveConfig {
    /// Integrator.
    pub method: Method,
    /// Relative tolerance (adaptive methods).
    pub rtol: f64,
    /// Absolute tolerance (adaptive methods).
    pub atol: f64,
    /// Largest number of steps per segment.
    pub max_steps: usize,
    /// Which rows the sink gets.
    pub output: Output,
}

impl Default for DriveConfig {
    fn default() -> Self {
        DriveConfig {
            method: Method::Dop853,
            rtol: 1e-10,
            atol: 1e-10,
            max_steps: 2_000_000,
            output: Output::Steps,
        }
    }
}

/// What the driver hands to the sink, in time order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Emit<'a, E, const N: usize> {
    /// An output row.
    Row {
        /// Time.
        t: f64,
        /// State.
        x: &'a [f64; N],
    },
    /// A located event (terminal or not).
    Event {
        /// Which.
        id: E,
        /// Located time.
        t: f64,
        /// State there.
        x: &'a [f64; N],
    },
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DriveEnd<E> {
    /// Reached the final time.
    Finished,
    /// A terminal event stopped it.
    Stopped(E),
}

/// The result of [`drive`].
#[derive(Clone, Debug, PartialEq)]
pub struct DriveOutcome<E, M, const N: usize> {
    /// How it ended.
    pub end: DriveEnd<E>,
    /// Final time.
    pub t: f64,
    /// Final state.
    pub x: [f64; N],
    /// Mode at the end.
    pub mode: M,
    /// Work, summed over segments.
    pub stats: Stats,
    /// Number of segments.
    pub segments: usize,
}

/// Why a run could not be completed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DriveError {
    /// Bad settings or initial state.
    #[error("invalid simulation input: {0}")]
    Invalid(String),
    /// The integrator failed (with time, state and cause).
    #[error("{0}")]
    Integrate(#[from] IntegrateError),
}

/// Output times of a run over `[0, duration]` for `output`, checked.
pub fn requested_times(output: &Output, duration: f64) -> Result<Option<Vec<f64>>, DriveError> {
    let requested = match output {
        Output::Steps => None,
        Output::At(ts) => Some(ts.clone()),
        Output::Grid(dt) => {
            if !(dt.is_finite() && *dt > 0.0) {
                return Err(DriveError::Invalid(format!(
                    "the grid step must be positive, got {dt}"
                )));
            }
            let n = (duration / dt - 1e-9).floor() as usize;
            let mut v: Vec<f64> = (0..=n).map(|k| k as f64 * dt).collect();
            v.push(duration);
            Some(v)
        }
    };
    if let Some(ts) = &requested
        && let Some(bad) = ts.iter().find(|t| !(**t >= 0.0 && **t <= duration))
    {
        return Err(DriveError::Invalid(format!(
            "output time {bad} is outside the run [0, {duration}]"
        )));
    }
    Ok(requested)
}

/// What [`drive`] hands rows and events to, with the mode in force.
pub type Sink<'s, P, const N: usize> =
    dyn FnMut(<P as Problem<N>>::Mode, Emit<'_, <P as Problem<N>>::Event, N>) + 's;

/// A function of time and state filling the inputs.
pub type InputFn<'a, const N: usize> = dyn Fn(f64, &[f64; N], &mut [f64]) + Sync + 'a;

/// An event function of time and state.
pub type EventValue<'a, const N: usize> = dyn Fn(f64, &[f64; N]) -> f64 + Sync + 'a;

/// The first terminal event of `defs` whose value at (t, x) is strictly on
/// the far side of its crossing (positive for a rising event, negative for
/// a falling one; either sign never is) and whose transition stops the run.
/// Exactly zero is not past: that is where a located event leaves a restart.
fn already_past<const N: usize, P: Problem<N>>(
    problem: &P,
    mode: P::Mode,
    defs: &[EventDef<P::Event>],
    t: f64,
    x: &[f64; N],
) -> Option<P::Event> {
    defs.iter()
        .filter(|d| d.terminal)
        .find(|d| {
            let g = problem.event_value(mode, d.id, t, x);
            let past = match d.direction {
                Direction::Rising => g > 0.0,
                Direction::Falling => g < 0.0,
                Direction::Either => false,
            };
            past && problem.transition(mode, d.id, t, x) == Transition::Stop
        })
        .map(|d| d.id)
}

/// The cause the right-hand side reports once the run is cancelled.
const INTERRUPTED: &str = "interrupted";

/// Runs `problem` from `x0` over `[0, duration]`; see the module
/// documentation. A restarted segment's first row (which repeats the last
/// row before the restart) is not emitted again.
pub fn drive<const N: usize, P: Problem<N>>(
    problem: &P,
    x0: [f64; N],
    duration: f64,
    cfg: &DriveConfig,
    sink: &mut Sink<'_, P, N>,
) -> Result<DriveOutcome<P::Event, P::Mode, N>, DriveError> {
    if !x0.iter().all(|v| v.is_finite()) {
        return Err(DriveError::Invalid(
            "the initial state is not finite".into(),
        ));
    }
    if !(duration.is_finite() && duration > 0.0) {
        return Err(DriveError::Invalid(format!(
            "the duration must be positive, got {duration}"
        )));
    }
    let requested = requested_times(&cfg.output, duration)?;
    // read once: the check per evaluation is one relaxed load
    let cancel = CANCEL.with(|c| c.borrow().clone());
    let cancelled = || cancel.as_ref().is_some_and(|c| c.load(Ordering::Relaxed));
    let mut icfg = Config::new(cfg.method, Tolerances::scalar(cfg.rtol, cfg.atol));
    icfg.max_steps = cfg.max_steps;
    let mut stats = Stats::default();
    let mut t = 0.0;
    let mut x = x0;
    let mut segments = 0usize;
    let mut mode = problem.initial_mode(t, &x);
    let end = loop {
        segments += 1;
        problem.begin_segment(mode);
        // a model that cannot be evaluated at the start is reported as such,
        // before any event function sees it
        problem
            .rhs(mode, t, &x)
            .map_err(|cause| IntegrateError::Model {
                t,
                x: x.to_vec(),
                cause,
            })?;
        let mut sys = |tt: f64, xx: &[f64; N]| {
            if cancelled() {
                return Err(INTERRUPTED.to_string());
            }
            problem.rhs(mode, tt, xx)
        };
        let defs = problem.events(mode);
        // a terminal condition that already holds at the start of the
        // segment (a start past the fall limit, with a negative normal
        // force, ...) ends the run here: the integrator only sees crossings
        if let Some(id) = already_past(problem, mode, &defs, t, &x) {
            sink(mode, Emit::Event { id, t, x: &x });
            break DriveEnd::Stopped(id);
        }
        let closures: Vec<_> = defs
            .iter()
            .map(|d| {
                let id = d.id;
                ClosureEvent::new(
                    format!("{id:?}"),
                    d.direction,
                    d.terminal,
                    move |tt: f64, xx: &[f64; N]| problem.event_value(mode, id, tt, xx),
                )
            })
            .collect();
        let evs: Vec<&dyn EventFn<N>> = closures.iter().map(|c| c as &dyn EventFn<N>).collect();
        icfg.output = match &requested {
            None => Output::Steps,
            Some(ts) => Output::At(ts.iter().copied().filter(|&s| s >= t).collect()),
        };
        let mut skip_first = requested.is_none() && segments > 1;
        let mut observer = |tt: f64, xx: &[f64; N]| {
            if skip_first {
                skip_first = false;
                return;
            }
            sink(mode, Emit::Row { t: tt, x: xx });
        };
        let out = match integrate(&mut sys, t, x, duration, &icfg, &evs, &mut observer) {
            Err(IntegrateError::Model { t, .. }) if cancelled() => {
                return Err(IntegrateError::Interrupted { t }.into());
            }
            r => r?,
        };
        stats.accepted += out.stats.accepted;
        stats.rejected += out.stats.rejected;
        stats.evaluations += out.stats.evaluations;
        for h in &out.events {
            sink(
                mode,
                Emit::Event {
                    id: defs[h.index].id,
                    t: h.t,
                    x: &h.x,
                },
            );
        }
        t = out.t;
        x = out.x;
        match out.stop {
            Stop::Finished => break DriveEnd::Finished,
            Stop::Event { index, .. } => {
                let id = defs[index].id;
                match problem.transition(mode, id, t, &x) {
                    Transition::Stop => break DriveEnd::Stopped(id),
                    Transition::Switch(m) => {
                        problem.remap(mode, m, t, &mut x);
                        mode = m;
                        if t >= duration {
                            break DriveEnd::Finished;
                        }
                    }
                }
            }
        }
    };
    Ok(DriveOutcome {
        end,
        t,
        x,
        mode,
        stats,
        segments,
    })
}

// ---------------------------------------------------------------------------
// Any system
// ---------------------------------------------------------------------------

/// The inputs of a run: constants, or a function of time and state that
/// fills them.
pub enum Inputs<'a, const N: usize> {
    /// The same values throughout.
    Constant(Vec<f64>),
    /// `f(t, x, inp)` fills `inp` at every evaluation.
    Function(Box<InputFn<'a, N>>),
}

/// A user event: `f(t, x)` crossing zero.
pub struct UserEvent<'a, const N: usize> {
    /// Name, for reports.
    pub name: String,
    /// Which crossings count.
    pub direction: Direction,
    /// Whether it ends the run.
    pub terminal: bool,
    /// The event function.
    pub f: Box<EventValue<'a, N>>,
}

/// Largest magnitude of a state value of a [`SystemRun`]: beyond it
/// squares overflow and the run's numbers are noise (`pendulum:3` started
/// at q1 = 1e300 kept finite numbers while its energy went from -10 to
/// 1722). A start beyond it is refused; a state that passes it ends the
/// run as a numerical failure.
pub const MAX_STATE: f64 = 1e150;

/// A run of any [`System`]: the system, its parameters and inputs, events.
pub struct SystemRun<'a, const N: usize, S: System<N> + ?Sized> {
    /// The system.
    pub system: &'a S,
    /// Parameters, in the system's order.
    pub params: Vec<f64>,
    /// Inputs.
    pub inputs: Inputs<'a, N>,
    /// Events, identified by their index here.
    pub events: Vec<UserEvent<'a, N>>,
    /// The system's names and sizes, read once (`System::info` builds
    /// strings: not for the right-hand side or every row).
    info: crate::system::SystemInfo,
}

/// Largest input count [`SystemRun`] evaluates without allocating.
const MAX_INPUTS: usize = 32;

impl<'a, const N: usize, S: System<N> + ?Sized> SystemRun<'a, N, S> {
    /// The system with its default parameters and inputs and no events.
    pub fn new(system: &'a S) -> Self {
        let info = system.info();
        SystemRun {
            system,
            params: info.defaults(),
            inputs: Inputs::Constant(info.input_defaults()),
            events: Vec::new(),
            info,
        }
    }

    /// The inputs at (t, x) into `buf`; returns the filled slice.
    fn inputs_at<'b>(
        &self,
        t: f64,
        x: &[f64; N],
        buf: &'b mut [f64; MAX_INPUTS],
        n: usize,
    ) -> &'b [f64] {
        match &self.inputs {
            Inputs::Constant(v) => {
                buf[..n].copy_from_slice(&v[..n]);
            }
            Inputs::Function(f) => f(t, x, &mut buf[..n]),
        }
        &buf[..n]
    }

    fn n_inputs(&self) -> usize {
        match &self.inputs {
            Inputs::Constant(v) => v.len(),
            Inputs::Function(_) => self.info.inputs.len(),
        }
    }

    /// ẋ at (t, x).
    pub fn xdot(&self, t: f64, x: &[f64; N]) -> [f64; N] {
        let mut buf = [0.0; MAX_INPUTS];
        let n = self.n_inputs().min(MAX_INPUTS);
        let inp = self.inputs_at(t, x, &mut buf, n);
        self.system.xdot(x, &self.params, inp)
    }

    /// Every output of the system at (t, x), flattened, into `out`.
    pub fn outputs(&self, t: f64, x: &[f64; N], out: &mut Vec<f64>) {
        let info = &self.info;
        let mut buf = [0.0; MAX_INPUTS];
        let n = info.inputs.len().min(MAX_INPUTS);
        let inp = self.inputs_at(t, x, &mut buf, n);
        out.clear();
        for (k, o) in info.outputs.iter().enumerate() {
            let start = out.len();
            out.resize(start + o.len, f64::NAN);
            self.system
                .output(k, x, &self.params, inp, &mut out[start..]);
        }
    }

    /// Whether the mass matrix at (t, x) is positive definite: only asked
    /// once a derivative came out not finite, to name the cause.
    fn mass_matrix_positive_definite(&self, t: f64, x: &[f64; N]) -> bool {
        let mut buf = [0.0; MAX_INPUTS];
        let n = self.n_inputs().min(MAX_INPUTS);
        let inp = self.inputs_at(t, x, &mut buf, n);
        crate::system::mass_matrix_positive_definite(self.system, x, &self.params, inp)
    }

    fn check(&self) -> Result<(), DriveError> {
        let info = &self.info;
        if self.params.len() != info.params.len() {
            return Err(DriveError::Invalid(format!(
                "{} takes {} parameters, got {}",
                info.name,
                info.params.len(),
                self.params.len()
            )));
        }
        if let Some(k) = self.params.iter().position(|v| !v.is_finite()) {
            return Err(DriveError::Invalid(format!(
                "parameter {} is not finite",
                info.params[k].name
            )));
        }
        if info.inputs.len() > MAX_INPUTS || self.n_inputs() != info.inputs.len() {
            return Err(DriveError::Invalid(format!(
                "{} takes {} inputs, got {}",
                info.name,
                info.inputs.len(),
                self.n_inputs()
            )));
        }
        Ok(())
    }
}

impl<const N: usize, S: System<N> + ?Sized> Problem<N> for SystemRun<'_, N, S> {
    type Mode = ();
    type Event = usize;
    fn initial_mode(&self, _t: f64, _x: &[f64; N]) {}
    fn rhs(&self, _mode: (), t: f64, x: &[f64; N]) -> Result<[f64; N], String> {
        let xd = self.xdot(t, x);
        if let Some(k) = x.iter().position(|v| v.abs() > MAX_STATE) {
            // finite, but its square is not: every number after it is noise
            return Err(format!(
                "numerical failure: state {} = {:e} is beyond {MAX_STATE:e} in magnitude",
                self.info.state[k], x[k]
            ));
        }
        if xd.iter().all(|v| v.is_finite()) {
            Ok(xd)
        } else if !x.iter().all(|v| v.is_finite()) {
            Err("the state is not finite".into())
        } else if !self.mass_matrix_positive_definite(t, x) {
            Err("the mass matrix is not positive definite".into())
        } else {
            Err("the state derivative is not finite".into())
        }
    }
    fn events(&self, _mode: ()) -> Vec<EventDef<usize>> {
        self.events
            .iter()
            .enumerate()
            .map(|(id, e)| EventDef {
                id,
                direction: e.direction,
                terminal: e.terminal,
            })
            .collect()
    }
    fn event_value(&self, _mode: (), id: usize, t: f64, x: &[f64; N]) -> f64 {
        (self.events[id].f)(t, x)
    }
    fn transition(&self, _mode: (), _id: usize, _t: f64, _x: &[f64; N]) -> Transition<()> {
        Transition::Stop
    }
}

/// A row of [`simulate_system`]: time, state, the outputs flattened.
#[derive(Clone, Debug, PartialEq)]
pub struct SystemRow<const N: usize> {
    /// Time.
    pub t: f64,
    /// State.
    pub x: [f64; N],
    /// Outputs, flattened in the system's order.
    pub outputs: Vec<f64>,
}

/// A located event of [`simulate_system`].
#[derive(Clone, Debug, PartialEq)]
pub struct SystemEvent<const N: usize> {
    /// Index into [`SystemRun::events`].
    pub index: usize,
    /// Time.
    pub t: f64,
    /// State.
    pub x: [f64; N],
}

/// The result of [`simulate_system`].
#[derive(Clone, Debug, PartialEq)]
pub struct SystemTrajectory<const N: usize> {
    /// Events in time order.
    pub events: Vec<SystemEvent<N>>,
    /// How the run ended and where.
    pub outcome: DriveOutcome<usize, (), N>,
}

/// Simulates any system from `x0` over `[0, duration]`, handing each row to
/// `sink` as it is computed.
pub fn simulate_system<const N: usize, S: System<N> + ?Sized>(
    run: &SystemRun<'_, N, S>,
    x0: [f64; N],
    duration: f64,
    cfg: &DriveConfig,
    sink: &mut dyn FnMut(SystemRow<N>),
) -> Result<SystemTrajectory<N>, DriveError> {
    run.check()?;
    if let Some(k) = x0.iter().position(|v| v.abs() > MAX_STATE) {
        return Err(DriveError::Invalid(format!(
            "the start's {} = {:e} is beyond {MAX_STATE:e} in magnitude",
            run.info.state[k], x0[k]
        )));
    }
    let mut events = Vec::new();
    let mut outs = Vec::new();
    let outcome = drive(run, x0, duration, cfg, &mut |_, e| match e {
        Emit::Row { t, x } => {
            run.outputs(t, x, &mut outs);
            sink(SystemRow {
                t,
                x: *x,
                outputs: outs.clone(),
            });
        }
        Emit::Event { id, t, x } => events.push(SystemEvent {
            index: id,
            t,
            x: *x,
        }),
    })?;
    Ok(SystemTrajectory { events, outcome })
}

#[cfg(test)]
mod cancel_tests {
    use super::*;

    /// x'' = -x, no events, one mode.
    struct Oscillator;

    impl Problem<2> for Oscillator {
        type Mode = ();
        type Event = usize;
        fn initial_mode(&self, _t: f64, _x: &[f64; 2]) {}
        fn rhs(&self, _m: (), _t: f64, x: &[f64; 2]) -> Result<[f64; 2], String> {
            Ok([x[1], -x[0]])
        }
        fn events(&self, _m: ()) -> Vec<EventDef<usize>> {
            Vec::new()
        }
        fn event_value(&self, _m: (), _id: usize, _t: f64, _x: &[f64; 2]) -> f64 {
            1.0
        }
        fn transition(&self, _m: (), _id: usize, _t: f64, _x: &[f64; 2]) -> Transition<()> {
            Transition::Stop
        }
    }

    fn rk4() -> DriveConfig {
        DriveConfig {
            method: Method::Rk4 { step: 0.01 },
            ..DriveConfig::default()
        }
    }

    #[test]
    fn a_flag_set_during_the_run_stops_it_with_the_rows_so_far() {
        let flag = Arc::new(AtomicBool::new(false));
        let mut rows = 0usize;
        let res = with_cancel(&flag, || {
            drive(&Oscillator, [1.0, 0.0], 100.0, &rk4(), &mut |_, e| {
                if let Emit::Row { .. } = e {
                    rows += 1;
                    if rows == 10 {
                        flag.store(true, Ordering::Relaxed);
                    }
                }
            })
        });
        match res {
            Err(DriveError::Integrate(IntegrateError::Interrupted { t })) => {
                assert!((0.08..0.11).contains(&t), "t = {t}");
            }
            other => panic!("expected an interruption, got {other:?}"),
        }
        assert_eq!(rows, 10);
        // outside with_cancel the flag is not seen
        let done = drive(&Oscillator, [1.0, 0.0], 1.0, &rk4(), &mut |_, _| {});
        assert!(matches!(
            done,
            Ok(DriveOutcome {
                end: DriveEnd::Finished,
                ..
            })
        ));
    }

    #[test]
    fn an_unset_flag_changes_nothing() {
        let flag = Arc::new(AtomicBool::new(false));
        let mut a = Vec::new();
        let mut b = Vec::new();
        let ra = with_cancel(&flag, || {
            drive(&Oscillator, [1.0, 0.0], 2.0, &rk4(), &mut |_, e| {
                if let Emit::Row { t, x } = e {
                    a.push((t, *x));
                }
            })
        });
        let rb = drive(&Oscillator, [1.0, 0.0], 2.0, &rk4(), &mut |_, e| {
            if let Emit::Row { t, x } = e {
                b.push((t, *x));
            }
        });
        assert_eq!(ra, rb);
        assert_eq!(a, b);
    }
}
