//! What is integrated and how: the system ([`OdeSystem`]), the method
//! ([`Method`]), the tolerances and the settings ([`Config`]), the initial
//! value problem, and the checks made on them before the first step.

use super::error::{IntegrateError, first_non_finite};
use super::output::Output;

/// A system of first-order ODEs `x' = f(t, x)` with `N` states.
///
/// Closures `FnMut(f64, &[f64; N]) -> Result<[f64; N], String>` implement it.
pub trait OdeSystem<const N: usize> {
    /// Right-hand side. Err(cause) when the model cannot be evaluated at
    /// (t, x) (e.g. a surface that is not differentiable there, a mass matrix
    /// not positive definite).
    fn rhs(&mut self, t: f64, x: &[f64; N]) -> Result<[f64; N], String>;
}

impl<const N: usize, F> OdeSystem<N> for F
where
    F: FnMut(f64, &[f64; N]) -> Result<[f64; N], String>,
{
    fn rhs(&mut self, t: f64, x: &[f64; N]) -> Result<[f64; N], String> {
        self(t, x)
    }
}

/// Integration method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Classical 4th-order Runge-Kutta with fixed step `step` (> 0); the last
    /// step is shortened to end exactly at `t_end`. Tolerances, `h0` and
    /// `h_max` are not used (tolerances are still validated).
    Rk4 {
        /// The step size.
        step: f64,
    },
    /// Adaptive Dormand-Prince 5(4) (Hairer's `dopri5`).
    Dopri5,
    /// Adaptive Dormand-Prince 8(5,3) (Hairer's `dop853`).
    Dop853,
}

/// Per-component relative and absolute error tolerances.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerances<const N: usize> {
    /// Relative tolerances (finite, > 0).
    pub rtol: [f64; N],
    /// Absolute tolerances (finite, > 0).
    pub atol: [f64; N],
}

impl<const N: usize> Tolerances<N> {
    /// The same `rtol` and `atol` for every component.
    #[must_use]
    pub fn scalar(rtol: f64, atol: f64) -> Self {
        Self {
            rtol: [rtol; N],
            atol: [atol; N],
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Config<const N: usize> {
    /// The method.
    pub method: Method,
    /// Error tolerances (adaptive methods).
    pub tol: Tolerances<N>,
    /// Initial step for the adaptive methods; `None`: Hairer's `hinit`.
    pub h0: Option<f64>,
    /// Largest step for the adaptive methods (> 0; `f64::INFINITY` for
    /// none: the step is then bounded by `t_end - t0`).
    pub h_max: f64,
    /// Largest number of attempted steps (accepted + rejected), >= 1.
    pub max_steps: usize,
    /// Which rows go to the observer.
    pub output: Output,
}

impl<const N: usize> Config<N> {
    /// `method` with tolerances `tol`, `h0 = None`, no `h_max`,
    /// `max_steps = 100_000` (Hairer's default) and [`Output::Steps`].
    #[must_use]
    pub fn new(method: Method, tol: Tolerances<N>) -> Self {
        Self {
            method,
            tol,
            h0: None,
            h_max: f64::INFINITY,
            max_steps: 100_000,
            output: Output::Steps,
        }
    }
}

/// Initial value problem data.
#[derive(Clone, Copy)]
pub(crate) struct Problem<const N: usize> {
    /// Start time.
    pub(crate) t0: f64,
    /// State at `t0`.
    pub(crate) x0: [f64; N],
    /// End time (`>= t0`).
    pub(crate) t_end: f64,
}

/// `Err(InvalidConfig(msg))`.
fn invalid<T>(msg: String) -> Result<T, IntegrateError> {
    Err(IntegrateError::InvalidConfig(msg))
}

/// Finite and > 0.
fn positive_finite(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

/// Checks the problem and the settings (see [`super::integrate`]'s
/// `# Errors`); `fixed` is the fixed step, if any.
pub(crate) fn validate<const N: usize>(
    p: &Problem<N>,
    cfg: &Config<N>,
    fixed: Option<f64>,
) -> Result<(), IntegrateError> {
    let Problem { t0, x0, t_end } = *p;
    if !t0.is_finite() {
        return invalid(format!("t0 = {t0} is not finite"));
    }
    if !t_end.is_finite() {
        return invalid(format!("t_end = {t_end} is not finite"));
    }
    if t_end < t0 {
        return invalid(format!(
            "t_end = {t_end} is before t0 = {t0} (only forward integration is supported)"
        ));
    }
    if let Some(i) = first_non_finite(&x0) {
        return invalid(format!("x0[{i}] = {} is not finite", x0[i]));
    }
    for i in 0..N {
        if !positive_finite(cfg.tol.rtol[i]) {
            return invalid(format!(
                "rtol[{i}] = {} must be finite and > 0",
                cfg.tol.rtol[i]
            ));
        }
        if !positive_finite(cfg.tol.atol[i]) {
            return invalid(format!(
                "atol[{i}] = {} must be finite and > 0",
                cfg.tol.atol[i]
            ));
        }
    }
    if let Some(step) = fixed
        && !positive_finite(step)
    {
        return invalid(format!("fixed step = {step} must be finite and > 0"));
    }
    if let Some(h0) = cfg.h0
        && !positive_finite(h0)
    {
        return invalid(format!("h0 = {h0} must be finite and > 0"));
    }
    if cfg.h_max.is_nan() || cfg.h_max <= 0.0 {
        return invalid(format!(
            "h_max = {} must be > 0 (f64::INFINITY for no limit)",
            cfg.h_max
        ));
    }
    if cfg.max_steps == 0 {
        return invalid("max_steps must be at least 1".to_string());
    }
    match &cfg.output {
        Output::Steps => {}
        Output::At(times) => {
            for (i, &tau) in times.iter().enumerate() {
                if !(tau >= t0 && tau <= t_end) {
                    return invalid(format!(
                        "Output::At time[{i}] = {tau} is outside [t0, t_end] = [{t0}, {t_end}]"
                    ));
                }
                if i > 0 && tau < times[i - 1] {
                    return invalid(format!(
                        "Output::At times must be non-decreasing: time[{i}] = {tau} < time[{}] = {}",
                        i - 1,
                        times[i - 1]
                    ));
                }
            }
        }
        Output::Grid(dt) => {
            if !positive_finite(*dt) {
                return invalid(format!("Output::Grid step = {dt} must be finite and > 0"));
            }
        }
    }
    Ok(())
}
