//! The paper's printed linearized equations, coded exactly as printed, and
//! their comparison with the generated partial linearization
//! ([`crate::linearize`]).
//!
//! Three tables of first-order coefficients, each entry tagged with the
//! equation it comes from:
//! - [`eq29`]: flat surface, fixed tip (r1 = 0), eqs. (29)-(31);
//! - [`eq34`]: flat surface, finite tip, eqs. (34)-(39);
//! - [`eq40`]: curved surface, eqs. (40)-(45) (42 pairs: rows q1̇..u5̇,
//!   columns q3, q4, u3, u4, hx, hy; u̇5 = 0 is stated in the text after
//!   eq. 45).
//!
//! The coefficients K2, G2, K2′, G2′, B1, Î1 are built from their printed
//! definitions (35)-(37), (43)-(45) with ω the symbol `w`, in the same
//! [`Graph`] as the generated equations so that they can be subtracted.
//!
//! [`compare_expr`] decides agreement by computation only: first
//! symbolically (the [`crate::linearize::expand`]ed difference is the
//! constant 0), otherwise numerically at Table 1 parameters over sampled
//! spins and curvatures ([`Samples`]).

use crate::expr::{Graph, Id};
use crate::linearize::{TopLinearization, difference, tidy};
use crate::sample::Rng;
use crate::top::{PAPER_PARAMS, PARAM_NAMES};

/// The printed coefficient definitions, as expressions.
#[derive(Clone, Copy, Debug)]
pub struct Coefficients {
    /// K1 = g m r2 / (I1 + m r2²)  (30)
    pub k1: Id,
    /// G1 = I3 ω / (I1 + m r2²)  (31)
    pub g1: Id,
    /// Î1 = I1 + m (r1 + r2)²  (37)
    pub i1hat: Id,
    /// K2 = m g r2 / Î1  (35)
    pub k2: Id,
    /// G2 = ω (I3 + m r1 (r1 + r2)) / Î1  (36)
    pub g2: Id,
    /// K2′ = m r1² ω² (r1 + r2) / Î1  (43)
    pub k2p: Id,
    /// G2′ = m r1² ω (r1 + r2) / Î1  (44)
    pub g2p: Id,
    /// B1 = m g r1 / Î1  (45)
    pub b1: Id,
}

/// The kept (nonlinear) symbols of the paper's equations, as expressions.
#[derive(Clone, Copy, Debug)]
pub struct Kept {
    /// ω (symbol `w`).
    pub w: Id,
    /// ∂²h/∂q1².
    pub hxx: Id,
    /// ∂²h/∂q1∂q2.
    pub hxy: Id,
    /// ∂²h/∂q2².
    pub hyy: Id,
}

impl Kept {
    /// The symbols `w`, `hxx`, `hxy`, `hyy` of `g` (created if new).
    pub fn new(g: &mut Graph) -> Kept {
        Kept {
            w: g.var("w"),
            hxx: g.var("hxx"),
            hxy: g.var("hxy"),
            hyy: g.var("hyy"),
        }
    }
}

impl Coefficients {
    /// Builds eqs. (30), (31), (35)-(37), (43)-(45) in `g`.
    pub fn new(g: &mut Graph) -> Coefficients {
        let [m, grav, r1, r2, i1, i3] = PARAM_NAMES.map(|n| g.var(n));
        let w = g.var("w");
        // (30), (31)
        let mr22 = {
            let r22 = g.pow(r2, 2.0);
            g.mul(m, r22)
        };
        let d1 = g.add(i1, mr22);
        let gmr2 = g.product(&[grav, m, r2]);
        let k1 = g.div(gmr2, d1);
        let i3w = g.mul(i3, w);
        let g1 = g.div(i3w, d1);
        // (37)
        let r12 = g.add(r1, r2);
        let i1hat = {
            let sq = g.pow(r12, 2.0);
            let t = g.mul(m, sq);
            g.add(i1, t)
        };
        // (35)
        let k2 = {
            let n = g.product(&[m, grav, r2]);
            g.div(n, i1hat)
        };
        // (36)
        let g2 = {
            let mr1 = g.product(&[m, r1, r12]);
            let s = g.add(i3, mr1);
            let n = g.mul(w, s);
            g.div(n, i1hat)
        };
        let r1sq = g.pow(r1, 2.0);
        // (43)
        let k2p = {
            let w2 = g.pow(w, 2.0);
            let n = g.product(&[m, r1sq, w2, r12]);
            g.div(n, i1hat)
        };
        // (44)
        let g2p = {
            let n = g.product(&[m, r1sq, w, r12]);
            g.div(n, i1hat)
        };
        // (45)
        let b1 = {
            let n = g.product(&[m, grav, r1]);
            g.div(n, i1hat)
        };
        Coefficients {
            k1,
            g1,
            i1hat,
            k2,
            g2,
            k2p,
            g2p,
            b1,
        }
    }
}

/// One printed coefficient: `∂(row)/∂(column)`.
#[derive(Clone, Debug)]
pub struct PaperTerm {
    /// State derivative, e.g. `u3dot`.
    pub row: &'static str,
    /// Small variable, e.g. `q3`.
    pub column: &'static str,
    /// The equation it is printed in, e.g. `40`.
    pub equation: &'static str,
    /// The coefficient as printed.
    pub expr: Id,
}

/// A table of printed coefficients, row-major.
#[derive(Clone, Debug)]
pub struct PaperTable {
    /// The equations, e.g. `(40)-(45)`.
    pub equations: &'static str,
    /// Row names in order.
    pub rows: Vec<&'static str>,
    /// Column names in order.
    pub columns: Vec<&'static str>,
    /// All `rows × columns` entries, zeros included, row-major.
    pub terms: Vec<PaperTerm>,
}

impl PaperTable {
    fn from_rows(
        equations: &'static str,
        columns: &[&'static str],
        rows: Vec<(&'static str, &'static str, Vec<Id>)>,
    ) -> PaperTable {
        let mut terms = Vec::new();
        for &(row, equation, ref vals) in &rows {
            assert_eq!(vals.len(), columns.len(), "row {row}");
            for (&column, &expr) in columns.iter().zip(vals) {
                terms.push(PaperTerm {
                    row,
                    column,
                    equation,
                    expr,
                });
            }
        }
        PaperTable {
            equations,
            rows: rows.iter().map(|r| r.0).collect(),
            columns: columns.to_vec(),
            terms,
        }
    }

    /// The entry for `(row, column)`.
    pub fn get(&self, row: &str, column: &str) -> Option<&PaperTerm> {
        self.terms
            .iter()
            .find(|t| t.row == row && t.column == column)
    }
}

/// Eqs. (40)-(45) as printed: rows q1̇ (41), q2̇ (42), q3̇, q4̇, u3̇, u4̇ (40),
/// u5̇ (0, the text after 45); columns q3, q4, u3, u4 and the slopes hx, hy
/// (the second matrix of eq. 40).
pub fn eq40(g: &mut Graph) -> PaperTable {
    let c = Coefficients::new(g);
    let k = Kept::new(g);
    let r1 = g.var("r1");
    let zero = g.num(0.0);
    let one = g.num(1.0);
    let wr1 = g.mul(k.w, r1);
    let m_wr1 = g.neg(wr1);
    let m_r1 = g.neg(r1);
    let hxy_k2p = g.mul(k.hxy, c.k2p);
    let hxx_k2p = g.mul(k.hxx, c.k2p);
    let hyy_k2p = g.mul(k.hyy, c.k2p);
    let hxy_g2p = g.mul(k.hxy, c.g2p);
    let hxx_g2p = g.mul(k.hxx, c.g2p);
    let hyy_g2p = g.mul(k.hyy, c.g2p);
    let k2_hxx = g.add(c.k2, hxx_k2p);
    let k2_hyy = g.add(c.k2, hyy_k2p);
    let g2_hxx = g.add(c.g2, hxx_g2p);
    let m_g2_hxx = g.neg(g2_hxx);
    let g2_hyy = g.add(c.g2, hyy_g2p);
    let m_hxy_g2p = g.neg(hxy_g2p);
    let b1_m = g.sub(c.b1, hxx_k2p);
    let m_b1 = g.neg(c.b1);
    let mb1_p = g.add(m_b1, hyy_k2p);
    PaperTable::from_rows(
        "(40)-(45)",
        &crate::linearize::COLUMNS,
        vec![
            // (41): q̇1 = r1 u4 − ω r1 q3 + ω r1 ∂h/∂q2
            ("q1dot", "41", vec![m_wr1, zero, zero, r1, zero, wr1]),
            // (42): q̇2 = −r1 u3 − ω r1 q4 + ω r1 ∂h/∂q1
            ("q2dot", "42", vec![zero, m_wr1, m_r1, zero, wr1, zero]),
            ("q3dot", "40", vec![zero, zero, one, zero, zero, zero]),
            ("q4dot", "40", vec![zero, zero, zero, one, zero, zero]),
            (
                "u3dot",
                "40",
                vec![k2_hxx, hxy_k2p, hxy_g2p, m_g2_hxx, hxy_k2p, b1_m],
            ),
            (
                "u4dot",
                "40",
                vec![hxy_k2p, k2_hyy, g2_hyy, m_hxy_g2p, mb1_p, hxy_k2p],
            ),
            // "When the other linearizations are made, u̇5 = 0"
            ("u5dot", "text after 45", vec![zero; 6]),
        ],
    )
}

/// Eqs. (34)-(39) as printed (flat surface, finite tip): rows q1̇ (38), q2̇
/// (39), q3̇..u4̇ (34); columns q3, q4, u3, u4.
pub fn eq34(g: &mut Graph) -> PaperTable {
    let c = Coefficients::new(g);
    let w = g.var("w");
    let r1 = g.var("r1");
    let zero = g.num(0.0);
    let one = g.num(1.0);
    let r1w = g.mul(r1, w);
    let m_r1w = g.neg(r1w);
    let m_r1 = g.neg(r1);
    let m_g2 = g.neg(c.g2);
    PaperTable::from_rows(
        "(34)-(39)",
        &crate::linearize::COLUMNS[..4],
        vec![
            // (38): q̇1 = −r1 ω q3 + r1 u4
            ("q1dot", "38", vec![m_r1w, zero, zero, r1]),
            // (39): q̇2 = −r1 ω q4 − r1 u3
            ("q2dot", "39", vec![zero, m_r1w, m_r1, zero]),
            ("q3dot", "34", vec![zero, zero, one, zero]),
            ("q4dot", "34", vec![zero, zero, zero, one]),
            ("u3dot", "34", vec![c.k2, zero, zero, m_g2]),
            ("u4dot", "34", vec![zero, c.k2, c.g2, zero]),
        ],
    )
}

/// Eqs. (29)-(31) as printed (flat surface, fixed tip r1 = 0): rows q3̇..u4̇;
/// columns q3, q4, u3, u4.
pub fn eq29(g: &mut Graph) -> PaperTable {
    let c = Coefficients::new(g);
    let zero = g.num(0.0);
    let one = g.num(1.0);
    let m_g1 = g.neg(c.g1);
    PaperTable::from_rows(
        "(29)-(31)",
        &crate::linearize::COLUMNS[..4],
        vec![
            ("q3dot", "29", vec![zero, zero, one, zero]),
            ("q4dot", "29", vec![zero, zero, zero, one]),
            ("u3dot", "29", vec![c.k1, zero, zero, m_g1]),
            ("u4dot", "29", vec![zero, c.k1, c.g1, zero]),
        ],
    )
}

/// Relative tolerance of the numerical comparison.
pub const REL_TOL: f64 = 1e-9;
/// Absolute floor: differences below it agree (both values zero, or
/// rounding noise around zero).
pub const ABS_FLOOR: f64 = 1e-12;
/// Number of numerical samples.
pub const SAMPLES: usize = 300;

/// Symbol values for the numerical comparison: Table 1 parameters, and for
/// each sample ω = ±[1, 400] rad/s (never near 0) and hxx, hxy, hyy in
/// [−1, 1] 1/cm, from a fixed-seed generator.
#[derive(Clone, Debug)]
pub struct Samples {
    /// One environment per sample, indexed by symbol id (NaN for symbols
    /// that have no value, so that a stray symbol cannot agree).
    pub envs: Vec<Vec<f64>>,
}

impl Samples {
    /// `n` samples over the symbols of `g` (call after every expression to
    /// be compared exists: symbols created later evaluate to NaN).
    pub fn table1(g: &mut Graph, n: usize) -> Samples {
        let params = PARAM_NAMES.map(|p| g.symbol(p));
        let [w, hxx, hxy, hyy] = ["w", "hxx", "hxy", "hyy"].map(|s| g.symbol(s));
        let len = g.symbol_count();
        let mut rng = Rng(0x2545_f491_4f6c_dd1d ^ 0x40);
        let envs = (0..n)
            .map(|_| {
                let mut env = vec![f64::NAN; len];
                for (s, v) in params.iter().zip(PAPER_PARAMS) {
                    env[s.0 as usize] = v;
                }
                let sign = if rng.uniform(0.0, 1.0) < 0.5 {
                    -1.0
                } else {
                    1.0
                };
                env[w.0 as usize] = sign * rng.uniform(1.0, 400.0);
                for s in [hxx, hxy, hyy] {
                    env[s.0 as usize] = rng.uniform(-1.0, 1.0);
                }
                env
            })
            .collect();
        Samples { envs }
    }
}

/// The computed verdict on one coefficient.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Verdict {
    /// The difference is the constant 0 in the expanded normal form.
    Symbolic,
    /// Not proved symbolically, but equal at every sample to [`REL_TOL`]
    /// (largest relative difference given).
    Numeric {
        /// Largest |p − q| / max(|p|, |q|) over the samples.
        max_rel: f64,
    },
    /// Different at some sample.
    Disagree {
        /// Largest relative difference over the samples (∞ if not finite).
        max_rel: f64,
        /// Samples at which they differ.
        failures: usize,
    },
}

impl Verdict {
    /// Whether the coefficients agree.
    pub fn agrees(&self) -> bool {
        !matches!(self, Verdict::Disagree { .. })
    }

    /// A short label: `agree (symbolic)`, `agree (numeric)` or `DISAGREE`.
    pub fn label(&self) -> &'static str {
        match self {
            Verdict::Symbolic => "agree (symbolic)",
            Verdict::Numeric { .. } => "agree (numeric)",
            Verdict::Disagree { .. } => "DISAGREE",
        }
    }
}

/// Compares a printed coefficient with a generated one: symbolically first,
/// then at every sample. Returns the verdict and the difference
/// `generated − paper` in normal form (tidied).
pub fn compare_expr(g: &mut Graph, paper: Id, generated: Id, samples: &Samples) -> (Verdict, Id) {
    let d = difference(g, generated, paper);
    let dt = tidy(g, d);
    if g.is_num(d, 0.0) {
        return (Verdict::Symbolic, dt);
    }
    let mut max_rel = 0.0f64;
    let mut failures = 0usize;
    for env in &samples.envs {
        let v = g.eval(&[paper, generated], env);
        let (p, q) = (v[0], v[1]);
        let diff = (p - q).abs();
        let scale = p.abs().max(q.abs());
        let ok = p.is_finite() && q.is_finite() && (diff <= REL_TOL * scale || diff <= ABS_FLOOR);
        let rel = if !(p.is_finite() && q.is_finite()) {
            f64::INFINITY
        } else if diff <= ABS_FLOOR {
            0.0
        } else {
            diff / scale
        };
        max_rel = max_rel.max(rel);
        if !ok {
            failures += 1;
        }
    }
    let verdict = if failures == 0 {
        Verdict::Numeric { max_rel }
    } else {
        Verdict::Disagree { max_rel, failures }
    };
    (verdict, dt)
}

/// One compared coefficient.
#[derive(Clone, Debug)]
pub struct TermComparison {
    /// Row (state derivative).
    pub row: &'static str,
    /// Column (small variable).
    pub column: &'static str,
    /// Equation number of the printed term.
    pub equation: &'static str,
    /// As printed.
    pub paper: Id,
    /// As generated.
    pub generated: Id,
    /// generated − paper, in normal form.
    pub difference: Id,
    /// The computed verdict.
    pub verdict: Verdict,
}

/// Compares every entry of `table` with the generated linearization `lin`
/// (same graph). Entries missing from `lin` are an error.
pub fn compare_table(
    g: &mut Graph,
    table: &PaperTable,
    lin: &TopLinearization,
    samples: &Samples,
) -> Result<Vec<TermComparison>, String> {
    table
        .terms
        .iter()
        .map(|t| {
            let gen_id = lin.coefficient(t.row, t.column).ok_or_else(|| {
                format!(
                    "the generated linearization has no coefficient ({}, {})",
                    t.row, t.column
                )
            })?;
            let (verdict, difference) = compare_expr(g, t.expr, gen_id, samples);
            Ok(TermComparison {
                row: t.row,
                column: t.column,
                equation: t.equation,
                paper: t.expr,
                generated: gen_id,
                difference,
                verdict,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn verdicts_are_computed() {
        let mut g = Graph::new();
        let c = Coefficients::new(&mut g);
        let k = Kept::new(&mut g);
        let s = Samples::table1(&mut g, 50);
        // identical: symbolic
        let (v, d) = compare_expr(&mut g, c.k2, c.k2, &s);
        assert_eq!(v, Verdict::Symbolic);
        assert!(g.is_num(d, 0.0));
        // equal but not in the same atoms: (a + b)/(a + b) vs 1 -> numeric
        let i1hat = c.i1hat;
        let one = g.num(1.0);
        let ratio = {
            let inv = g.pow(i1hat, -1.0);
            let a = g.var("I1");
            let rest = g.sub(i1hat, a);
            let t1 = g.mul(a, inv);
            let t2 = g.mul(rest, inv);
            g.add(t1, t2)
        };
        let (v, _) = compare_expr(&mut g, one, ratio, &s);
        assert!(matches!(v, Verdict::Numeric { .. }), "{v:?}");
        // a deliberately wrong coefficient: K2 with r1 + r2 for r2
        let wrong = {
            let [m, grav, r1, r2] = ["m", "g", "r1", "r2"].map(|n| g.var(n));
            let r12 = g.add(r1, r2);
            let n = g.product(&[m, grav, r12]);
            g.div(n, c.i1hat)
        };
        let (v, _) = compare_expr(&mut g, c.k2, wrong, &s);
        assert!(!v.agrees(), "{v:?}");
        // a relative error of 1e-6 is caught, and a sign flip of hxy·K2'
        let near = g.scale(1.0 + 1e-6, c.k2);
        assert!(!compare_expr(&mut g, c.k2, near, &s).0.agrees());
        let t = g.mul(k.hxy, c.k2p);
        let flipped = g.neg(t);
        let (v, d) = compare_expr(&mut g, t, flipped, &s);
        assert!(!v.agrees());
        let want = g.scale(-2.0, t);
        let z = difference(&mut g, d, want);
        assert!(g.is_num(z, 0.0));
    }
}
