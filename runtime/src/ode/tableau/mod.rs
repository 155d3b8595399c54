//! Butcher tableaux of the three methods, each in its own file with the
//! facts of the method (order, stages, FSAL, dense-output order, error
//! estimator) and tests that check its order conditions numerically; and
//! the sums over stages that the steps and the dense output are made of.

pub(crate) mod dop853;
pub(crate) mod dopri5;
pub(crate) mod rk4;

#[cfg(test)]
mod order;

pub(crate) use dop853::DOP853;
pub(crate) use dopri5::DOPRI5;
pub(crate) use rk4::RK4;

use super::problem::Tolerances;

/// A sparse row of Runge-Kutta coefficients: (stage index, coefficient).
pub(crate) type Row = &'static [(usize, f64)];

/// An explicit Runge-Kutta tableau, stages 0-based (stage 0 = f(t, x)),
/// with the facts of its method. The facts are checked by the tests
/// (order conditions, FSAL rows, stage counts); the stepping code reads
/// `order` (for `hinit`) and `f_end`.
#[cfg_attr(not(test), allow(dead_code))]
pub(crate) struct Tableau {
    /// Order of the propagated solution (weights `b`).
    pub(crate) order: u32,
    /// Orders of the embedded solutions the local error estimate compares
    /// the step with (RK4: 3, used only by its instability alarm).
    pub(crate) error_orders: &'static [u32],
    /// Stages of a trial step, `k[0..stages]` (stage 0 = f(t, x)).
    pub(crate) stages: usize,
    /// First same as last: the stage `f_end` is f(t + h, x_new) by the
    /// tableau (row `b`, node 1), not only by the driver's reuse.
    pub(crate) fsal: bool,
    /// Index in the stage array of f(t + h, x_new) once a step is accepted
    /// (the next step's stage 0, and the dense output's end derivative).
    pub(crate) f_end: usize,
    /// Order of the dense output.
    pub(crate) dense_order: u32,
    /// Extra stages the dense output evaluates (after `f_end`).
    pub(crate) dense_stages: usize,
    /// Nodes c_i of all stages, including extra dense-output stages.
    pub(crate) c: &'static [f64],
    /// Rows a_ij (row i gives stage i's state), including extra stages.
    pub(crate) a: &'static [Row],
    /// Weights of the propagated solution.
    pub(crate) b: Row,
}

/// The method a run steps with, as the step code dispatches on it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Scheme {
    /// [`RK4`].
    Rk4,
    /// [`DOPRI5`].
    Dopri5,
    /// [`DOP853`].
    Dop853,
}

impl Scheme {
    /// The method's tableau.
    #[inline]
    pub(crate) fn tableau(self) -> &'static Tableau {
        match self {
            Scheme::Rk4 => &RK4,
            Scheme::Dopri5 => &DOPRI5,
            Scheme::Dop853 => &DOP853,
        }
    }
}

/// Room for the 16 stages of DOP853 with its dense output.
pub(crate) const MAX_STAGES: usize = 16;

/// `x + h * sum_j a_j k_j`.
#[inline(always)]
pub(crate) fn combine<const N: usize>(
    x: &[f64; N],
    h: f64,
    row: Row,
    k: &[[f64; N]; MAX_STAGES],
) -> [f64; N] {
    let s = row_sum(row, k);
    std::array::from_fn(|i| x[i] + h * s[i])
}

/// `h * sum_j a_j k_j`.
#[inline(always)]
pub(crate) fn weighted<const N: usize>(h: f64, row: Row, k: &[[f64; N]; MAX_STAGES]) -> [f64; N] {
    let s = row_sum(row, k);
    std::array::from_fn(|i| h * s[i])
}

/// `sum_j a_j k_j`, stage by stage (so the loop over components
/// vectorises); each component is summed in the row's order, as before.
/// Inlined where the row is a constant, the loop unrolls with the
/// coefficients as immediates.
#[inline(always)]
pub(crate) fn row_sum<const N: usize>(row: Row, k: &[[f64; N]; MAX_STAGES]) -> [f64; N] {
    let mut s = [0.0; N];
    for &(j, a) in row {
        for (si, kji) in s.iter_mut().zip(&k[j]) {
            *si += a * kji;
        }
    }
    s
}

/// Scale `atol_i + rtol_i * max(|x_i|, |x_new_i|)`.
pub(crate) fn scale<const N: usize>(
    tol: &Tolerances<N>,
    x: &[f64; N],
    x_new: &[f64; N],
    i: usize,
) -> f64 {
    tol.atol[i] + tol.rtol[i] * x[i].abs().max(x_new[i].abs())
}
