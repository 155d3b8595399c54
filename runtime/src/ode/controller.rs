//! Step-size control: Hairer's controller ([`Controller`], `dopri5.f` /
//! `dop853.f`) and initial step guess ([`hinit`]).

use super::error::{IntegrateError, first_non_finite};
use super::outcome::Stats;
use super::problem::{OdeSystem, Tolerances};
use super::step::eval_rhs;
use super::tableau::Scheme;

/// Hairer's step-size controller (`dopri5.f` / `dop853.f`).
pub(crate) struct Controller {
    /// Safety factor.
    safe: f64,
    /// 1 / fac1: largest decrease factor h_old / h_new.
    facc1: f64,
    /// 1 / fac2: smallest h_old / h_new.
    facc2: f64,
    /// Lund stabilisation exponent.
    beta: f64,
    /// Exponent of the error in the step-size factor.
    expo1: f64,
    /// The previous accepted step's error norm (at least 1e-4).
    facold: f64,
    /// The last step was rejected.
    reject: bool,
}

impl Controller {
    /// Hairer's default settings for `scheme`.
    pub(crate) fn new(scheme: Scheme) -> Self {
        // Hairer's defaults: dopri5 fac1 = 0.2, fac2 = 10, beta = 0.04,
        // expo1 = 1/5 - 0.75 beta; dop853 fac1 = 0.333, fac2 = 6, beta = 0,
        // expo1 = 1/8 - 0.2 beta.
        let (fac1, fac2, beta, expo1) = match scheme {
            Scheme::Dop853 => (0.333, 6.0, 0.0, 1.0 / 8.0),
            Scheme::Dopri5 | Scheme::Rk4 => (0.2, 10.0, 0.04, 0.2 - 0.04 * 0.75),
        };
        Self {
            safe: 0.9,
            facc1: 1.0 / fac1,
            facc2: 1.0 / fac2,
            beta,
            expo1,
            facold: 1e-4,
            reject: false,
        }
    }

    /// Accept or reject a step of size `h` with error norm `err`; returns
    /// (accepted, next step size).
    pub(crate) fn decide(&mut self, err: f64, h: f64, h_max: f64) -> (bool, f64) {
        let err = if err.is_nan() { f64::INFINITY } else { err };
        // err^(1/8) as three square roots for DOP853: a pow per step showed
        // in the profile (2% of a Case 3 run); the two agree to an ulp or so
        let fac11 = if self.expo1 == 0.125 {
            err.sqrt().sqrt().sqrt()
        } else {
            err.powf(self.expo1)
        };
        if err <= 1.0 {
            // Lund stabilisation (none for DOP853, beta = 0)
            let fac = if self.beta == 0.0 {
                fac11
            } else {
                fac11 / self.facold.powf(self.beta)
            };
            let fac = self.facc2.max(self.facc1.min(fac / self.safe));
            let mut h_new = h / fac;
            self.facold = err.max(1e-4);
            h_new = h_new.min(h_max);
            if self.reject {
                h_new = h_new.min(h);
            }
            self.reject = false;
            (true, h_new)
        } else {
            self.reject = true;
            (false, h / self.facc1.min(fac11 / self.safe))
        }
    }
}

/// Hairer's `hinit`: initial step guess for a method of order `iord`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn hinit<const N: usize, S: OdeSystem<N>>(
    sys: &mut S,
    t: f64,
    x: &[f64; N],
    f0: &[f64; N],
    iord: u32,
    h_max: f64,
    tol: &Tolerances<N>,
    stats: &mut Stats,
) -> Result<f64, IntegrateError> {
    let sk = |i: usize| tol.atol[i] + tol.rtol[i] * x[i].abs();
    let dnf: f64 = (0..N).map(|i| (f0[i] / sk(i)).powi(2)).sum();
    let dny: f64 = (0..N).map(|i| (x[i] / sk(i)).powi(2)).sum();
    let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    h = h.min(h_max);
    // explicit Euler step
    let mut y1 = [0.0; N];
    for i in 0..N {
        y1[i] = x[i] + h * f0[i];
    }
    if first_non_finite(&y1).is_some() {
        return Ok((h * 1e-3).min(h_max));
    }
    let f1 = eval_rhs(sys, t + h, &y1, stats)?;
    let der2 = (0..N)
        .map(|i| ((f1[i] - f0[i]) / sk(i)).powi(2))
        .sum::<f64>()
        .sqrt()
        / h;
    let der12 = der2.abs().max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 {
        (h * 1e-3).max(1e-6)
    } else {
        (0.01 / der12).powf(1.0 / f64::from(iord))
    };
    Ok((100.0 * h).min(h1).min(h_max))
}
