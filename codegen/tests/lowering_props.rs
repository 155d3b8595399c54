//! Properties of the symbolic engine on random expressions in x and y built
//! from `+ - * /`, unary minus, `sin cos exp sqrt` and `powi`:
//! - canonicalisation keeps values: [`Graph::eval`] of the built DAG equals a
//!   direct f64 evaluation of the same expression tree;
//! - the lowering keeps values: [`Tape::eval`] of several outputs lowered
//!   together (with their derivatives, so that outputs share work) equals
//!   [`Graph::eval`];
//! - symbolic derivatives agree with central finite differences.
//!
//! Different evaluation orders of one expression round differently, and a
//! cancelling sum can lose every digit: values are compared relative to the
//! larger of the value and the expression's rounding scale, a running bound
//! on the magnitudes rounding errors are proportional to (|a| + |b| for a
//! sum, |b|·scale(a) + |a|·scale(b) for a product, and so on). Points where
//! a value is not finite (or huge) are skipped.

use kanegen_codegen::expr::{Graph, Id, SymId};
use kanegen_codegen::tape::Tape;
use proptest::prelude::*;

#[derive(Clone, Debug)]
enum Tree {
    X,
    Y,
    Const(f64),
    Add(Box<Tree>, Box<Tree>),
    Sub(Box<Tree>, Box<Tree>),
    Mul(Box<Tree>, Box<Tree>),
    Div(Box<Tree>, Box<Tree>),
    Neg(Box<Tree>),
    Sin(Box<Tree>),
    Cos(Box<Tree>),
    Exp(Box<Tree>),
    Sqrt(Box<Tree>),
    Powi(Box<Tree>, i32),
}

fn tree() -> impl Strategy<Value = Tree> {
    let leaf = prop_oneof![
        3 => Just(Tree::X),
        3 => Just(Tree::Y),
        2 => (-4i32..=4).prop_map(|k| Tree::Const(f64::from(k) * 0.5)),
        1 => (-3.0f64..3.0).prop_map(Tree::Const),
    ];
    leaf.prop_recursive(6, 48, 2, |inner| {
        let b = |t: Tree| Box::new(t);
        prop_oneof![
            4 => (inner.clone(), inner.clone()).prop_map(move |(l, r)| Tree::Add(b(l), b(r))),
            3 => (inner.clone(), inner.clone()).prop_map(move |(l, r)| Tree::Sub(b(l), b(r))),
            4 => (inner.clone(), inner.clone()).prop_map(move |(l, r)| Tree::Mul(b(l), b(r))),
            2 => (inner.clone(), inner.clone()).prop_map(move |(l, r)| Tree::Div(b(l), b(r))),
            1 => inner.clone().prop_map(move |t| Tree::Neg(b(t))),
            1 => inner.clone().prop_map(move |t| Tree::Sin(b(t))),
            1 => inner.clone().prop_map(move |t| Tree::Cos(b(t))),
            1 => inner.clone().prop_map(move |t| Tree::Exp(b(t))),
            1 => inner.clone().prop_map(move |t| Tree::Sqrt(b(t))),
            1 => (inner, -3i32..=4).prop_map(move |(t, n)| Tree::Powi(b(t), n)),
        ]
    })
}

/// Value and rounding scale of the tree at (x, y), evaluated directly.
fn direct(t: &Tree, x: f64, y: f64) -> (f64, f64) {
    match t {
        Tree::X => (x, x.abs()),
        Tree::Y => (y, y.abs()),
        Tree::Const(c) => (*c, c.abs()),
        Tree::Add(a, b) | Tree::Sub(a, b) => {
            let ((va, sa), (vb, sb)) = (direct(a, x, y), direct(b, x, y));
            let v = if matches!(t, Tree::Add(..)) {
                va + vb
            } else {
                va - vb
            };
            (v, sa + sb)
        }
        Tree::Mul(a, b) => {
            let ((va, sa), (vb, sb)) = (direct(a, x, y), direct(b, x, y));
            (va * vb, vb.abs() * sa + va.abs() * sb)
        }
        Tree::Div(a, b) => {
            let ((va, sa), (vb, sb)) = (direct(a, x, y), direct(b, x, y));
            let q = va / vb;
            (q, (sa + q.abs() * sb) / vb.abs())
        }
        Tree::Neg(a) => {
            let (v, s) = direct(a, x, y);
            (-v, s)
        }
        Tree::Sin(a) | Tree::Cos(a) => {
            let (v, s) = direct(a, x, y);
            let r = if matches!(t, Tree::Sin(..)) {
                v.sin()
            } else {
                v.cos()
            };
            (r, s + 1.0)
        }
        Tree::Exp(a) => {
            let (v, s) = direct(a, x, y);
            let e = v.exp();
            (e, e * (s + 1.0))
        }
        Tree::Sqrt(a) => {
            let (v, s) = direct(a, x, y);
            let r = v.sqrt();
            (r, s / (2.0 * r) + r)
        }
        Tree::Powi(a, n) => {
            let (v, s) = direct(a, x, y);
            let k = *n;
            let p = v.powi(k);
            let nf = f64::from(k);
            (
                p,
                (nf * v.powi(k - 1)).abs() * s + p.abs() * (nf.abs() + 1.0),
            )
        }
    }
}

fn build(g: &mut Graph, t: &Tree, x: Id, y: Id) -> Id {
    match t {
        Tree::X => x,
        Tree::Y => y,
        Tree::Const(c) => g.num(*c),
        Tree::Add(a, b) => {
            let (a, b) = (build(g, a, x, y), build(g, b, x, y));
            g.add(a, b)
        }
        Tree::Sub(a, b) => {
            let (a, b) = (build(g, a, x, y), build(g, b, x, y));
            g.sub(a, b)
        }
        Tree::Mul(a, b) => {
            let (a, b) = (build(g, a, x, y), build(g, b, x, y));
            g.mul(a, b)
        }
        Tree::Div(a, b) => {
            let (a, b) = (build(g, a, x, y), build(g, b, x, y));
            g.div(a, b)
        }
        Tree::Neg(a) => {
            let a = build(g, a, x, y);
            g.neg(a)
        }
        Tree::Sin(a) => {
            let a = build(g, a, x, y);
            g.sin(a)
        }
        Tree::Cos(a) => {
            let a = build(g, a, x, y);
            g.cos(a)
        }
        Tree::Exp(a) => {
            let a = build(g, a, x, y);
            g.exp(a)
        }
        Tree::Sqrt(a) => {
            let a = build(g, a, x, y);
            g.sqrt(a)
        }
        Tree::Powi(a, n) => {
            let a = build(g, a, x, y);
            g.pow(a, f64::from(*n))
        }
    }
}

/// The rounding scale of each root evaluated as the DAG stands (the
/// analogue of [`direct`]'s second value, node by node).
fn dag_scale(g: &Graph, roots: &[Id], env: &[f64]) -> Vec<f64> {
    use kanegen_codegen::expr::{Func, Node, powf};
    let order = g.reachable(roots);
    let mut val: std::collections::HashMap<Id, (f64, f64)> = std::collections::HashMap::new();
    for &id in &order {
        let vs = match g.node(id) {
            Node::Num(n) => (n.get(), n.get().abs()),
            Node::Sym(s) => (env[s.0 as usize], env[s.0 as usize].abs()),
            Node::Add(c0, t) => {
                let v = t
                    .iter()
                    .fold(c0.get(), |acc, (t, c)| acc + c.get() * val[t].0);
                let s = t
                    .iter()
                    .fold(c0.get().abs(), |acc, (t, c)| acc + c.get().abs() * val[t].1);
                (v, s)
            }
            Node::Mul(f) => {
                let v = f
                    .iter()
                    .fold(1.0, |acc, (b, e)| acc * powf(val[b].0, e.get()));
                let mut s = v.abs();
                for (i, (b, e)) in f.iter().enumerate() {
                    let e = e.get();
                    let (vb, sb) = val[b];
                    let mut term = e.abs() * sb * vb.abs().powf(e - 1.0);
                    for (j, (c, ec)) in f.iter().enumerate() {
                        if i != j {
                            term *= val[c].0.abs().powf(ec.get());
                        }
                    }
                    s += term;
                }
                (v, s)
            }
            Node::Call(f, a) => {
                let (va, sa) = val[a];
                let v = f.apply(va);
                let s = match f {
                    Func::Exp => v * (sa + 1.0),
                    _ => sa + v.abs() + 1.0,
                };
                (v, s)
            }
        };
        val.insert(id, vs);
    }
    roots.iter().map(|r| val[r].1).collect()
}

/// Usable for a comparison: finite and not astronomically large.
fn tame(v: f64) -> bool {
    v.is_finite() && v.abs() < 1e100
}

fn close(a: f64, b: f64, scale: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(scale)
}

struct Setup {
    g: Graph,
    xs: SymId,
    ys: SymId,
    roots: Vec<Id>,
    /// ∂/∂x and ∂/∂y of each root.
    dx: Vec<Id>,
    dy: Vec<Id>,
}

fn setup(trees: &[Tree]) -> Setup {
    let mut g = Graph::new();
    let xs = g.symbol("x");
    let ys = g.symbol("y");
    let (x, y) = (g.sym(xs), g.sym(ys));
    let roots: Vec<Id> = trees.iter().map(|t| build(&mut g, t, x, y)).collect();
    let dx = roots.iter().map(|&r| g.diff(r, xs)).collect();
    let dy = roots.iter().map(|&r| g.diff(r, ys)).collect();
    Setup {
        g,
        xs,
        ys,
        roots,
        dx,
        dy,
    }
}

fn env(s: &Setup, x: f64, y: f64) -> Vec<f64> {
    let mut e = vec![f64::NAN; s.g.symbol_count()];
    e[s.xs.0 as usize] = x;
    e[s.ys.0 as usize] = y;
    e
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 384, ..ProptestConfig::default() })]

    #[test]
    fn canonical_dag_keeps_values(t in tree(), x in -2.5f64..2.5, y in -2.5f64..2.5) {
        let s = setup(std::slice::from_ref(&t));
        let e = env(&s, x, y);
        let got = s.g.eval(&s.roots, &e)[0];
        let (want, scale) = direct(&t, x, y);
        let scale = scale.max(dag_scale(&s.g, &s.roots, &e)[0]);
        if tame(got) && tame(want) && tame(scale) {
            prop_assert!(close(got, want, scale, 1e-12), "{got} vs direct {want} (scale {scale}) for {t:?}");
        }
    }

    #[test]
    fn tape_matches_graph_eval(
        trees in proptest::collection::vec(tree(), 1..5),
        x in -2.5f64..2.5,
        y in -2.5f64..2.5,
    ) {
        let s = setup(&trees);
        let mut outs = s.roots.clone();
        outs.extend(&s.dx);
        outs.extend(&s.dy);
        let tape = Tape::build(&s.g, &[s.xs, s.ys], &outs).unwrap();
        let got = tape.eval(&[x, y]);
        let e = env(&s, x, y);
        let want = s.g.eval(&outs, &e);
        let scale = dag_scale(&s.g, &outs, &e);
        for (k, ((&a, &b), &sc)) in got.iter().zip(&want).zip(&scale).enumerate() {
            if tame(a) && tame(b) && tame(sc) {
                prop_assert!(close(a, b, sc, 1e-12), "output {k}: tape {a} vs graph {b} (scale {sc})");
            }
        }
    }

    #[test]
    fn derivatives_match_central_differences(t in tree(), x in -2.5f64..2.5, y in -2.5f64..2.5) {
        let s = setup(std::slice::from_ref(&t));
        let tape = Tape::build(&s.g, &[s.xs, s.ys], &[s.roots[0], s.dx[0], s.dy[0]]).unwrap();
        let at = |px: f64, py: f64| tape.eval(&[px, py]);
        let v = at(x, y);
        let (f, dfx, dfy) = (v[0], v[1], v[2]);
        for (axis, d) in [(0usize, dfx), (1, dfy)] {
            let p = [x, y][axis];
            let quotient = |h: f64| {
                let (mut lo, mut hi) = ([x, y], [x, y]);
                lo[axis] -= h;
                hi[axis] += h;
                (at(hi[0], hi[1])[0] - at(lo[0], lo[1])[0]) / (2.0 * h)
            };
            let h = 1e-4 * p.abs().max(1.0);
            let (q1, q2, q3) = (quotient(h), quotient(h / 2.0), quotient(h / 4.0));
            // the step must be short against the length over which f
            // changes, or the quotients alias an oscillation
            if !(tame(f) && tame(d) && tame(q1) && tame(q2) && tame(q3))
                || d.abs() * h > 1e-2 * f.abs().max(1.0)
            {
                continue;
            }
            // Richardson: q(h/2) + (q(h/2) − q(h))/3 has error O(h⁴); two
            // such estimates that disagree mean a singularity or a very
            // curved function nearby, where differences say nothing
            let (r1, r2) = (q2 + (q2 - q1) / 3.0, q3 + (q3 - q2) / 3.0);
            let spread = (r1 - r2).abs();
            let mag = d.abs().max(r2.abs()).max(1e-3);
            if spread > 1e-5 * mag {
                continue;
            }
            let rounding = 1e-14 * f.abs().max(1.0) / h;
            prop_assert!(
                (d - r2).abs() <= 1e-6 * mag + 10.0 * spread + rounding,
                "d/d{} = {d} but central differences give {r2} (spread {spread}) for {t:?}",
                ["x", "y"][axis]
            );
        }
    }
}
