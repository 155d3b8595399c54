//! The remaining statements checked against closed forms: torques in both
//! forms, D(), TRANSPOSE, CROSS, ANGVEL, UNITVEC, MAG, DT of a scalar, and
//! a kinematic equation given as U = f(Q').

use kanegen_codegen::autolev;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-14 * b.abs().max(1.0)
}

#[test]
fn torques_in_both_forms() {
    // two bodies turning about N3, a torque between them and one on A
    let src = "\
NEWTONIAN N
BODIES A, B
MOTIONVARIABLES' Q{2}', U{2}'
CONSTANTS IA+, IB+, T1, T2, M
SIMPROT(N, A, 3, Q1)
SIMPROT(N, B, 3, Q2)
W_A_N> = U1*N3>
W_B_N> = U2*N3>
Q1' = U1
Q2' = U2
POINT O
V_O_N> = 0>
P_O_AO> = 0>
P_O_BO> = 0>
V_AO_N> = 0>
V_BO_N> = 0>
MASS A = M, B = M
INERTIA A, 1, 1, IA
INERTIA B, 1, 1, IB
TORQUE_A_B> = T1*N3>
TORQUE_A> = T2*A3>
ZERO = FR() + FRSTAR()
KANE()
INPUT IA = 2, IB = 0.5, T1 = 3, T2 = 0.7, M = 1
";
    let read = autolev::read(src).unwrap_or_else(|e| panic!("{e}"));
    let m = &read.model;
    let xd = m
        .tapes()
        .expect("tapes")
        .xdot(&[0.3, -0.4, 0.1, 0.2], &m.defaults(), &[])
        .expect("xdot");
    // B gets +T1, A gets -T1 + T2
    assert!(close(xd[2], (-3.0 + 0.7) / 2.0), "{xd:?}");
    assert!(close(xd[3], 3.0 / 0.5), "{xd:?}");
}

#[test]
fn torque_and_force_commands_are_the_vector_forms() {
    // the same two bodies with the command forms TORQUE(A/B, ...) and
    // TORQUE(A, ...), and a particle pushed by FORCE(O/P, ...) and
    // FORCE(P, ...): the same closed forms as the assignments above
    let src = "\
NEWTONIAN N
BODIES A, B
PARTICLES P
MOTIONVARIABLES' Q{3}', U{3}'
CONSTANTS IA+, IB+, T1, T2, M, F1, F2
SIMPROT(N, A, 3, Q1)
SIMPROT(N, B, 3, Q2)
W_A_N> = U1*N3>
W_B_N> = U2*N3>
Q1' = U1
Q2' = U2
Q3' = U3
POINT O
V_O_N> = 0>
P_O_AO> = 0>
P_O_BO> = 0>
V_AO_N> = 0>
V_BO_N> = 0>
P_O_P> = Q3*N1>
V_P_N> = U3*N1>
MASS A = M, B = M, P = M
INERTIA A, 1, 1, IA
INERTIA B, 1, 1, IB
TORQUE(A/B, T1*N3>)
TORQUE(A, T2*A3>)
FORCE(O/P, F1*N1>)
FORCE(P, F2*N1>)
ZERO = FR() + FRSTAR()
KANE()
INPUT IA = 2, IB = 0.5, T1 = 3, T2 = 0.7, M = 1, F1 = 0.25, F2 = 0.5
";
    let read = autolev::read(src).unwrap_or_else(|e| panic!("{e}"));
    let m = &read.model;
    let xd = m
        .tapes()
        .expect("tapes")
        .xdot(&[0.3, -0.4, 1.0, 0.1, 0.2, 0.0], &m.defaults(), &[])
        .expect("xdot");
    assert!(close(xd[3], (-3.0 + 0.7) / 2.0), "{xd:?}");
    assert!(close(xd[4], 3.0 / 0.5), "{xd:?}");
    // O is fixed: only P's share of FORCE(O/P) moves anything
    assert!(close(xd[5], 0.25 + 0.5), "{xd:?}");
    // a place that is neither a name nor A/B is an error at its column
    let bad = src.replace("TORQUE(A, T2*A3>)", "TORQUE(A*B, T2*A3>)");
    let e = autolev::read(&bad).unwrap_err().to_string();
    assert!(e.starts_with("25:8: TORQUE takes a place"), "{e}");
}

#[test]
fn functions_of_vectors_and_matrices() {
    let src = "\
NEWTONIAN N
FRAMES A, B
VARIABLES Q, R
CONSTANTS C
SIMPROT(N, A, 3, Q)
SIMPROT(A, B, 1, R)
V> = 3*N1> + 4*N2>
W> = A1>
X> = CROSS(V>, W>)
NV = MAG(V>)
UV> = UNITVEC(V>)
E = C*Q^2*SIN(R)
DE = D(E, Q)
DR = D(E, R)
DTE = DT(E)
M = [1, 2, 3; 4, 5, 6]
MT = TRANSPOSE(M)
MM = M*MT
WB> = ANGVEL(B, N)
";
    let mut ws = autolev::evaluate(src).unwrap_or_else(|e| panic!("{e}"));
    let (q, r, c, qd, rd) = (0.3, -0.7, 1.5, 0.25, -2.0);
    let env = [("q", q), ("r", r), ("c", c), ("q_d", qd), ("r_d", rd)];
    let mut get = |name: &str| {
        let ids = ws
            .components(name, "n")
            .unwrap_or_else(|| panic!("no {name}"));
        ws.eval(&ids, &env)
            .unwrap_or_else(|e| panic!("{name}: {e}"))
    };
    // v × a1 with a1 = (cos q, sin q, 0)
    let x = get("x>");
    assert!(
        close(x[2], 3.0 * q.sin() - 4.0 * q.cos()) && close(x[0], 0.0) && close(x[1], 0.0),
        "{x:?}"
    );
    assert!(close(get("nv")[0], 5.0));
    let uv = get("uv>");
    assert!(close(uv[0], 0.6) && close(uv[1], 0.8));
    assert!(close(get("de")[0], 2.0 * c * q * r.sin()));
    assert!(close(get("dr")[0], c * q * q * r.cos()));
    assert!(close(
        get("dte")[0],
        2.0 * c * q * qd * r.sin() + c * q * q * r.cos() * rd
    ));
    assert_eq!(get("mt"), [1.0, 4.0, 2.0, 5.0, 3.0, 6.0]);
    assert_eq!(get("mm"), [14.0, 32.0, 32.0, 77.0]);
    // B's angular velocity: q' n3 + r' a1
    let wb = get("wb>");
    assert!(
        close(wb[0], rd * q.cos()) && close(wb[1], rd * q.sin()) && close(wb[2], qd),
        "{wb:?}"
    );
}

#[test]
fn kinematic_equation_solved_for_the_derivative() {
    // U = 2*Q' + Q, so Q' = (U - Q)/2
    let src = "\
NEWTONIAN N
PARTICLES P
POINT O
MOTIONVARIABLES' Q', U'
CONSTANTS M
V_O_N> = 0>
P_O_P> = Q*N1>
V_P_N> = DT(P_O_P>, N)
MASS P = M
U = 2*Q' + Q
ZERO = FR() + FRSTAR()
";
    let read = autolev::read(src).unwrap_or_else(|e| panic!("{e}"));
    let m = &read.model;
    assert_eq!(m.state_names(), ["q", "u"]);
    let xd = m
        .tapes()
        .expect("tapes")
        .xdot(&[0.4, 1.0], &m.defaults(), &[])
        .expect("xdot");
    assert!(close(xd[0], 0.3), "{xd:?}");
    // free particle: q'' = 0, so u' = 2 q'' + q' = q'
    assert!(close(xd[1], 0.3), "{xd:?}");
}

#[test]
fn a_coordinate_declared_with_two_primes_stays_one_inside_a_rate() {
    // Q2'' has no kinematic equation but appears in Q1's: still a coordinate
    let src = "\
NEWTONIAN N
PARTICLES P, R
POINT O
MOTIONVARIABLES' Q1', Q2'', U1'
CONSTANTS M
V_O_N> = 0>
P_O_P> = Q1*N1>
P_O_R> = Q2*N2>
V_P_N> = DT(P_O_P>, N)
V_R_N> = DT(P_O_R>, N)
MASS P = M, R = M
Q1' = U1*(1 + Q2^2)
ZERO = FR() + FRSTAR()
";
    let read = autolev::read(src).unwrap_or_else(|e| panic!("{e}"));
    // speeds in declaration order, the derivative speed where its coordinate is
    assert_eq!(read.model.state_names(), ["q1", "q2", "q2_d", "u1"]);
}

#[test]
fn time_has_rate_one() {
    // a frame turning at the constant rate 1 (angle T): the particle on its
    // first axis at distance Q feels the centripetal and Coriolis terms
    let src = "\
NEWTONIAN N
FRAMES A
POINT O
PARTICLES P
MOTIONVARIABLES' Q''
CONSTANTS M
SIMPROT(N, A, 3, T)
V_O_N> = 0>
P_O_P> = Q*A1>
V_P_N> = DT(P_O_P>, N)
MASS P = M
ZERO = FR() + FRSTAR()
S = DT(SIN(T))
";
    let read = autolev::read(src).unwrap_or_else(|e| panic!("{e}"));
    let m = &read.model;
    // free particle seen in a frame turning at 1 rad/s: q'' = q
    let xd = m
        .tapes()
        .expect("tapes")
        .xdot(&[0.7, 0.2], &m.defaults(), &[])
        .expect("xdot");
    assert!(close(xd[1], 0.7), "{xd:?}");
    let mut ws = autolev::evaluate(src).unwrap_or_else(|e| panic!("{e}"));
    let ids = ws.components("s", "n").expect("s");
    assert!(close(
        ws.eval(&ids, &[("t", 0.4)]).expect("eval")[0],
        0.4f64.cos()
    ));
}

#[test]
fn input_of_a_coordinate_rate_sets_its_speed_and_unused_inputs_are_listed() {
    let mut src = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/autolev/double_pendulum.al"
    ))
    .expect("file");
    src = src
        .replace("CONSTANTS L,M,G", "CONSTANTS L,M,G,K")
        .replace("U1=0,U2=0", "U1=0");
    assert!(!src.contains("U2=0"));
    src.push_str("INPUT Q2' = 0.5, K = 3\n");
    let read = autolev::read(&src).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(read.initial_state, [0.1, 0.2, 0.0, 0.5]);
    let unused: Vec<&str> = read
        .ignored
        .iter()
        .filter(|i| i.reason.starts_with("not a state"))
        .map(|i| i.statement.as_str())
        .collect();
    assert_eq!(unused, ["INPUT k = ..."]);
}

#[test]
fn dyadics_inertia_about_a_point_and_products() {
    let src = "\
NEWTONIAN N
BODIES B
POINT O
VARIABLES Q
CONSTANTS L, M
SIMPROT(N, B, 3, Q)
P_O_BO> = L*B1>
MASS B = M
INERTIA B, 1, 2, 3
D>> = I_B_O>>
E>> = INERTIA(O)
C>> = I_B_BO>>
H> = DOT(D>>, B2>)
G> = DOT(B2>, D>>)
U>> = EXPRESS(1>>, B)
K>> = N1>*N2> + 2*U>>
";
    let mut ws = autolev::evaluate(src).unwrap_or_else(|e| panic!("{e}"));
    let (q, l, m) = (0.6, 1.5, 2.0);
    let env = [("q", q), ("l", l), ("m", m)];
    let mut on = |name: &str, frame: &str| {
        let ids = ws
            .components(name, frame)
            .unwrap_or_else(|| panic!("no {name}"));
        ws.eval(&ids, &env)
            .unwrap_or_else(|e| panic!("{name}: {e}"))
    };
    let ml2 = m * l * l;
    let want = [1.0, 0.0, 0.0, 0.0, 2.0 + ml2, 0.0, 0.0, 0.0, 3.0 + ml2];
    for (name, w) in [
        ("d>>", want),
        ("e>>", want),
        ("c>>", [1.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 3.0]),
    ] {
        let got = on(name, "b");
        for k in 0..9 {
            assert!(close(got[k], w[k]), "{name}: {got:?}");
        }
    }
    let h = on("h>", "b");
    let g = on("g>", "b");
    assert!(
        close(h[1], 2.0 + ml2) && close(h[0], 0.0) && close(g[1], 2.0 + ml2),
        "{h:?} {g:?}"
    );
    // n1 n2 + 2 (unit dyadic) on N: the identity doubled plus one off-diagonal 1
    let k = on("k>>", "n");
    let want = [2.0, 1.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 2.0];
    for i in 0..9 {
        assert!(close(k[i], want[i]), "{k:?}");
    }
}

#[test]
fn v1pt_and_negative_simprot_axes() {
    let src = "\
NEWTONIAN N
FRAMES A, B, C
POINTS O, P
VARIABLES Q, R
SIMPROT(N, A, 3, Q)
SIMPROT(N, B, -3, Q)
SIMPROT(N, C, 3, -Q)
V_O_N> = 0>
P_O_P> = R*A1>
V_P_A> = R'*A1>
V1PT(N, A, O, P)
D> = V_P_N> - DT(P_O_P>, N)
E> = B1> - C1>
F> = W_B_N> - W_C_N>
VP> = V_P_N>
";
    let mut ws = autolev::evaluate(src).unwrap_or_else(|e| panic!("{e}"));
    let env = [("q", 0.4), ("q_d", -1.1), ("r", 0.8), ("r_d", 0.3)];
    for name in ["d>", "e>", "f>"] {
        let ids = ws.components(name, "n").expect("value");
        let v = ws.eval(&ids, &env).expect("eval");
        assert!(v.iter().all(|x| x.abs() < 1e-15), "{name}: {v:?}");
    }
    // and the velocity compared is not zero: r' a1 + r q' a2
    let ids = ws.components("vp>", "a").expect("vp>");
    let v = ws.eval(&ids, &env).expect("eval");
    assert!(
        close(v[0], 0.3) && close(v[1], 0.8 * -1.1) && close(v[2], 0.0),
        "{v:?}"
    );
}

/// ATAN, ATAN2, ASIN and ACOS outside SIMPROT: values against `f64`'s, in
/// every quadrant of ATAN2 but the negative x axis, and D() of them
/// against the closed-form derivatives.
#[test]
fn inverse_trigonometric_functions() {
    let src = "\
VARIABLES X, Y
A = ATAN(X)
B = ATAN2(Y, X)
C = ASIN(X)
E = ACOS(X)
DA = D(A, X)
DB = D(B, X)
DC = D(C, X)
DE = D(E, X)
";
    let mut ws = autolev::evaluate(src).unwrap_or_else(|e| panic!("{e}"));
    let ids: Vec<_> = ["a", "b", "c", "e", "da", "db", "dc", "de"]
        .iter()
        .map(|n| ws.components(n, "").expect(n)[0])
        .collect();
    for (x, y) in [(0.3, 0.4), (-0.6, 0.2), (-0.5, -0.7), (0.9, -0.1)] {
        let v = ws.eval(&ids, &[("x", x), ("y", y)]).expect("eval");
        let want = [
            f64::atan(x),
            f64::atan2(y, x),
            f64::asin(x),
            f64::acos(x),
            1.0 / (1.0 + x * x),
            -y / (x * x + y * y),
            1.0 / (1.0 - x * x).sqrt(),
            -1.0 / (1.0 - x * x).sqrt(),
        ];
        for (got, w) in v.iter().zip(want) {
            assert!(close(*got, w), "at ({x}, {y}): {v:?} vs {want:?}");
        }
    }
}

/// `CONSTANTS A-` gives the parameter `Domain::Negative`; an INPUT default
/// outside it is an error at the declaration, with line, column and caret.
#[test]
fn a_negative_sign_declaration_is_a_domain() {
    let src = |z: &str| {
        format!(
            "\
NEWTONIAN N
FRAMES A
MOTIONVARIABLES' Q', U'
CONSTANTS ZC-, M+
SIMPROT(N, A, 3, Q)
POINT O
PARTICLES P
P_O_P> = ZC*A1>
V_O_N> = 0>
V2PTS(N, A, O, P)
MASS P = M
Q' = U
ZERO = FR() + FRSTAR()
INPUT ZC = {z}
"
        )
    };
    let read = autolev::read(&src("-0.5")).unwrap_or_else(|e| panic!("{e}"));
    let p = &read.model.params;
    assert_eq!(p[0].name, "zc");
    assert_eq!(p[0].domain, kanegen_codegen::model::Domain::Negative);
    assert_eq!(p[1].domain, kanegen_codegen::model::Domain::Positive);
    assert!(read.ignored.is_empty(), "{:?}", read.ignored);
    let e = autolev::read(&src("0.5")).unwrap_err();
    assert_eq!(e.kind, autolev::ErrorKind::Model);
    let text = e.to_string();
    assert!(
        text.starts_with("4:11: the model: ") && text.contains("negative"),
        "{text}"
    );
    assert!(text.ends_with("CONSTANTS ZC-, M+\n          ^"), "{text}");
}

/// DOT and MAG pair each term on the deeper of its two frames: the
/// vertical component of a vector on a yawed and leaned frame does not
/// carry the yaw (it would, as cos² + sin², on the Newtonian basis).
#[test]
fn dot_of_a_root_vector_skips_the_rotations_above() {
    let src = "\
NEWTONIAN N
FRAMES Y, A
VARIABLES PSI, PHI
CONSTANTS R
SIMPROT(N, Y, 3, PSI)
SIMPROT(Y, A, 1, PHI)
H = DOT(R*A3> + A2>, N3>)
L = MAG(N3> - DOT(N3>, A2>)*A2>)
";
    let mut ws = autolev::evaluate(src).unwrap_or_else(|e| panic!("{e}"));
    let h = ws.components("h", "").unwrap()[0];
    let l = ws.components("l", "").unwrap()[0];
    let psi = ws.graph.find_symbol("psi").unwrap();
    assert!(!ws.graph.free_symbols(&[h, l]).contains(&psi));
    let v = ws.eval(&[h, l], &[("phi", 0.3), ("r", 2.0)]).unwrap();
    // a3 = (0, -sin phi, cos phi) and a2 = (0, cos phi, sin phi) on Y
    assert!(close(v[0], 2.0 * 0.3f64.cos() + 0.3f64.sin()), "{v:?}");
    assert!(close(v[1], (1.0 - 0.3f64.sin().powi(2)).sqrt()), "{v:?}");
}
