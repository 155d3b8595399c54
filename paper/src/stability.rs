//! The critical spin rates of the upright top on a flat
//! surface, from the generated linearization.
//!
//! The critical spins come from the exact linearization of any model
//! ([`kanegen_codegen::linear::Linearizer`]): the top on the flat surface
//! as a generic model, its full 8×8 `A` at the upright state spinning at ω
//! (q = 0, u3 = u4 = 0, u5 = ω) with Table 1 parameters; the onset of
//! instability is where an eigenvalue (nalgebra, real Schur form) first has
//! a positive real part as ω decreases, found by bisection on ω. The same
//! spins from the 4×4 matrix of (q3, q4, u3, u4) of
//! [`top_partial_linearization`] (symbolic in ω; the route of eq. 40) are
//! computed beside them as a check, and that matrix's u̇3 row is printed.
//! The paper's closed forms are printed alongside: eq. (33) for the fixed
//! tip, and for the finite tip the same condition G2² = 4 K2 with (35)-(37).

use kanegen_codegen::expr::{Graph, Id, SymId};
use kanegen_codegen::linear::{Linear, Linearizer};
use kanegen_codegen::linearize::{TopCase, top_partial_linearization};
use kanegen_codegen::top::{PAPER_PARAMS, PARAM_NAMES, TopDerivation};
use nalgebra::{Complex, Matrix4};

use crate::Error;

/// The paper's critical spin for the fixed tip (after eq. 33), rad/s.
pub const PAPER_FIXED_TIP: f64 = 146.67;
/// The paper's critical spin for the finite tip (after eq. 39), rad/s.
pub const PAPER_FINITE_TIP: f64 = 134.25;

/// The generated 4×4 linear system of (q3, q4, u3, u4) for one tip, as
/// expressions in ω and the parameters.
#[derive(Clone, Debug)]
pub struct FlatSystem {
    graph: Graph,
    /// Row-major entries: rows q3̇, q4̇, u3̇, u4̇; columns q3, q4, u3, u4.
    entries: [Id; 16],
    w: SymId,
    params: [SymId; 6],
}

impl FlatSystem {
    /// Linearizes the derived top for `case` (`Flat` or `FlatFixedTip`).
    pub fn new(top: &TopDerivation, case: TopCase) -> Result<FlatSystem, Error> {
        let mut top = top.clone();
        let lin = top_partial_linearization(&mut top, case)
            .map_err(|e| Error(format!("linearization: {e}")))?;
        let rows = ["q3dot", "q4dot", "u3dot", "u4dot"];
        let cols = ["q3", "q4", "u3", "u4"];
        let mut entries = [top.graph.num(0.0); 16];
        for (i, r) in rows.iter().enumerate() {
            for (j, c) in cols.iter().enumerate() {
                entries[4 * i + j] = lin
                    .coefficient(r, c)
                    .ok_or_else(|| Error(format!("no coefficient ({r}, {c})")))?;
            }
        }
        let params = PARAM_NAMES.map(|p| top.graph.symbol(p));
        Ok(FlatSystem {
            graph: top.graph,
            entries,
            w: lin.w,
            params,
        })
    }

    /// The matrix at spin `w` and parameters `p` (m, g, r1, r2, I1, I3).
    pub fn matrix(&self, p: &[f64; 6], w: f64) -> Matrix4<f64> {
        let mut env = vec![f64::NAN; self.graph.symbol_count()];
        for (s, v) in self.params.iter().zip(p) {
            env[s.0 as usize] = *v;
        }
        env[self.w.0 as usize] = w;
        let v = self.graph.eval(&self.entries, &env);
        Matrix4::from_row_slice(&v)
    }

    /// The matrix entry (row, column) as text.
    pub fn entry_text(&self, row: usize, col: usize) -> String {
        self.graph.to_text(self.entries[4 * row + col])
    }
}

/// The eigenvalues of `a` from nalgebra's real Schur form.
///
/// Unshifted, the Francis iteration can stall for ever on this matrix: in
/// the unstable range its four eigenvalues ±a ± ib all have the modulus
/// √K. So the iteration count is bounded and the matrix is shifted by a
/// few multiples σ of √(1 + ‖A‖) (eigenvalues of A + σI are λ + σ, which
/// separates the moduli), until one converges. `None` if none does.
pub fn eigenvalues(a: &Matrix4<f64>) -> Option<[Complex<f64>; 4]> {
    let base = (1.0 + a.norm()).sqrt();
    for c in [0.37, -0.61, 0.83, -1.3, 1.9, 0.0] {
        let sigma = c * base;
        let shifted = a + Matrix4::identity() * sigma;
        if let Some(s) = shifted.try_schur(f64::EPSILON, 10_000) {
            let ev = s.complex_eigenvalues();
            return Some(std::array::from_fn(|i| ev[i] - sigma));
        }
    }
    None
}

/// Largest real part of the eigenvalues, and the spectral radius (NaN if
/// the eigenvalues cannot be computed).
pub fn max_real_part(a: &Matrix4<f64>) -> (f64, f64) {
    let Some(ev) = eigenvalues(a) else {
        return (f64::NAN, f64::NAN);
    };
    let re = ev.iter().fold(f64::NEG_INFINITY, |m, z| m.max(z.re));
    let rho = ev.iter().fold(0.0f64, |m, z| m.max(z.norm()));
    (re, rho)
}

/// True when some eigenvalue has a positive real part (beyond the rounding
/// of a nearly defective eigenvalue pair: 1e-6 of the spectral radius).
pub fn unstable(a: &Matrix4<f64>) -> bool {
    let (re, rho) = max_real_part(a);
    !re.is_finite() || re > 1e-6 * (1.0 + rho)
}

/// The smallest spin for which `a(ω)` has no eigenvalue with positive real
/// part, by bisection between ω = 1 (must be unstable) and ω = 10⁴ (must be
/// stable), to 1e-10 rad/s.
pub fn critical_spin(a: &dyn Fn(f64) -> Matrix4<f64>) -> Result<f64, Error> {
    critical_spin_by(&|w| {
        let m = a(w);
        eigenvalues(&m).map(|_| unstable(&m))
    })
}

/// [`critical_spin`] for any test: `unstable_at(ω)` is whether the upright
/// top is unstable at ω, None when the eigenvalues cannot be computed
/// (taken as unstable at the ends of the bracket, an error inside it).
pub fn critical_spin_by(unstable_at: &dyn Fn(f64) -> Option<bool>) -> Result<f64, Error> {
    let (mut lo, mut hi) = (1.0, 1.0e4);
    let mut steps = 0usize;
    if !unstable_at(lo).unwrap_or(true) {
        return Err(Error(format!("the top is already stable at ω = {lo}")));
    }
    if unstable_at(hi).unwrap_or(true) {
        return Err(Error(format!("the top is still unstable at ω = {hi}")));
    }
    while hi - lo > 1e-10 {
        let mid = 0.5 * (lo + hi);
        steps += 1;
        match unstable_at(mid) {
            None => {
                return Err(Error(format!(
                    "no eigenvalues at ω = {mid} (bisection step {steps})"
                )));
            }
            Some(true) => lo = mid,
            Some(false) => hi = mid,
        }
    }
    Ok(0.5 * (lo + hi))
}

/// The upright top on the flat surface through the linearization of any
/// model: its `A` at (q = 0, u3 = u4 = 0, u5 = ω).
pub struct GenericFlat {
    lin: Linearizer,
}

impl GenericFlat {
    /// Derives the top on the flat surface and lowers its linearization.
    pub fn new() -> Result<GenericFlat, Error> {
        let model = kanegen_codegen::top::model_on("flat")
            .map_err(|e| Error(format!("derivation: {e}")))?;
        let lin = Linearizer::new(&model).map_err(|e| Error(format!("linearization: {e}")))?;
        Ok(GenericFlat { lin })
    }

    /// The exact linearization at spin `w`, parameters `p` (m, g, r1, r2,
    /// I1, I3), no torque.
    pub fn linear(&self, p: &[f64; 6], w: f64) -> Result<Linear, Error> {
        let mut x = [0.0; 8];
        x[7] = w;
        self.lin
            .at(&x, p, &[0.0])
            .map_err(|e| Error(format!("linearization at ω = {w}: {e}")))
    }

    /// Whether some eigenvalue of the full `A` has a positive real part
    /// (beyond 1e-6 of the spectral radius, as [`unstable`]); None when the
    /// linearization or its eigenvalues cannot be computed.
    pub fn unstable(&self, p: &[f64; 6], w: f64) -> Option<bool> {
        let l = self.linear(p, w).ok()?;
        let ev = kanegen_runtime::linear::eigenvalues(l.n(), &l.a)?;
        let re = ev.iter().fold(f64::NEG_INFINITY, |m, z| m.max(z.re));
        let rho = ev.iter().fold(0.0f64, |m, z| m.max(z.norm()));
        Some(re > 1e-6 * (1.0 + rho))
    }
}

/// The computed stability results.
#[derive(Clone, Debug)]
pub struct Stability {
    /// Critical spin, fixed tip (r1 = 0), from the exact linearization of
    /// the generated equations (all 8 states).
    pub fixed_tip: f64,
    /// Critical spin, finite tip (r1 of Table 1), the same way.
    pub finite_tip: f64,
    /// Critical spin, fixed tip, from the 4×4 partial linearization.
    pub fixed_tip_partial: f64,
    /// Critical spin, finite tip, from the 4×4 partial linearization.
    pub finite_tip_partial: f64,
    /// Eq. (33): √(4 m g r2 (I1 + m r2²)) / I3.
    pub fixed_tip_closed_form: f64,
    /// Finite-tip analogue, G2² = 4 K2 with (35)-(37):
    /// √(4 m g r2 Î1) / (I3 + m r1 (r1 + r2)).
    pub finite_tip_closed_form: f64,
    /// 2√K / (G/ω) from the generated K (u̇3 per q3) and G (u̇4 per u3), fixed tip.
    pub fixed_tip_generated_closed_form: f64,
    /// The same for the finite tip.
    pub finite_tip_generated_closed_form: f64,
    /// The generated u̇3 row (q3, q4, u3, u4 coefficients), fixed tip.
    pub fixed_tip_u3dot_row: [String; 4],
    /// The generated u̇3 row, finite tip.
    pub finite_tip_u3dot_row: [String; 4],
}

/// Eq. (33) and its finite-tip analogue at parameters `p`.
pub fn closed_forms(p: &[f64; 6]) -> (f64, f64) {
    let [m, g, r1, r2, i1, i3] = *p;
    let fixed = (4.0 * m * g * r2 * (i1 + m * r2 * r2)).sqrt() / i3;
    let i1hat = i1 + m * (r1 + r2).powi(2);
    let finite = (4.0 * m * g * r2 * i1hat).sqrt() / (i3 + m * r1 * (r1 + r2));
    (fixed, finite)
}

/// Computes everything from a derived top.
pub fn compute(top: &TopDerivation) -> Result<Stability, Error> {
    let p = PAPER_PARAMS;
    let mut p0 = p;
    p0[2] = 0.0;
    let fixed = FlatSystem::new(top, TopCase::FlatFixedTip)?;
    let finite = FlatSystem::new(top, TopCase::Flat)?;
    let fixed_tip_partial = critical_spin(&|w| fixed.matrix(&p0, w))?;
    let finite_tip_partial = critical_spin(&|w| finite.matrix(&p, w))?;
    let generic = GenericFlat::new()?;
    let fixed_tip = critical_spin_by(&|w| generic.unstable(&p0, w))?;
    let finite_tip = critical_spin_by(&|w| generic.unstable(&p, w))?;
    let (fixed_tip_closed_form, finite_tip_closed_form) = closed_forms(&p);
    // G² = 4K with K = ∂u̇3/∂q3 and G = ∂u̇4/∂u3 (G ∝ ω): ω_c = 2√K/(G/ω)
    let generated_cf = |s: &FlatSystem, p: &[f64; 6]| {
        let a = s.matrix(p, 1.0);
        2.0 * a[(2, 0)].sqrt() / a[(3, 2)]
    };
    let row = |s: &FlatSystem| std::array::from_fn(|j| s.entry_text(2, j));
    Ok(Stability {
        fixed_tip,
        finite_tip,
        fixed_tip_partial,
        finite_tip_partial,
        fixed_tip_closed_form,
        finite_tip_closed_form,
        fixed_tip_generated_closed_form: generated_cf(&fixed, &p0),
        finite_tip_generated_closed_form: generated_cf(&finite, &p),
        fixed_tip_u3dot_row: row(&fixed),
        finite_tip_u3dot_row: row(&finite),
    })
}

/// rad/s to revolutions per minute.
pub fn rpm(w: f64) -> f64 {
    w * 60.0 / (2.0 * std::f64::consts::PI)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The exact linearization of the generic model and the symbolic
    /// partial linearization are independent routes to the same 4×4 block.
    #[test]
    fn generic_linearization_agrees_with_the_partial_one() {
        let top = TopDerivation::derive().unwrap();
        let generic = GenericFlat::new().unwrap();
        let mut p0 = PAPER_PARAMS;
        p0[2] = 0.0;
        for (case, p) in [(TopCase::Flat, PAPER_PARAMS), (TopCase::FlatFixedTip, p0)] {
            let partial = FlatSystem::new(&top, case).unwrap();
            for w in [0.0, 90.0, 140.0, 300.0] {
                let a = partial.matrix(&p, w);
                let l = generic.linear(&p, w).unwrap();
                let sub = l.a_sub(&["q3", "q4", "u3", "u4"]).unwrap();
                for r in 0..4 {
                    for c in 0..4 {
                        let (x, y) = (sub[4 * r + c], a[(r, c)]);
                        assert!(
                            (x - y).abs() <= 1e-12 * (1.0 + y.abs()),
                            "{case:?}, ω = {w}: ({r}, {c}) generic {x}, partial {y}"
                        );
                    }
                }
            }
        }
        let s = compute(&top).unwrap();
        assert!((s.fixed_tip - s.fixed_tip_partial).abs() < 1e-8);
        assert!((s.finite_tip - s.finite_tip_partial).abs() < 1e-8);
    }

    #[test]
    fn eigenvalues_of_the_gyroscopic_matrix() {
        // K = 4, G = 2: λ² − K = ±iGλ → λ = ±(√3 ± i)
        let (k, g) = (4.0, 2.0);
        let a = Matrix4::new(
            0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, k, 0.0, 0.0, -g, 0.0, k, g, 0.0,
        );
        let ev = eigenvalues(&a).unwrap();
        for z in ev {
            assert!((z.re.abs() - 3f64.sqrt()).abs() < 1e-12 && (z.im.abs() - 1.0).abs() < 1e-12);
        }
        assert!(unstable(&a));
        // G² ≥ 4K: marginal
        let g = 4.5;
        let b = Matrix4::new(
            0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, k, 0.0, 0.0, -g, 0.0, k, g, 0.0,
        );
        assert!(!unstable(&b));
        let wc = critical_spin(&|w| {
            Matrix4::new(
                0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, k, 0.0, 0.0, -w, 0.0, k, w, 0.0,
            )
        })
        .unwrap();
        assert!((wc - 4.0).abs() < 1e-8, "{wc}");
    }
}
