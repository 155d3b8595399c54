//! `kanegen eq40` and `kanegen stability`, run as the built binary: the
//! JSON shapes, the critical spins, and that docs/eq40-comparison.md is the
//! current output of `kanegen eq40 --markdown`.

use std::process::{Command, Output};

const REGENERATE: &str = "cargo run -q -- eq40 --markdown > docs/eq40-comparison.md";

fn kanegen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kanegen"))
        .args(args)
        .output()
        .expect("run kanegen")
}

fn stdout_ok(args: &[&str]) -> String {
    let o = kanegen(args);
    assert!(
        o.status.success(),
        "kanegen {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).expect("utf-8 output")
}

#[test]
fn committed_comparison_document_is_not_stale() {
    let now = stdout_ok(&["eq40", "--markdown"]);
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/eq40-comparison.md");
    let committed = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {path}: {e}; generate it with `{REGENERATE}`"));
    if now != committed {
        let line = now
            .lines()
            .zip(committed.lines())
            .position(|(a, b)| a != b)
            .unwrap_or_else(|| now.lines().count().min(committed.lines().count()));
        panic!(
            "docs/eq40-comparison.md is stale (first difference at line {}): \
             regenerate it with `{REGENERATE}`",
            line + 1
        );
    }
}

#[test]
fn json_has_the_42_terms_of_eq40() {
    let out = stdout_ok(&["eq40", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&out).expect("one JSON object");
    let terms = v["terms"].as_array().expect("terms array");
    assert_eq!(terms.len(), 42);
    let rows = [
        "q1dot", "q2dot", "q3dot", "q4dot", "u3dot", "u4dot", "u5dot",
    ];
    let cols = ["q3", "q4", "u3", "u4", "hx", "hy"];
    let mut disagree = Vec::new();
    for (i, t) in terms.iter().enumerate() {
        assert_eq!(t["row"], rows[i / 6], "term {i}");
        assert_eq!(t["column"], cols[i % 6], "term {i}");
        for k in ["paper", "generated", "equation"] {
            assert!(t[k].is_string(), "term {i}: {k}");
        }
        let agree = t["agree"].as_bool().expect("agree is a boolean");
        if !agree {
            disagree.push(format!(
                "{}/{}",
                t["row"].as_str().unwrap(),
                t["column"].as_str().unwrap()
            ));
        }
    }
    assert!(terms[24]["paper"].as_str().unwrap().contains("hxx"));
    assert_eq!(terms[14]["generated"], "1");
    assert_eq!(terms[0]["equation"], "41");
    assert_eq!(terms[6]["equation"], "42");
    assert_eq!(terms[24]["equation"], "40");
    assert_eq!(disagree, ["q2dot/hx", "u4dot/hy"]);
}

#[test]
fn critical_spins_match_the_paper() {
    let out = stdout_ok(&["stability", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&out).expect("one JSON object");
    let fixed = v["fixed_tip_rad_s"].as_f64().unwrap();
    let finite = v["finite_tip_rad_s"].as_f64().unwrap();
    assert!((fixed - 146.67).abs() <= 0.01, "fixed tip {fixed}");
    assert!((finite - 134.25).abs() <= 0.01, "finite tip {finite}");
    let text = stdout_ok(&["stability"]);
    assert!(text.contains("(33)") && text.contains("146.67"));
}

#[test]
fn text_table_and_bad_input() {
    let text = stdout_ok(&["eq40"]);
    assert!(text.starts_with("Eqs. (40)-(45): 42 coefficients"));
    assert!(text.contains("DISAGREE"));
    let o = kanegen(&["eq40", "--json", "--markdown"]);
    assert_eq!(o.status.code(), Some(2));
    let o = kanegen(&["stability", "--bogus"]);
    assert_eq!(o.status.code(), Some(2));
}
