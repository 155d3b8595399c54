//! The contact force on the tip and the rolling check of section 6.
//!
//! Newton's second law for the whole top, `m a_M = Z − m g c₃`, gives the
//! contact force at P: `Z = m (a_M + g c₃)`, with `a_M = a₀ + Σ vᵣ u̇ᵣ` (the
//! generated remainder acceleration and partial velocities of M). Then
//! `Fn = Z·n` along the outward surface normal and `Ff = |Z − Fn n|` in the
//! tangent plane. The paper's printed eqs. (55)-(56) carry the opposite sign
//! on `m a`; see docs/contact-force.md.

use crate::models::{ContactKinematics, TopModel, TopParams};

/// The contact force at one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactForce {
    /// Z on C's basis, dyne.
    pub z: [f64; 3],
    /// Normal component Fn = Z·n (positive: pressing), dyne.
    pub normal: f64,
    /// Friction magnitude Ff = |Z − Fn n|, dyne.
    pub friction: f64,
}

impl ContactForce {
    /// Ff / Fn (infinite if Fn ≤ 0).
    pub fn ratio(&self) -> f64 {
        if self.normal > 0.0 {
            self.friction / self.normal
        } else {
            f64::INFINITY
        }
    }
}

/// The contact force at state `x` given the speeds' derivatives `udot`
/// (u̇3, u̇4, u̇5).
pub fn contact_force<M: TopModel + ?Sized>(
    model: &M,
    x: &[f64; 8],
    p: &TopParams,
    udot: [f64; 3],
) -> ContactForce {
    contact_force_from(&model.contact(x, p), p, udot)
}

/// The contact force from the contact kinematics `k` of a state (the
/// `contact` output of a top in either orientation) and the independent
/// speeds' derivatives `udot` (u̇3, u̇4, u̇5, or ẇ1, ẇ2, ẇ3 in quaternion
/// coordinates: the speeds `k`'s partial velocities are for).
pub fn contact_force_from(k: &ContactKinematics, p: &TopParams, udot: [f64; 3]) -> ContactForce {
    let v = &k.partial_velocity;
    let a = |i: usize| k.accel0[i] + v[0][i] * udot[0] + v[1][i] * udot[1] + v[2][i] * udot[2];
    let z = [p.m * a(0), p.m * a(1), p.m * a(2) + p.m * p.g];
    let n = k.normal;
    let fnorm = z[0] * n[0] + z[1] * n[1] + z[2] * n[2];
    let t = [
        z[0] - fnorm * n[0],
        z[1] - fnorm * n[1],
        z[2] - fnorm * n[2],
    ];
    let ff = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
    ContactForce {
        z,
        normal: fnorm,
        friction: ff,
    }
}
