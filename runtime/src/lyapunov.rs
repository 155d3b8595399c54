//! Lyapunov exponents of any system from its variational equations with the
//! generated Jacobian (`System::jacobian`), by Benettin's method: the state
//! and `k` tangent vectors `Φ' = J(x) Φ` are integrated together (classical
//! RK4 with a fixed step, so every trajectory and every tangent vector sees
//! the same steps), and every `renormalize_every` steps the tangent vectors
//! are re-orthonormalized by modified Gram-Schmidt; the exponents are the
//! time averages of the logarithms of the stretches, after a transient.
//!
//! For a conservative system the exponents sum to about zero (the flow
//! preserves a volume up to the bounded factor det M), and for a Hamiltonian
//! one they come in ± pairs.

use crate::system::System;

/// Most segments (renormalizations) a two-trajectory estimate runs: its
/// history keeps one point per segment.
pub const MAX_SEGMENTS: f64 = 1e8;

/// How to compute the exponents.
#[derive(Clone, Debug, PartialEq)]
pub struct LyapunovConfig {
    /// RK4 step.
    pub step: f64,
    /// Steps between re-orthonormalizations.
    pub renormalize_every: usize,
    /// Time integrated before the averages start (the tangent vectors align).
    pub transient: f64,
    /// Time averaged over, after the transient.
    pub duration: f64,
    /// Number of exponents (1..=N): the largest `k`.
    pub count: usize,
}

/// The result.
#[derive(Clone, Debug, PartialEq)]
pub struct Lyapunov {
    /// The exponents, largest first, 1/time unit.
    pub exponents: Vec<f64>,
    /// The running estimates `(t, exponents)` at every re-orthonormalization
    /// after the transient (t from the start of the averaging), to show
    /// their convergence.
    pub history: Vec<(f64, Vec<f64>)>,
}

/// Why the exponents could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LyapunovError {
    /// The system has no Jacobian.
    #[error("the system `{0}` has no Jacobian")]
    NoJacobian(String),
    /// A setting is out of range.
    #[error("{0}")]
    Config(String),
    /// The state or a tangent vector stopped being finite.
    #[error("the variational equations are not finite at t = {t}")]
    NonFinite {
        /// Time.
        t: f64,
    },
}

/// `(ẋ, J Φ)` at `x` for the `N × k` row-major tangent block `phi`.
fn rhs<const N: usize, S: System<N> + ?Sized>(
    s: &S,
    x: &[f64; N],
    phi: &[f64],
    k: usize,
    p: &[f64],
    inp: &[f64],
    jac: &mut [f64],
) -> Option<([f64; N], Vec<f64>)> {
    let xd = s.xdot(x, p, inp);
    if !s.jacobian(x, p, inp, jac) {
        return None;
    }
    let mut dphi = vec![0.0; N * k];
    for r in 0..N {
        for c in 0..k {
            let mut acc = 0.0;
            for m in 0..N {
                acc += jac[r * N + m] * phi[m * k + c];
            }
            dphi[r * k + c] = acc;
        }
    }
    Some((xd, dphi))
}

/// Modified Gram-Schmidt on the columns of `phi` (`N × k`, row-major): the
/// logarithms of the norms before normalization, column by column.
fn orthonormalize(n: usize, k: usize, phi: &mut [f64]) -> Vec<f64> {
    let mut logs = Vec::with_capacity(k);
    for c in 0..k {
        for prev in 0..c {
            let dot: f64 = (0..n).map(|r| phi[r * k + c] * phi[r * k + prev]).sum();
            for r in 0..n {
                phi[r * k + c] -= dot * phi[r * k + prev];
            }
        }
        let norm = (0..n).map(|r| phi[r * k + c].powi(2)).sum::<f64>().sqrt();
        logs.push(norm.ln());
        for r in 0..n {
            phi[r * k + c] /= norm;
        }
    }
    logs
}

/// The `cfg.count` largest Lyapunov exponents of `s` from `x0` with
/// parameters `p` and constant inputs `inp`.
pub fn lyapunov<const N: usize, S: System<N> + ?Sized>(
    s: &S,
    x0: [f64; N],
    p: &[f64],
    inp: &[f64],
    cfg: &LyapunovConfig,
) -> Result<Lyapunov, LyapunovError> {
    let k = cfg.count;
    let ok = |v: f64| v.is_finite() && v > 0.0;
    if !(1..=N).contains(&k) {
        return Err(LyapunovError::Config(format!(
            "count must be 1 to {N}, got {k}"
        )));
    }
    if !(ok(cfg.step) && ok(cfg.duration) && cfg.transient.is_finite() && cfg.transient >= 0.0) {
        return Err(LyapunovError::Config(
            "step and duration must be positive and the transient not negative".into(),
        ));
    }
    if cfg.renormalize_every == 0 {
        return Err(LyapunovError::Config(
            "renormalize_every must be at least 1".into(),
        ));
    }
    let steps_total = ((cfg.transient + cfg.duration) / cfg.step).round();
    if steps_total > 1e9 {
        return Err(LyapunovError::Config("more than 1e9 steps".into()));
    }
    let n_transient = (cfg.transient / cfg.step).round() as usize;
    let n_steps = steps_total as usize;
    let mut jac = vec![0.0; N * N];
    if !s.jacobian(&x0, p, inp, &mut jac) {
        return Err(LyapunovError::NoJacobian(s.info().name));
    }
    // k generic orthonormal vectors (a fixed pseudo-random stream): unit
    // vectors could lie in an invariant subspace (an ignorable coordinate's
    // direction never grows) and then never find the largest exponent
    let mut rng = kanegen_codegen::sample::Rng(0x9e37_79b9_7f4a_7c15);
    let mut phi: Vec<f64> = (0..N * k).map(|_| rng.uniform(-1.0, 1.0)).collect();
    orthonormalize(N, k, &mut phi);
    let mut x = x0;
    let h = cfg.step;
    let mut sums = vec![0.0; k];
    let mut history = Vec::new();
    let axpy = |x: &[f64; N], d: &[f64; N], a: f64| -> [f64; N] {
        std::array::from_fn(|i| x[i] + a * d[i])
    };
    let vaxpy = |x: &[f64], d: &[f64], a: f64| -> Vec<f64> {
        x.iter().zip(d).map(|(u, v)| u + a * v).collect()
    };
    for step in 1..=n_steps {
        let t = step as f64 * h;
        let nf = || LyapunovError::NonFinite { t };
        let (k1x, k1p) = rhs(s, &x, &phi, k, p, inp, &mut jac).ok_or_else(nf)?;
        let (k2x, k2p) = rhs(
            s,
            &axpy(&x, &k1x, 0.5 * h),
            &vaxpy(&phi, &k1p, 0.5 * h),
            k,
            p,
            inp,
            &mut jac,
        )
        .ok_or_else(nf)?;
        let (k3x, k3p) = rhs(
            s,
            &axpy(&x, &k2x, 0.5 * h),
            &vaxpy(&phi, &k2p, 0.5 * h),
            k,
            p,
            inp,
            &mut jac,
        )
        .ok_or_else(nf)?;
        let (k4x, k4p) = rhs(
            s,
            &axpy(&x, &k3x, h),
            &vaxpy(&phi, &k3p, h),
            k,
            p,
            inp,
            &mut jac,
        )
        .ok_or_else(nf)?;
        for i in 0..N {
            x[i] += h / 6.0 * (k1x[i] + 2.0 * k2x[i] + 2.0 * k3x[i] + k4x[i]);
        }
        for i in 0..N * k {
            phi[i] += h / 6.0 * (k1p[i] + 2.0 * k2p[i] + 2.0 * k3p[i] + k4p[i]);
        }
        if x.iter().chain(&phi).any(|v| !v.is_finite()) {
            return Err(nf());
        }
        if step.is_multiple_of(cfg.renormalize_every) || step == n_transient {
            let logs = orthonormalize(N, k, &mut phi);
            if step > n_transient {
                for (s, l) in sums.iter_mut().zip(&logs) {
                    *s += l;
                }
                let span = (step - n_transient) as f64 * h;
                history.push((span, sums.iter().map(|s| s / span).collect()));
            }
        }
    }
    // the stretch since the last re-orthonormalization
    let logs = orthonormalize(N, k, &mut phi);
    let span = (n_steps - n_transient) as f64 * h;
    if !n_steps.is_multiple_of(cfg.renormalize_every) && n_steps > n_transient {
        for (s, l) in sums.iter_mut().zip(&logs) {
            *s += l;
        }
    }
    Ok(Lyapunov {
        exponents: sums.iter().map(|s| s / span).collect(),
        history,
    })
}

// ------------------------------------------------- two trajectories

/// How to estimate the largest exponent from two neighbouring trajectories
/// ([`two_trajectory`]).
#[derive(Clone, Debug, PartialEq)]
pub struct TwoTrajectoryConfig {
    /// Distance between the two states after each renormalization (the
    /// Euclidean norm of the state difference).
    pub separation: f64,
    /// Time both trajectories are advanced between renormalizations.
    pub segment: f64,
    /// Time the reference trajectory alone is advanced before the neighbour
    /// is placed and the averages start.
    pub transient: f64,
    /// Time averaged over, after the transient (rounded to whole segments).
    pub duration: f64,
}

/// The result of [`two_trajectory`].
#[derive(Clone, Debug, PartialEq)]
pub struct LargestExponent {
    /// The estimate at the end of the span averaged over: the last entry of
    /// `history` (`None` when not one segment was completed).
    pub exponent: Option<f64>,
    /// Time averaged over, from the end of the transient: the whole
    /// duration, or less when a run stopped.
    pub span: f64,
    /// The running estimate `(t, λ(t))` after every segment, t from the end
    /// of the transient: `λ(t) = S(t)/t`, `S(t)` the summed logarithms of
    /// the separation's growth per segment.
    pub history: Vec<(f64, f64)>,
    /// Why the averaging stopped before `duration` (a fall, a failed run),
    /// with the time from the start of the transient at which the segment
    /// that failed began.
    pub stopped: Option<(f64, String)>,
}

impl LargestExponent {
    /// The running estimate at the first recorded time `>= t` (`t` from
    /// the end of the transient; a tolerance of 1e-9 on the time), `None`
    /// past the span.
    pub fn at(&self, t: f64) -> Option<f64> {
        self.history
            .iter()
            .find(|(s, _)| *s >= t - 1e-9)
            .map(|(_, e)| *e)
    }

    /// The summed logarithm `S(t) = λ(t) t` (the separation's total growth
    /// `ln(d(t)/d0)` had it not been renormalized) at the first recorded
    /// time `>= t`.
    pub fn growth_at(&self, t: f64) -> Option<f64> {
        self.history
            .iter()
            .find(|(s, _)| *s >= t - 1e-9)
            .map(|(s, e)| e * s)
    }

    /// Two fits over the later part of the span, `t >= from_frac · span`,
    /// that tell a positive exponent from zero:
    ///
    /// * `growth_rate`: the least-squares slope of `S(t) = λ(t) t` against
    ///   `t`. For an exponentially growing separation it tends to the
    ///   exponent; for a separation that grows polynomially (neighbouring
    ///   regular, quasi-periodic orbits: zero exponent) `S` grows like
    ///   `ln t` and the slope falls to zero with the span.
    /// * `loglog_slope`: the least-squares slope of `ln λ(t)` against
    ///   `ln t` where `λ > 0`: about −1 when `λ` falls like 1/t (zero
    ///   exponent, `S` about constant), about 0 when it has converged to a
    ///   positive value.
    ///
    /// `None` with fewer than three points in that part.
    pub fn fits(&self, from_frac: f64) -> Option<ConvergenceFit> {
        let t0 = from_frac * self.span;
        let late: Vec<(f64, f64)> = self
            .history
            .iter()
            .copied()
            .filter(|(t, _)| *t >= t0 - 1e-9)
            .collect();
        let growth: Vec<(f64, f64)> = late.iter().map(|&(t, e)| (t, e * t)).collect();
        let logs: Vec<(f64, f64)> = late
            .iter()
            .filter(|(t, e)| *t > 0.0 && *e > 0.0)
            .map(|&(t, e)| (t.ln(), e.ln()))
            .collect();
        Some(ConvergenceFit {
            from: t0,
            growth_rate: slope(&growth)?,
            loglog_slope: slope(&logs),
        })
    }
}

/// See [`LargestExponent::fits`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConvergenceFit {
    /// Start of the fitted part (from the end of the transient).
    pub from: f64,
    /// Least-squares slope of `S(t) = λ(t) t` against `t`, 1/time.
    pub growth_rate: f64,
    /// Least-squares slope of `ln λ` against `ln t` (`None` when fewer
    /// than three estimates there are positive).
    pub loglog_slope: Option<f64>,
}

/// Least-squares slope through the points; `None` with fewer than three
/// or a degenerate abscissa.
fn slope(p: &[(f64, f64)]) -> Option<f64> {
    if p.len() < 3 {
        return None;
    }
    let n = p.len() as f64;
    let (mx, my) = p
        .iter()
        .fold((0.0, 0.0), |(a, b), &(x, y)| (a + x / n, b + y / n));
    let sxx: f64 = p.iter().map(|&(x, _)| (x - mx).powi(2)).sum();
    let sxy: f64 = p.iter().map(|&(x, y)| (x - mx) * (y - my)).sum();
    (sxx > 0.0 && sxy.is_finite()).then(|| sxy / sxx)
}

/// Why [`two_trajectory`] could not start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TwoTrajectoryError {
    /// A setting is out of range.
    #[error("{0}")]
    Config(String),
    /// The reference trajectory stopped during the transient.
    #[error("stopped in the transient: {0}")]
    Transient(String),
}

/// The largest Lyapunov exponent by the two-trajectory method, from the
/// flow alone: no Jacobian and no variational equations, so it covers
/// systems whose right-hand side jumps across a surface (the powered top's
/// torque band) as long as `advance` locates the jumps (events).
///
/// `advance(x, t)` is the state reached from `x` after time `t` (the flow
/// must not depend on the absolute time: each segment starts again from
/// `t = 0`), or why it stopped (a fall, a lost contact, a failed
/// integration). After the transient, the neighbour `x + separation ·
/// direction/|direction|` is placed; both are advanced a segment at a time,
/// the logarithm of the separation's growth is summed and the neighbour
/// pulled back along the difference to `separation` (Benettin's
/// renormalization for one vector). A segment that fails ends the
/// averaging there (`stopped`); the estimate so far is kept.
pub fn two_trajectory<const N: usize, E: std::fmt::Display>(
    mut advance: impl FnMut(&[f64; N], f64) -> Result<[f64; N], E>,
    x0: [f64; N],
    direction: &[f64; N],
    cfg: &TwoTrajectoryConfig,
) -> Result<LargestExponent, TwoTrajectoryError> {
    let ok = |v: f64| v.is_finite() && v > 0.0;
    if !(ok(cfg.separation) && ok(cfg.segment) && ok(cfg.duration)) {
        return Err(TwoTrajectoryError::Config(
            "separation, segment and duration must be positive".into(),
        ));
    }
    if !(cfg.transient.is_finite() && cfg.transient >= 0.0) {
        return Err(TwoTrajectoryError::Config(
            "the transient must not be negative".into(),
        ));
    }
    let norm = direction.iter().map(|v| v * v).sum::<f64>().sqrt();
    if !ok(norm) {
        return Err(TwoTrajectoryError::Config(
            "the direction must be finite and not zero".into(),
        ));
    }
    let n = (cfg.duration / cfg.segment).round().max(1.0);
    if n > MAX_SEGMENTS {
        return Err(TwoTrajectoryError::Config(format!(
            "{n:e} segments of {} s asked, at most {MAX_SEGMENTS:e}",
            cfg.segment
        )));
    }
    let n = n as usize;
    let d0 = cfg.separation;
    let mut x = if cfg.transient > 0.0 {
        advance(&x0, cfg.transient).map_err(|e| TwoTrajectoryError::Transient(e.to_string()))?
    } else {
        x0
    };
    let mut y: [f64; N] = std::array::from_fn(|i| x[i] + d0 * direction[i] / norm);
    let mut sum = 0.0;
    let mut history = Vec::with_capacity(n);
    let mut stopped = None;
    for k in 1..=n {
        let start = cfg.transient + (k - 1) as f64 * cfg.segment;
        let step = advance(&x, cfg.segment).and_then(|a| Ok((a, advance(&y, cfg.segment)?)));
        let (xa, ya) = match step {
            Ok(v) => v,
            Err(e) => {
                stopped = Some((start, e.to_string()));
                break;
            }
        };
        let d = (0..N).map(|i| (ya[i] - xa[i]).powi(2)).sum::<f64>().sqrt();
        if !(d.is_finite() && d > 0.0) {
            stopped = Some((
                start,
                format!("the separation became {d} (not finite and positive)"),
            ));
            break;
        }
        sum += (d / d0).ln();
        x = xa;
        y = std::array::from_fn(|i| x[i] + (ya[i] - x[i]) * d0 / d);
        let t = k as f64 * cfg.segment;
        history.push((t, sum / t));
    }
    Ok(LargestExponent {
        exponent: history.last().map(|h| h.1),
        span: history.last().map_or(0.0, |h| h.0),
        history,
        stopped,
    })
}

/// [`two_trajectory`] for the top, each segment a full simulation
/// ([`crate::simulate::simulate`] with `sim`: its model, parameters,
/// torque band and drag, integrator and tolerances; the band's edges are
/// located as events and the integration restarts there); a segment that
/// ends in a terminal event (a fall, a lost contact) stops the averaging.
pub fn top_two_trajectory<M: crate::models::TopModel + ?Sized>(
    model: &M,
    x0: [f64; 8],
    direction: &[f64; 8],
    sim: &crate::simulate::SimConfig,
    cfg: &TwoTrajectoryConfig,
) -> Result<LargestExponent, TwoTrajectoryError> {
    use crate::simulate::{End, SimConfig, simulate};
    let sim = SimConfig {
        output: crate::ode::Output::At(vec![]),
        energy: false,
        ..sim.clone()
    };
    two_trajectory(
        |x: &[f64; 8], t| -> Result<[f64; 8], String> {
            let tr = simulate(model, *x, t, &sim).map_err(|e| e.to_string())?;
            match tr.end {
                End::Finished => Ok(tr.x_end),
                End::Stopped(k) => Err(format!(
                    "{} at t = {:.3} s of the segment",
                    k.name(),
                    tr.t_end
                )),
            }
        },
        x0,
        direction,
        cfg,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(duration: f64) -> TwoTrajectoryConfig {
        TwoTrajectoryConfig {
            separation: 1e-8,
            segment: 0.1,
            transient: 1.0,
            duration,
        }
    }

    /// x' = diag(0.5, -1) x: the largest exponent is 0.5, from the first
    /// segment on (the flow is exact and linear, the separation aligns
    /// with the growing direction). About the origin, a fixed point: the
    /// reference stays there, so no separation is lost to round-off on a
    /// growing state.
    #[test]
    fn a_linear_saddle_has_its_growth_rate() {
        let flow = |x: &[f64; 2], t: f64| -> Result<[f64; 2], String> {
            Ok([x[0] * (0.5 * t).exp(), x[1] * (-t).exp()])
        };
        let l = two_trajectory(flow, [0.0, 0.0], &[1.0, 1.0], &cfg(50.0)).unwrap();
        assert!(l.stopped.is_none() && (l.span - 50.0).abs() < 1e-9);
        let e = l.exponent.unwrap();
        assert!((e - 0.5).abs() < 0.02, "{e}");
        let f = l.fits(0.5).unwrap();
        assert!((f.growth_rate - 0.5).abs() < 1e-6, "{f:?}");
        assert!(f.loglog_slope.unwrap().abs() < 0.05, "{f:?}");
    }

    /// A shear (x' = y, y' = 0): neighbours separate linearly, the exponent
    /// is zero and the estimate falls like ln t / t; S(t) = λ t grows like
    /// ln t only.
    #[test]
    fn a_shear_has_a_falling_estimate() {
        let flow =
            |x: &[f64; 2], t: f64| -> Result<[f64; 2], String> { Ok([x[0] + t * x[1], x[1]]) };
        let l = two_trajectory(flow, [0.0, 0.0], &[0.0, 1.0], &cfg(200.0)).unwrap();
        let e = l.exponent.unwrap();
        assert!(e > 0.0 && e < 0.03, "{e}");
        // ln(200)/200
        assert!((e - 200f64.ln() / 200.0).abs() < 5e-3, "{e}");
        let f = l.fits(0.5).unwrap();
        assert!(f.growth_rate.abs() < 0.01, "{f:?}");
        assert!(f.loglog_slope.unwrap() < -0.7, "{f:?}");
        assert!((l.at(100.0).unwrap() - l.history[999].1).abs() < 1e-15);
        assert!((l.growth_at(200.0).unwrap() - e * 200.0).abs() < 1e-9);
        assert!(l.at(201.0).is_none());
    }

    /// A run that stops ends the averaging there, the estimate so far kept;
    /// one that stops in the transient, or bad settings, are errors.
    #[test]
    fn stops_and_bad_settings() {
        let mut clock = 0.0;
        // the reference and the neighbour share the clock: it stops when
        // their total time passes 10
        let flow = |x: &[f64; 1], t: f64| -> Result<[f64; 1], String> {
            clock += t;
            if clock > 10.0 {
                Err("fell".into())
            } else {
                Ok([x[0] * (0.2 * t).exp()])
            }
        };
        let l = two_trajectory(flow, [0.0], &[1.0], &cfg(20.0)).unwrap();
        let (at, why) = l.stopped.clone().unwrap();
        assert_eq!(why, "fell");
        assert!((at - (1.0 + l.span)).abs() < 1e-9, "{at} {}", l.span);
        assert!(l.span > 4.0 && l.span < 5.0, "{}", l.span);
        assert!((l.exponent.unwrap() - 0.2).abs() < 1e-9);
        let never = |_: &[f64; 1], _: f64| -> Result<[f64; 1], String> { Err("no".into()) };
        assert!(matches!(
            two_trajectory(never, [1.0], &[1.0], &cfg(1.0)),
            Err(TwoTrajectoryError::Transient(_))
        ));
        let id = |x: &[f64; 1], _: f64| -> Result<[f64; 1], String> { Ok(*x) };
        for c in [
            TwoTrajectoryConfig {
                separation: 0.0,
                ..cfg(1.0)
            },
            TwoTrajectoryConfig {
                segment: f64::NAN,
                ..cfg(1.0)
            },
            TwoTrajectoryConfig {
                transient: -1.0,
                ..cfg(1.0)
            },
        ] {
            assert!(matches!(
                two_trajectory(id, [1.0], &[1.0], &c),
                Err(TwoTrajectoryError::Config(_))
            ));
        }
        assert!(two_trajectory(id, [1.0], &[0.0], &cfg(1.0)).is_err());
        // the neighbour falls onto the reference: stopped, not -inf
        let collapse = |_: &[f64; 1], _: f64| -> Result<[f64; 1], String> { Ok([0.0]) };
        let l = two_trajectory(collapse, [1.0], &[1.0], &cfg(1.0)).unwrap();
        assert!(l.exponent.is_none() && l.stopped.is_some());
    }
}
