//! Orientation by Euler parameters (`Frames::orient_quaternion`) checked
//! independently of itself:
//!
//! * a torque-free asymmetric rigid body in quaternion coordinates conserves
//!   its kinetic energy and its angular momentum in the Newtonian frame over
//!   many turns (through `driver::simulate_system` on the tape), and the
//!   norm residual `e·e − 1` stays at the integrator's error on the
//!   invariant;
//! * its motion equals the same body's in body-fixed 1-2-3 angles
//!   (`Frames::rotate`) to 1e-9 where the angles are regular;
//! * the motion does not depend on the norm of `e` (the direction cosines
//!   are those of `e/|e|`);
//! * the linearization eliminates `e0` through the norm constraint and gives
//!   the closed-form frequency of a steady spin about the major axis, and a
//!   typed error where `e0 = 0`; the emitted Rust compiles the model.

use kanegen_codegen::emit::EmitOptions;
use kanegen_codegen::expr::{Graph, Id, SymId};
use kanegen_codegen::frame::{Dyadic, FrameId, Frames, Vector, quaternion_kinematics};
use kanegen_codegen::kane::{self, Body, System};
use kanegen_codegen::linear::{LinearError, Linearizer};
use kanegen_codegen::model::Model;
use kanegen_runtime::driver::{DriveConfig, SystemRun, simulate_system};
use kanegen_runtime::integrate::{Method, Output};
use kanegen_runtime::{System as _, TapeSystem};

/// Central inertia of the test body on its own axes (asymmetric, with a
/// product of inertia so no axis is principal).
const INERTIA: [[f64; 3]; 3] = [[1.0, 0.1, 0.0], [0.1, 2.0, -0.05], [0.0, -0.05, 3.0]];

/// The body's outputs: `energy`, `momentum` (N components of I·ω), `dcm`
/// (N components of b1, b2, b3) and `omega` (ω on the body's axes), for
/// `sys` (its coordinates, speeds, kinematics and quaternions given) with
/// the body oriented by `b` added.
fn finish(name: &str, mut g: Graph, fr: Frames, b: FrameId, mut sys: System) -> Model {
    let n = fr.root();
    let m = INERTIA.map(|r| r.map(|v| g.num(v)));
    let inertia = Dyadic { frame: b, m };
    let omega = fr.omega(b).clone();
    sys.bodies = vec![Body {
        name: "body".into(),
        mass: g.num(1.0),
        velocity: Vector::zero(),
        angular_velocity: omega.clone(),
        inertia: Some(inertia.clone()),
    }];
    let eq = kane::derive(&mut g, &fr, &sys).expect("derives");
    let ke = kane::kinetic_energy(&mut g, &fr, &sys, &eq);
    let h = fr.dyadic_dot(&mut g, &inertia, &omega);
    let h = fr.express(&mut g, &h, n);
    let mut dcm = Vec::new();
    for k in 1..=3 {
        let bk = fr.unit(&mut g, b, k);
        dcm.extend(fr.express(&mut g, &bk, n));
    }
    let w = fr.express(&mut g, &omega, b);
    Model::builder(name, g, &sys, &eq)
        .output("energy", "kinetic energy", &[ke])
        .output("momentum", "angular momentum, N components", &h)
        .output("dcm", "b1, b2, b3 on N", &dcm)
        .output("omega", "angular velocity on B", &w)
        .build()
        .expect("builds")
}

/// The body oriented by Euler parameters e0..e3, speeds w1..w3 (ω on B).
fn quaternion_body() -> Model {
    let mut g = Graph::new();
    let e: Vec<SymId> = (0..4).map(|i| g.symbol(&format!("e{i}"))).collect();
    let w: Vec<SymId> = (1..=3).map(|i| g.symbol(&format!("w{i}"))).collect();
    let ee = [g.sym(e[0]), g.sym(e[1]), g.sym(e[2]), g.sym(e[3])];
    let we = [g.sym(w[0]), g.sym(w[1]), g.sym(w[2])];
    let mut fr = Frames::new("N");
    let b = fr.orient_quaternion(&mut g, "B", fr.root(), ee, we);
    let rates = quaternion_kinematics(&mut g, ee, we);
    let kin = e.iter().copied().zip(rates).collect();
    let sys = System {
        unit_quaternions: vec![[e[0], e[1], e[2], e[3]]],
        coordinates: e,
        speeds: w,
        kinematics: kin,
        ..Default::default()
    };
    finish("body_quaternion", g, fr, b, sys)
}

/// The body oriented by body-fixed 1-2-3 angles q1..q3, speeds u = q̇.
fn angle_body() -> Model {
    let mut g = Graph::new();
    let q: Vec<SymId> = (1..=3).map(|i| g.symbol(&format!("q{i}"))).collect();
    let u: Vec<SymId> = (1..=3).map(|i| g.symbol(&format!("u{i}"))).collect();
    let qe: Vec<Id> = q.iter().map(|&s| g.sym(s)).collect();
    let ue: Vec<Id> = u.iter().map(|&s| g.sym(s)).collect();
    let mut fr = Frames::new("N");
    let a = fr.rotate(&mut g, "A", fr.root(), 1, qe[0], ue[0]);
    let a2 = fr.rotate(&mut g, "A2", a, 2, qe[1], ue[1]);
    let b = fr.rotate(&mut g, "B", a2, 3, qe[2], ue[2]);
    let kin = (0..3).map(|i| (q[i], ue[i])).collect();
    let sys = System {
        coordinates: q,
        speeds: u,
        kinematics: kin,
        ..Default::default()
    };
    finish("body_angles", g, fr, b, sys)
}

/// Euler parameters (e0 scalar) of the rotation whose columns are b1, b2,
/// b3 on N (`dcm` row-major by basis vector: dcm[3k + i] = bk · ni), by
/// Shepperd's method.
fn quaternion_of(dcm: &[f64]) -> [f64; 4] {
    // C[i][k] = n_i · b_k
    let c = |i: usize, k: usize| dcm[3 * k + i];
    let tr = c(0, 0) + c(1, 1) + c(2, 2);
    let e0 = 0.5 * (1.0 + tr).sqrt();
    assert!(e0 > 0.3, "a start far from a half turn");
    [
        e0,
        (c(2, 1) - c(1, 2)) / (4.0 * e0),
        (c(0, 2) - c(2, 0)) / (4.0 * e0),
        (c(1, 0) - c(0, 1)) / (4.0 * e0),
    ]
}

fn tight() -> DriveConfig {
    DriveConfig {
        method: Method::Dop853,
        rtol: 1e-13,
        atol: 1e-13,
        max_steps: 2_000_000,
        output: Output::Steps,
    }
}

/// Rows `(t, outputs)` of a run of `sys` from `x0`.
fn run<const N: usize>(
    sys: &TapeSystem<N>,
    x0: [f64; N],
    duration: f64,
    cfg: &DriveConfig,
) -> Vec<(f64, Vec<Vec<f64>>, [f64; N])> {
    let info = sys.info();
    let run = SystemRun::new(sys);
    let mut rows = Vec::new();
    simulate_system(&run, x0, duration, cfg, &mut |row| {
        // split the flat outputs by output
        let mut outs = Vec::new();
        let mut k = 0;
        for o in &info.outputs {
            outs.push(row.outputs[k..k + o.len].to_vec());
            k += o.len;
        }
        rows.push((row.t, outs, row.x));
    })
    .expect("the run completes");
    rows
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn a_torque_free_body_in_quaternions_conserves_energy_and_momentum() {
    let model = quaternion_body();
    assert_eq!(
        model.state_names(),
        ["e0", "e1", "e2", "e3", "w1", "w2", "w3"]
    );
    assert_eq!(model.dependent_coordinates, [0]);
    let sys = TapeSystem::<7>::new(&model).expect("tape");
    let info = sys.info();
    let out = |name: &str| {
        info.outputs
            .iter()
            .position(|o| o.name == name)
            .expect(name)
    };
    let (ie, ih, ir) = (
        out("energy"),
        out("momentum"),
        out("configuration_residual"),
    );
    // near the intermediate axis: the body tumbles, turning every way
    // (through orientations where any set of three angles is singular)
    let s = (0.5f64).sqrt();
    let x0 = [s, 0.5, 0.0, 0.5, 0.05, 2.0, 0.1];
    let duration = 200.0;
    let rows = run(&sys, x0, duration, &tight());
    let (e0, h0) = (rows[0].1[ie][0], rows[0].1[ih].clone());
    let (mut de, mut dh, mut res) = (0.0f64, 0.0f64, 0.0f64);
    let (mut lo, mut hi) = ([f64::INFINITY; 4], [f64::NEG_INFINITY; 4]);
    for (_, o, x) in &rows {
        de = de.max(((o[ie][0] - e0) / e0).abs());
        dh = dh.max(max_abs_diff(&o[ih], &h0) / h0.iter().map(|v| v * v).sum::<f64>().sqrt());
        res = res.max(o[ir][0].abs());
        for k in 0..4 {
            lo[k] = lo[k].min(x[k]);
            hi[k] = hi[k].max(x[k]);
        }
    }
    eprintln!(
        "free body, quaternions, {duration} s DOP853 rtol = atol = 1e-13: {} rows, relative drift of energy {de:e}, of angular momentum {dh:e}, largest |e·e - 1| {res:e}",
        rows.len()
    );
    // many turns: every Euler parameter sweeps most of [-1, 1]
    for k in 0..4 {
        assert!(
            hi[k] - lo[k] > 1.0,
            "e{k} ranges over [{}, {}]",
            lo[k],
            hi[k]
        );
    }
    assert!(de < 1e-11, "energy drift {de:e}");
    assert!(dh < 1e-11, "angular momentum drift {dh:e}");
    assert!(res < 1e-11, "norm residual {res:e}");
}

#[test]
fn quaternion_and_angle_bodies_move_alike() {
    let qm = quaternion_body();
    let am = angle_body();
    let qs = TapeSystem::<7>::new(&qm).expect("tape");
    let asys = TapeSystem::<6>::new(&am).expect("tape");
    // mostly spinning about b3 (the major axis) with N3 near b3: q2 stays
    // small, far from the angles' singularity at 90 degrees
    let xa0 = [0.05, -0.04, 0.2, 0.1, -0.15, 3.0];
    let info = asys.info();
    let mut outs = vec![0.0; info.outputs.iter().map(|o| o.len).sum()];
    let p = info.defaults();
    let mut k = 0;
    let mut at = std::collections::BTreeMap::new();
    for (i, o) in info.outputs.iter().enumerate() {
        asys.output(i, &xa0, &p, &[], &mut outs[k..k + o.len]);
        at.insert(o.name.clone(), outs[k..k + o.len].to_vec());
        k += o.len;
    }
    let e = quaternion_of(&at["dcm"]);
    let w = &at["omega"];
    let xq0 = [e[0], e[1], e[2], e[3], w[0], w[1], w[2]];
    let duration = 20.0;
    let times: Vec<f64> = (0..=200).map(|i| i as f64 * 0.1).collect();
    let cfg = DriveConfig {
        output: Output::At(times.clone()),
        ..tight()
    };
    let rq = run(&qs, xq0, duration, &cfg);
    let ra = run(&asys, xa0, duration, &cfg);
    assert_eq!(rq.len(), times.len());
    assert_eq!(ra.len(), times.len());
    let idx = |m: &Model, name: &str| m.outputs.iter().position(|o| o.name == name).unwrap();
    let (qd, qw) = (idx(&qm, "dcm"), idx(&qm, "omega"));
    let (ad, aw) = (idx(&am, "dcm"), idx(&am, "omega"));
    let mut worst = 0.0f64;
    let mut q2max = 0.0f64;
    for (q, a) in rq.iter().zip(&ra) {
        assert_eq!(q.0, a.0);
        worst = worst
            .max(max_abs_diff(&q.1[qd], &a.1[ad]))
            .max(max_abs_diff(&q.1[qw], &a.1[aw]));
        q2max = q2max.max(a.2[1].abs());
    }
    let turns = 3.0 * duration / std::f64::consts::TAU;
    eprintln!(
        "quaternion vs 1-2-3 angles, {duration} s (about {turns:.0} turns), DOP853 1e-13: largest difference of the direction cosines and body rates {worst:e} (|q2| <= {q2max:.3} rad)"
    );
    assert!(q2max < 0.5, "the angles stay regular");
    assert!(
        worst < 1e-9,
        "quaternion and angle motions differ by {worst:e}"
    );
}

#[test]
fn the_motion_does_not_depend_on_the_quaternions_norm() {
    let model = quaternion_body();
    let sys = TapeSystem::<7>::new(&model).expect("tape");
    let x0 = [
        0.8,
        0.2,
        -0.3,
        (1.0f64 - 0.64 - 0.04 - 0.09).sqrt(),
        0.4,
        -1.0,
        1.5,
    ];
    let scaled: [f64; 7] = std::array::from_fn(|k| if k < 4 { 1.5 * x0[k] } else { x0[k] });
    let p = sys.info().defaults();
    let a = sys.xdot(&x0, &p, &[]);
    let b = sys.xdot(&scaled, &p, &[]);
    for k in 0..7 {
        let expect = if k < 4 { 1.5 * a[k] } else { a[k] };
        assert!(
            (b[k] - expect).abs() < 1e-14,
            "component {k}: {} vs {expect}",
            b[k]
        );
    }
}

#[test]
fn linearization_eliminates_e0_and_gives_the_spin_frequency() {
    let model = quaternion_body();
    let lin = Linearizer::new(&model).expect("lowers");
    // a steady spin about the principal axis nearest b3: find it from the
    // inertia (its product couples b2 and b3 slightly)
    let i = nalgebra::Matrix3::from_fn(|r, c| INERTIA[r][c]);
    let eig = i.symmetric_eigen();
    let k = (0..3)
        .max_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]))
        .unwrap();
    let axis = eig.eigenvectors.column(k);
    let omega = 2.0;
    let x = [
        1.0,
        0.0,
        0.0,
        0.0,
        omega * axis[0],
        omega * axis[1],
        omega * axis[2],
    ];
    let l = lin.at(&x, &[], &[]).expect("linearizes");
    assert_eq!(l.states, ["e1", "e2", "e3", "w1", "w2", "w3"]);
    let mut ev = kanegen_runtime::linear::eigenvalues(6, &l.a).expect("eigenvalues");
    kanegen_runtime::linear::sort(&mut ev);
    // Euler's equations about the major principal axis: ±i Ω √((I3−I1)(I3−I2)/(I1 I2))
    let mut p: Vec<f64> = (0..3).map(|j| eig.eigenvalues[j]).collect();
    p.sort_by(f64::total_cmp);
    let nut = omega * ((p[2] - p[0]) * (p[2] - p[1]) / (p[0] * p[1])).sqrt();
    let imag: Vec<f64> = ev.iter().map(|z| z.im.abs()).collect();
    assert!(ev.iter().all(|z| z.re.abs() < 1e-9), "{ev:?}");
    assert!(
        imag.iter().any(|v| (v - nut).abs() < 1e-9),
        "nutation {nut} among {ev:?}"
    );
    // the attitude turning at Ω: ±iΩ/2 in Euler parameters (half angles)
    assert!(
        imag.iter().any(|v| (v - omega / 2.0).abs() < 1e-9),
        "{ev:?}"
    );
    // e0 = 0 (a half turn from the reference): the norm cannot be solved
    // for e0 there
    let x = [0.0, 1.0, 0.0, 0.0, 0.0, 0.0, omega];
    assert_eq!(lin.at(&x, &[], &[]).unwrap_err(), LinearError::Singular);
    // off the unit sphere: refused, as for any configuration constraint
    let x = [1.1, 0.0, 0.0, 0.0, 0.0, 0.0, omega];
    assert!(matches!(
        lin.at(&x, &[], &[]),
        Err(LinearError::Inconsistent { .. })
    ));
}

#[test]
fn the_emitted_rust_of_a_quaternion_model_parses_and_has_its_jacobian() {
    let model = quaternion_body();
    let tapes = model.tapes_with_jacobian().expect("lowers");
    assert!(tapes.jacobian.is_some(), "the Jacobian is built");
    let code = kanegen_codegen::emit::emit_model(&model, &tapes, &EmitOptions::runtime());
    let text = kanegen_codegen::emit::file_text(&code.items, &model.name);
    assert_eq!(kanegen_codegen::emit::parse_check(&text), Ok(()), "{text}");
    assert!(text.contains("pub fn jacobian("), "{text}");
    assert!(text.contains("pub fn configuration_residual("), "{text}");
}

/// The quaternion body of [`quaternion_body`] written as a model file with
/// `EULERPARAMETERS` (docs/autolev.md, "Orientation").
const BODY_AL: &str = "\
NEWTONIAN N
BODIES B
MOTIONVARIABLES' E{0:3}', W{3}'
EULERPARAMETERS(N, B, E0, E1, E2, E3, W1, W2, W3)
V_BO_N> = 0>
MASS B = 1
INERTIA B, 1, 2, 3, 0.1, -0.05, 0
ENERGY = KE()
ZERO = FR() + FRSTAR()
KANE()
OUTPUT ENERGY
";

#[test]
fn a_model_file_with_euler_parameters_is_the_rust_apis_body() {
    let file = kanegen_codegen::autolev::read(BODY_AL).unwrap_or_else(|e| panic!("{e}"));
    let (fm, am) = (&file.model, quaternion_body());
    assert_eq!(fm.state_names(), am.state_names());
    assert_eq!(fm.dependent_coordinates, am.dependent_coordinates);
    let (ft, at) = (fm.tapes().expect("tapes"), am.tapes().expect("tapes"));
    // seeded random states, e not normalised (the directions are e/|e|)
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut worst = 0.0f64;
    for _ in 0..20 {
        let x: Vec<f64> = (0..7)
            .map(|k| if k < 4 { rnd() } else { 3.0 * rnd() })
            .collect();
        let a = ft.xdot(&x, &fm.defaults(), &[]).expect("xdot");
        let b = at.xdot(&x, &am.defaults(), &[]).expect("xdot");
        let scale = b.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        worst = worst.max(max_abs_diff(&a, &b) / scale);
    }
    eprintln!("model file vs Rust API, xdot at 20 random states: {worst:e} relative");
    assert!(worst < 1e-12, "xdot differs by {worst:e}");
    // and its energy (the file's KE() output) is conserved on a tumble
    let sys = TapeSystem::<7>::new(fm).expect("tape");
    let ie = sys
        .info()
        .outputs
        .iter()
        .position(|o| o.name == "energy")
        .expect("energy");
    let s = (0.5f64).sqrt();
    let rows = run(&sys, [s, 0.5, 0.0, 0.5, 0.05, 2.0, 0.1], 50.0, &tight());
    let e0 = rows[0].1[ie][0];
    let de = rows
        .iter()
        .map(|r| ((r.1[ie][0] - e0) / e0).abs())
        .fold(0.0, f64::max);
    eprintln!("model file body, 50 s DOP853: relative energy drift {de:e}");
    assert!(e0 > 0.0 && de < 1e-11, "energy drift {de:e}");
}

#[test]
fn euler_parameters_with_a_wrong_count_are_an_error_at_the_command() {
    let src = BODY_AL.replace(
        "EULERPARAMETERS(N, B, E0, E1, E2, E3, W1, W2, W3)",
        "EULERPARAMETERS(N, B, E0, E1, E2, W1, W2, W3)",
    );
    let e = kanegen_codegen::autolev::read(&src).expect_err("eight arguments");
    let text = e.to_string();
    assert!(
        text.starts_with("4:1: EULERPARAMETERS takes 9 arguments"),
        "{text}"
    );
    assert!(text.contains("got 8"), "{text}");
}
