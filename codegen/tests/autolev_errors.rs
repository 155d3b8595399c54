//! Bad Autolev input: every error names line and column, shows the line
//! with a caret under the place, and a few messages are checked exactly.
//! Deep nesting is an error, not a stack overflow.

use kanegen_codegen::autolev::{self, ErrorKind};

fn err(src: &str) -> autolev::AutolevError {
    match autolev::read(src) {
        Ok(_) => panic!("accepted:\n{src}"),
        Err(e) => e,
    }
}

#[test]
fn unknown_name_suggests_the_nearest() {
    let e = err("CONSTANTS LENGTH, MASS1\nNEWTONIAN N\nX = LENGHT*2\n");
    assert_eq!(
        e.to_string(),
        "3:5: unknown name `LENGHT`; did you mean `LENGTH`?\nX = LENGHT*2\n    ^"
    );
    assert_eq!(
        e.kind,
        ErrorKind::UnknownName {
            name: "LENGHT".into(),
            suggestion: Some("LENGTH".into())
        }
    );
    assert_eq!(e.statement, "X = LENGHT*2");
}

#[test]
fn wrong_arity() {
    let e = err("NEWTONIAN N\nFRAMES A\nMOTIONVARIABLES Q\nSIMPROT(N, A, 3)\n");
    assert_eq!(
        e.to_string(),
        "4:1: SIMPROT takes 4 arguments, got 3\nSIMPROT(N, A, 3)\n^"
    );
    assert_eq!(e.kind, ErrorKind::Arity);
    let e = err("NEWTONIAN N\nX = SIN(1, 2)\n");
    assert_eq!(
        e.to_string(),
        "2:5: SIN takes 1 argument, got 2\nX = SIN(1, 2)\n    ^"
    );
}

#[test]
fn frame_not_declared_or_not_oriented() {
    let e = err("NEWTONIAN N\nFRAMES A\nVARIABLES Q\nSIMPROT(N, C, 3, Q)\n");
    assert_eq!(e.line, 4);
    assert_eq!(e.col, 12);
    assert!(e.message.starts_with("unknown name `C`"), "{}", e.message);
    let e = err("NEWTONIAN N\nFRAMES A, B\nVARIABLES Q\nV> = Q*B1>\n");
    assert_eq!(
        e.to_string(),
        "4:8: frame `B` is not oriented relative to the Newtonian frame `N` (no SIMPROT defines it yet)\nV> = Q*B1>\n       ^"
    );
}

#[test]
fn unsupported_statements_and_functions() {
    let e = err("NEWTONIAN N\nFOO BAR\n");
    assert_eq!(
        e.to_string(),
        "2:1: unsupported statement `FOO`\nFOO BAR\n^"
    );
    assert_eq!(e.kind, ErrorKind::Unsupported);
    let e = err("NEWTONIAN N\nVARIABLES Q\nX = ROOTS(Q, Q)\n");
    assert_eq!(
        e.to_string(),
        "3:5: unsupported function `ROOTS`\nX = ROOTS(Q, Q)\n    ^"
    );
    let e = err("NEWTONIAN N\nX = ASINH(0.5)\n");
    assert_eq!(e.kind, ErrorKind::Unsupported);
    assert_eq!((e.line, e.col), (2, 5));
}

#[test]
fn unclosed_bracket_is_reported_on_its_line() {
    let e = err("NEWTONIAN N\nX = (1 + 2\nY = 3\n");
    assert_eq!(
        e.to_string(),
        "2:11: expected `)`, found the end of the statement\nX = (1 + 2\n          ^"
    );
}

/// Every error: `line:col: message`, the line, and a caret at `col`.
#[test]
fn every_error_has_a_place_and_a_caret() {
    let bad = [
        "NEWTONIAN N\nX = 1 +\n",
        "NEWTONIAN N\nX = $\n",
        "NEWTONIAN N\n  X = Y\n",
        "NEWTONIAN N\nFRAMES A\nFRAMES A\n",
        "NEWTONIAN N\nCONSTANTS L\nX = L^L\n",
        "NEWTONIAN N\nPOINT O\nV_O_M> = 0>\n",
        "NEWTONIAN N\nBODIES B\nMOTIONVARIABLES' Q'', U'\nSIMPROT(N, B, 3, Q)\nZERO = FR() + FRSTAR()\n",
        "NEWTONIAN N\nX = [1, 2; 3]\n",
        "NEWTONIAN N\nM = [1, 2; 3, 4]\nY = M[3, 1]\n",
        "NEWTONIAN N\nINPUT Q = 1 FURLONG\n",
        "NEWTONIAN N\nSIMPROT(N, N, 3, 1)\n",
        "NEWTONIAN N\nFRAMES A\nSIMPROT(N, A, 4, 1)\n",
        "NEWTONIAN N\nCONSTANTS G\n",
        "NEWTONIAN N\n\tX = DOT(N1>, 1)\n",
        "% only a comment\nX = 1 &\n + \n",
        "NEWTONIAN N\nX = 1 2\n",
        "NEWTONIAN N\nIMAGINARY J\n",
        "NEWTONIAN N\nUNITSYSTEM SLUG, FOOT, SEC\n",
        "NEWTONIAN N\nFRAMES A\nVARIABLES Z\nA_N = [1,0,0;0,1,0;0,0,1]\n",
    ];
    for src in bad {
        let e = match autolev::read(src) {
            Ok(_) => panic!("accepted:\n{src}"),
            Err(e) => e,
        };
        let text = e.to_string();
        let lines: Vec<&str> = text.split('\n').collect();
        assert_eq!(lines.len(), 3, "{text}");
        assert!(
            lines[0].starts_with(&format!("{}:{}: ", e.line, e.col)),
            "{text}"
        );
        assert!(e.line >= 1 && e.col >= 1);
        let src_line = src.lines().nth(e.line - 1).unwrap_or("");
        assert_eq!(lines[1], src_line, "{text}");
        assert_eq!(lines[2].chars().count(), e.col, "{text}");
        assert!(lines[2].ends_with('^'), "{text}");
    }
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    for (open, close) in [("(", ")"), ("[", "]"), ("-", ""), ("SIN(", ")")] {
        let src = format!("X = {}1{}\n", open.repeat(10_000), close.repeat(10_000));
        let e = err(&src);
        assert_eq!(e.kind, ErrorKind::Limit, "{open}: {}", e.message);
        assert_eq!(e.line, 1);
    }
    // a right-associative tower of powers too
    let src = format!("X = {}2\n", "2^".repeat(10_000));
    assert_eq!(err(&src).kind, ErrorKind::Limit);
}

#[test]
fn huge_input_is_refused() {
    let src = "X = 1\n".repeat(autolev::MAX_INPUT / 6 + 1);
    assert_eq!(err(&src).kind, ErrorKind::Limit);
}

#[test]
fn settings_and_code_generation_are_listed_as_ignored() {
    let src = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/autolev/chaos_pendulum.al"
    ))
    .expect("file");
    let src =
        format!("AUTOZ ON\nOVERWRITE ALL\nBEEPSOUND OFF\n{src}PAUSE\nSAVE CHAOS.ALL\nDISPLAY\n");
    let r = autolev::read(&src).unwrap_or_else(|e| panic!("{e}"));
    let lines: Vec<usize> = r.ignored.iter().map(|i| i.line).collect();
    assert_eq!(lines, [1, 2, 3, 36, 37, 38, 39]);
    assert!(r.ignored.iter().all(|i| !i.reason.is_empty()));
    assert!(r.ignored[3].statement.starts_with("CODE DYNAMICS()"));
    // the run settings of INPUT
    assert_eq!(r.tfinal, Some(10.0));
    assert_eq!(r.integstp, Some(0.02));
    let theta = r
        .model
        .state_names()
        .iter()
        .position(|n| n == "theta")
        .expect("theta");
    assert!((r.initial_state[theta] - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
}

#[test]
fn keywords_and_names_are_case_insensitive() {
    let a = "newtonian n\nframes a\nmotionvariables' q', u'\nconstants l, m, g\nsimprot(n, a, 3, q)\nw_a_n> = u*n3>\npoint o\nparticles p\np_o_p> = l*a1>\nv_o_n> = 0>\nv2pts(n, a, o, p)\nmass p = m\nq' = u\ngravity(g*n1>)\nzero = fr() + frstar()\nkane()\n";
    let b = a.to_ascii_uppercase();
    let (ma, mb) = (
        autolev::read(a).expect("lower"),
        autolev::read(&b).expect("upper"),
    );
    let x = [0.3, -0.2];
    let p = ma.model.defaults();
    let xa = ma.model.tapes().expect("t").xdot(&x, &p, &[]).expect("x");
    let xb = mb.model.tapes().expect("t").xdot(&x, &p, &[]).expect("x");
    assert_eq!(xa, xb);
    assert_eq!(ma.model.state_names(), ["q", "u"]);
}

#[test]
fn continuation_and_comments() {
    let src = "NEWTONIAN N % the ground\nCONSTANTS A, &\n  B % more\nX = A + &\n B\n";
    let ws = autolev::evaluate(src).unwrap_or_else(|e| panic!("{e}"));
    let mut ws = ws;
    let ids = ws.components("x", "n").expect("x");
    assert_eq!(
        ws.eval(&ids, &[("a", 1.5), ("b", 2.0)]).expect("eval"),
        [3.5]
    );
}

#[test]
fn a_long_sum_is_flat_not_deep() {
    // 100,000 terms on one line: no deep tree, no stack overflow
    let src = format!(
        "X = {}1\nY = {}2\n",
        "1 + ".repeat(100_000),
        "2 * ".repeat(1_000)
    );
    let mut ws = autolev::evaluate(&src).unwrap_or_else(|e| panic!("{e}"));
    let ids = ws.components("x", "").expect("x");
    assert_eq!(ws.eval(&ids, &[]).expect("eval"), [100_001.0]);
    let ids = ws.components("y", "").expect("y");
    assert_eq!(ws.eval(&ids, &[]).expect("eval"), [2f64.powi(1_001)]);
}

#[test]
fn too_many_frames_is_an_error() {
    let mut src = String::from("NEWTONIAN N\nFRAMES A{1000}, B{200}\nSIMPROT(N, A1, 3, 0.1)\n");
    for i in 2..=1000 {
        src.push_str(&format!("SIMPROT(A{}, A{i}, 3, 0.1)\n", i - 1));
    }

    let e = autolev::evaluate(&src).expect_err("refused");
    assert_eq!(e.kind, ErrorKind::Limit);
    assert_eq!(e.line, 1002);
}

#[test]
fn changing_the_system_after_the_equations_is_refused() {
    let base = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/autolev/double_pendulum.al"
    ))
    .expect("file");
    let at = base.find("KANE()").expect("KANE");
    for late in [
        "FORCE_P> = G*N2>",
        "MASS P = 2*M",
        "GRAVITY(-G*N1>)",
        "V_O_N> = L*N1>",
    ] {
        let src = format!("{}{late}\n{}", &base[..at], &base[at..]);
        let e = err(&src);
        assert_eq!(e.line, 21, "{late}: {e}");
        assert!(
            e.message
                .contains("after the equations of motion were formed (line 20)"),
            "{e}"
        );
    }
}

#[test]
fn a_name_the_model_refuses_is_reported_where_it_is_declared() {
    let src = "\
NEWTONIAN N
FRAMES A
MOTIONVARIABLES' Q', U'
CONSTANTS L, M
SIMPROT(N, A, 3, Q)
W_A_N> = U*N3>
POINT O
PARTICLES P
P_O_P> = L*A1>
V_O_N> = 0>
V2PTS(N, A, O, P)
MASS P = M
Q' = U
ZERO = FR() + FRSTAR()
INFO = 1
OUTPUT Q, INFO
";
    assert_eq!(
        err(src).to_string(),
        "16:11: the model: `info` cannot name an output: the emitted module uses it\nOUTPUT Q, INFO\n          ^"
    );
}

#[test]
fn prescribed_motion_is_refused() {
    // a specified angle turning the frame: Kane's method here would miss
    // its derivatives, so the reader refuses it
    for angle in ["TH", "SIN(T)"] {
        let src = format!(
            "NEWTONIAN N\nFRAMES A\nSPECIFIED TH\nMOTIONVARIABLES' Q''\nCONSTANTS M\nSIMPROT(N, A, 3, {angle})\nPOINT O\nPARTICLES P\nV_O_N> = 0>\nP_O_P> = Q*A1>\nV_P_N> = DT(P_O_P>, N)\nMASS P = M\nZERO = FR() + FRSTAR()\n"
        );
        let e = err(&src);
        assert_eq!(e.kind, ErrorKind::Unsupported, "{e}");
        assert_eq!(e.line, 13);
        assert!(e.message.contains("prescribed motion"), "{e}");
    }
}
