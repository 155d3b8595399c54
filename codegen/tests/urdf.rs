//! Robots from URDF, checked without Pinocchio: a planar double pendulum
//! against the hand formulas, energy conserved by a free spatial arm, the
//! bias output against the forcing, and the errors with their lines.

use kanegen_codegen::model::{Model, ModelTapes};
use kanegen_codegen::urdf::{self, UrdfErrorKind};

fn data(name: &str) -> String {
    let p = format!("{}/../tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{p}: {e}"))
}

/// Mass matrix (full), forcing and ẋ at `(x, p, inp)`.
fn evaluate(
    m: &Model,
    t: &ModelTapes,
    x: &[f64],
    p: &[f64],
    inp: &[f64],
) -> (Vec<Vec<f64>>, Vec<f64>) {
    let d = t.dynamics.eval(&t.pack(x, p, inp).unwrap());
    let (nq, nu) = (m.n_coordinates, m.n_speeds());
    let mut mm = vec![vec![0.0; nu]; nu];
    let upper = (0..nu).flat_map(|r| (r..nu).map(move |c| (r, c)));
    for ((r, c), &v) in upper.zip(&d[nq..]) {
        mm[r][c] = v;
        mm[c][r] = v;
    }
    (mm, d[nq + nu * (nu + 1) / 2..].to_vec())
}

fn output(m: &Model, t: &ModelTapes, name: &str, x: &[f64], p: &[f64], inp: &[f64]) -> Vec<f64> {
    let i = m.outputs.iter().position(|o| o.name == name).unwrap();
    t.outputs[i].eval(&t.pack(x, p, inp).unwrap())
}

#[test]
fn double_pendulum_matches_the_hand_formulas() {
    let m = urdf::read_named("two_link", &data("two_link.urdf")).unwrap();
    let names: Vec<String> = m.state_names();
    assert_eq!(names, ["q_shoulder", "q_elbow", "u_shoulder", "u_elbow"]);
    let inputs: Vec<&str> = m.inputs.iter().map(|q| q.name.as_str()).collect();
    assert_eq!(inputs, ["tau_shoulder", "tau_elbow"]);
    let t = m.tapes().unwrap();
    let (m1, m2, l1, l2, g) = (2.0, 1.5, 0.7, 0.5, 9.81);
    let p = m.defaults();
    let mut rng = kanegen_codegen::sample::Rng(7);
    for _ in 0..20 {
        let x: Vec<f64> = (0..4).map(|_| rng.uniform(-3.0, 3.0)).collect();
        let tau = [rng.uniform(-5.0, 5.0), rng.uniform(-5.0, 5.0)];
        let (t1, t2, u1, u2) = (x[0], x[1], x[2], x[3]);
        let (mm, f) = evaluate(&m, &t, &x, &p, &tau);
        let m11 = m1 * l1 * l1 + m2 * (l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * t2.cos());
        let m12 = m2 * (l2 * l2 + l1 * l2 * t2.cos());
        let m22 = m2 * l2 * l2;
        let h1 = -m2 * l1 * l2 * t2.sin() * (2.0 * u1 * u2 + u2 * u2)
            + m1 * g * l1 * t1.sin()
            + m2 * g * (l1 * t1.sin() + l2 * (t1 + t2).sin());
        let h2 = m2 * l1 * l2 * t2.sin() * u1 * u1 + m2 * g * l2 * (t1 + t2).sin();
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + b.abs());
        assert!(close(mm[0][0], m11) && close(mm[0][1], m12) && close(mm[1][1], m22));
        assert!(
            close(f[0], tau[0] - h1) && close(f[1], tau[1] - h2),
            "{f:?}"
        );
        let h = output(&m, &t, "bias", &x, &p, &tau);
        assert!(close(h[0], h1) && close(h[1], h2), "{h:?}");
        // the tip's origin: the elbow's plus l2 along the turned -z
        let e = output(&m, &t, "tip_position", &x, &p, &tau);
        let want = [
            -l1 * t1.sin() - l2 * (t1 + t2).sin(),
            0.0,
            -l1 * t1.cos() - l2 * (t1 + t2).cos(),
        ];
        for k in 0..3 {
            assert!((e[k] - want[k]).abs() < 1e-14, "{e:?} {want:?}");
        }
        // the tip's axes: turned by t1 + t2 about y
        let r = output(&m, &t, "tip_rotation", &x, &p, &tau);
        let (c, s) = ((t1 + t2).cos(), (t1 + t2).sin());
        let want = [c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c];
        for k in 0..9 {
            assert!((r[k] - want[k]).abs() < 1e-14, "{r:?} {want:?}");
        }
        // inverse dynamics at the model's own accelerations gives tau back,
        // and M a + h at any a
        let xd = t.xdot(&x, &p, &tau).unwrap();
        let back = t.inverse_dynamics(&x, &p, &[0.0, 0.0], &xd[2..]).unwrap();
        assert!(close(back[0], tau[0]) && close(back[1], tau[1]), "{back:?}");
        let a = [x[2] * 1.7 - x[0], x[3] * 0.9 + x[1]];
        let id = t.inverse_dynamics(&x, &p, &[0.0, 0.0], &a).unwrap();
        assert!(close(id[0], m11 * a[0] + m12 * a[1] + h1));
        assert!(close(id[1], m12 * a[0] + m22 * a[1] + h2));
    }
    let x = [0.0; 4];
    assert!(t.inverse_dynamics(&x, &p, &[0.0, 0.0], &[1.0]).is_err());
}

fn rk4(t: &ModelTapes, x: &[f64], p: &[f64], inp: &[f64], h: f64) -> Vec<f64> {
    let f = |x: &[f64]| t.xdot(x, p, inp).unwrap();
    let axpy = |a: &[f64], k: &[f64], s: f64| -> Vec<f64> {
        a.iter().zip(k).map(|(a, k)| a + s * k).collect()
    };
    let k1 = f(x);
    let k2 = f(&axpy(x, &k1, h / 2.0));
    let k3 = f(&axpy(x, &k2, h / 2.0));
    let k4 = f(&axpy(x, &k3, h));
    (0..x.len())
        .map(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
        .collect()
}

#[test]
fn a_free_spatial_arm_conserves_energy_and_damping_dissipates_it() {
    let m = urdf::read_named("arm", &data("arm.urdf")).unwrap();
    assert_eq!(m.n_speeds(), 4);
    let outs: Vec<&str> = m.outputs.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(
        outs,
        [
            "bias",
            "energy",
            "l2_motor_position",
            "tool_position",
            "side_position",
            "l2_motor_rotation",
            "tool_rotation",
            "side_rotation"
        ]
    );
    let params: Vec<(&str, f64)> = m
        .params
        .iter()
        .map(|q| (q.name.as_str(), q.default))
        .collect();
    assert_eq!(
        params,
        [
            ("g", 9.81),
            ("damping_j1", 0.1),
            ("damping_j2", 0.0),
            ("damping_j3", 0.0),
            ("damping_j4", 0.0)
        ]
    );
    let t = m.tapes().unwrap();
    let free = [9.81, 0.0, 0.0, 0.0, 0.0];
    let inp = [0.0; 4];
    let x0 = [0.3, -0.8, 1.2, 0.05, 1.0, -0.5, 2.0, 0.3];
    let energy = |x: &[f64], p: &[f64]| output(&m, &t, "energy", x, p, &inp)[0];
    let e0 = energy(&x0, &free);
    let run = |h: f64| {
        let mut x = x0.to_vec();
        let mut drift: f64 = 0.0;
        for _ in 0..(2.0 / h).round() as usize {
            x = rk4(&t, &x, &free, &inp, h);
            drift = drift.max((energy(&x, &free) - e0).abs());
        }
        (x, drift)
    };
    let (x, drift) = run(1e-3);
    let (_, coarse) = run(2e-3);
    // two seconds of tumbling: the motion is not trivial, the energy holds
    // to RK4's error, which falls as h⁴ (a wrong model's would not vanish)
    assert!((x[2] - x0[2]).abs() > 0.5, "{x:?}");
    assert!(drift < 1e-7 * e0.abs(), "drift {drift}, E0 {e0}");
    let ratio = coarse / drift;
    assert!(
        (10.0..25.0).contains(&ratio),
        "drift {coarse} at h = 2e-3, {drift} at 1e-3"
    );
    // with the file's damping on j1, energy only decreases
    let damped = m.defaults();
    let mut x = x0.to_vec();
    let mut last = energy(&x, &damped);
    for _ in 0..500 {
        x = rk4(&t, &x, &damped, &inp, 1e-3);
        let e = energy(&x, &damped);
        assert!(e <= last + 1e-9, "{e} > {last}");
        last = e;
    }
    assert!(last < e0 - 1e-3);
}

#[test]
fn the_bias_is_effort_minus_forcing_and_power_balances() {
    // M u̇ + h = τ, and d(energy)/dt = τ·u − damping u² (by the tape's xdot)
    let m = urdf::read_named("arm", &data("arm.urdf")).unwrap();
    let t = m.tapes().unwrap();
    let p = m.defaults();
    let mut rng = kanegen_codegen::sample::Rng(11);
    for _ in 0..10 {
        let x: Vec<f64> = (0..8).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let tau: Vec<f64> = (0..4).map(|_| rng.uniform(-3.0, 3.0)).collect();
        let (mm, f) = evaluate(&m, &t, &x, &p, &tau);
        let h = output(&m, &t, "bias", &x, &p, &tau);
        for i in 0..4 {
            assert!((f[i] - (tau[i] - h[i])).abs() < 1e-12 * (1.0 + f[i].abs()));
        }
        let xd = t.xdot(&x, &p, &tau).unwrap();
        for i in 0..4 {
            let lhs: f64 = (0..4).map(|j| mm[i][j] * xd[4 + j]).sum::<f64>() + h[i];
            assert!((lhs - tau[i]).abs() < 1e-10 * (1.0 + tau[i].abs()));
        }
        // power: dE/dt by central differences along ẋ
        let eps = 1e-6;
        let e = |s: f64| {
            let y: Vec<f64> = x.iter().zip(&xd).map(|(a, b)| a + s * b).collect();
            output(&m, &t, "energy", &y, &p, &tau)[0]
        };
        let de = (e(eps) - e(-eps)) / (2.0 * eps);
        let power: f64 = (0..4).map(|i| tau[i] * x[4 + i]).sum::<f64>() - 0.1 * x[4] * x[4];
        assert!(
            (de - power).abs() < 1e-6 * (1.0 + power.abs()),
            "{de} vs {power}"
        );
    }
}

/// The 1-based line of the first line holding `needle`.
fn line_with(text: &str, needle: &str) -> Option<usize> {
    let l = text.lines().position(|l| l.contains(needle)).map(|i| i + 1);
    assert!(l.is_some(), "{needle}");
    l
}

fn error_of(text: &str) -> (Option<usize>, UrdfErrorKind, String) {
    let e = urdf::read_named("bad", text).unwrap_err();
    let s = e.to_string();
    (e.line, e.kind, s)
}

#[test]
fn bad_files_are_typed_errors_with_their_lines() {
    let good = data("two_link.urdf");
    // a joint naming a missing link
    let t = good.replace("<child link=\"lower\"/>", "<child link=\"lowr\"/>");
    let (line, kind, s) = error_of(&t);
    assert!(
        matches!(kind, UrdfErrorKind::MissingLink { role: "child", .. }),
        "{s}"
    );
    assert_eq!(line, line_with(&t, "name=\"elbow\""), "{s}");
    assert!(s.contains("`lowr`") && s.contains("`elbow`"), "{s}");
    // a loop: a link with two parent joints
    let t = good.replace(
        "</robot>",
        "  <joint name=\"loop\" type=\"revolute\">\n    <parent link=\"base\"/>\n    <child link=\"lower\"/>\n    <axis xyz=\"1 0 0\"/>\n  </joint>\n</robot>",
    );
    let (line, kind, s) = error_of(&t);
    assert!(matches!(kind, UrdfErrorKind::TwoParents { .. }), "{s}");
    assert_eq!(line, line_with(&t, "name=\"loop\""), "{s}");
    // a cycle with no root
    let t = good.replace(
        "</robot>",
        "  <joint name=\"back\" type=\"fixed\">\n    <parent link=\"lower\"/>\n    <child link=\"base\"/>\n  </joint>\n</robot>",
    );
    let (_, kind, s) = error_of(&t);
    assert!(matches!(kind, UrdfErrorKind::Cycle(_)), "{s}");
    // an inertia that is not positive definite
    let t = good.replacen("iyy=\"0\"", "iyy=\"-1\"", 1);
    let (line, kind, s) = error_of(&t);
    assert!(matches!(kind, UrdfErrorKind::Inertia { .. }), "{s}");
    assert_eq!(line, line_with(&t, "name=\"upper\""), "{s}");
    assert!(
        s.contains("`upper`") && s.contains("positive definite"),
        "{s}"
    );
    let t = good
        .replacen("ixx=\"0\" ixy=\"0\"", "ixx=\"1\" ixy=\"2\"", 1)
        .replacen("iyy=\"0\"", "iyy=\"1\"", 1);
    let (_, kind, s) = error_of(&t);
    assert!(matches!(kind, UrdfErrorKind::Inertia { .. }), "{s}");
    // planar joints: said so
    let t = good.replace("type=\"continuous\"", "type=\"planar\"");
    let (line, kind, s) = error_of(&t);
    assert!(matches!(kind, UrdfErrorKind::Unsupported { .. }), "{s}");
    assert_eq!(line, line_with(&t, "name=\"shoulder\""), "{s}");
    assert!(s.contains("planar") && s.contains("not supported"), "{s}");
    // a floating joint anywhere but between the root link and the base
    let t = good.replace("type=\"revolute\"", "type=\"floating\"");
    let (line, kind, s) = error_of(&t);
    assert!(matches!(kind, UrdfErrorKind::Unsupported { .. }), "{s}");
    assert_eq!(line, line_with(&t, "name=\"elbow\""), "{s}");
    assert!(s.contains("floating") && s.contains("root link"), "{s}");
    // the root link's only joint, with a zero origin
    let t = on_a_floating_base(&good, "base").replace(
        "<parent link=\"world\"/>",
        "<origin xyz=\"0 0 1\"/>\n    <parent link=\"world\"/>",
    );
    let (line, kind, s) = error_of(&t);
    assert!(matches!(kind, UrdfErrorKind::Unsupported { .. }), "{s}");
    assert_eq!(
        line,
        line_with(&t, "name=\"base\" type=\"floating\""),
        "{s}"
    );
    assert!(s.contains("<origin> must be zero"), "{s}");
    let t = on_a_floating_base(&good, "base").replace(
        "</robot>",
        "  <link name=\"other\"/>\n  <joint name=\"other\" type=\"fixed\">\n    <parent link=\"world\"/>\n    <child link=\"other\"/>\n  </joint>\n</robot>",
    );
    let (line, kind, s) = error_of(&t);
    assert!(matches!(kind, UrdfErrorKind::Unsupported { .. }), "{s}");
    assert_eq!(
        line,
        line_with(&t, "name=\"base\" type=\"floating\""),
        "{s}"
    );
    assert!(s.contains("only joint of the root link"), "{s}");
    // not XML
    let (_, kind, s) = error_of("<robot name=\"x\"><link name=\"a\">");
    assert!(matches!(kind, UrdfErrorKind::Parse(_)), "{s}");
    // nothing moves
    let t = good
        .replace("type=\"continuous\"", "type=\"fixed\"")
        .replace("type=\"revolute\"", "type=\"fixed\"");
    let (_, kind, _) = error_of(&t);
    assert_eq!(kind, UrdfErrorKind::NoJoints);
}

/// `text` with a `world` link joined to the link `root` by a floating
/// joint `base`.
fn on_a_floating_base(text: &str, root: &str) -> String {
    text.replace(
        "</robot>",
        &format!(
            "  <link name=\"world\"/>\n  <joint name=\"base\" type=\"floating\">\n    <parent link=\"world\"/>\n    <child link=\"{root}\"/>\n  </joint>\n</robot>"
        ),
    )
}

/// The rotation matrix (parent components = R child components) of the
/// unit quaternion `e` (e0 scalar).
fn dcm(e: &[f64]) -> [[f64; 3]; 3] {
    let n = e.iter().map(|x| x * x).sum::<f64>();
    let [e0, e1, e2, e3] = [e[0], e[1], e[2], e[3]];
    [
        [
            e0 * e0 + e1 * e1 - e2 * e2 - e3 * e3,
            2.0 * (e1 * e2 - e0 * e3),
            2.0 * (e1 * e3 + e0 * e2),
        ],
        [
            2.0 * (e1 * e2 + e0 * e3),
            e0 * e0 - e1 * e1 + e2 * e2 - e3 * e3,
            2.0 * (e2 * e3 - e0 * e1),
        ],
        [
            2.0 * (e1 * e3 - e0 * e2),
            2.0 * (e2 * e3 + e0 * e1),
            e0 * e0 - e1 * e1 - e2 * e2 + e3 * e3,
        ],
    ]
    .map(|r| r.map(|x| x / n))
}

#[test]
fn a_free_floating_arm_conserves_energy_momentum_and_its_unit_quaternion() {
    let m = urdf::read_named("arm", &on_a_floating_base(&data("arm.urdf"), "base")).unwrap();
    let names = m.state_names();
    assert_eq!(
        names[..8],
        [
            "q_base_x",
            "q_base_y",
            "q_base_z",
            "q_base_e0",
            "q_base_e1",
            "q_base_e2",
            "q_base_e3",
            "q_j1"
        ]
    );
    assert_eq!(
        names[11..18],
        [
            "u_base_vx",
            "u_base_vy",
            "u_base_vz",
            "u_base_wx",
            "u_base_wy",
            "u_base_wz",
            "u_j1"
        ]
    );
    let (nq, nv) = (m.n_coordinates, m.n_speeds());
    assert_eq!((nq, nv), (11, 10));
    let t = m.tapes().unwrap();
    // no gravity, no damping, no efforts
    let p = [0.0; 5];
    let inp = [0.0; 4];
    let e = [0.9f64, 0.2, -0.3, 0.25];
    let norm = e.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut x0 = vec![0.1, -0.2, 0.3];
    x0.extend(e.iter().map(|x| x / norm));
    x0.extend([0.3, -0.8, 1.2, 0.05]);
    x0.extend([0.2, -0.1, 0.3, 0.5, -1.0, 0.7, 1.0, -0.5, 2.0, 0.3]);
    let energy = |x: &[f64]| output(&m, &t, "energy", x, &p, &inp)[0];
    // linear momentum and angular momentum about the world's origin, in
    // the world: the base's rows of M u are the momentum and the angular
    // momentum about the base's origin, on the base's basis
    let momentum = |x: &[f64]| -> [f64; 6] {
        let (mm, _) = evaluate(&m, &t, x, &p, &inp);
        let u = &x[nq..];
        let b: Vec<f64> = (0..6)
            .map(|r| (0..nv).map(|c| mm[r][c] * u[c]).sum())
            .collect();
        let r = dcm(&x[3..7]);
        let rot =
            |v: &[f64]| -> [f64; 3] { [0, 1, 2].map(|i| (0..3).map(|k| r[i][k] * v[k]).sum()) };
        let l = rot(&b[..3]);
        let h = rot(&b[3..]);
        let pos = &x[..3];
        let pxl = [
            pos[1] * l[2] - pos[2] * l[1],
            pos[2] * l[0] - pos[0] * l[2],
            pos[0] * l[1] - pos[1] * l[0],
        ];
        [
            l[0],
            l[1],
            l[2],
            h[0] + pxl[0],
            h[1] + pxl[1],
            h[2] + pxl[2],
        ]
    };
    let residual = |x: &[f64]| output(&m, &t, "configuration_residual", x, &p, &inp)[0];
    let (e0, m0) = (energy(&x0), momentum(&x0));
    let scale = m0.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let mut x = x0.clone();
    let (mut de, mut dm, mut dq) = (0.0f64, 0.0f64, 0.0f64);
    let h = 1e-3;
    for _ in 0..1000 {
        x = rk4(&t, &x, &p, &inp, h);
        de = de.max((energy(&x) - e0).abs() / e0.abs());
        let mk = momentum(&x);
        dm = dm.max((0..6).map(|i| (mk[i] - m0[i]).abs()).fold(0.0, f64::max) / scale);
        dq = dq.max(residual(&x).abs());
    }
    eprintln!(
        "floating arm, 1 s at h = {h}: energy {de:.1e}, momentum {dm:.1e} (relative), |e|² − 1 {dq:.1e}; E0 {e0}, momentum {m0:?}"
    );
    // the same at a coarse step: RK4's error shows, so the model is not
    // conserving by accident (a wrong model's would not vanish as h⁴)
    let coarse = |h: f64| {
        let mut x = x0.clone();
        let mut de = 0.0f64;
        for _ in 0..(1.0 / h).round() as usize {
            x = rk4(&t, &x, &p, &inp, h);
            de = de.max((energy(&x) - e0).abs() / e0.abs());
        }
        de
    };
    let (c1, c2) = (coarse(2e-2), coarse(4e-2));
    eprintln!("floating arm, 1 s: energy drift {c1:.1e} at h = 2e-2, {c2:.1e} at h = 4e-2");
    assert!(
        c1 > 1e-9 && (8.0..40.0).contains(&(c2 / c1)),
        "{c1:e} {c2:e}"
    );
    // the base moved and turned, the joints too
    assert!(
        (x[0] - x0[0]).abs() > 5e-3 && (x[3] - x0[3]).abs() > 0.05,
        "{x:?}"
    );
    assert!(de < 1e-10 && dm < 1e-10, "energy {de:e}, momentum {dm:e}");
    assert!(dq < 1e-10, "quaternion norm {dq:e}");
}
