//! Coulomb's law at the tip: the coefficients ([`Friction`]) and their
//! domains, the static limit's hysteresis, and the sliding top under
//! kinetic friction `F = Fn k`, whose normal force is solved exactly
//! ([`solve_sliding`]; see "The normal force while sliding" in the
//! module documentation of [`crate::coulomb`]).

use kanegen_codegen::sliding::outputs as out;

use crate::system::System;

/// Relative hysteresis of the static limit: rolling turns to sliding where
/// the friction it needs passes μs (1 + δ) Fn, and a stopped slip rolls
/// again if rolling needs less than that. Without it, with μk = μs a slip
/// that dies away leaves rolling needing exactly μs Fn, which rounding puts
/// either side of the limit: the contact switched 50 times in 1e-9 s
/// (powered Case 1 with μs = μk = 0.15). Like the torque band's 1e-9 cm, far
/// below anything a friction coefficient means.
pub const FRICTION_HYSTERESIS: f64 = 1e-6;

/// Coulomb's friction coefficients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Friction {
    /// Static coefficient μs: rolling holds while Ff ≤ μs Fn.
    pub mu_s: f64,
    /// Kinetic coefficient μk: sliding friction is μk Fn.
    pub mu_k: f64,
}

/// The static coefficient's domain: positive.
pub const MU_S_DOMAIN: crate::Domain = crate::Domain::Positive;

/// The kinetic coefficient's domain for the static coefficient `mu_s`:
/// from 0 to `mu_s` (kinetic friction above static lets no slip start
/// consistently).
pub fn mu_k_domain(mu_s: f64) -> crate::Domain {
    crate::Domain::Closed(0.0, mu_s)
}

/// Checks `mu_s` alone (a run that never slides takes no `mu_k`).
pub fn check_mu_s(mu_s: f64) -> Result<(), crate::ParamError> {
    crate::system::check_value("mu_s", MU_S_DOMAIN, mu_s)
}

impl Friction {
    /// Checks the coefficients: `mu_s` positive, `mu_k` from 0 to `mu_s`;
    /// the first one outside, by name (`mu_s = -1 is outside its domain
    /// (positive)`).
    pub fn check(&self) -> Result<(), crate::ParamError> {
        check_mu_s(self.mu_s)?;
        crate::system::check_value("mu_k", mu_k_domain(self.mu_s), self.mu_k)
    }
}

/// The sliding top's u̇1..u̇5 and Fn at `x10` with the friction force
/// `Fn k` at the contact (k on C's basis; see the module documentation),
/// and ω·d3: `(u̇, Fn, ω·d3)`. Any orientation: the five speeds are the
/// state's last five (N = 10 in the paper's angles, 11 in quaternion
/// coordinates).
pub fn solve_sliding<const N: usize, S: System<N> + ?Sized>(
    s: &S,
    x10: &[f64; N],
    p: &[f64],
    tau: f64,
    k: [f64; 3],
) -> ([f64; 5], f64, f64) {
    let (xd, fnorm, spin) = solve_sliding_xdot(s, x10, p, tau, k);
    (std::array::from_fn(|i| xd[N - 5 + i]), fnorm, spin)
}

/// [`solve_sliding`] with the whole ẋ: the coordinates' rates (which do
/// not depend on the friction: q̇ = u in the paper's angles, the Euler
/// parameters' ė = ½ E(e) w in quaternion coordinates) followed by
/// u̇1..u̇5, then Fn and ω·d3.
pub fn solve_sliding_xdot<const N: usize, S: System<N> + ?Sized>(
    s: &S,
    x: &[f64; N],
    p: &[f64],
    tau: f64,
    k: [f64; 3],
) -> ([f64; N], f64, f64) {
    let inp0 = [tau, 0.0, 0.0, 0.0];
    let o = N - 5;
    let r =
        |row: &[f64; 6], xd: &[f64; N]| (0..5).map(|i| row[i] * xd[o + i]).sum::<f64>() - row[5];
    let xd0 = s.xdot(x, p, &inp0);
    let mut row0 = [0.0; 6];
    s.output(out::NORMAL_FORCE_ROW, x, p, &inp0, &mut row0);
    let r0 = r(&row0, &xd0);
    let (fnorm, xd) = if k == [0.0; 3] {
        // frictionless: the second evaluation would repeat the first
        (r0, xd0)
    } else {
        let inp1 = [tau, k[0], k[1], k[2]];
        let xd1 = s.xdot(x, p, &inp1);
        let mut row1 = [0.0; 6];
        s.output(out::NORMAL_FORCE_ROW, x, p, &inp1, &mut row1);
        let r1 = r(&row1, &xd1);
        let fnorm = r0 / (1.0 - (r1 - r0));
        let mut xd = xd0;
        for (v, (a, b)) in xd[o..].iter_mut().zip(xd0[o..].iter().zip(&xd1[o..])) {
            *v = a + fnorm * (b - a);
        }
        (fnorm, xd)
    };
    let mut spin = [0.0];
    s.output(out::SPIN, x, p, &inp0, &mut spin);
    (xd, fnorm, spin[0])
}
