//! How an integration fails: [`IntegrateError`], and the cold constructors
//! the hot paths call once something is wrong (kept out of line so that the
//! step loop stays small).

use crate::events::EventFn;

/// Integration failure.
#[derive(thiserror::Error, Debug, Clone, PartialEq)]
pub enum IntegrateError {
    /// The model's right-hand side returned an error.
    #[error("model cannot be evaluated at t = {t}, x = {x:?}: {cause}")]
    Model {
        /// Time of the failed evaluation (may be a stage time inside a step).
        t: f64,
        /// State of the failed evaluation (may be a stage state).
        x: Vec<f64>,
        /// The model's message.
        cause: String,
    },
    /// A right-hand side value, an accepted state, an interpolated state or
    /// an event value is NaN or infinite.
    #[error("non-finite value at t = {t}, x = {x:?}: {what}")]
    NonFinite {
        /// Time where it appeared.
        t: f64,
        /// State there (the argument of the evaluation, or the state itself).
        x: Vec<f64>,
        /// What was not finite (which component).
        what: String,
    },
    /// The adaptive step fell below `16 * eps * |t|`.
    #[error(
        "step size underflow at t = {t}: h = {h} is below 16*eps*|t| (singularity or severe stiffness?)"
    )]
    StepUnderflow {
        /// Time where it happened.
        t: f64,
        /// The too-small step.
        h: f64,
    },
    /// `max_steps` steps were attempted before reaching `t_end`.
    #[error("too many steps: {steps} steps attempted and t = {t} is still before t_end")]
    TooManySteps {
        /// Time reached.
        t: f64,
        /// Steps attempted (accepted + rejected).
        steps: usize,
    },
    /// A fixed RK4 step is numerically unstable: its local error estimate
    /// is many times the state (see [`super::RK4_ALARM`]). The motion after it is
    /// an artefact of the step, not of the model.
    #[error(
        "numerical failure at t = {t}: the fixed step h = {h} is unstable (the local error estimate of state component {component} is {ratio:.3e} times its size); use a smaller step or an adaptive integrator"
    )]
    Unstable {
        /// End of the step where it was seen.
        t: f64,
        /// The step.
        h: f64,
        /// Index of the state component.
        component: usize,
        /// Error estimate over the component's size.
        ratio: f64,
    },
    /// The run was cancelled through [`crate::driver::with_cancel`] (the
    /// rows before it were handed to the observer).
    #[error("interrupted at t = {t}")]
    Interrupted {
        /// Time of the evaluation that saw the cancellation.
        t: f64,
    },
    /// Bad input.
    #[error("invalid integrator configuration: {0}")]
    InvalidConfig(String),
}

/// Index of the first non-finite component.
pub(crate) fn first_non_finite<const N: usize>(x: &[f64; N]) -> Option<usize> {
    x.iter().position(|v| !v.is_finite())
}

/// Whether every component is finite. Without early exit, so that it
/// compiles to a few vector compares on the hot path; [`first_non_finite`]
/// names the component once something is wrong.
#[inline(always)]
pub(crate) fn all_finite<const N: usize>(x: &[f64; N]) -> bool {
    x.iter().fold(true, |ok, v| ok & v.is_finite())
}

/// A derivative `f = f(t, x)` with a non-finite component.
#[cold]
#[inline(never)]
pub(crate) fn rhs_not_finite<const N: usize>(t: f64, x: &[f64; N], f: &[f64; N]) -> IntegrateError {
    let i = first_non_finite(f).unwrap_or(0);
    IntegrateError::NonFinite {
        t,
        x: x.to_vec(),
        what: format!("right-hand side component {i} is {}", f[i]),
    }
}

/// The model's own error at `(t, x)`.
#[cold]
#[inline(never)]
pub(crate) fn model_error<const N: usize>(t: f64, x: &[f64; N], cause: String) -> IntegrateError {
    IntegrateError::Model {
        t,
        x: x.to_vec(),
        cause,
    }
}

/// Event `index` has the non-finite value `value` at `(t, x)`.
pub(crate) fn event_not_finite<const N: usize>(
    index: usize,
    ev: &dyn EventFn<N>,
    t: f64,
    x: &[f64; N],
    value: f64,
) -> IntegrateError {
    IntegrateError::NonFinite {
        t,
        x: x.to_vec(),
        what: format!("event {index} ({:?}) value is {value}", ev.name()),
    }
}
