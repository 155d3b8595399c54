//! The lowering on deep and wide inputs: the tape grows linearly with the
//! input, deep nesting does not overflow the stack, and the tape computes
//! what the DAG does. (Time and memory: `examples/lowering_scale.rs`.)

use kanegen_codegen::expr::{Graph, Id, SymId};
use kanegen_codegen::tape::{LoweringWork, Tape, TapeError};
use kanegen_codegen::top::TopDerivation;

fn nested_sin(g: &mut Graph, n: usize) -> Id {
    let mut e = g.var("x");
    for _ in 0..n {
        e = g.sin(e);
    }
    e
}

/// The tape of `outs` over all symbols, checked against `Graph::eval` at
/// two points; returns its instruction count.
fn lowered(g: &Graph, outs: &[Id]) -> usize {
    let inputs: Vec<SymId> = (0..g.symbol_count() as u32).map(SymId).collect();
    let t = Tape::build(g, &inputs, outs).unwrap();
    for shift in [0.0, 0.37] {
        let env: Vec<f64> = (0..inputs.len())
            .map(|k| 0.3 + shift + 0.11 * k as f64)
            .collect();
        let (got, want) = (t.eval(&env), g.eval(outs, &env));
        for (a, b) in got.iter().zip(&want) {
            assert!((a - b).abs() <= 1e-12 * b.abs().max(1.0), "{a} vs {b}");
        }
    }
    t.op_count()
}

/// h = sin(sin(…sin(x))) and its derivatives as the surface tape has them:
/// hx is a product of n cosines, hxx a sum of n products of about n factors.
fn surface_instrs(n: usize) -> usize {
    let mut g = Graph::new();
    let xs = g.symbol("x");
    let h = nested_sin(&mut g, n);
    let hx = g.diff(h, xs);
    let hxx = g.diff(hx, xs);
    lowered(&g, &[h, hx, hxx])
}

#[test]
fn nested_sine_and_its_derivatives_lower_to_a_linear_tape() {
    let (a, b) = (surface_instrs(200), surface_instrs(400));
    assert!(a >= 3 * 200, "{a}");
    assert!(b <= 2 * a + 16, "instrs(400) = {b}, instrs(200) = {a}");
}

#[test]
fn deep_nesting_lowers_on_a_small_stack() {
    let t = std::thread::Builder::new()
        .stack_size(2 << 20)
        .spawn(|| {
            let mut g = Graph::new();
            let h = nested_sin(&mut g, 3000);
            // nested sums and products too: a ← x·sin(a) + y, 3000 deep
            let (x, y) = (g.var("x"), g.var("y"));
            let mut a = x;
            for _ in 0..3000 {
                let s = g.sin(a);
                let p = g.mul(x, s);
                a = g.add(p, y);
            }
            (lowered(&g, &[h]), lowered(&g, &[h, a]))
        })
        .unwrap()
        .join()
        .unwrap();
    assert_eq!(t.0, 3000);
    assert!(t.1 <= 3000 + 3 * 3000, "{}", t.1);
}

/// One sum of n products v_i·v_(i+1)·sin(v_i).
fn wide_instrs(n: usize) -> usize {
    let mut g = Graph::new();
    let v: Vec<Id> = (0..=n).map(|i| g.var(&format!("v{i}"))).collect();
    let terms: Vec<Id> = (0..n)
        .map(|i| {
            let s = g.sin(v[i]);
            g.product(&[v[i], v[i + 1], s])
        })
        .collect();
    let s = g.sum(&terms);
    lowered(&g, &[s])
}

#[test]
fn wide_sums_and_many_products_lower_to_a_linear_tape() {
    let (a, b) = (wide_instrs(400), wide_instrs(800));
    assert!(a >= 400, "{a}");
    assert!(b <= 2 * a + 16, "instrs(800) = {b}, instrs(400) = {a}");
    // many outputs sharing runs of operands: v_i … v_(i+7)
    let prods = |n: usize| {
        let mut g = Graph::new();
        let v: Vec<Id> = (0..n + 8).map(|i| g.var(&format!("v{i}"))).collect();
        let outs: Vec<Id> = (0..n).map(|i| g.product(&v[i..i + 8])).collect();
        lowered(&g, &outs)
    };
    let (a, b) = (prods(300), prods(600));
    assert!(a >= 300, "{a}");
    assert!(b <= 2 * a + 16, "instrs(600) = {b}, instrs(300) = {a}");
}

#[test]
fn long_products_share_their_common_runs() {
    // hx of a nested sine: the products cos(s0)·…·cos(s(k−1)) for every k
    // are one chain, not k multiplications each
    let mut g = Graph::new();
    let xs = g.symbol("x");
    let h = nested_sin(&mut g, 300);
    let hx = g.diff(h, xs);
    let n = lowered(&g, &[h, hx]);
    assert!(n <= 3 * 300, "{n}");
}

#[test]
fn too_large_is_a_typed_error() {
    let e = TapeError::TooLarge { size: 10, limit: 5 };
    assert_eq!(
        e.to_string(),
        "expression too large: 10 nodes and operands (limit 5)"
    );
}

/// The work of lowering the top's equations (dynamics, contact, energy, as
/// `Model::tapes` of the top lowers them) on the surface sin(sin(…sin(x))) of
/// n levels, built directly in the graph (the parser takes 64).
fn top_work(n: usize) -> Vec<LoweringWork> {
    let mut top = TopDerivation::derive().unwrap();
    let h = nested_sin(&mut top.graph, n);
    let out = top.bind_surface(h);
    let inputs = top.inputs();
    [out.dynamics(), out.contact(), vec![out.energy]]
        .iter()
        .map(|outs| Tape::build_measured(&top.graph, &inputs, outs).unwrap().1)
        .collect()
}

#[test]
fn the_top_on_a_deeply_nested_surface_lowers_in_linear_work() {
    // the input is quadratic in n (hxx has n terms of about n factors); the
    // factoring must not be: past the Horner limit (n³ > 2²⁰ for hxx) no
    // level of any sum may factor hxx again after flattening it into a
    // product's quotient, which made this cubic (n = 200: 2.7 M list
    // entries and 22 k new nodes of ~n operands in each of two sums)
    let (a, b) = (top_work(150), top_work(300));
    for w in a.iter().chain(&b) {
        assert!(w.factored <= 3 * w.input, "{w:?}");
        assert!(w.plans <= 2 * w.input, "{w:?}");
    }
    for (x, y) in a.iter().zip(&b) {
        assert!(y.instrs <= 2 * x.instrs + 16, "{x:?} then {y:?}");
    }
}
