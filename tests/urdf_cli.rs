//! Robots from URDF wherever a system is named, run as the built binary:
//! `kanegen check`, `xdot` of the planar double pendulum
//! (tests/data/two_link.urdf) against the hand formulas, a free run of the
//! spatial arm (tests/data/arm.urdf) that conserves energy, `eig`, and bad
//! files (exit status 2, one line naming the file's line).

mod common;

use common::kanegen;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn ok(args: &[&str], stdin: &str) -> String {
    let o = kanegen(args, stdin);
    assert!(
        o.status.success(),
        "kanegen {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).expect("utf-8")
}

fn data(name: &str) -> String {
    format!("{ROOT}/tests/data/{name}")
}

#[test]
fn check_lists_the_state_and_what_is_ignored() {
    let info: serde_json::Value =
        serde_json::from_str(&ok(&["check", &data("two_link.urdf"), "--json"], "")).unwrap();
    assert_eq!(
        info["state"],
        serde_json::json!(["q_shoulder", "q_elbow", "u_shoulder", "u_elbow"])
    );
    assert_eq!(info["name"], "two_link");
    let ignored = info["ignored"].as_array().unwrap();
    assert_eq!(ignored.len(), 1, "{ignored:?}");
    assert_eq!(ignored[0]["line"], 27);
    assert!(ignored[0]["statement"].as_str().unwrap().contains("elbow"));
}

#[test]
fn xdot_of_the_double_pendulum_is_the_hand_formula() {
    let (m1, m2, l1, l2, g) = (2.0f64, 1.5f64, 0.7f64, 0.5f64, 9.81f64);
    let (tau1, tau2) = (0.7, -1.3);
    let states: [[f64; 4]; 2] = [[0.3, -0.4, 1.1, 0.2], [2.0, 1.0, -0.5, 3.0]];
    let stdin: String = states
        .iter()
        .map(|s| format!("{} {} {} {}\n", s[0], s[1], s[2], s[3]))
        .collect();
    let out = ok(
        &[
            "xdot",
            "--system",
            &data("two_link.urdf"),
            "--param",
            "tau_shoulder=0.7",
            "--param",
            "tau_elbow=-1.3",
        ],
        &stdin,
    );
    for (s, line) in states.iter().zip(out.lines()) {
        let got: Vec<f64> = line
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect();
        let (t1, t2, u1, u2) = (s[0], s[1], s[2], s[3]);
        let m11 = m1 * l1 * l1 + m2 * (l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * t2.cos());
        let m12 = m2 * (l2 * l2 + l1 * l2 * t2.cos());
        let m22 = m2 * l2 * l2;
        let h1 = -m2 * l1 * l2 * t2.sin() * (2.0 * u1 * u2 + u2 * u2)
            + m1 * g * l1 * t1.sin()
            + m2 * g * (l1 * t1.sin() + l2 * (t1 + t2).sin());
        let h2 = m2 * l1 * l2 * t2.sin() * u1 * u1 + m2 * g * l2 * (t1 + t2).sin();
        let (f1, f2) = (tau1 - h1, tau2 - h2);
        let det = m11 * m22 - m12 * m12;
        let a1 = (m22 * f1 - m12 * f2) / det;
        let a2 = (m11 * f2 - m12 * f1) / det;
        let want = [u1, u2, a1, a2];
        for k in 0..4 {
            assert!(
                (got[k] - want[k]).abs() < 1e-12 * (1.0 + want[k].abs()),
                "{got:?} {want:?}"
            );
        }
    }
}

#[test]
fn a_free_arm_conserves_energy_and_eig_runs() {
    let dir = std::env::temp_dir().join(format!("kanegen-urdf-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("arm.csv");
    ok(
        &[
            "simulate",
            "--system",
            &data("arm.urdf"),
            "--param",
            "damping_j1=0",
            "--x0",
            "0.3,-0.8,1.2,0.05,1,-0.5,2,0.3",
            "--duration",
            "2",
            "--out",
            out.to_str().unwrap(),
        ],
        "",
    );
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let e = header.iter().position(|h| *h == "energy").expect("energy");
    let energy: Vec<f64> = lines
        .map(|l| l.split(',').nth(e).unwrap().parse().unwrap())
        .collect();
    assert!(energy.len() > 10);
    let drift = energy
        .iter()
        .map(|v| (v - energy[0]).abs())
        .fold(0.0, f64::max);
    assert!(drift < 1e-6 * energy[0].abs(), "energy drift {drift}");
    // the hanging double pendulum: eigenvalues ±iω with ω² those of
    // M⁻¹K, M and K its mass and stiffness matrices at rest
    let o = ok(
        &[
            "eig",
            "--system",
            &data("two_link.urdf"),
            "--speed-state",
            "u_shoulder",
            "--speeds",
            "0",
            "--json",
        ],
        "",
    );
    let v: serde_json::Value = serde_json::from_str(&o).unwrap();
    let mut omega: Vec<f64> = v["eigenvalues"][0]
        .as_array()
        .unwrap()
        .iter()
        .map(|z| {
            assert!(z[0].as_f64().unwrap().abs() < 1e-12, "{z}");
            z[1].as_f64().unwrap().abs()
        })
        .collect();
    omega.sort_by(f64::total_cmp);
    let (m1, m2, l1, l2, g) = (2.0f64, 1.5f64, 0.7f64, 0.5f64, 9.81f64);
    let (a, b, d) = (
        m1 * l1 * l1 + m2 * (l1 + l2) * (l1 + l2),
        m2 * (l2 * l2 + l1 * l2),
        m2 * l2 * l2,
    );
    let (k11, k12, k22) = ((m1 + m2) * g * l1 + m2 * g * l2, m2 * g * l2, m2 * g * l2);
    // det(K − ω² M) = 0: (ad − b²) w² − (a k22 + d k11 − 2 b k12) w + (k11 k22 − k12²) = 0
    let (qa, qb, qc) = (
        a * d - b * b,
        -(a * k22 + d * k11 - 2.0 * b * k12),
        k11 * k22 - k12 * k12,
    );
    let r = (qb * qb - 4.0 * qa * qc).sqrt();
    let w = [(-qb - r) / (2.0 * qa), (-qb + r) / (2.0 * qa)].map(f64::sqrt);
    for (k, want) in [w[0], w[0], w[1], w[1]].iter().enumerate() {
        assert!((omega[k] - want).abs() < 1e-10 * want, "{omega:?} {w:?}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_urdf_files_exit_2_with_one_line_naming_the_line() {
    let dir = std::env::temp_dir().join(format!("kanegen-bad-urdf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.urdf");
    let text = std::fs::read_to_string(data("two_link.urdf"))
        .unwrap()
        .replace("<child link=\"lower\"/>", "<child link=\"lowr\"/>");
    std::fs::write(&bad, text).unwrap();
    let path = bad.to_str().unwrap();
    for args in [
        vec!["check", path],
        vec!["simulate", "--system", path, "--duration", "1"],
        vec!["xdot", "--system", path],
    ] {
        let o = kanegen(&args, "");
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8(o.stderr).unwrap();
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.starts_with(&format!(
                "kanegen: error: {path}: line 27: joint `elbow` names child link `lowr`"
            )),
            "{err}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The spatial arm on a floating base (a `world` link joined to `base` by
/// a floating joint), written to `dir`.
fn floating_arm(dir: &std::path::Path) -> String {
    let text = std::fs::read_to_string(data("arm.urdf")).unwrap().replace(
        "</robot>",
        "  <link name=\"world\"/>\n  <joint name=\"float\" type=\"floating\">\n    <parent link=\"world\"/>\n    <child link=\"base\"/>\n  </joint>\n</robot>",
    );
    let path = dir.join("floating_arm.urdf");
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn a_floating_arm_falls_freely_and_a_misplaced_floating_joint_exits_2() {
    let dir = std::env::temp_dir().join(format!("kanegen-floating-urdf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = floating_arm(&dir);
    // at rest from the default state (e0 = 1): the whole robot falls, its
    // joints unmoved: z = −g t²/2
    let out = dir.join("fall.csv");
    ok(
        &[
            "simulate",
            "--system",
            &path,
            "--param",
            "damping_j1=0",
            "--duration",
            "0.5",
            "--out",
            out.to_str().unwrap(),
        ],
        "",
    );
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        header[1..8],
        [
            "q_float_x",
            "q_float_y",
            "q_float_z",
            "q_float_e0",
            "q_float_e1",
            "q_float_e2",
            "q_float_e3"
        ]
    );
    let last: Vec<f64> = lines
        .next_back()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert!((last[0] - 0.5).abs() < 1e-12);
    assert!((last[3] + 9.81 * 0.125).abs() < 1e-9, "z {}", last[3]);
    assert!((last[4] - 1.0).abs() < 1e-12 && last[8].abs() < 1e-12);
    // a floating joint below the root: exit 2, one line with its line
    let bad = dir.join("bad.urdf");
    let text = std::fs::read_to_string(data("two_link.urdf"))
        .unwrap()
        .replace("type=\"revolute\"", "type=\"floating\"");
    std::fs::write(&bad, text).unwrap();
    let bad = bad.to_str().unwrap();
    let o = kanegen(&["check", bad], "");
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8(o.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with(&format!(
            "kanegen: error: {bad}: line 27: joint `elbow`: a floating joint must join the root link"
        )),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
