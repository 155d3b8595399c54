//! The repository's model files of two in-tree systems,
//! `models/rolling_disk.al` (`systems::rolling_disk`, a nonholonomic body
//! with dependent speeds) and `models/cart_pendulum_2.al`
//! (`systems::pendulum(2)`, a cart with a specified force and two links),
//! read by the reader and
//! compared with the models the Rust API builds: xdot at seeded random
//! states and parameters, to 1e-12 relative. These exercise what SymPy's
//! examples do not: chains of SIMPROT with relative angular velocities,
//! DT of a position, CONSTRAIN with named speeds, INERTIA expressions,
//! SPECIFIED inputs and point forces.

use kanegen_codegen::autolev;
use kanegen_codegen::model::Model;
use kanegen_codegen::sample::Rng;
use kanegen_codegen::systems;

const ROLLING_DISK: &str = include_str!("../../models/rolling_disk.al");

const CART_PENDULUM: &str = include_str!("../../models/cart_pendulum_2.al");

const TOP_BOWL: &str = include_str!("../../models/top_bowl.al");

const BICYCLE: &str = include_str!("../../models/bicycle.al");

const RATTLEBACK: &str = include_str!("../../models/rattleback.al");

fn compare(ours: &Model, theirs: &Model, seed: u64) -> f64 {
    assert_eq!(ours.state_names(), theirs.state_names());
    let (t1, t2) = (ours.tapes().expect("tapes"), theirs.tapes().expect("tapes"));
    let mut rng = Rng(seed);
    let mut worst = 0.0f64;
    for _ in 0..20 {
        let x: Vec<f64> = (0..ours.n_state())
            .map(|_| rng.uniform(-1.0, 1.0))
            .collect();
        let p2: Vec<f64> = theirs
            .params
            .iter()
            .map(|_| rng.uniform(0.5, 2.0))
            .collect();
        let i2: Vec<f64> = theirs
            .inputs
            .iter()
            .map(|_| rng.uniform(-1.0, 1.0))
            .collect();
        // the same values by name
        let p1: Vec<f64> = ours
            .params
            .iter()
            .map(|q| {
                let i = theirs
                    .params
                    .iter()
                    .position(|t| t.name.eq_ignore_ascii_case(&q.name));
                p2[i.unwrap_or_else(|| panic!("no parameter {}", q.name))]
            })
            .collect();
        let i1: Vec<f64> = ours
            .inputs
            .iter()
            .map(|q| {
                let i = theirs
                    .inputs
                    .iter()
                    .position(|t| t.name.eq_ignore_ascii_case(&q.name));
                i2[i.unwrap_or_else(|| panic!("no input {}", q.name))]
            })
            .collect();
        assert_eq!(p1.len(), p2.len());
        assert_eq!(i1.len(), i2.len());
        let a = t1.xdot(&x, &p1, &i1).expect("xdot");
        let b = t2.xdot(&x, &p2, &i2).expect("xdot");
        let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (u, v) in a.iter().zip(&b) {
            let err = (u - v).abs() / v.abs().max(1e-3 * scale);
            worst = worst.max(err);
            assert!(err < 1e-12, "{a:?} vs {b:?} at {x:?}");
        }
    }
    worst
}

#[test]
fn rolling_disk_matches_the_rust_model() {
    let read = autolev::read_named("rolling_disk", ROLLING_DISK).unwrap_or_else(|e| panic!("{e}"));
    let theirs = systems::rolling_disk().expect("disk");
    let worst = compare(&read.model, &theirs, 0x5eed_0024);
    eprintln!("rolling disk: max relative difference {worst:e}");
    // the declared signs are the domains
    let m = read.model.params.iter().find(|p| p.name == "m").expect("m");
    assert_eq!(m.domain, kanegen_codegen::model::Domain::Positive);
    assert_eq!(read.model.defaults(), [0.5, 9.81, 0.1]);
}

#[test]
fn cart_pendulum_matches_the_rust_model() {
    let read = autolev::read_named("cart", CART_PENDULUM).unwrap_or_else(|e| panic!("{e}"));
    let theirs = systems::pendulum(2).expect("pendulum");
    assert_eq!(read.model.inputs.len(), 1);
    let worst = compare(&read.model, &theirs, 0x5eed_0025);
    eprintln!("cart pendulum: max relative difference {worst:e}");
}

/// The paper's top on the bowl written as a model file (1-2-3 rotations,
/// the normal from D() of the surface, rolling as CONSTRAIN of the contact
/// point's horizontal velocity) against `top::model_on("bowl")`, derived
/// through the Rust API with the surface's derivatives bound afterwards.
#[test]
fn top_on_the_bowl_matches_the_rust_model() {
    let read = autolev::read_named("top_bowl", TOP_BOWL).unwrap_or_else(|e| panic!("{e}"));
    let theirs = kanegen_codegen::top::model_on("bowl").expect("top");
    let worst = compare(&read.model, &theirs, 0x5eed_0026);
    eprintln!("top on the bowl: max relative difference {worst:e}");
    // Table 1 as the INPUT defaults
    assert_eq!(read.model.defaults(), kanegen_codegen::top::PAPER_PARAMS);
}

/// The Whipple bicycle as a model file (`models/bicycle.al`: SIMPROT
/// chains with a constant steer-axis tilt, V2PTS, rolling as DEPENDENT /
/// CONSTRAIN, the pitch as CONFIG with DT(CONFIG[1]) as the third velocity
/// constraint) against `systems::bicycle()`: the same state, parameters
/// (case aside: `rR` is the file's `RR`) and Table 1 defaults, the pitch as
/// the dependent coordinate, and xdot, the configuration residual and the
/// energy at seeded random consistent states (the pitch from Newton's
/// method) and parameters near the benchmark's, to 1e-12 relative.
#[test]
fn bicycle_matches_the_rust_model() {
    use kanegen_codegen::constraint::{ConfigurationTape, NewtonOptions};
    let read = autolev::read_named("bicycle", BICYCLE).unwrap_or_else(|e| panic!("{e}"));
    let ours = &read.model;
    let theirs = systems::bicycle().expect("bicycle");
    assert_eq!(ours.state_names(), theirs.state_names());
    assert_eq!(ours.dependent_coordinates, [4]);
    assert_eq!(ours.dependent_coordinates, theirs.dependent_coordinates);
    let names: Vec<String> = ours.params.iter().map(|p| p.name.clone()).collect();
    let want: Vec<String> = systems::BICYCLE_PARAMS
        .iter()
        .map(|(n, ..)| n.to_ascii_lowercase())
        .collect();
    assert_eq!(names, want);
    for ((_, v, ..), d) in systems::BICYCLE_PARAMS.iter().zip(ours.defaults()) {
        assert!((v - d).abs() <= 1e-15 * v.abs(), "default {d} vs {v}");
    }
    // the sign declarations are the domains
    let dom = |n: &str| ours.params.iter().find(|p| p.name == n).unwrap().domain;
    assert_eq!(dom("zb"), kanegen_codegen::model::Domain::Negative);
    assert_eq!(dom("mb"), kanegen_codegen::model::Domain::Positive);
    assert_eq!(dom("ibxz"), kanegen_codegen::model::Domain::Any);
    let input_names: Vec<&str> = ours.inputs.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(input_names, ["t_phi", "t_delta"]);
    let (t1, t2) = (ours.tapes().expect("tapes"), theirs.tapes().expect("tapes"));
    let output = |m: &Model, name: &str| m.outputs.iter().position(|o| o.name == name).unwrap();
    let (e1, e2) = (output(ours, "energy"), output(&theirs, "energy"));
    let (h1, h2) = (
        output(ours, "configuration_residual"),
        output(&theirs, "configuration_residual"),
    );
    let config = ConfigurationTape::new(&theirs).expect("configuration tape");
    let mut rng = Rng(0x5eed_0027);
    let mut worst = 0.0f64;
    for _ in 0..20 {
        let p: Vec<f64> = theirs
            .defaults()
            .iter()
            .map(|v| v * rng.uniform(0.8, 1.2))
            .collect();
        let inp = [rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)];
        let mut x: Vec<f64> = (0..ours.n_state())
            .map(|_| rng.uniform(-1.0, 1.0))
            .collect();
        x[4] = 0.0; // the pitch: from the constraint
        x[10] = rng.uniform(0.0, 8.0);
        let (x, _) = config
            .solve(&x, &p, &inp, NewtonOptions::default())
            .expect("a consistent pitch");
        let a = t1.xdot(&x, &p, &inp).expect("xdot");
        let b = t2.xdot(&x, &p, &inp).expect("xdot");
        let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (u, v) in a.iter().zip(&b) {
            let err = (u - v).abs() / v.abs().max(1e-3 * scale);
            worst = worst.max(err);
            assert!(err < 1e-12, "{a:?} vs {b:?} at {x:?}");
        }
        let packed = t1.pack(&x, &p, &inp).unwrap();
        let h = t1.outputs[h1].eval(&packed)[0];
        let h_rust = t2.outputs[h2].eval(&packed)[0];
        assert!(h.abs() < 1e-12 && h_rust.abs() < 1e-12, "h {h} vs {h_rust}");
        let (ea, eb) = (
            t1.outputs[e1].eval(&packed)[0],
            t2.outputs[e2].eval(&packed)[0],
        );
        assert!(
            (ea - eb).abs() < 1e-12 * eb.abs().max(1.0),
            "energy {ea} vs {eb}"
        );
    }
    eprintln!("bicycle: max relative difference {worst:e}");
    // the initial state of its INPUT: upright, a small lean, 5 m/s
    assert_eq!(read.initial_state[3], 0.01);
    assert_eq!(read.initial_state[10], 5.0);
}

/// A2PTS agrees with the derivative of V2PTS's velocity; SOLVE and RHS
/// solve linear equations; FORCE_O_P> puts equal and opposite forces.
#[test]
fn kinematics_commands_agree() {
    let src = "\
NEWTONIAN N
FRAMES A
POINTS O, P
MOTIONVARIABLES' Q', U'
CONSTANTS L, K
SIMPROT(N, A, 3, Q)
W_A_N> = U*N3>
P_O_P> = L*A1> + K*A2>
V_O_N> = 0>
A_O_N> = 0>
V2PTS(N, A, O, P)
A2PTS(N, A, O, P)
D> = DT(V_P_N>, N) - A_P_N>
EQ = [2*X + Y - 3; X - Y]
SOLVE(EQ, X, Y)
SX = RHS(X)
FORCE_O_P> = K*N1>
FORCE_P> += L*A2>
FP> = FORCE_P>
FO> = FORCE_O>
";
    let src = format!("VARIABLES X, Y\n{src}");
    let mut ws = autolev::evaluate(&src).unwrap_or_else(|e| panic!("{e}"));
    let env = [
        ("q", 0.4),
        ("u", -1.3),
        ("u_d", 0.7),
        ("q_d", -1.3),
        ("l", 1.2),
        ("k", 0.3),
    ];
    let d = ws.components("d>", "n").expect("d>");
    let d = ws.eval(&d, &env).expect("eval");
    assert!(d.iter().all(|v| v.abs() < 1e-14), "{d:?}");
    let sx = ws.components("sx", "n").expect("sx");
    assert!((ws.eval(&sx, &env).expect("eval")[0] - 1.0).abs() < 1e-15);
    // K N1 on P and its reaction on O; P's forces add up
    let fp = ws.components("fp>", "n").expect("fp>");
    let fo = ws.components("fo>", "n").expect("fo>");
    let fp = ws.eval(&fp, &env).expect("eval");
    let fo = ws.eval(&fo, &env).expect("eval");
    let (s, c) = 0.4f64.sin_cos();
    let want = [0.3 - 1.2 * s, 1.2 * c, 0.0];
    for k in 0..3 {
        assert!((fp[k] - want[k]).abs() < 1e-15, "{fp:?}");
    }
    assert!((fo[0] + 0.3).abs() < 1e-15 && fo[1].abs() < 1e-15, "{fo:?}");
}

#[test]
fn units_convert_on_input_and_output() {
    let src = "\
NEWTONIAN N
FRAMES A
MOTIONVARIABLES' Q', U'
CONSTANTS L, M, G
SIMPROT(N, A, 3, Q)
W_A_N> = U*N3>
POINT O
PARTICLES P
P_O_P> = L*A1>
V_O_N> = 0>
V2PTS(N, A, O, P)
MASS P = M
Q' = U
GRAVITY(G*N1>)
ZERO = FR() + FRSTAR()
OUTPUT Q DEG, U DEG/SEC, L CM
INPUT L = 50 CM, M = 200 G, G = 9.81 M/SEC^2, Q = 30 DEG, U = 90 DEG/SEC
INPUT TINITIAL = 0, TFINAL = 2, INTEGSTP = 0.01, PRINTINT = 5, ABSERR = 1E-8, RELERR = 1E-7
";
    let read = autolev::read(src).unwrap_or_else(|e| panic!("{e}"));
    let m = &read.model;
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-15 * b.abs().max(1.0);
    assert!(
        close(m.defaults()[0], 0.5) && close(m.defaults()[1], 0.2),
        "{:?}",
        m.defaults()
    );
    assert!(close(read.initial_state[0], std::f64::consts::PI / 6.0));
    assert!(close(read.initial_state[1], std::f64::consts::FRAC_PI_2));
    assert_eq!(
        (
            read.tinitial,
            read.tfinal,
            read.integstp,
            read.printint,
            read.abserr,
            read.relerr
        ),
        (
            Some(0.0),
            Some(2.0),
            Some(0.01),
            Some(5.0),
            Some(1e-8),
            Some(1e-7)
        )
    );
    let tapes = m.tapes().expect("tapes");
    let packed = tapes
        .pack(&read.initial_state, &m.defaults(), &[])
        .expect("pack");
    let shown: Vec<f64> = tapes.outputs.iter().map(|t| t.eval(&packed)[0]).collect();
    assert!(
        close(shown[0], 30.0) && close(shown[1], 90.0) && close(shown[2], 50.0),
        "{shown:?}"
    );
}

/// Kane and Levinson's rattleback as a model file (`models/rattleback.al`:
/// EULERPARAMETERS, the contact point in closed form from DOT of the
/// vertical, the mass centre's velocity set as CROSS of the angular
/// velocity, kinematic equations of X, Y in the speeds) against
/// `rattleback::model()`: the same state, the parameters in the same order
/// (Autolev's names are case-insensitive, so the file's semi-axes are `A,
/// B, C` and its inertia `I1, I2, I3, I12` where the Rust model has `a, b,
/// c` and `A, B, C, D`), Kane and Levinson's defaults and initial state,
/// and xdot, energy, spin and contact point at seeded random states (the
/// Euler parameters off the unit sphere too) and parameters, to 1e-12.
#[test]
fn rattleback_matches_the_rust_model() {
    use kanegen_codegen::rattleback;
    let read = autolev::read_named("rattleback", RATTLEBACK).unwrap_or_else(|e| panic!("{e}"));
    let ours = &read.model;
    let theirs = rattleback::model().expect("rattleback");
    assert_eq!(ours.state_names(), theirs.state_names());
    assert_eq!(ours.dependent_coordinates, theirs.dependent_coordinates);
    let names: Vec<&str> = ours.params.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(
        names,
        ["a", "b", "c", "h", "m", "i1", "i2", "i3", "i12", "g"]
    );
    assert_eq!(ours.defaults(), theirs.defaults());
    assert_eq!(read.initial_state, rattleback::initial_state());
    let (t1, t2) = (ours.tapes().expect("tapes"), theirs.tapes().expect("tapes"));
    let output = |m: &Model, name: &str| m.outputs.iter().position(|o| o.name == name).unwrap();
    let pairs: Vec<(usize, usize)> = [
        ("energy", "energy"),
        ("spin", "spin"),
        ("configuration_residual", "configuration_residual"),
    ]
    .iter()
    .map(|(a, b)| (output(ours, a), output(&theirs, b)))
    .collect();
    let contact = output(&theirs, "contact");
    let contact_file = ["contact1", "contact2", "contact3"].map(|n| output(ours, n));
    let mut rng = Rng(0x5eed_0028);
    let mut worst = 0.0f64;
    for _ in 0..20 {
        let p: Vec<f64> = theirs
            .defaults()
            .iter()
            .map(|v| v * rng.uniform(0.8, 1.2))
            .collect();
        let x: Vec<f64> = (0..ours.n_state())
            .map(|_| rng.uniform(-1.0, 1.0))
            .collect();
        let a = t1.xdot(&x, &p, &[]).expect("xdot");
        let b = t2.xdot(&x, &p, &[]).expect("xdot");
        let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (u, v) in a.iter().zip(&b) {
            let err = (u - v).abs() / v.abs().max(1e-3 * scale);
            worst = worst.max(err);
            assert!(err < 1e-12, "{a:?} vs {b:?} at {x:?}");
        }
        let (pa, pb) = (t1.pack(&x, &p, &[]).unwrap(), t2.pack(&x, &p, &[]).unwrap());
        for &(i, j) in &pairs {
            let (u, v) = (t1.outputs[i].eval(&pa)[0], t2.outputs[j].eval(&pb)[0]);
            assert!((u - v).abs() < 1e-12 * v.abs().max(1.0), "{u} vs {v}");
        }
        let cb = t2.outputs[contact].eval(&pb);
        for (k, &i) in contact_file.iter().enumerate() {
            let u = t1.outputs[i].eval(&pa)[0];
            assert!((u - cb[k]).abs() < 1e-14, "contact {k}: {u} vs {}", cb[k]);
        }
    }
    eprintln!("rattleback: max relative difference {worst:e}");
}
