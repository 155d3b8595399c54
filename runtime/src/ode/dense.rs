//! Dense output: the interpolant of one accepted step ([`Dense`]) and its
//! construction from the step's stages ([`build_dense`]; DOP853 evaluates
//! its three extra stages here).

use super::error::{IntegrateError, first_non_finite};
use super::outcome::Stats;
use super::problem::OdeSystem;
use super::step::eval_rhs;
use super::tableau::{MAX_STAGES, Scheme, combine, dop853, dopri5, weighted};

/// + theta (c3 + theta1 (c4 + ...))))` with `theta1 = 1 - theta`, the form of
/// Hairer's `contd5` / `contd8` (cubic Hermite is the case `n = 4`).
#[derive(Clone, Copy)]
pub(crate) struct Dense<const N: usize> {
    /// Start of the step.
    t: f64,
    /// Step size.
    h: f64,
    /// Number of coefficient vectors in use (4, 5 or 8).
    n: usize,
    /// The coefficient vectors c0..c{n-1}.
    c: [[f64; N]; 8],
}

impl<const N: usize> Dense<N> {
    /// The interpolated state at `tau` (within the step).
    pub(crate) fn eval(&self, tau: f64) -> [f64; N] {
        let th = (tau - self.t) / self.h;
        let th1 = 1.0 - th;
        let mut out = [0.0; N];
        for (i, o) in out.iter_mut().enumerate() {
            let mut r = self.c[self.n - 1][i];
            for j in (0..self.n - 1).rev() {
                let w = if j % 2 == 0 { th } else { th1 };
                r = self.c[j][i] + w * r;
            }
            *o = r;
        }
        out
    }
}

/// Build the dense output of the accepted step `(t, x) -> (t + h, x_new)`;
/// `k` holds the stages and the FSAL derivative (RK4: `k[4]`, DOPRI5:
/// `k[6]`, DOP853: `k[12]`). DOP853 computes its three extra stages here.
#[allow(clippy::too_many_arguments)]
pub(crate) fn build_dense<const N: usize, S: OdeSystem<N>>(
    scheme: Scheme,
    sys: &mut S,
    t: f64,
    x: &[f64; N],
    h: f64,
    x_new: &[f64; N],
    k: &mut [[f64; N]; MAX_STAGES],
    stats: &mut Stats,
) -> Result<Dense<N>, IntegrateError> {
    let f1_index = scheme.tableau().f_end;
    let mut d = Dense {
        t,
        h,
        n: 4,
        c: [[0.0; N]; 8],
    };
    for i in 0..N {
        let ydiff = x_new[i] - x[i];
        let bspl = h * k[0][i] - ydiff;
        d.c[0][i] = x[i];
        d.c[1][i] = ydiff;
        d.c[2][i] = bspl;
        d.c[3][i] = ydiff - h * k[f1_index][i] - bspl;
    }
    match scheme {
        Scheme::Rk4 => {}
        Scheme::Dopri5 => {
            d.n = 5;
            d.c[4] = weighted(h, dopri5::D, k);
        }
        Scheme::Dop853 => {
            d.n = 8;
            for s in 13..16 {
                let ts = t + dop853::C[s] * h;
                let y = combine(x, h, dop853::A[s], k);
                if let Some(i) = first_non_finite(&y) {
                    return Err(IntegrateError::NonFinite {
                        t: ts,
                        x: y.to_vec(),
                        what: format!("dense-output stage state component {i} is {}", y[i]),
                    });
                }
                k[s] = eval_rhs(sys, ts, &y, stats)?;
            }
            for (r, row) in dop853::D.iter().enumerate() {
                d.c[4 + r] = weighted(h, row, k);
            }
        }
    }
    Ok(d)
}
