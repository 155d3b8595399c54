//! One trial step: the stages of a tableau ([`stage`]), the new state and
//! its scaled error norm ([`attempt`]); the counted, checked evaluation of
//! the right-hand side ([`eval_rhs`]).

use super::error::{IntegrateError, all_finite, first_non_finite, model_error, rhs_not_finite};
use super::outcome::Stats;
use super::problem::{OdeSystem, Tolerances};
use super::tableau::dop853::dop853_error;
use super::tableau::dopri5::dopri5_error;
use super::tableau::{DOP853, DOPRI5, MAX_STAGES, RK4, Scheme, Tableau, combine, row_sum};

/// Evaluate the right-hand side, counting it, mapping a model error and
/// rejecting non-finite derivatives. The error paths are out of line.
#[inline(always)]
pub(crate) fn eval_rhs<const N: usize, S: OdeSystem<N>>(
    sys: &mut S,
    t: f64,
    x: &[f64; N],
    stats: &mut Stats,
) -> Result<[f64; N], IntegrateError> {
    stats.evaluations += 1;
    match sys.rhs(t, x) {
        Ok(f) if all_finite(&f) => Ok(f),
        Ok(f) => Err(rhs_not_finite(t, x, &f)),
        Err(cause) => Err(model_error(t, x, cause)),
    }
}

/// Outcome of one trial step.
pub(crate) enum Trial<const N: usize> {
    /// The step was computed; `err` is the scaled error norm (0 for RK4).
    Done { x_new: [f64; N], err: f64 },
    /// A stage state or the new state overflowed (not finite).
    Overflow {
        /// Time of the stage (or of the step's end).
        t: f64,
        /// The state that overflowed.
        x: [f64; N],
        /// Its first non-finite component.
        component: usize,
    },
}

/// The overflow of the state `x` at `t`.
#[cold]
#[inline(never)]
fn overflow<const N: usize>(t: f64, x: [f64; N]) -> Trial<N> {
    Trial::Overflow {
        t,
        x,
        component: first_non_finite(&x).unwrap_or(0),
    }
}

/// Stage `i` of `tab`: `k[i] = f(t + c_i h, x + h sum_j a_ij k_j)`, or the
/// overflowed stage state. Inlined at call sites where `tab` and `i` are
/// constants, so each stage's combination is straight-line code.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn stage<const N: usize, S: OdeSystem<N>>(
    tab: &'static Tableau,
    i: usize,
    sys: &mut S,
    t: f64,
    x: &[f64; N],
    h: f64,
    k: &mut [[f64; N]; MAX_STAGES],
    stats: &mut Stats,
) -> Result<Option<Trial<N>>, IntegrateError> {
    let ts = t + tab.c[i] * h;
    let y = combine(x, h, tab.a[i], k);
    if !all_finite(&y) {
        return Ok(Some(overflow(ts, y)));
    }
    k[i] = eval_rhs(sys, ts, &y, stats)?;
    Ok(None)
}

/// One trial step of `scheme` from `(t, x)` with `f0 = f(t, x)`.
/// On return `k[0..stages]` hold the stages (DOPRI5 also `k[6]`, its FSAL).
#[allow(clippy::too_many_arguments)]
pub(crate) fn attempt<const N: usize, S: OdeSystem<N>>(
    scheme: Scheme,
    sys: &mut S,
    t: f64,
    x: &[f64; N],
    f0: &[f64; N],
    h: f64,
    tol: &Tolerances<N>,
    k: &mut [[f64; N]; MAX_STAGES],
    stats: &mut Stats,
) -> Result<Trial<N>, IntegrateError> {
    k[0] = *f0;
    // The stages written out, one call per stage with constant indices
    // (a loop over a runtime tableau kept the rows' loops rolled).
    macro_rules! stages {
        ($tab:expr; $($i:literal)*) => {
            $(
                if let Some(o) = stage($tab, $i, sys, t, x, h, k, stats)? {
                    return Ok(o);
                }
            )*
        };
    }
    let tab = match scheme {
        Scheme::Rk4 => {
            stages!(&RK4; 1 2 3);
            &RK4
        }
        Scheme::Dopri5 => {
            stages!(&DOPRI5; 1 2 3 4 5);
            &DOPRI5
        }
        Scheme::Dop853 => {
            stages!(&DOP853; 1 2 3 4 5 6 7 8 9 10 11);
            &DOP853
        }
    };
    // sum_j b_j k_j, also the 8th-order increment in DOP853's error estimate
    let bsum = row_sum(tab.b, k);
    let x_new: [f64; N] = std::array::from_fn(|i| x[i] + h * bsum[i]);
    if !all_finite(&x_new) {
        return Ok(overflow(t + h, x_new));
    }
    let err = match scheme {
        Scheme::Rk4 => 0.0,
        Scheme::Dopri5 => {
            k[6] = eval_rhs(sys, t + h, &x_new, stats)?;
            dopri5_error(x, &x_new, h, tol, k)
        }
        Scheme::Dop853 => dop853_error(x, &x_new, &bsum, h, tol, k),
    };
    Ok(Trial::Done { x_new, err })
}
