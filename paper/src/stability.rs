//! The critical spin rates of the upright top on a flat
//! surface, from the generated linearization.
//!
//! The critical spins are what `kanegen eig --system top --surface flat
//! --speed-state u5` reports, on the same path
//! ([`kanegen_runtime::eig::SpeedAnalysis`]): the top on the flat surface as
//! a generic model, the exact linearization
//! ([`kanegen_codegen::linear::Linearizer`]) of its 8 states at the upright
//! state spinning at ω (q = 0, u3 = u4 = 0, u5 = ω) with Table 1
//! parameters, the eigenvalues of its coupled states, and the start of its
//! one stable interval of ω ([`kanegen_runtime::eig::stable_intervals`]:
//! there two pairs of imaginary eigenvalues collide, located by the root of
//! their discriminant). The same spins from the 4×4 matrix of (q3, q4, u3,
//! u4) of [`top_partial_linearization`] (symbolic in ω; the route of eq.
//! 40), through the same interval search, are computed beside them as a
//! check, and that matrix's u̇3 row is printed.
//! The paper's closed forms are printed alongside: eq. (33) for the fixed
//! tip, and for the finite tip the same condition G2² = 4 K2 with (35)-(37).

use kanegen_codegen::expr::{Graph, Id, SymId};
use kanegen_codegen::linear::{Linear, Linearizer};
use kanegen_codegen::linearize::{TopCase, top_partial_linearization};
use kanegen_codegen::model::Model;
use kanegen_codegen::top::{PAPER_PARAMS, PARAM_NAMES, TopDerivation};
use kanegen_runtime::eig::{EigError, SpeedAnalysis, stable_intervals};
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

    /// The eigenvalues of [`FlatSystem::matrix`] (the shared
    /// [`kanegen_runtime::linear::eigenvalues`]).
    pub fn eigenvalues(&self, p: &[f64; 6], w: f64) -> Result<Vec<Complex<f64>>, EigError> {
        let m = self.matrix(p, w).transpose();
        kanegen_runtime::linear::eigenvalues(4, m.as_slice()).ok_or(EigError::Eigenvalues(w))
    }

    /// The matrix entry (row, column) as text.
    pub fn entry_text(&self, row: usize, col: usize) -> String {
        self.graph.to_text(self.entries[4 * row + col])
    }
}

/// The spins the interval search starts from, rad/s: the top must be
/// unstable at the first and stable from the critical spin to the last.
pub const SPINS: [f64; 10] = [1.0, 10.0, 50.0, 100.0, 125.0, 150.0, 200.0, 500.0, 1e3, 1e4];

/// The critical spin from the eigenvalues `spectrum(ω)` of the upright
/// top: the start of its one stable interval within [`SPINS`]
/// ([`stable_intervals`], the path of `kanegen eig`), which must reach the
/// last.
pub fn critical_spin(
    spectrum: &dyn Fn(f64) -> Result<Vec<Complex<f64>>, EigError>,
) -> Result<f64, Error> {
    let iv =
        stable_intervals(&SPINS, spectrum).map_err(|e| Error(format!("critical spin: {e}")))?;
    let (first, last) = (SPINS[0], SPINS[SPINS.len() - 1]);
    match iv.as_slice() {
        [[from, to]] if *from > first && *to == last => Ok(*from),
        _ => Err(Error(format!(
            "the upright top is not stable on exactly one interval of spin from above {first} to {last} rad/s: {iv:?}"
        ))),
    }
}

/// The upright top on the flat surface through the linearization of any
/// model: its `A` at (q = 0, u3 = u4 = 0, u5 = ω).
pub struct GenericFlat {
    model: Model,
    lin: Linearizer,
}

impl GenericFlat {
    /// Derives the top on the flat surface and lowers its linearization.
    pub fn new() -> Result<GenericFlat, Error> {
        let model = kanegen_codegen::top::model_on("flat")
            .map_err(|e| Error(format!("derivation: {e}")))?;
        let lin = Linearizer::new(&model).map_err(|e| Error(format!("linearization: {e}")))?;
        Ok(GenericFlat { model, lin })
    }

    /// The eigenvalues against the spin u5 at parameters `p` (m, g, r1,
    /// r2, I1, I3), no torque: `kanegen eig --system top --surface flat
    /// --speed-state u5`.
    pub fn analysis(&self, p: &[f64; 6]) -> Result<SpeedAnalysis, Error> {
        SpeedAnalysis::new(&self.model, "u5", vec![0.0; 8], p.to_vec(), vec![0.0])
            .map_err(|e| Error(format!("linearization: {e}")))
    }

    /// The critical spin at parameters `p`, on the path of `kanegen eig`.
    pub fn critical_spin(&self, p: &[f64; 6]) -> Result<f64, Error> {
        let an = self.analysis(p)?;
        critical_spin(&|w| Ok(an.at(w)?.eigenvalues))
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
    let fixed_tip_partial = critical_spin(&|w| fixed.eigenvalues(&p0, w))?;
    let finite_tip_partial = critical_spin(&|w| finite.eigenvalues(&p, w))?;
    let generic = GenericFlat::new()?;
    let fixed_tip = generic.critical_spin(&p0)?;
    let finite_tip = generic.critical_spin(&p)?;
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

    /// The critical spins on the path of `kanegen eig` reach the closed
    /// forms after eqs. (33) and (39) to 1e-9 rad/s (the collision of the
    /// two pairs located by their discriminant; the real parts alone, with
    /// the 1e-10 allowance of marginal modes, stopped 2e-9 to 1e-8 rad/s
    /// above it), also for r1 → 0, and the paper's printed 146.67 and
    /// 134.25 to 0.005.
    #[test]
    fn critical_spins_reach_the_closed_forms() {
        let generic = GenericFlat::new().unwrap();
        for r1 in [PAPER_PARAMS[2], 1e-3, 1e-6, 0.0] {
            let mut p = PAPER_PARAMS;
            p[2] = r1;
            let (fixed, finite) = closed_forms(&p);
            let w = generic.critical_spin(&p).unwrap();
            assert!((w - finite).abs() < 1e-9, "r1 = {r1}: {w} against {finite}");
            if r1 == 0.0 {
                assert!(
                    (w - fixed).abs() < 1e-9,
                    "r1 = 0: {w} against eq. (33)'s {fixed}"
                );
                assert!((w - PAPER_FIXED_TIP).abs() < 0.005, "{w}");
            }
            if r1 == PAPER_PARAMS[2] {
                assert!((w - PAPER_FINITE_TIP).abs() < 0.005, "{w}");
            }
        }
    }
}
