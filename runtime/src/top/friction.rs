//! The sliding top under a smooth friction law, as an ordinary
//! [`System<N>`]: what runs the top in quaternion coordinates (the tippe
//! top turning over) on the generic driver, and the sliding top in the
//! paper's angles the same way.
//!
//! The sliding model (`kanegen_codegen::sliding`, either orientation) takes
//! the friction force at the contact as three inputs; here it is
//!
//! ```text
//! F = −μ Fn v_P / √(|v_P|² + v_ε²)
//! ```
//!
//! Coulomb's kinetic friction μ Fn against the slip v_P wherever the slip
//! is well above `v_ε`, turned smoothly to zero through `|v_P| = 0` (below
//! `v_ε` it is viscous, `−μ Fn v_P / v_ε`), so that one smooth ODE holds
//! through the whole run and no switch to rolling is needed: a slip that
//! dies away decays on the time scale `v_ε m / (μ Fn)`. The normal force Fn
//! is solved exactly as the Coulomb runs solve it
//! ([`crate::coulomb::solve_sliding`]: ẋ is affine in F, two evaluations).
//! [`crate::coulomb`] is the law with exact stick and slip (in either
//! orientation); this one is the same law regularised, as an ordinary
//! system.
//!
//! The wrapped system has the sliding model's state, parameters and
//! outputs, the single input τ, and one output more, `normal_force` (Fn,
//! dyne). A state where the surface would have to pull (Fn < 0) is reported
//! by that output, not prevented.

use kanegen_codegen::sliding::outputs as out;

use crate::coulomb::solve_sliding;
use crate::system::{OutputInfo, System, SystemInfo};

/// The smooth friction law's coefficients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmoothFriction {
    /// Kinetic coefficient μ (zero or positive).
    pub mu: f64,
    /// Slip speed `v_ε` below which the friction fades out linearly, cm/s
    /// (positive).
    pub v_eps: f64,
}

/// The sliding top (a system of `N` states whose last five are u1..u5,
/// with the inputs τ, fx, fy, fz) under [`SmoothFriction`]: a
/// [`System<N>`] with the one input τ.
#[derive(Debug)]
pub struct SmoothSliding<S> {
    /// The sliding model.
    pub inner: S,
    /// The law.
    pub law: SmoothFriction,
    /// The sliding model's number of outputs.
    n_outputs: usize,
}

/// Why a smooth sliding top could not be made.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum SmoothSlidingError {
    /// The coefficients are outside their domains.
    #[error("{0}")]
    Friction(String),
    /// The system is not a sliding top.
    #[error("`{0}` is not the sliding top's model (its inputs or outputs differ)")]
    Shape(String),
}

impl<S> SmoothSliding<S> {
    /// `inner` under `law`, after checking the coefficients (μ ≥ 0, v_ε >
    /// 0, both finite) and that `inner` has the sliding top's inputs and
    /// its outputs up to `slip_velocity`.
    pub fn new<const N: usize>(inner: S, law: SmoothFriction) -> Result<Self, SmoothSlidingError>
    where
        S: System<N>,
    {
        if !(law.mu >= 0.0 && law.mu.is_finite()) {
            return Err(SmoothSlidingError::Friction(format!(
                "mu = {} must be zero or positive",
                law.mu
            )));
        }
        if !(law.v_eps > 0.0 && law.v_eps.is_finite()) {
            return Err(SmoothSlidingError::Friction(format!(
                "v_eps = {} must be positive",
                law.v_eps
            )));
        }
        let info = inner.info();
        let inputs: Vec<&str> = info.inputs.iter().map(|q| q.name.as_str()).collect();
        let ok = inputs == kanegen_codegen::sliding::INPUT_NAMES
            && info.outputs.len() > out::SLIP_VELOCITY
            && info.outputs[out::NORMAL_FORCE_ROW].name == "normal_force_row"
            && info.outputs[out::SLIP_VELOCITY].name == "slip_velocity"
            && N >= 5;
        if !ok {
            return Err(SmoothSlidingError::Shape(info.name));
        }
        let n_outputs = info.outputs.len();
        Ok(SmoothSliding {
            inner,
            law,
            n_outputs,
        })
    }
}

impl<S> SmoothSliding<S> {
    /// The friction force and the normal force at `x` with torque `tau`:
    /// `([τ, fx, fy, fz], Fn, u̇1..u̇5)`.
    pub fn contact<const N: usize>(
        &self,
        x: &[f64; N],
        p: &[f64],
        tau: f64,
    ) -> ([f64; 4], f64, [f64; 5])
    where
        S: System<N>,
    {
        let inp0 = [tau, 0.0, 0.0, 0.0];
        let mut v = [0.0; 3];
        self.inner.output(out::SLIP_VELOCITY, x, p, &inp0, &mut v);
        let speed2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        let scale = -self.law.mu / (speed2 + self.law.v_eps * self.law.v_eps).sqrt();
        let k = v.map(|c| scale * c);
        let (ud, fnorm, _) = solve_sliding(&self.inner, x, p, tau, k);
        ([tau, fnorm * k[0], fnorm * k[1], fnorm * k[2]], fnorm, ud)
    }
}

impl<const N: usize, S: System<N>> System<N> for SmoothSliding<S> {
    fn info(&self) -> SystemInfo {
        let mut info = self.inner.info();
        info.name = format!("{}_smooth_friction", info.name);
        info.doc = format!(
            "{}, under the friction -mu Fn v_P / sqrt(|v_P|^2 + v_eps^2) (mu = {}, v_eps = {} cm/s)",
            info.doc, self.law.mu, self.law.v_eps
        );
        info.inputs.truncate(1);
        info.outputs.push(OutputInfo {
            name: "normal_force".into(),
            len: 1,
            doc: "the normal force Fn at the contact, dyne".into(),
        });
        info
    }

    fn xdot(&self, x: &[f64; N], p: &[f64], inp: &[f64]) -> [f64; N] {
        let tau = inp.first().copied().unwrap_or(0.0);
        let (_, _, ud) = self.contact(x, p, tau);
        // the kinematics do not depend on the friction
        let mut xd = self.inner.xdot(x, p, &[tau, 0.0, 0.0, 0.0]);
        xd[N - 5..].copy_from_slice(&ud);
        xd
    }

    fn mass_matrix(&self, x: &[f64; N], p: &[f64], inp: &[f64], o: &mut [f64]) {
        let tau = inp.first().copied().unwrap_or(0.0);
        self.inner.mass_matrix(x, p, &[tau, 0.0, 0.0, 0.0], o)
    }

    fn forcing(&self, x: &[f64; N], p: &[f64], inp: &[f64], o: &mut [f64]) {
        let tau = inp.first().copied().unwrap_or(0.0);
        let (f, _, _) = self.contact(x, p, tau);
        self.inner.forcing(x, p, &f, o)
    }

    fn output(&self, k: usize, x: &[f64; N], p: &[f64], inp: &[f64], o: &mut [f64]) {
        let tau = inp.first().copied().unwrap_or(0.0);
        let (f, fnorm, _) = self.contact(x, p, tau);
        let n_inner = self.n_outputs;
        if k < n_inner {
            self.inner.output(k, x, p, &f, o)
        } else if k == n_inner
            && let Some(v) = o.first_mut()
        {
            *v = fnorm;
        }
    }
}
