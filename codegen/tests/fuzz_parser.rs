//! The surface parser and the tape on random input: random strings never
//! panic, and whatever parses lowers to a tape that evaluates like the DAG.

use kanegen_codegen::expr::Graph;
use kanegen_codegen::surface::parse_str;
use kanegen_codegen::tape::Tape;
use proptest::prelude::*;

/// Fragments of the surface language and of things that are not in it.
const TOKENS: &[&str] = &[
    "x",
    "y",
    "z",
    "0.5",
    "2",
    "1e999",
    "-",
    "+",
    "*",
    "/",
    "%",
    "(",
    ")",
    "{",
    "}",
    ";",
    "let",
    "r",
    "=",
    ".sqrt()",
    ".powi(3)",
    ".powi(x)",
    ".powf(0.5)",
    ".sin()",
    ".cos()",
    ".tan()",
    ".exp()",
    ".ln()",
    ".abs()",
    ".cbrt()",
    "|x, y|",
    "|",
    ",",
    "\"s\"",
    "'c'",
    "true",
    "f(x)",
    "::",
    "[0]",
    " ",
    "0.0",
];

fn eval_both(src: &str) {
    let mut g = Graph::new();
    let Ok(h) = parse_str(&mut g, src) else {
        return;
    };
    let x = g.find_symbol("x").expect("x is always declared");
    let y = g.find_symbol("y").expect("y is always declared");
    let Ok(t) = Tape::build(&g, &[x, y], &[h]) else {
        panic!("`{src}` parsed but does not lower")
    };
    for (a, b) in [(0.3, -1.2), (2.0, 0.7)] {
        let mut env = vec![f64::NAN; g.symbol_count()];
        env[x.0 as usize] = a;
        env[y.0 as usize] = b;
        let d = g.eval(&[h], &env)[0];
        let v = t.eval(&[a, b])[0];
        if d.is_finite() && v.is_finite() {
            assert!(
                (d - v).abs() <= 1e-9 * d.abs().max(1.0),
                "`{src}` at ({a}, {b}): dag {d} tape {v}"
            );
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn random_token_strings_never_panic(idx in proptest::collection::vec(0..TOKENS.len(), 0..14)) {
        let src: String = idx.iter().map(|&i| TOKENS[i]).collect();
        eval_both(&src);
    }

    #[test]
    fn random_bytes_never_panic(s in "\\PC{0,40}") {
        eval_both(&s);
    }
}

/// Prefix-like and bracket fragments, repeated: the shapes that make a
/// recursive parser overflow its stack.
const DEEP: &[&str] = &[
    "(", ")", "-", "!", "&", "*", "{", "}", "[", "]", "|a| ", "return ", "x = ", "x + ", ".sin()",
    "let r = ", ";", "x", "0.5", "..", "if ", "move ", " as f64", "+=",
];

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Long random sequences of those fragments, one fragment often
    /// repeated many times, never crash the parser (the test thread has a
    /// 2 MiB stack) and are either parsed or rejected with an error.
    #[test]
    fn long_deep_strings_never_overflow(
        parts in proptest::collection::vec((0..DEEP.len(), 1usize..800), 1..6)
    ) {
        let src: String = parts.iter().map(|&(i, n)| DEEP[i].repeat(n)).collect();
        let mut g = Graph::new();
        let _ = parse_str(&mut g, &src);
    }
}
