//! The rolling top as a Coulomb run reads it, in either orientation
//! ([`RollingTop`]): the paper's angles (any [`TopModel`], 8 states
//! q1..q5, u3, u4, u5) or quaternion coordinates (the model of
//! `kanegen_codegen::top::model_on_with(_, Orientation::Quaternion)`, 9
//! states q1, q2, e0..e3, w1, w2, w3), and the shape check of the
//! quaternion models a run is given.

use crate::contact::{ContactForce, contact_force, contact_force_from};
use crate::models::{
    ContactKinematics, SurfacePoint, TopModel, TopParams, diagnose, diagnose_with,
};
use crate::simulate::{SimError, tilt};
use crate::system::System;

/// What the Coulomb problem needs of the rolling top with `N` states (the
/// coordinates, then the three independent speeds).
pub(crate) trait RollingTop<const N: usize> {
    /// ẋ with the torque `tau` about the symmetry axis.
    fn xdot(&self, x: &[f64; N], p: &TopParams, tau: f64) -> [f64; N];
    /// u1 = q̇1, u2 = q̇2 from the rolling constraints.
    fn dependent_speeds(&self, x: &[f64; N], p: &TopParams) -> [f64; 2];
    /// The contact force for the independent speeds' rates `udot`.
    fn contact_force(&self, x: &[f64; N], p: &TopParams, udot: [f64; 3]) -> ContactForce;
    /// Whether the surface at (x, y) is within the range the contact is
    /// evaluated in.
    fn surface_in_range(&self, x: f64, y: f64) -> bool;
    /// Why ẋ is not finite at `x`.
    fn diagnose(&self, x: &[f64; N], p: &TopParams) -> String;
    /// cos of the tilt (d3·c3), as the fall event compares it.
    fn cos_tilt(&self, x: &[f64; N]) -> f64;
    /// The tilt, rad, as the fall event reports it.
    fn tilt(&self, x: &[f64; N]) -> f64;
    /// The length that turns the three rates of turn into their share of
    /// the slip speed (the tip's radius r1 for the top): the scale of
    /// the integration's error level in v_P (`CoulombProblem::slip_floor`).
    fn lever(&self, p: &TopParams) -> f64 {
        p.r1
    }
    /// The parameters as the sliding model takes them (the top's six).
    fn sliding_params(&self, p: &TopParams) -> Vec<f64> {
        p.as_array().to_vec()
    }
    /// The unit of the slip speed, as the events report it.
    fn speed_unit(&self) -> &'static str {
        "cm/s"
    }
}

/// A [`TopModel`] (the paper's angles) as a [`RollingTop`].
pub(crate) struct Angles<'a, M: ?Sized>(pub(crate) &'a M);

impl<M: TopModel + ?Sized> RollingTop<8> for Angles<'_, M> {
    fn xdot(&self, x: &[f64; 8], p: &TopParams, tau: f64) -> [f64; 8] {
        self.0.xdot(x, p, tau)
    }
    fn dependent_speeds(&self, x: &[f64; 8], p: &TopParams) -> [f64; 2] {
        self.0.dependent_speeds(x, p)
    }
    fn contact_force(&self, x: &[f64; 8], p: &TopParams, udot: [f64; 3]) -> ContactForce {
        contact_force(self.0, x, p, udot)
    }
    fn surface_in_range(&self, x: f64, y: f64) -> bool {
        self.0.surface(x, y).in_range()
    }
    fn diagnose(&self, x: &[f64; 8], p: &TopParams) -> String {
        diagnose(self.0, x, p).to_string()
    }
    fn cos_tilt(&self, x: &[f64; 8]) -> f64 {
        crate::math::cos(x[2]) * crate::math::cos(x[3])
    }
    fn tilt(&self, x: &[f64; 8]) -> f64 {
        tilt(x)
    }
}

/// The rolling top in quaternion coordinates (a [`System<9>`] of the
/// shape [`check_quaternion_models`] checks) as a [`RollingTop`].
pub(crate) struct Quaternion<'a, R: ?Sized>(pub(crate) &'a R);

/// The outputs of the rolling top's models, by index
/// (`kanegen_codegen::top::OUTPUT_NAMES`).
const DEPENDENT_SPEEDS: usize = 0;
const CONTACT: usize = 1;
const SURFACE: usize = 3;

impl<R: System<9> + ?Sized> Quaternion<'_, R> {
    fn surface(&self, x: f64, y: f64) -> SurfacePoint {
        // the surface depends on q1, q2 only
        let at = [x, y, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut o = [f64::NAN; 6];
        self.0
            .output(SURFACE, &at, &TopParams::paper().as_array(), &[0.0], &mut o);
        SurfacePoint::from_array(o)
    }
}

impl<R: System<9> + ?Sized> RollingTop<9> for Quaternion<'_, R> {
    fn xdot(&self, x: &[f64; 9], p: &TopParams, tau: f64) -> [f64; 9] {
        self.0.xdot(x, &p.as_array(), &[tau])
    }
    fn dependent_speeds(&self, x: &[f64; 9], p: &TopParams) -> [f64; 2] {
        let mut o = [f64::NAN; 2];
        self.0
            .output(DEPENDENT_SPEEDS, x, &p.as_array(), &[0.0], &mut o);
        o
    }
    fn contact_force(&self, x: &[f64; 9], p: &TopParams, udot: [f64; 3]) -> ContactForce {
        let mut o = [f64::NAN; 15];
        self.0.output(CONTACT, x, &p.as_array(), &[0.0], &mut o);
        contact_force_from(&ContactKinematics::from_array(o), p, udot)
    }
    fn surface_in_range(&self, x: f64, y: f64) -> bool {
        self.surface(x, y).in_range()
    }
    fn diagnose(&self, x: &[f64; 9], p: &TopParams) -> String {
        diagnose_with(
            x,
            || self.surface(x[0], x[1]),
            || {
                let mut m = [f64::NAN; 9];
                self.0.mass_matrix(x, &p.as_array(), &[0.0], &mut m);
                [[m[0], m[1], m[2]], [m[3], m[4], m[5]], [m[6], m[7], m[8]]]
            },
        )
        .to_string()
    }
    fn cos_tilt(&self, x: &[f64; 9]) -> f64 {
        cos_tilt_of(&[x[2], x[3], x[4], x[5]])
    }
    fn tilt(&self, x: &[f64; 9]) -> f64 {
        self.cos_tilt(x).clamp(-1.0, 1.0).acos()
    }
}

/// d3·c3 of the orientation with Euler parameters `e` (any norm but zero:
/// the direction cosines are those of e/|e|).
pub(crate) fn cos_tilt_of(e: &[f64; 4]) -> f64 {
    let [e0, e1, e2, e3] = *e;
    (e0 * e0 - e1 * e1 - e2 * e2 + e3 * e3) / (e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3)
}

/// The rolling top's state names in quaternion coordinates.
pub const ROLLING_QUATERNION_STATE: [&str; 9] =
    ["q1", "q2", "e0", "e1", "e2", "e3", "w1", "w2", "w3"];

/// The sliding top's state names in quaternion coordinates.
pub const SLIDING_QUATERNION_STATE: [&str; 11] = [
    "q1", "q2", "e0", "e1", "e2", "e3", "u1", "u2", "w1", "w2", "w3",
];

/// The sliding top's outputs a Coulomb run reads, by index
/// (`kanegen_codegen::sliding::outputs`), with their sizes.
const SLIDING_OUTPUTS: [(&str, usize); 6] = [
    ("normal_force_row", 6),
    ("slip_velocity", 3),
    ("slip_rate", 18),
    ("normal", 3),
    ("spin", 1),
    ("energy", 1),
];

/// Checks that `rolling` and `sliding` are the rolling and the sliding top
/// in quaternion coordinates: their states, parameters and inputs, and the
/// outputs a Coulomb run reads, in order; the first difference, as
/// [`SimError::Invalid`].
pub fn check_quaternion_models<R: System<9> + ?Sized, S: System<11> + ?Sized>(
    rolling: &R,
    sliding: &S,
) -> Result<(), SimError> {
    use kanegen_codegen::top::{OUTPUT_NAMES, OUTPUT_SIZES, PARAM_NAMES};
    let differ = |name: &str, what: &str, got: String, want: String| {
        Err(SimError::Invalid(format!(
            "`{name}` is not the {what}: {got}, the model's {want}"
        )))
    };
    let check = |info: crate::system::SystemInfo,
                 what: &str,
                 state: &[&str],
                 inputs: &[&str],
                 outputs: &[(&str, usize)]|
     -> Result<(), SimError> {
        let got: Vec<&str> = info.state.iter().map(String::as_str).collect();
        if got != state {
            return differ(
                &info.name,
                what,
                format!("its states are {got:?}"),
                format!("{state:?}"),
            );
        }
        let got: Vec<&str> = info.params.iter().map(|q| q.name.as_str()).collect();
        if got != PARAM_NAMES {
            return differ(
                &info.name,
                what,
                format!("its parameters are {got:?}"),
                format!("{PARAM_NAMES:?}"),
            );
        }
        let got: Vec<&str> = info.inputs.iter().map(|q| q.name.as_str()).collect();
        if got != inputs {
            return differ(
                &info.name,
                what,
                format!("its inputs are {got:?}"),
                format!("{inputs:?}"),
            );
        }
        let got: Vec<(&str, usize)> = info
            .outputs
            .iter()
            .map(|o| (o.name.as_str(), o.len))
            .collect();
        if got.len() < outputs.len() || got[..outputs.len()] != *outputs {
            return differ(
                &info.name,
                what,
                format!("its outputs are {got:?}"),
                format!("begin {outputs:?}"),
            );
        }
        Ok(())
    };
    let top_outputs: Vec<(&str, usize)> = OUTPUT_NAMES.into_iter().zip(OUTPUT_SIZES).collect();
    check(
        rolling.info(),
        "rolling top in quaternion coordinates",
        &ROLLING_QUATERNION_STATE,
        &kanegen_codegen::top::INPUT_NAMES,
        &top_outputs,
    )?;
    check(
        sliding.info(),
        "sliding top in quaternion coordinates",
        &SLIDING_QUATERNION_STATE,
        &kanegen_codegen::sliding::INPUT_NAMES,
        &SLIDING_OUTPUTS,
    )
}
