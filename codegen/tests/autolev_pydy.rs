//! SymPy's four PyDy Autolev examples, read by kanegen's reader and
//! compared with SymPy's own translation of each file: xdot at seeded
//! random states and parameters, from `tests/data/autolev/reference.json`
//! (written by `tests/data/autolev/reference.py`, see there), to 1e-12
//! relative.

use kanegen_codegen::autolev;
use serde_json::Value;

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/autolev");

fn reference() -> Value {
    let text = std::fs::read_to_string(format!("{DATA}/reference.json")).expect("reference.json");
    serde_json::from_str(&text).expect("reference.json parses")
}

fn read(name: &str) -> autolev::AutolevModel {
    let src = std::fs::read_to_string(format!("{DATA}/{name}.al")).expect("the .al file");
    match autolev::read_named(name, &src) {
        Ok(m) => m,
        Err(e) => panic!("{name}.al:\n{e}"),
    }
}

/// Largest relative difference, |a - b| / max(|b|, 1e-3 scale), over the
/// reference cases of `name`.
fn compare(name: &str) -> f64 {
    let r = reference();
    let r = &r[name];
    let read = read(name);
    let model = &read.model;
    let tapes = model.tapes().expect("tapes");
    let names = model.state_names();
    let want: Vec<String> = r["state"]
        .as_array()
        .expect("state")
        .iter()
        .map(|s| s.as_str().expect("name").to_string())
        .collect();
    assert_eq!(
        names, want,
        "{name}: the state differs from SymPy's q, u_ind"
    );
    let cases = r["cases"].as_array().expect("cases");
    assert!(!cases.is_empty());
    let mut worst = 0.0f64;
    for c in cases {
        let x: Vec<f64> = names
            .iter()
            .map(|n| c["x"][n].as_f64().expect("x"))
            .collect();
        let p: Vec<f64> = model
            .params
            .iter()
            .map(|q| c["p"][&q.name].as_f64().unwrap_or(q.default))
            .collect();
        // every SymPy parameter is one of ours
        for k in c["p"].as_object().expect("p").keys() {
            assert!(
                model.params.iter().any(|q| &q.name == k),
                "{name}: no parameter `{k}`"
            );
        }
        let inp: Vec<f64> = model
            .inputs
            .iter()
            .map(|q| {
                c["inp"][&q.name]
                    .as_f64()
                    .expect("an input in the reference")
            })
            .collect();
        let got = tapes.xdot(&x, &p, &inp).expect("xdot");
        let scale = names
            .iter()
            .map(|n| c["xdot"][n].as_f64().expect("xdot").abs())
            .fold(0.0, f64::max);
        for (i, n) in names.iter().enumerate() {
            let w = c["xdot"][n].as_f64().expect("xdot");
            let err = (got[i] - w).abs() / w.abs().max(1e-3 * scale).max(1e-300);
            worst = worst.max(err);
            assert!(
                err < 1e-12,
                "{name}: d{n}/dt = {} but SymPy gives {w} (relative {err:e}) at x = {x:?}, p = {p:?}",
                got[i]
            );
        }
    }
    eprintln!("{name}: max relative difference from SymPy {worst:e}");
    worst
}

#[test]
fn chaos_pendulum_matches_sympy() {
    compare("chaos_pendulum");
}

#[test]
fn double_pendulum_matches_sympy() {
    compare("double_pendulum");
}

#[test]
fn mass_spring_damper_matches_sympy() {
    compare("mass_spring_damper");
}

#[test]
fn non_min_pendulum_matches_sympy() {
    compare("non_min_pendulum");
}
