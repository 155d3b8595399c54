//! The paper's hand-derived "partially linearized" model, eqs. (40)-(45),
//! with the powered spin equation (48)-(49), written exactly as printed, on
//! any surface (its slopes and curvatures come from the generated surface
//! function of a [`TopModel`]).
//!
//! State order as everywhere: (q1, q2, q3, q4, q5, u3, u4, u5), with u5 = ω.
//! q̇5 = u5 (the paper does not print it; it is the kinematic equation).

use crate::models::{TopModel, TopParams};

/// The coefficients of eqs. (35)-(37) and (43)-(45) at spin `w`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coefficients {
    /// K2 = m g r2 / Î1 (35)
    pub k2: f64,
    /// G2 = ω (I3 + m r1 (r1 + r2)) / Î1 (36)
    pub g2: f64,
    /// K2' = m r1² ω² (r1 + r2) / Î1 (43)
    pub k2p: f64,
    /// G2' = m r1² ω (r1 + r2) / Î1 (44)
    pub g2p: f64,
    /// B1 = m g r1 / Î1 (45)
    pub b1: f64,
}

impl Coefficients {
    /// At parameters `p` and spin `w`.
    pub fn new(p: &TopParams, w: f64) -> Coefficients {
        let i1h = p.i1 + p.m * (p.r1 + p.r2).powi(2); // (37)
        Coefficients {
            k2: p.m * p.g * p.r2 / i1h,
            g2: w * (p.i3 + p.m * p.r1 * (p.r1 + p.r2)) / i1h,
            k2p: p.m * p.r1 * p.r1 * w * w * (p.r1 + p.r2) / i1h,
            g2p: p.m * p.r1 * p.r1 * w * (p.r1 + p.r2) / i1h,
            b1: p.m * p.g * p.r1 / i1h,
        }
    }
}

/// ẋ of eqs. (40)-(42) as printed, with u̇5 = `u5dot` (0 unpowered; eq. 48
/// powered). Non-finite if the surface is not differentiable at (q1, q2).
pub fn xdot_as_printed<M: TopModel + ?Sized>(
    model: &M,
    x: &[f64; 8],
    p: &TopParams,
    u5dot: f64,
) -> [f64; 8] {
    let s = model.surface(x[0], x[1]);
    let (q3, q4, u3, u4, w) = (x[2], x[3], x[5], x[6], x[7]);
    let c = Coefficients::new(p, w);
    let (hx, hy, hxx, hxy, hyy) = (s.hx, s.hy, s.hxx, s.hxy, s.hyy);
    let r1 = p.r1;
    // eq. (40), rows u̇3 and u̇4: matrix times (q3, q4, u3, u4) plus slope terms
    let u3dot = (c.k2 + hxx * c.k2p) * q3 + hxy * c.k2p * q4 + hxy * c.g2p * u3
        - (c.g2 + hxx * c.g2p) * u4
        + hxy * c.k2p * hx
        + (c.b1 - hxx * c.k2p) * hy;
    let u4dot = hxy * c.k2p * q3 + (c.k2 + hyy * c.k2p) * q4 + (c.g2 + hyy * c.g2p) * u3
        - hxy * c.g2p * u4
        + (-c.b1 + hyy * c.k2p) * hx
        + hxy * c.k2p * hy;
    // eqs. (41), (42)
    let q1dot = r1 * u4 - w * r1 * q3 + w * r1 * hy;
    let q2dot = -r1 * u3 - w * r1 * q4 + w * r1 * hx;
    [q1dot, q2dot, u3, u4, w, u3dot, u4dot, u5dot]
}
