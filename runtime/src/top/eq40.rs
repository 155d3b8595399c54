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

/// Eq. (40)-(42) with the generated coefficients: the same partially
/// linearized structure (first order in q3, q4, u3, u4, hx, hy; nonlinear in
/// the spin and the curvatures), with every coefficient taken from the
/// engine's own partial linearization of the full equations instead of the
/// printed one. Offered as `--model eq40-corrected`.
#[derive(Debug)]
pub struct Corrected {
    uid: u64,
    /// Inputs m, g, r1, r2, I1, I3, w, hxx, hxy, hyy; outputs per row of
    /// [`kanegen_codegen::linearize::ROWS`]: the zeroth-order term, then the
    /// coefficients of q3, q4, u3, u4, hx, hy.
    tape: kanegen_codegen::tape::Tape,
}

impl Corrected {
    /// Derives the top, linearizes it and lowers the coefficients.
    pub fn new() -> Result<Corrected, String> {
        use kanegen_codegen::linearize::{TopCase, top_partial_linearization};
        let mut top = kanegen_codegen::top::TopDerivation::derive().map_err(|e| e.to_string())?;
        let lin =
            top_partial_linearization(&mut top, TopCase::Curved).map_err(|e| e.to_string())?;
        let mut outs = Vec::new();
        for r in &lin.rows {
            outs.push(r.zeroth);
            outs.extend(&r.first);
        }
        let mut inputs = top.sym.params.to_vec();
        inputs.push(lin.w);
        inputs.extend(&top.sym.surface[3..6]);
        let tape = kanegen_codegen::tape::Tape::build(&top.graph, &inputs, &outs)
            .map_err(|e| e.to_string())?;
        Ok(Corrected {
            uid: crate::models::next_tape_uid(),
            tape,
        })
    }

    /// The model, derived once per process.
    pub fn shared() -> Result<&'static Corrected, String> {
        static CELL: std::sync::OnceLock<Result<Corrected, String>> = std::sync::OnceLock::new();
        CELL.get_or_init(Corrected::new)
            .as_ref()
            .map_err(Clone::clone)
    }

    /// ẋ with u̇5 = `u5dot` added to the generated u̇5 row (which is 0).
    pub fn xdot<M: TopModel + ?Sized>(
        &self,
        model: &M,
        x: &[f64; 8],
        p: &TopParams,
        u5dot: f64,
    ) -> [f64; 8] {
        let s = model.surface(x[0], x[1]);
        let a = p.as_array();
        let inputs = [
            a[0], a[1], a[2], a[3], a[4], a[5], x[7], s.hxx, s.hxy, s.hyy,
        ];
        let c: [f64; 49] = crate::models::eval_tape(&self.tape, (self.uid, 0), &inputs);
        let small = [x[2], x[3], x[5], x[6], s.hx, s.hy];
        let row = |r: usize| c[7 * r] + (0..6).map(|j| c[7 * r + 1 + j] * small[j]).sum::<f64>();
        [
            row(0),
            row(1),
            row(2),
            row(3),
            x[7],
            row(4),
            row(5),
            row(6) + u5dot,
        ]
    }
}
