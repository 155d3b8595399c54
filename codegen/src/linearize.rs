//! Partial linearization: expand chosen outputs to first order in a set of
//! "small" symbols about an operating point, keeping every other symbol
//! nonlinear (symbolic).
//!
//! For an explicit output `y(s, k)` with small symbols `s` and kept symbols
//! `k`, [`partial_linearize`] returns `y(s₀, k)` and `∂y/∂sⱼ (s₀, k)`. For the
//! accelerations of Kane's equations `M u̇ = f`, `u̇ = M⁻¹ f` is not an
//! explicit expression; [`linearize_implicit`] uses
//! `∂(M⁻¹f)/∂s = M₀⁻¹ (∂f/∂s − ∂M/∂s · M₀⁻¹ f₀)` at the operating point,
//! solved symbolically with [`crate::kane::solve_linear`].
//!
//! Every coefficient is brought to the normal form of [`expand`] (products
//! of sums multiplied out, like terms collected, the denominators of a
//! rational function kept as canonical atoms) and then [`tidy`]'d (common
//! factors pulled out) for printing, so two coefficients that are the same
//! rational function in the same atoms expand to the same node.
//!
//! [`top_partial_linearization`] applies this to the paper's top: small
//! q3, q4, u3, u4 and the slopes hx, hy; kept the curvatures hxx, hxy, hyy
//! and the spin u5, renamed `w` (ω).

use rustc_hash::FxHashMap as HashMap;

use crate::expr::{Graph, Id, Node, SymId};
use crate::kane::{KaneError, solve_linear};
use crate::top::TopDerivation;

/// The first-order expansion of one output.
#[derive(Clone, Debug, PartialEq)]
pub struct Expansion {
    /// The output at the operating point.
    pub zeroth: Id,
    /// `∂output/∂s` at the operating point, one per small symbol, in order.
    pub first: Vec<Id>,
}

/// The value of `s` at the operating point `point`; 0 when absent.
fn point_value(g: &mut Graph, point: &[(SymId, Id)], s: SymId) -> Id {
    match point.iter().find(|(k, _)| *k == s) {
        Some(&(_, v)) => v,
        None => g.num(0.0),
    }
}

/// The substitution map of the operating point: every small symbol gets its
/// value (0 unless `point` says otherwise); other entries of `point` too.
fn point_map(g: &mut Graph, small: &[SymId], point: &[(SymId, Id)]) -> Vec<(SymId, Id)> {
    let mut map: Vec<(SymId, Id)> = small
        .iter()
        .map(|&s| (s, point_value(g, point, s)))
        .collect();
    for &(s, v) in point {
        if !small.contains(&s) {
            map.push((s, v));
        }
    }
    map
}

/// Partial linearization of explicit outputs: for each output, its value
/// and its first derivative with respect to each of `small` at `point`
/// (small symbols missing from `point` are 0), in normal form ([`tidy`] of
/// [`expand`]). All other symbols are kept as they are.
pub fn partial_linearize(
    g: &mut Graph,
    outputs: &[Id],
    small: &[SymId],
    point: &[(SymId, Id)],
) -> Vec<Expansion> {
    let map = point_map(g, small, point);
    let n = small.len();
    let mut roots = Vec::with_capacity(outputs.len() * (n + 1));
    for &y in outputs {
        roots.push(y);
        for &s in small {
            roots.push(g.diff(y, s));
        }
    }
    let at = g.substitute(&roots, &map);
    let ex = expand(g, &at);
    let nice: Vec<Id> = ex.iter().map(|&e| tidy(g, e)).collect();
    nice.chunks(n + 1)
        .map(|c| Expansion {
            zeroth: c[0],
            first: c[1..].to_vec(),
        })
        .collect()
}

/// Partial linearization of the solution `u̇` of `mass · u̇ = forcing`
/// (`mass` square, row-major): zeroth order `M₀⁻¹ f₀` and first order
/// `M₀⁻¹ (∂f/∂s − ∂M/∂s · M₀⁻¹ f₀)` for each small symbol `s`, where `M₀`,
/// `f₀` are `M`, `f` at `point`. Fails if `M₀` is singular.
pub fn linearize_implicit(
    g: &mut Graph,
    mass: &[Vec<Id>],
    forcing: &[Id],
    small: &[SymId],
    point: &[(SymId, Id)],
) -> Result<Vec<Expansion>, KaneError> {
    let n = forcing.len();
    let k = small.len();
    let map = point_map(g, small, point);
    // roots: M, f, then for each s: ∂M/∂s, ∂f/∂s
    let mut roots: Vec<Id> = Vec::with_capacity((n * n + n) * (k + 1));
    roots.extend(mass.iter().flatten().copied());
    roots.extend(forcing.iter().copied());
    for &s in small {
        for &e in mass.iter().flatten() {
            roots.push(g.diff(e, s));
        }
        for &e in forcing {
            roots.push(g.diff(e, s));
        }
    }
    let at = g.substitute(&roots, &map);
    let at = expand(g, &at);
    let block = n * n + n;
    let split = |b: &[Id]| -> (Vec<Vec<Id>>, Vec<Id>) {
        let m: Vec<Vec<Id>> = (0..n).map(|r| b[r * n..(r + 1) * n].to_vec()).collect();
        (m, b[n * n..n * n + n].to_vec())
    };
    let (m0, f0) = split(&at[..block]);
    let x0 = solve_linear(g, &m0, &f0)?;
    let x0 = expand(g, &x0);
    let mut firsts: Vec<Vec<Id>> = Vec::with_capacity(k);
    for j in 0..k {
        let (dm, df) = split(&at[block * (j + 1)..block * (j + 2)]);
        let rhs: Vec<Id> = (0..n)
            .map(|r| {
                let mut terms: Vec<(Id, f64)> = vec![(df[r], 1.0)];
                for c in 0..n {
                    let t = g.mul(dm[r][c], x0[c]);
                    terms.push((t, -1.0));
                }
                g.add_terms(0.0, &terms)
            })
            .collect();
        let rhs = expand(g, &rhs);
        let x = solve_linear(g, &m0, &rhs)?;
        firsts.push(expand(g, &x));
    }
    Ok((0..n)
        .map(|r| Expansion {
            zeroth: tidy(g, x0[r]),
            first: (0..k).map(|j| tidy(g, firsts[j][r])).collect(),
        })
        .collect())
}

/// A polynomial over atoms during expansion: constant plus scaled terms
/// (each term a non-constant, non-sum node).
#[derive(Clone, Debug)]
struct Poly {
    konst: f64,
    terms: Vec<(Id, f64)>,
}

impl Poly {
    fn of(g: &Graph, id: Id) -> Poly {
        match g.node(id) {
            Node::Num(n) => Poly {
                konst: n.get(),
                terms: Vec::new(),
            },
            Node::Add(c0, t) => Poly {
                konst: c0.get(),
                terms: t.iter().map(|(t, c)| (*t, c.get())).collect(),
            },
            _ => Poly {
                konst: 0.0,
                terms: vec![(id, 1.0)],
            },
        }
    }

    fn build(&self, g: &mut Graph) -> Id {
        g.add_terms(self.konst, &self.terms)
    }

    /// `self · other`, collected.
    fn mul(&self, g: &mut Graph, other: &Poly) -> Poly {
        let mut terms: Vec<(Id, f64)> =
            Vec::with_capacity((self.terms.len() + 1) * (other.terms.len() + 1));
        let mut konst = self.konst * other.konst;
        if other.konst != 0.0 {
            terms.extend(self.terms.iter().map(|&(t, c)| (t, c * other.konst)));
        }
        if self.konst != 0.0 {
            terms.extend(other.terms.iter().map(|&(t, c)| (t, c * self.konst)));
        }
        for &(a, ca) in &self.terms {
            for &(b, cb) in &other.terms {
                let p = g.mul(a, b);
                match g.node(p) {
                    Node::Num(n) => konst += ca * cb * n.get(),
                    _ => terms.push((p, ca * cb)),
                }
            }
        }
        let id = g.add_terms(konst, &terms);
        Poly::of(g, id)
    }
}

/// `base^e` as an atom of the normal form, for a base already in normal
/// form that is a sum: the sum is scaled so that its first term (or its
/// constant, if it has one) is 1, and the scale becomes a coefficient, so
/// `(2a + 2b)⁻¹` and `(a + b)⁻¹/2` are the same atom.
fn power_atom(g: &mut Graph, base: Id, e: f64) -> Id {
    if let Node::Add(c0, terms) = g.node(base) {
        let lead = if c0.get() != 0.0 {
            c0.get()
        } else {
            terms[0].1.get()
        };
        if lead != 1.0 && (lead > 0.0 || e.fract() == 0.0) {
            let unit = g.scale(1.0 / lead, base);
            let p = g.pow(unit, e);
            return g.scale(lead.powf(e), p);
        }
    }
    g.pow(base, e)
}

/// Largest integer power of a sum that [`expand`] multiplies out; higher
/// powers stay atoms.
const MAX_EXPANDED_POWER: f64 = 12.0;

/// The expanded normal form of each root: products of sums multiplied out
/// (integer powers of sums up to 12 too), like terms collected; a sum under
/// a negative or fractional power, and the argument of a function, are
/// themselves in normal form and become atoms. Two rational functions that
/// are equal with the same denominators (up to a constant factor) get the
/// same node; an exact zero becomes the constant 0. Common factors are not
/// cancelled between numerator and denominator.
pub fn expand(g: &mut Graph, roots: &[Id]) -> Vec<Id> {
    let order = g.reachable(roots);
    let mut memo: HashMap<Id, Id> =
        HashMap::with_capacity_and_hasher(order.len(), Default::default());
    for id in order {
        let r = match g.node(id).clone() {
            Node::Num(_) | Node::Sym(_) => id,
            Node::Call(f, a) => {
                let a2 = memo[&a];
                g.call(f, a2)
            }
            Node::Add(c0, terms) => {
                let t: Vec<(Id, f64)> = terms.iter().map(|(t, c)| (memo[t], c.get())).collect();
                g.add_terms(c0.get(), &t)
            }
            Node::Mul(factors) => {
                let mut acc = Poly {
                    konst: 1.0,
                    terms: Vec::new(),
                };
                for (b, e) in factors.iter() {
                    let (b, e) = (memo[b], e.get());
                    let is_sum = matches!(g.node(b), Node::Add(..));
                    if is_sum && e > 0.0 && e.fract() == 0.0 && e <= MAX_EXPANDED_POWER {
                        let p = Poly::of(g, b);
                        for _ in 0..e as usize {
                            acc = acc.mul(g, &p);
                        }
                    } else {
                        let atom = if is_sum {
                            power_atom(g, b, e)
                        } else {
                            g.pow(b, e)
                        };
                        let p = Poly::of(g, atom);
                        acc = acc.mul(g, &p);
                    }
                }
                acc.build(g)
            }
        };
        memo.insert(id, r);
    }
    roots.iter().map(|r| memo[r]).collect()
}

/// The factors of one term of a normal form: `(base, exponent)`.
fn factors_of(g: &Graph, t: Id) -> Vec<(Id, f64)> {
    match g.node(t) {
        Node::Mul(f) => f.iter().map(|(b, e)| (*b, e.get())).collect(),
        _ => vec![(t, 1.0)],
    }
}

/// Presentation form of an expression in [`expand`]ed normal form: the
/// factors common to every term of a sum (each base that occurs in all
/// terms with exponents of one sign, to the smallest such power) are pulled
/// out, e.g. `m·r1²·ω²·r1/D + m·r1²·ω²·r2/D` becomes `m·r1²·ω²·(r1 + r2)/D`,
/// and with them a numeric factor that divides every coefficient (or the
/// sign of the first term).
/// The value is unchanged; [`expand`] undoes it.
pub fn tidy(g: &mut Graph, e: Id) -> Id {
    let terms: Vec<(Id, f64)> = match g.node(e) {
        Node::Add(c0, t) if t.len() >= 2 && c0.get() == 0.0 => {
            t.iter().map(|(t, c)| (*t, c.get())).collect()
        }
        _ => return e,
    };
    let per_term: Vec<Vec<(Id, f64)>> = terms.iter().map(|(t, _)| factors_of(g, *t)).collect();
    let mut common: Vec<(Id, f64)> = Vec::new();
    for &(b, e0) in &per_term[0] {
        let mut ex = e0;
        let mut ok = true;
        for f in &per_term[1..] {
            match f.iter().find(|(bb, _)| *bb == b) {
                Some(&(_, e1)) if e1.signum() == e0.signum() => {
                    ex = if e0 > 0.0 { ex.min(e1) } else { ex.max(e1) };
                }
                _ => {
                    ok = false;
                    break;
                }
            }
        }
        if ok {
            common.push((b, ex));
        }
    }
    if common.is_empty() {
        return e;
    }
    // the overall factor: the first term's coefficient when every other
    // coefficient is an integer multiple of it, else its sign
    let lead = terms[0].1;
    let factor = if terms.iter().all(|(_, c)| (c / lead).fract() == 0.0) {
        lead
    } else {
        lead.signum()
    };
    let inverse: Vec<(Id, f64)> = common.iter().map(|&(b, x)| (b, -x)).collect();
    let reduced: Vec<(Id, f64)> = terms
        .iter()
        .map(|&(t, c)| {
            let mut f = inverse.clone();
            f.push((t, 1.0));
            (g.mul_factors(&f), c / factor)
        })
        .collect();
    let sum = g.add_terms(0.0, &reduced);
    let mut f = common;
    f.push((sum, 1.0));
    let p = g.mul_factors(&f);
    g.scale(factor, p)
}

/// `a − b` in normal form: the constant 0 when `a` and `b` are the same
/// rational function in the same atoms.
pub fn difference(g: &mut Graph, a: Id, b: Id) -> Id {
    let d = g.sub(a, b);
    expand(g, &[d])[0]
}

/// Row names of the top's linearization: the state derivatives.
pub const ROWS: [&str; 7] = [
    "q1dot", "q2dot", "q3dot", "q4dot", "u3dot", "u4dot", "u5dot",
];
/// Column names: the small symbols (the flat cases use the first four).
pub const COLUMNS: [&str; 6] = ["q3", "q4", "u3", "u4", "hx", "hy"];

/// Which surface and tip the top's linearization is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TopCase {
    /// Any surface: slopes hx, hy small, curvatures hxx, hxy, hyy kept
    /// (eqs. 40-45).
    Curved,
    /// Flat horizontal surface, h ≡ 0 (eqs. 34-39; with r1 = 0, eqs. 29-31).
    Flat,
    /// Flat surface and a fixed tip: also r1 = 0 (eqs. 29-31).
    FlatFixedTip,
}

impl TopCase {
    /// The small symbols' names (columns).
    pub fn columns(self) -> &'static [&'static str] {
        match self {
            TopCase::Curved => &COLUMNS,
            TopCase::Flat | TopCase::FlatFixedTip => &COLUMNS[..4],
        }
    }
}

/// The top's partial linearization.
#[derive(Clone, Debug)]
pub struct TopLinearization {
    /// The case.
    pub case: TopCase,
    /// The spin symbol `w` (ω), substituted for u5.
    pub w: SymId,
    /// The small symbols, in column order.
    pub small: Vec<SymId>,
    /// One expansion per row of [`ROWS`], first-order terms in column order.
    pub rows: Vec<Expansion>,
}

impl TopLinearization {
    /// The first-order coefficient of `row` with respect to `column`.
    pub fn coefficient(&self, row: &str, column: &str) -> Option<Id> {
        let r = ROWS.iter().position(|x| *x == row)?;
        let c = self.case.columns().iter().position(|x| *x == column)?;
        Some(self.rows[r].first[c])
    }
}

/// The partial linearization of the top's state derivatives q1̇..q4̇, u3̇,
/// u4̇, u5̇ about the upright spinning state q3 = q4 = u3 = u4 = 0 (and slopes
/// hx = hy = 0 for [`TopCase::Curved`]), with u5 replaced by the symbol `w`
/// and τ = 0. The dependent speeds give q1̇, q2̇; u3̇..u5̇ come from Kane's
/// `M u̇ = f` by [`linearize_implicit`]. Flat cases substitute h ≡ 0 (and
/// r1 = 0) first.
pub fn top_partial_linearization(
    top: &mut TopDerivation,
    case: TopCase,
) -> Result<TopLinearization, KaneError> {
    let out = top.abstract_outputs();
    let sym = top.sym.clone();
    let g = &mut top.graph;
    let w = g.symbol("w");
    let we = g.sym(w);
    let zero = g.num(0.0);
    let [_, hx, hy, _, _, _] = sym.surface;
    // fixed substitutions: u5 -> w, tau -> 0, and the case's surface / tip
    let mut pre: Vec<(SymId, Id)> = vec![(sym.u[4], we), (sym.tau, zero)];
    if case != TopCase::Curved {
        pre.extend(sym.surface.iter().map(|&s| (s, zero)));
    }
    if case == TopCase::FlatFixedTip {
        pre.push((sym.params[2], zero));
    }
    let mut small = vec![sym.q[2], sym.q[3], sym.u[2], sym.u[3]];
    if case == TopCase::Curved {
        small.extend([hx, hy]);
    }
    let [m00, m01, m02, m11, m12, m22] = out.mass_upper;
    let mut roots = vec![out.dependent[0], out.dependent[1]];
    roots.extend([m00, m01, m02, m11, m12, m22]);
    roots.extend(out.forcing);
    let r = g.substitute(&roots, &pre);
    let u3 = g.sym(sym.u[2]);
    let u4 = g.sym(sym.u[3]);
    let explicit = partial_linearize(g, &[r[0], r[1], u3, u4], &small, &[]);
    let mass = vec![
        vec![r[2], r[3], r[4]],
        vec![r[3], r[5], r[6]],
        vec![r[4], r[6], r[7]],
    ];
    let implicit = linearize_implicit(g, &mass, &r[8..11], &small, &[])?;
    let mut rows = explicit;
    rows.extend(implicit);
    Ok(TopLinearization {
        case,
        w,
        small,
        rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expand_multiplies_out_and_cancels() {
        let mut g = Graph::new();
        let a = g.var("a");
        let b = g.var("b");
        let s = g.add(a, b);
        let sq = g.pow(s, 2.0);
        let a2 = g.pow(a, 2.0);
        let b2 = g.pow(b, 2.0);
        let ab = g.mul(a, b);
        let want = g.add_terms(0.0, &[(a2, 1.0), (ab, 2.0), (b2, 1.0)]);
        assert_ne!(sq, want);
        assert_eq!(expand(&mut g, &[sq])[0], want);
        // (a+b)^2/(2a+2b) - (a^2+2ab+b^2)/(2(a+b)) == 0
        let two_s = g.scale(2.0, s);
        let l = g.div(sq, two_s);
        let r = g.div(want, two_s);
        let z = difference(&mut g, l, r);
        assert!(g.is_num(z, 0.0));
        // and a genuine difference stays
        let d = difference(&mut g, l, a);
        assert!(!g.is_num(d, 0.0));
    }

    #[test]
    fn tidy_pulls_out_common_factors() {
        let mut g = Graph::new();
        let m = g.var("m");
        let r1 = g.var("r1");
        let r2 = g.var("r2");
        let d = g.var("D");
        let s = g.add(r1, r2);
        let e = g.product(&[m, r1, r1, s]);
        let e = g.div(e, d);
        let x = expand(&mut g, &[e])[0];
        let t = tidy(&mut g, x);
        assert_eq!(g.to_text(t), "m*r1^2*(r1 + r2)/D");
        assert_eq!(expand(&mut g, &[t])[0], x);
        // a numeric factor common to all coefficients comes out too
        let e2 = g.scale(-2.0, e);
        let x2 = expand(&mut g, &[e2])[0];
        let t2 = tidy(&mut g, x2);
        assert_eq!(g.to_text(t2), "-2*m*r1^2*(r1 + r2)/D");
    }

    #[test]
    fn linearizes_explicit_and_implicit() {
        // y = sin(x)·k + x²·k², small x about 0: y0 = 0, dy/dx = k
        let mut g = Graph::new();
        let xs = g.symbol("x");
        let x = g.sym(xs);
        let k = g.var("k");
        let sx = g.sin(x);
        let t1 = g.mul(sx, k);
        let x2 = g.pow(x, 2.0);
        let k2 = g.pow(k, 2.0);
        let t2 = g.mul(x2, k2);
        let y = g.add(t1, t2);
        let e = partial_linearize(&mut g, &[y], &[xs], &[]);
        assert!(g.is_num(e[0].zeroth, 0.0));
        assert_eq!(e[0].first[0], k);
        // (k + x) u̇ = k + 2x: u̇ = 1 + x/k + O(x²)
        let kx = g.add(k, x);
        let two_x = g.scale(2.0, x);
        let f = g.add(k, two_x);
        let l = linearize_implicit(&mut g, &[vec![kx]], &[f], &[xs], &[]).unwrap();
        assert!(g.is_num(l[0].zeroth, 1.0));
        let want = g.pow(k, -1.0);
        assert_eq!(l[0].first[0], want);
    }
}
