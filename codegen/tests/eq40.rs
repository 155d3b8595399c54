//! The generated partial linearization against the paper's printed
//! linearized equations: (29)-(31) and (34)-(39) agree term by term; in
//! (40)-(42) exactly two printed coefficients differ (sign errors), and a
//! first-principles check (isotropy about the vertical) independent of the
//! printed equations decides for the generated ones.

use kanegen_codegen::expr::{Graph, Id};
use kanegen_codegen::linearize::{
    COLUMNS, ROWS, TopCase, TopLinearization, expand, top_partial_linearization,
};
use kanegen_codegen::paper::{self, SAMPLES, Samples, Verdict, compare_table};
use kanegen_codegen::top::{PAPER_PARAMS, PARAM_NAMES, TopDerivation};

fn linearized(case: TopCase) -> (TopDerivation, TopLinearization) {
    let mut top = TopDerivation::derive().unwrap();
    let lin = top_partial_linearization(&mut top, case).unwrap();
    (top, lin)
}

#[test]
fn flat_fixed_tip_recovers_eqs_29_to_31() {
    let (mut top, lin) = linearized(TopCase::FlatFixedTip);
    let g = &mut top.graph;
    let table = paper::eq29(g);
    assert_eq!(table.terms.len(), 16);
    let s = Samples::table1(g, SAMPLES);
    let cmp = compare_table(g, &table, &lin, &s).unwrap();
    for c in &cmp {
        assert!(
            c.verdict.agrees(),
            "({}, {}) of eq. {}: paper {} generated {} ({:?})",
            c.row,
            c.column,
            c.equation,
            g.to_text(c.paper),
            g.to_text(c.generated),
            c.verdict
        );
    }
    // with r1 = 0 the tip point R does not move: q1dot = q2dot = 0
    for row in ["q1dot", "q2dot", "u5dot"] {
        for col in TopCase::FlatFixedTip.columns() {
            let e = lin.coefficient(row, col).unwrap();
            assert!(g.is_num(e, 0.0), "{row} {col}: {}", g.to_text(e));
        }
    }
}

#[test]
fn flat_finite_tip_recovers_eqs_34_to_39() {
    let (mut top, lin) = linearized(TopCase::Flat);
    let g = &mut top.graph;
    let table = paper::eq34(g);
    assert_eq!(table.terms.len(), 24);
    let s = Samples::table1(g, SAMPLES);
    let cmp = compare_table(g, &table, &lin, &s).unwrap();
    for c in &cmp {
        assert_eq!(
            c.verdict,
            Verdict::Symbolic,
            "({}, {}) of eq. {}: paper {} generated {}",
            c.row,
            c.column,
            c.equation,
            g.to_text(c.paper),
            g.to_text(c.generated)
        );
    }
    for col in TopCase::Flat.columns() {
        let e = lin.coefficient("u5dot", col).unwrap();
        assert!(g.is_num(e, 0.0));
    }
}

#[test]
fn eq40_all_pairs_compared_and_exactly_two_disagree() {
    let (mut top, lin) = linearized(TopCase::Curved);
    let g = &mut top.graph;
    let table = paper::eq40(g);
    assert_eq!(table.terms.len(), 42);
    let pairs: Vec<(&str, &str)> = table.terms.iter().map(|t| (t.row, t.column)).collect();
    let want: Vec<(&str, &str)> = ROWS
        .iter()
        .flat_map(|r| COLUMNS.iter().map(move |c| (*r, *c)))
        .collect();
    assert_eq!(pairs, want);
    let s = Samples::table1(g, SAMPLES);
    let cmp = compare_table(g, &table, &lin, &s).unwrap();
    let bad: Vec<(&str, &str)> = cmp
        .iter()
        .filter(|c| !c.verdict.agrees())
        .map(|c| (c.row, c.column))
        .collect();
    assert_eq!(bad, [("q2dot", "hx"), ("u4dot", "hy")]);
    // both are sign flips: generated = −paper, i.e. generated − paper = −2·paper
    for c in cmp.iter().filter(|c| !c.verdict.agrees()) {
        let two = g.scale(-2.0, c.paper);
        let z = g.sub(c.difference, two);
        let z = expand(g, &[z])[0];
        assert!(g.is_num(z, 0.0), "{} {}", c.row, c.column);
        assert!(matches!(c.verdict, Verdict::Disagree { failures, .. } if failures == SAMPLES));
    }
    // the generated u5dot row is identically zero, as the text after (45) says
    for col in COLUMNS {
        assert!(g.is_num(lin.coefficient("u5dot", col).unwrap(), 0.0));
    }
}

/// Numerical values of a 2x2 block `rows × cols` of a linearization.
fn block(g: &Graph, rows: [Id; 4], env: &[f64]) -> [[f64; 2]; 2] {
    let v = g.eval(&rows, env);
    [[v[0], v[1]], [v[2], v[3]]]
}

fn mat_mul(a: [[f64; 2]; 2], b: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
    std::array::from_fn(|i| std::array::from_fn(|j| a[i][0] * b[0][j] + a[i][1] * b[1][j]))
}

fn transpose(a: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
    [[a[0][0], a[1][0]], [a[0][1], a[1][1]]]
}

/// Largest violation of `F(R H Rᵀ) = R F(H) Rᵀ` over the 2x2 blocks of
/// the given coefficient table (ids in ROWS × COLUMNS order), for a
/// rotation of the horizontal axes by φ. q3, q4 (small rotations about c1,
/// c2′), u3, u4, the slope ∇h and q̇1, q̇2 are horizontal vectors; the
/// curvature H is a symmetric tensor. A top that is symmetric about its
/// axis, in gravity along −c3, on a surface described in a rotated frame,
/// obeys the same equations: every block must be covariant.
fn covariance_violations(g: &mut Graph, coef: &dyn Fn(&str, &str) -> Id) -> Vec<(String, f64)> {
    let params = PARAM_NAMES.map(|p| g.symbol(p));
    let [w, hxx, hxy, hyy] = ["w", "hxx", "hxy", "hyy"].map(|s| g.symbol(s));
    let mut env = vec![f64::NAN; g.symbol_count()];
    for (s, v) in params.iter().zip(PAPER_PARAMS) {
        env[s.0 as usize] = v;
    }
    env[w.0 as usize] = 314.0;
    let h = [[0.31, -0.47], [-0.47, 0.83]];
    let phi: f64 = 0.7;
    let r = [[phi.cos(), -phi.sin()], [phi.sin(), phi.cos()]];
    let hr = mat_mul(mat_mul(r, h), transpose(r));
    let blocks: [(&str, [&str; 2], [&str; 2]); 5] = [
        ("q1dot,q2dot / q3,q4", ["q1dot", "q2dot"], ["q3", "q4"]),
        ("q1dot,q2dot / hx,hy", ["q1dot", "q2dot"], ["hx", "hy"]),
        ("u3dot,u4dot / q3,q4", ["u3dot", "u4dot"], ["q3", "q4"]),
        ("u3dot,u4dot / u3,u4", ["u3dot", "u4dot"], ["u3", "u4"]),
        ("u3dot,u4dot / hx,hy", ["u3dot", "u4dot"], ["hx", "hy"]),
    ];
    let mut out = Vec::new();
    for (name, rr, cc) in blocks {
        let ids = [
            coef(rr[0], cc[0]),
            coef(rr[0], cc[1]),
            coef(rr[1], cc[0]),
            coef(rr[1], cc[1]),
        ];
        let set = |env: &mut Vec<f64>, m: [[f64; 2]; 2]| {
            env[hxx.0 as usize] = m[0][0];
            env[hxy.0 as usize] = m[0][1];
            env[hyy.0 as usize] = m[1][1];
        };
        set(&mut env, h);
        let f = block(g, ids, &env);
        set(&mut env, hr);
        let fr = block(g, ids, &env);
        let want = mat_mul(mat_mul(r, f), transpose(r));
        let mut worst = 0.0f64;
        let scale = f.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
        for i in 0..2 {
            for j in 0..2 {
                worst = worst.max((fr[i][j] - want[i][j]).abs() / scale);
            }
        }
        out.push((name.to_string(), worst));
    }
    out
}

#[test]
fn generated_eq40_is_isotropic_and_the_printed_one_is_not() {
    let (mut top, lin) = linearized(TopCase::Curved);
    let g = &mut top.graph;
    let gen_v = covariance_violations(g, &|r, c| lin.coefficient(r, c).unwrap());
    for (name, v) in &gen_v {
        assert!(*v < 1e-12, "generated block {name} not covariant: {v}");
    }
    let table = paper::eq40(g);
    let paper_v = covariance_violations(g, &|r, c| table.get(r, c).unwrap().expr);
    let broken: Vec<&str> = paper_v
        .iter()
        .filter(|(_, v)| *v > 1e-6)
        .map(|(n, _)| n.as_str())
        .collect();
    // exactly the blocks holding the two disagreeing entries
    assert_eq!(broken, ["q1dot,q2dot / hx,hy", "u3dot,u4dot / hx,hy"]);
}
