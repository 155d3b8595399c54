//! SymPy's Autolev rule tests 1, 2, 3, 4, 8 and 9: the quantities each
//! computes (expressions, a direction cosine matrix, vectors, matrices),
//! read by kanegen's reader and compared with SymPy's translation of the
//! same file at seeded random symbol values (`ruletest_reference.json`,
//! written by `reference.py`), to 1e-12 relative.
//!
//! Lines that use what the reader does not support are dropped first, each
//! listed below with the reason (and in `docs/autolev.md`); the test
//! checks that each dropped line is in the file and that the reader
//! refuses it, so that the list cannot hide a silently different result.

use kanegen_codegen::autolev;
use serde_json::Value;

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/autolev");

/// Lines kanegen refuses, per file (exact text, trimmed), with the reason.
const DROPPED: &[(&str, &str, &str)] = &[
    ("ruletest2", "IMAGINARY N", "IMAGINARY: the model is real"),
    (
        "ruletest3",
        "V1> = X1*A1> + X2*A2> + X3*A3>",
        "A is not oriented",
    ),
    (
        "ruletest3",
        "V2> = X1*B1> + X2*B2> + X3*B3>",
        "B is not oriented",
    ),
    ("ruletest3", "V> = V1> + V2> + V3>", "uses the lines above"),
    ("ruletest3", "PARTICLES L", "L is already the constant L"),
    (
        "ruletest3",
        "V4> = X1*S1> + X2*S2> + X3*S3>",
        "S is not oriented",
    ),
    ("ruletest4", "VARIABLES U, A", "A is already the frame A"),
    ("ruletest4", "S = U*T - 1/2*A*T^2", "uses the variable A"),
    (
        "ruletest4",
        "EXPR1 = 2*A*0.5 - 1.25 + 0.25",
        "uses the variable A",
    ),
    (
        "ruletest8",
        "R_A = [1,1,1;1,1,0;0,0,1]",
        "orientation by a DCM",
    ),
    (
        "ruletest8",
        "A>> = EXPRESS(I_R_O>>, A)",
        "R's frame is not oriented",
    ),
    (
        "ruletest8",
        "A>> = EXPRESS(INERTIA(O), A)",
        "R's frame is not oriented",
    ),
    (
        "ruletest8",
        "A>> = EXPRESS(INERTIA(O, P1, R), A)",
        "R's frame is not oriented",
    ),
    (
        "ruletest8",
        "A>> = EXPRESS(I_R_RO>>, A)",
        "R's frame is not oriented",
    ),
    ("ruletest9", "D>> = EXPRESS(1>>, A)", "A is not oriented"),
    ("ruletest9", "P_P1_PO2> = C1*A1>", "A is not oriented"),
    (
        "ruletest9",
        "V> = 2*P_P1_PO2> + C2*A2>",
        "A is not oriented",
    ),
    ("ruletest9", "W_A_N> = C3*A3>", "A is not oriented"),
    ("ruletest9", "V> = 2*W_A_N> + C2*A2>", "A is not oriented"),
    ("ruletest9", "W_R_N> = C3*A3>", "A is not oriented"),
    ("ruletest9", "V> = 2*W_R_N> + C2*A2>", "A is not oriented"),
    ("ruletest9", "ALF_A_N> = DT(W_A_N>, A)", "A is not oriented"),
    ("ruletest9", "V> = 2*ALF_A_N> + C2*A2>", "A is not oriented"),
    (
        "ruletest9",
        "V_P1_A> = C1*A1> + C3*A2>",
        "A is not oriented",
    ),
    ("ruletest9", "A_RO_N> = C2*A2>", "A is not oriented"),
    (
        "ruletest9",
        "V_A> = CROSS(A_RO_N>, V_P1_A>)",
        "uses the lines above",
    ),
    ("ruletest9", "X_B_C> = V_A>", "uses the lines above"),
    ("ruletest9", "X_B_D> = 2*X_B_C>", "uses the lines above"),
    ("ruletest9", "A_B_C_D_E> = X_B_D>*2", "uses the lines above"),
    (
        "ruletest9",
        "Y'' = X*X'^2 + 1",
        "a variable's second derivative assigned",
    ),
    ("ruletest9", "A = 2*M[1]", "A is already the frame A"),
    ("ruletest9", "A = M[1, 2]*2", "A is already the frame A"),
];

/// The frame each compared vector is expressed in.
fn frame_of(file: &str) -> &'static str {
    if file == "ruletest9" || file == "ruletest3" {
        "n"
    } else {
        "a"
    }
}

fn kept(file: &str) -> String {
    let src = std::fs::read_to_string(format!("{DATA}/{file}.al")).expect("the .al file");
    let drops: Vec<&str> = DROPPED
        .iter()
        .filter(|(f, _, _)| *f == file)
        .map(|(_, l, _)| *l)
        .collect();
    for d in &drops {
        assert!(
            src.lines().any(|l| l.trim() == *d),
            "{file}: no line `{d}` to drop"
        );
    }
    src.lines()
        .filter(|l| !drops.contains(&l.trim()))
        .collect::<Vec<_>>()
        .join("\n")
}

fn compare(file: &str) -> f64 {
    let r: Value = serde_json::from_str(
        &std::fs::read_to_string(format!("{DATA}/ruletest_reference.json")).expect("reference"),
    )
    .expect("json");
    let r = &r[file];
    let mut ws = match autolev::evaluate(&kept(file)) {
        Ok(w) => w,
        Err(e) => panic!("{file}:\n{e}"),
    };
    let symbols: Vec<(String, f64)> = r["symbols"]
        .as_object()
        .expect("symbols")
        .iter()
        .map(|(k, v)| (k.clone(), v.as_f64().expect("number")))
        .collect();
    let env: Vec<(&str, f64)> = symbols.iter().map(|(k, v)| (k.as_str(), *v)).collect();
    let mut worst = 0.0f64;
    let quantities = r["quantities"].as_object().expect("quantities");
    assert!(!quantities.is_empty());
    for (name, want) in quantities {
        let want: Vec<f64> = want
            .as_array()
            .expect("list")
            .iter()
            .map(|v| v.as_f64().expect("number"))
            .collect();
        let ids = if let Some(k) = name.strip_prefix("a_dyadic_") {
            // the k-th dyadic assigned to A>> (SymPy's `a`)
            let k: usize = k.parse().expect("index");
            let history: Vec<autolev::Item> = ws
                .history()
                .iter()
                .filter(|(_, n, _)| n == "a>>")
                .map(|(_, _, v)| v.clone())
                .collect();
            // three kept; the other four are inertias involving the body R,
            // whose frame only the dropped `R_A = [...]` orients
            assert_eq!(history.len(), 3, "{file}: the dyadics assigned to A>>");
            if k > history.len() {
                continue;
            }
            ws.item_components(&history[k - 1], "a")
                .expect("components")
        } else {
            let ours = if ws.get(name).is_some() {
                name.clone()
            } else if ws.get(&format!("{name}>")).is_some() {
                format!("{name}>")
            } else {
                format!("{name}>>")
            };
            ws.components(&ours, frame_of(file))
                .unwrap_or_else(|| panic!("{file}: no `{name}` (have {:?})", ws.names()))
        };
        let got = ws
            .eval(&ids, &env)
            .unwrap_or_else(|e| panic!("{file}: {name}: {e}"));
        assert_eq!(got.len(), want.len(), "{file}: {name}: sizes");
        for (g, w) in got.iter().zip(&want) {
            let err = (g - w).abs() / w.abs().max(1e-300);
            let err = if *w == 0.0 { g.abs() } else { err };
            worst = worst.max(err);
            assert!(err < 1e-12, "{file}: {name} = {got:?}, SymPy {want:?}");
        }
    }
    eprintln!("{file}: max relative difference from SymPy {worst:e}");
    worst
}

#[test]
fn dropped_lines_are_refused() {
    // each dropped line, put back at its place, makes the reader fail
    for (file, line, why) in DROPPED {
        let src = std::fs::read_to_string(format!("{DATA}/{file}.al")).expect("the .al file");
        let mut text = String::new();
        for l in src.lines() {
            let t = l.trim();
            if t == *line {
                text.push_str(l);
                text.push('\n');
                break;
            }
            if !DROPPED.iter().any(|(f, d, _)| f == file && *d == t) {
                text.push_str(l);
                text.push('\n');
            }
        }
        assert!(
            autolev::evaluate(&text).is_err(),
            "{file}: `{line}` ({why}) was accepted"
        );
    }
}

#[test]
fn ruletest1_matches_sympy() {
    compare("ruletest1");
}

#[test]
fn ruletest2_matches_sympy() {
    compare("ruletest2");
}

#[test]
fn ruletest3_matches_sympy() {
    compare("ruletest3");
}

#[test]
fn ruletest4_matches_sympy() {
    compare("ruletest4");
}

#[test]
fn ruletest8_matches_sympy() {
    compare("ruletest8");
}

#[test]
fn ruletest9_matches_sympy() {
    compare("ruletest9");
}
