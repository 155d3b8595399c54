//! The Autolev reader on random input: token soup built from the
//! language's own words and random bytes never panic (the reader returns
//! a model or an error with a place), and the error's place is inside the
//! text.

use kanegen_codegen::autolev;
use proptest::prelude::*;

/// Fragments of Autolev and of things that are not in it.
const TOKENS: &[&str] = &[
    "NEWTONIAN N",
    "FRAMES A",
    "BODIES B",
    "PARTICLES P",
    "POINTS O",
    "CONSTANTS L",
    "CONSTANTS K{3}",
    "MOTIONVARIABLES'",
    "VARIABLES",
    "SPECIFIED",
    "Q",
    "U",
    "Q'",
    "U'",
    "Q''",
    "Q{2}",
    "L{1:3}",
    "A+",
    "B-",
    "SIMPROT",
    "V2PTS",
    "A2PTS",
    "GRAVITY",
    "KANE()",
    "ZERO",
    "FR()",
    "FRSTAR()",
    "MASS",
    "INERTIA",
    "INPUT",
    "OUTPUT",
    "DEG",
    "TFINAL",
    "CONSTRAIN",
    "DEPENDENT",
    "CONFIG",
    "SOLVE",
    "RHS",
    "DOT",
    "CROSS",
    "MAG",
    "UNITVEC",
    "EXPRESS",
    "DT",
    "D",
    "ATAN",
    "SIN",
    "TRANSPOSE",
    "KE()",
    "W_A_N>",
    "V_O_N>",
    "P_O_P>",
    "A_P_N>",
    "FORCE_P>",
    "TORQUE_A>",
    "N1>",
    "A3>",
    "0>",
    "1>>",
    "T",
    "PI",
    "(",
    ")",
    "[",
    "]",
    "{",
    "}",
    ",",
    ";",
    ":",
    "=",
    "+=",
    ":=",
    "+",
    "-",
    "*",
    "/",
    "^",
    "'",
    ">",
    ">>",
    "&",
    "%",
    "1",
    "2",
    "3",
    "0.5",
    "1E-3",
    ".",
    "\n",
    "\n",
    "\n",
    "$",
    "é",
    "\t",
    "1e999",
];

fn soup() -> impl Strategy<Value = String> {
    prop::collection::vec(prop::sample::select(TOKENS), 0..80).prop_map(|v| v.join(" "))
}

fn check(src: &str) {
    if let Err(e) = autolev::read(src) {
        let lines = src.split('\n').count().max(1);
        assert!(e.line >= 1 && e.line <= lines + 1, "{e}");
        assert!(e.col >= 1);
        let shown = e.to_string();
        assert!(shown.starts_with(&format!("{}:{}: ", e.line, e.col)));
    }
    let _ = autolev::parse_only(src);
    let _ = autolev::evaluate(src);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn token_soup_never_panics(src in soup()) {
        check(&src);
    }

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        check(&String::from_utf8_lossy(&bytes));
    }

    /// Statements that are each well formed, in random order and number:
    /// the evaluator meets them out of order.
    #[test]
    fn shuffled_statements_never_panic(idx in prop::collection::vec(0usize..STATEMENTS.len(), 0..30)) {
        let src: Vec<&str> = idx.iter().map(|&i| STATEMENTS[i]).collect();
        check(&src.join("\n"));
    }
}

const STATEMENTS: &[&str] = &[
    "NEWTONIAN N",
    "FRAMES A, B",
    "BODIES C",
    "PARTICLES P, R",
    "POINT O",
    "MOTIONVARIABLES' Q{2}', U{2}'",
    "MOTIONVARIABLES' X''",
    "CONSTANTS L, M, G",
    "SPECIFIED F",
    "SIMPROT(N, A, 3, Q1)",
    "SIMPROT(A, B, 1, Q2)",
    "SIMPROT(N, C, 2, ATAN(Q1/Q2))",
    "W_A_N> = U1*N3>",
    "W_B_A> = U2*A1>",
    "P_O_P> = L*A1>",
    "P_P_R> = L*B1>",
    "P_O_CO> = X*N1>",
    "V_O_N> = 0>",
    "V2PTS(N, A, O, P)",
    "V2PTS(N, B, P, R)",
    "V_CO_N> = DT(P_O_CO>, N)",
    "MASS P = M, R = M, C = M",
    "INERTIA C, 1, 2, 3",
    "Q1' = U1",
    "U2 = Q2'",
    "GRAVITY(G*N1>)",
    "FORCE_R> = F*N2>",
    "FORCE_P_R> = F*A1>",
    "TORQUE_A_B> = F*A3>",
    "DEP[1] = DOT(V_R_N>, N1>)",
    "CONSTRAIN(DEP[U1])",
    "CONFIG[1] = DOT(P_O_R>, N1>) - L",
    "ZERO = FR() + FRSTAR()",
    "KANE()",
    "E = KE()",
    "OUTPUT E, Q1 DEG",
    "INPUT L = 1, M = 2, G = 9.81, Q1 = 10 DEG, TFINAL = 3",
    "EQ = [Q1 + 2*U1; U1 - U2]",
    "SOLVE(EQ, U1, U2)",
    "S = RHS(U1)",
    "ZERO[3] = CONFIG[1]",
    "AUTOZ ON",
    "CODE DYNAMICS() x.c",
];

/// The statements the fuzz shuffles, in order, are one valid model (so the
/// shuffles reach every stage of the reader).
#[test]
fn the_statements_in_order_read_into_a_model() {
    let src = STATEMENTS.join("\n");
    let read = autolev::read(&src).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(read.model.state_names(), ["q1", "q2", "x", "u2", "x_d"]);
    assert_eq!(read.model.dependent_coordinates, [0]);
    assert!(read.model.output("e").is_some());
}
