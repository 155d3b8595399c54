//! Kane and Levinson's rattleback under Coulomb friction: the rolling
//! rattleback (`kanegen_codegen::rattleback::model`, 9 states e0..e3, x,
//! y, w1, w2, w3) and the sliding one
//! (`kanegen_codegen::rattleback::sliding_model`, 11 states e0..e3, x, y,
//! vx, vy, w1, w2, w3) as the two modes of the same [`CoulombProblem`]
//! the top runs in: the coordinates first, G's horizontal velocity
//! (u1, u2 of the top: dependent while rolling, independent while sliding)
//! next, the three rates of turn last, so the switches map the state as
//! for the top in quaternion coordinates (carrier of 13 numbers).
//!
//! What differs from the top is read through [`RollingTop`]: the
//! parameters (the rattleback's ten, SI units), the lever of the rates of
//! turn in the slip speed (the longest semi-axis `a`), the fall (none: the
//! ellipsoid's lowest point is defined in every orientation; the tilt
//! reported is b3's from the downward vertical), and the contact force the
//! rolling rattleback needs, which its model does not give: from the
//! sliding model at the same state (v_P = 0) and the rolling model's ẇ,
//! G's horizontal acceleration is the one that keeps v_P at zero (the
//! sliding model's `slip_rate`), the friction is M times it (the only
//! horizontal force on the body), and the normal force is the auxiliary
//! speed's row at those accelerations. The sliding model's inputs (τ, fx,
//! fy: friction in the plane) and outputs (the builder puts
//! `configuration_residual` first) are mapped to the sliding top's by
//! name ([`SlidingRattleback`]).
//!
//! Units: m, kg, s, N; the slip speed in m/s; the drive's work stays 0
//! (no torque is applied: τ = 0).

use kanegen_codegen::rattleback::{SLIDING_INPUT_NAMES, SLIDING_OUTPUTS, SLIDING_STATE_NAMES};
use kanegen_codegen::sliding::outputs as out;

use super::law::Friction;
use super::problem::rolling_of;
use super::rolling::{RollingTop, cos_tilt_of};
use super::run::run;
use super::{CARRIER_QUATERNION, CoulombRow, CoulombTrajectory, RESOLVE_FROM_FLOOR};
use crate::contact::ContactForce;
use crate::driver::DriveConfig;
use crate::models::TopParams;
use crate::simulate::{ModelKind, NO_FALL_LIMIT, SimConfig, SimError};
use crate::system::{System, SystemInfo};

/// The rolling rattleback's state names.
pub const ROLLING_RATTLEBACK_STATE: [&str; 9] =
    ["e0", "e1", "e2", "e3", "x", "y", "w1", "w2", "w3"];

/// The sliding rattleback's state names (G's horizontal velocity vx, vy in
/// the slots of the top's u1, u2).
pub const SLIDING_RATTLEBACK_STATE: [&str; 11] = SLIDING_STATE_NAMES;

/// The sliding rattleback as the sliding top's interface: inputs τ, fx,
/// fy, fz (fz, the friction's vertical component, must be zero: the slip
/// velocity has none, so Coulomb's law gives none; a nonzero fz makes ẋ
/// NaN) and the first six outputs in the sliding top's order
/// (`kanegen_codegen::sliding::outputs`), found by name.
pub struct SlidingRattleback<'a, S: ?Sized> {
    inner: &'a S,
    /// The model's index of each of the sliding top's six outputs, then of
    /// `configuration_residual`.
    map: [usize; 7],
}

/// The sliding top's outputs a Coulomb run reads, in its order.
const TOP_OUTPUTS: [&str; 6] = [
    "normal_force_row",
    "slip_velocity",
    "slip_rate",
    "normal",
    "spin",
    "energy",
];

/// The index of [`SlidingRattleback`]'s `configuration_residual` (after
/// the six of the sliding top).
pub const RESIDUAL: usize = 6;

impl<'a, S: System<11> + ?Sized> SlidingRattleback<'a, S> {
    /// The view of `sliding`, checked to be the sliding rattleback (its
    /// states, inputs, and outputs by name and size).
    pub fn new(sliding: &'a S) -> Result<Self, SimError> {
        let info = sliding.info();
        let state: Vec<&str> = info.state.iter().map(String::as_str).collect();
        if state != SLIDING_STATE_NAMES {
            return Err(not_the(
                &info,
                "sliding",
                format!("its states are {state:?}"),
            ));
        }
        let inputs: Vec<&str> = info.inputs.iter().map(|q| q.name.as_str()).collect();
        if inputs != SLIDING_INPUT_NAMES {
            return Err(not_the(
                &info,
                "sliding",
                format!("its inputs are {inputs:?}"),
            ));
        }
        let mut map = [0; 7];
        for (k, name) in TOP_OUTPUTS
            .iter()
            .chain(["configuration_residual"].iter())
            .enumerate()
        {
            let want = SLIDING_OUTPUTS
                .iter()
                .find(|(n, _)| n == name)
                .map_or(0, |(_, len)| *len);
            match info.outputs.iter().position(|o| o.name == *name) {
                Some(i) if info.outputs[i].len == want => map[k] = i,
                _ => {
                    return Err(not_the(
                        &info,
                        "sliding",
                        format!("it has no output `{name}` of {want} values"),
                    ));
                }
            }
        }
        Ok(SlidingRattleback {
            inner: sliding,
            map,
        })
    }
}

/// The error for a model that is not the rolling or sliding rattleback.
fn not_the(info: &SystemInfo, what: &str, why: String) -> SimError {
    SimError::Invalid(format!(
        "`{}` is not the {what} rattleback: {why}",
        info.name
    ))
}

/// The inputs of the sliding rattleback from the sliding top's (τ, fx, fy,
/// fz), or `None` where fz is not zero.
fn plane_inputs(inp: &[f64]) -> Option<[f64; 3]> {
    match inp {
        [tau, fx, fy, fz] if *fz == 0.0 => Some([*tau, *fx, *fy]),
        _ => None,
    }
}

impl<S: System<11> + ?Sized> System<11> for SlidingRattleback<'_, S> {
    fn info(&self) -> SystemInfo {
        self.inner.info()
    }
    fn xdot(&self, x: &[f64; 11], p: &[f64], inp: &[f64]) -> [f64; 11] {
        match plane_inputs(inp) {
            Some(i) => self.inner.xdot(x, p, &i),
            None => [f64::NAN; 11],
        }
    }
    fn mass_matrix(&self, x: &[f64; 11], p: &[f64], inp: &[f64], out: &mut [f64]) {
        match plane_inputs(inp) {
            Some(i) => self.inner.mass_matrix(x, p, &i, out),
            None => out.fill(f64::NAN),
        }
    }
    fn forcing(&self, x: &[f64; 11], p: &[f64], inp: &[f64], out: &mut [f64]) {
        match plane_inputs(inp) {
            Some(i) => self.inner.forcing(x, p, &i, out),
            None => out.fill(f64::NAN),
        }
    }
    fn output(&self, k: usize, x: &[f64; 11], p: &[f64], inp: &[f64], out: &mut [f64]) {
        match (plane_inputs(inp), self.map.get(k)) {
            (Some(i), Some(&m)) => self.inner.output(m, x, p, &i, out),
            _ => out.fill(f64::NAN),
        }
    }
}

/// The rolling rattleback as a [`RollingTop`], with the sliding model that
/// gives its contact force and its parameters.
pub(super) struct Rattleback<'a, R: ?Sized, S: ?Sized> {
    rolling: &'a R,
    sliding: &'a SlidingRattleback<'a, S>,
    p: Vec<f64>,
    /// Index of the mass M in `p`.
    mass: usize,
    /// The longest semi-axis.
    lever: f64,
}

impl<R: System<9> + ?Sized, S: System<11> + ?Sized> Rattleback<'_, R, S> {
    fn sliding_state(&self, x: &[f64; 9]) -> [f64; 11] {
        let d = self.dependent_speeds(x, &TopParams::paper());
        [
            x[0], x[1], x[2], x[3], x[4], x[5], d[0], d[1], x[6], x[7], x[8],
        ]
    }
}

impl<R: System<9> + ?Sized, S: System<11> + ?Sized> RollingTop<9> for Rattleback<'_, R, S> {
    fn xdot(&self, x: &[f64; 9], _p: &TopParams, _tau: f64) -> [f64; 9] {
        self.rolling.xdot(x, &self.p, &[])
    }
    /// G's horizontal velocity: the rolling model's ẋ, ẏ.
    fn dependent_speeds(&self, x: &[f64; 9], _p: &TopParams) -> [f64; 2] {
        let xd = self.rolling.xdot(x, &self.p, &[]);
        [xd[4], xd[5]]
    }
    fn contact_force(&self, x: &[f64; 9], _p: &TopParams, udot: [f64; 3]) -> ContactForce {
        let xs = self.sliding_state(x);
        let zero = [0.0; 4];
        let mut sr = [f64::NAN; 18];
        self.sliding
            .output(out::SLIP_RATE, &xs, &self.p, &zero, &mut sr);
        // v̇_P = sr0 + J (v̇x, v̇y, ẇ) = 0 for the two horizontal components:
        // (J_vx J_vy) (v̇x, v̇y) = −(sr0 + J_w ẇ), by Cramer's rule
        let rest: [f64; 2] = std::array::from_fn(|c| {
            -(sr[c]
                + (0..3)
                    .map(|r| sr[3 + 3 * (r + 2) + c] * udot[r])
                    .sum::<f64>())
        });
        let (m11, m12, m21, m22) = (sr[3], sr[6], sr[4], sr[7]);
        let det = m11 * m22 - m12 * m21;
        let a = [
            (rest[0] * m22 - m12 * rest[1]) / det,
            (m11 * rest[1] - rest[0] * m21) / det,
        ];
        let m = self.p[self.mass];
        let f = [m * a[0], m * a[1]];
        let inp = [0.0, f[0], f[1], 0.0];
        let mut row = [f64::NAN; 6];
        self.sliding
            .output(out::NORMAL_FORCE_ROW, &xs, &self.p, &inp, &mut row);
        let ud = [a[0], a[1], udot[0], udot[1], udot[2]];
        let normal = (0..5).map(|s| row[s] * ud[s]).sum::<f64>() - row[5];
        ContactForce {
            z: [f[0], f[1], -normal],
            normal,
            friction: f[0].hypot(f[1]),
        }
    }
    fn surface_in_range(&self, _x: f64, _y: f64) -> bool {
        true
    }
    fn diagnose(&self, x: &[f64; 9], _p: &TopParams) -> String {
        if !x.iter().all(|v| v.is_finite()) {
            "the state is not finite".into()
        } else if x[..4].iter().all(|v| *v == 0.0) {
            "the Euler parameters e0..e3 are all zero (no orientation)".into()
        } else if !crate::system::mass_matrix_positive_definite(self.rolling, x, &self.p, &[]) {
            "the mass matrix is not positive definite".into()
        } else {
            "the rattleback's equations are not finite at this state".into()
        }
    }
    fn cos_tilt(&self, x: &[f64; 9]) -> f64 {
        cos_tilt_of(&[x[0], x[1], x[2], x[3]])
    }
    fn tilt(&self, x: &[f64; 9]) -> f64 {
        self.cos_tilt(x).clamp(-1.0, 1.0).acos()
    }
    fn lever(&self, _p: &TopParams) -> f64 {
        self.lever
    }
    fn sliding_params(&self, _p: &TopParams) -> Vec<f64> {
        self.p.clone()
    }
    fn speed_unit(&self) -> &'static str {
        "m/s"
    }
}

/// Checks that `rolling` is the rolling rattleback with the sliding one's
/// parameters, and `p` a value for each.
fn check_rolling<R: System<9> + ?Sized>(
    rolling: &R,
    sliding: &SystemInfo,
    p: &[f64],
) -> Result<(), SimError> {
    let info = rolling.info();
    let state: Vec<&str> = info.state.iter().map(String::as_str).collect();
    if state != ROLLING_RATTLEBACK_STATE {
        return Err(not_the(
            &info,
            "rolling",
            format!("its states are {state:?}"),
        ));
    }
    if !info.inputs.is_empty() {
        return Err(not_the(&info, "rolling", "it has inputs".into()));
    }
    let names =
        |i: &SystemInfo| -> Vec<String> { i.params.iter().map(|q| q.name.clone()).collect() };
    if names(&info) != names(sliding) {
        return Err(SimError::Invalid(format!(
            "the rolling and the sliding rattleback's parameters differ: {:?} and {:?}",
            names(&info),
            names(sliding)
        )));
    }
    if p.len() != info.params.len() {
        return Err(SimError::Invalid(format!(
            "expected {} parameters ({}), got {}",
            info.params.len(),
            names(&info).join(", "),
            p.len()
        )));
    }
    for (q, v) in info.params.iter().zip(p) {
        crate::system::check_value(&q.name, q.domain, *v)
            .map_err(|e| SimError::Invalid(e.to_string()))?;
    }
    Ok(())
}

/// Runs the rattleback with Coulomb friction from `x0` (the sliding
/// rattleback's state e0..e3, x, y, vx, vy, w1, w2, w3: with vx, vy those
/// of rolling, or not, in which case it starts sliding) over
/// `[0, duration]`, with the parameters `p` (in the models' order: a, b,
/// c, h, M, A, B, C, D, g) and the integrator settings `drive`. The same
/// problem as the top's ([`super::simulate_coulomb_quaternion`]): rolling
/// while the friction rolling needs is within μs Fn (rows with `sliding`
/// false, vx, vy from the rolling constraint), sliding with friction
/// −μk Fn v_P/|v_P| otherwise, exact switches; no torque (W_drive = 0),
/// no fall limit, loss of contact (Fn < 0) ends the run; E = E0 −
/// W_friction. Rows in SI units (slip speed m/s, forces N, energy J).
#[allow(clippy::too_many_arguments)]
pub fn simulate_coulomb_rattleback<R: System<9> + ?Sized, S: System<11> + ?Sized>(
    rolling: &R,
    sliding: &S,
    p: &[f64],
    x0: [f64; 11],
    duration: f64,
    drive: &DriveConfig,
    friction: Friction,
    sink: &mut dyn FnMut(CoulombRow<11>),
) -> Result<CoulombTrajectory<11, CARRIER_QUATERNION>, SimError> {
    let view = SlidingRattleback::new(sliding)?;
    let info = sliding.info();
    check_rolling(rolling, &info, p)?;
    if x0[..4].iter().all(|v| *v == 0.0) {
        return Err(SimError::Invalid(
            "the Euler parameters e0..e3 of the initial state are all zero (no orientation)".into(),
        ));
    }
    let index = |name: &str| info.params.iter().position(|q| q.name == name);
    let (Some(mass), Some(ia), Some(ib), Some(ic)) =
        (index("M"), index("a"), index("b"), index("c"))
    else {
        return Err(not_the(
            &info,
            "sliding",
            "its parameters lack M, a, b or c".into(),
        ));
    };
    let client = Rattleback {
        rolling,
        sliding: &view,
        p: p.to_vec(),
        mass,
        lever: p[ia].max(p[ib]).max(p[ic]),
    };
    let cfg = SimConfig {
        model: ModelKind::Full,
        params: TopParams::paper(),
        powered: None,
        method: drive.method,
        rtol: drive.rtol,
        atol: drive.atol,
        output: drive.output.clone(),
        fall_limit_deg: NO_FALL_LIMIT,
        mu_s: friction.mu_s,
        slip_terminal: false,
        max_steps: drive.max_steps,
        energy: true,
    };
    run::<9, 11, CARRIER_QUATERNION, _, _>(
        client,
        &view,
        x0,
        duration,
        &cfg,
        friction,
        RESOLVE_FROM_FLOOR,
        sink,
    )
}

/// [`simulate_coulomb_rattleback`] collecting the rows.
pub fn simulate_coulomb_rattleback_rows<R: System<9> + ?Sized, S: System<11> + ?Sized>(
    rolling: &R,
    sliding: &S,
    p: &[f64],
    x0: [f64; 11],
    duration: f64,
    drive: &DriveConfig,
    friction: Friction,
) -> Result<CoulombTrajectory<11, CARRIER_QUATERNION>, SimError> {
    let mut rows = Vec::new();
    let mut tr = simulate_coulomb_rattleback(
        rolling,
        sliding,
        p,
        x0,
        duration,
        drive,
        friction,
        &mut |r| rows.push(r),
    )?;
    tr.rows = rows;
    Ok(tr)
}

/// The sliding rattleback's 11-number state of the rolling one's `x9`
/// (e0..e3, x, y, w1, w2, w3): vx, vy from the rolling constraint.
pub fn rolling_to_sliding_state_rattleback<R: System<9> + ?Sized>(
    rolling: &R,
    x9: &[f64; 9],
    p: &[f64],
) -> [f64; 11] {
    let xd = rolling.xdot(x9, p, &[]);
    [
        x9[0], x9[1], x9[2], x9[3], x9[4], x9[5], xd[4], xd[5], x9[6], x9[7], x9[8],
    ]
}

/// The rolling rattleback's state of the sliding one's `x11` (vx, vy
/// dropped).
pub fn sliding_to_rolling_state_rattleback(x11: &[f64; 11]) -> [f64; 9] {
    rolling_of(x11)
}

/// The spin (the upward vertical component of ω, rad/s) and the unit
/// norm's residual `e·e − 1` of the sliding rattleback's state `x`, from
/// the model's own outputs (the columns a Coulomb run's CSV adds).
pub fn rattleback_spin_and_residual<S: System<11> + ?Sized>(
    sliding: &SlidingRattleback<'_, S>,
    x: &[f64; 11],
    p: &[f64],
) -> [f64; 2] {
    let (mut s, mut r) = ([f64::NAN], [f64::NAN]);
    sliding.output(out::SPIN, x, p, &[0.0; 4], &mut s);
    sliding.output(RESIDUAL, x, p, &[0.0; 4], &mut r);
    [s[0], r[0]]
}

#[cfg(test)]
mod tests {
    use super::{Rattleback, RollingTop, SlidingRattleback};
    use crate::TapeSystem;
    use crate::models::TopParams;
    use crate::system::System;
    use kanegen_codegen::rattleback;

    /// The contact force the rolling rattleback needs, put into the sliding
    /// one as its friction input at the same state (v_P = 0), gives the
    /// rolling model's ẇ (to 1e-10 relative) and no slip acceleration, along
    /// a rolling run's states; its normal force is the sliding model's
    /// (the row at those accelerations).
    #[test]
    fn the_rolling_contact_force_makes_the_sliding_model_roll() {
        let rm = rattleback::model().unwrap();
        let p = rm.defaults();
        let rolling = TapeSystem::<9>::new(&rm).unwrap();
        let sliding = TapeSystem::<11>::new(&rattleback::sliding_model().unwrap()).unwrap();
        let view = SlidingRattleback::new(&sliding).unwrap();
        let client = Rattleback {
            rolling: &rolling,
            sliding: &view,
            p: p.clone(),
            mass: 4,
            lever: 0.2,
        };
        let tp = TopParams::paper();
        // a crude rolling trajectory (RK4, 1e-3 s): states to test at
        let mut x = rattleback::initial_state();
        let mut checked = 0;
        for step in 0..1500 {
            if step % 100 == 0 {
                let xd = client.xdot(&x, &tp, 0.0);
                let c = client.contact_force(&x, &tp, [xd[6], xd[7], xd[8]]);
                assert!(c.normal > 0.0 && c.friction > 0.0, "{c:?}");
                let xs = client.sliding_state(&x);
                let sd = view.xdot(&xs, &p, &[0.0, c.z[0], c.z[1], 0.0]);
                for k in 0..3 {
                    let (a, b) = (sd[8 + k], xd[6 + k]);
                    assert!(
                        (a - b).abs() < 1e-10 * b.abs().max(1.0),
                        "step {step} w{}': {a} vs {b}",
                        k + 1
                    );
                }
                let a =
                    super::super::slip_rate(&view, &xs, &p, &[sd[6], sd[7], sd[8], sd[9], sd[10]]);
                assert!(a.iter().all(|v| v.abs() < 1e-10), "{a:?}");
                let (_, fnorm, _) = super::super::solve_sliding(
                    &view,
                    &xs,
                    &p,
                    0.0,
                    [c.z[0] / c.normal, c.z[1] / c.normal, 0.0],
                );
                assert!(
                    (fnorm - c.normal).abs() < 1e-10 * c.normal,
                    "{fnorm} vs {}",
                    c.normal
                );
                checked += 1;
            }
            let h = 1e-3;
            let f = |y: &[f64; 9]| client.xdot(y, &tp, 0.0);
            let add = |y: &[f64; 9], k: &[f64; 9], c: f64| -> [f64; 9] {
                std::array::from_fn(|i| y[i] + c * h * k[i])
            };
            let k1 = f(&x);
            let k2 = f(&add(&x, &k1, 0.5));
            let k3 = f(&add(&x, &k2, 0.5));
            let k4 = f(&add(&x, &k3, 1.0));
            x = std::array::from_fn(|i| {
                x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
        }
        assert_eq!(checked, 15);
    }
}
