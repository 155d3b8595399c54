//! kanegen's URDF models against Pinocchio: at random states and efforts,
//! the accelerations against `pin.aba`, the mass matrix against
//! `pin.crba` and the `bias` output against `pin.rnea(q, v, 0)`, to 1e-10
//! relative, inverse dynamics (`ModelTapes::inverse_dynamics`, M a + h)
//! against `pin.rnea(q, v, a)` to 1e-10 relative, and each leaf link's
//! `<leaf>_position` and `<leaf>_rotation` against Pinocchio's `oMf` to
//! 1e-12 absolute, on the Franka Panda (fingers fixed, 7 DoF; and with its two
//! finger joints, 9 DoF, a branching tree), the UR5 and a generated
//! spatial 10-link chain with full inertias.
//!
//! Pinocchio's numbers come from `python3 python/tests/pinocchio_urdf.py`
//! (the interpreter named by `KANEGEN_PYTHON` if set: CI points it at the
//! virtual environment where it installed `pin`)
//! (pip `pin` and `example-robot-data`, python/requirements-test.txt).
//! Without them the test says so and passes, unless
//! `KANEGEN_PINOCCHIO_TEST=1` is set: then it fails.
//!
//! `cargo test -p kanegen-codegen --test urdf_pinocchio -- --nocapture`
//! prints the largest relative differences.

use std::io::Write;
use std::process::{Command, Stdio};

use kanegen_codegen::urdf::{self, dynamics::identifier};
use serde_json::{Value, json};

/// The Python interpreter: `KANEGEN_PYTHON`, or `python3` on the PATH.
fn python() -> String {
    std::env::var("KANEGEN_PYTHON").unwrap_or_else(|_| "python3".into())
}

fn script() -> String {
    format!(
        "{}/../python/tests/pinocchio_urdf.py",
        env!("CARGO_MANIFEST_DIR")
    )
}

/// Whether Pinocchio and example-robot-data are there (else the reason).
fn available() -> Result<(), String> {
    let out = Command::new(python())
        .args([
            "-c",
            "import pinocchio, importlib.metadata as m; m.distribution('example-robot-data')",
        ])
        .output()
        .map_err(|e| format!("cannot run python3: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(String::from_utf8_lossy(&out.stderr).trim().to_string())
    }
}

fn skip() -> bool {
    match available() {
        Ok(()) => false,
        Err(why) => {
            assert!(
                std::env::var("KANEGEN_PINOCCHIO_TEST").as_deref() != Ok("1"),
                "KANEGEN_PINOCCHIO_TEST=1 but Pinocchio is not usable: {why}"
            );
            eprintln!(
                "skipped: the Pinocchio comparison needs python3 with pip `pin` and `example-robot-data` ({why})"
            );
            true
        }
    }
}

fn run(args: &[&str], stdin: &str) -> String {
    let mut child = Command::new(python())
        .arg(script())
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python3");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(stdin.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// `max |a − b| / max |b|`.
fn relative(a: &[f64], b: &[f64]) -> f64 {
    let d = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    let s = b.iter().map(|y| y.abs()).fold(0.0, f64::max);
    d / s.max(f64::MIN_POSITIVE)
}

/// Accelerations (in Pinocchio's order), the mass matrix (`upper`: its
/// upper triangle row by row, in ours) and the bias (`h`, ours) at state
/// `k` against Pinocchio's `aba`, `crba` and `rnea(q, v, 0)`, relative,
/// asserted below 1e-10; `perm[i]` is our index of Pinocchio's speed i.
fn dynamics_errors(
    acc: &[f64],
    upper: &[f64],
    h: &[f64],
    perm: &[usize],
    reply: &Value,
    k: usize,
    label: &str,
) -> (f64, f64, f64) {
    let n = perm.len();
    let mut mm = vec![vec![0.0; n]; n];
    let cells = (0..n).flat_map(|r| (r..n).map(move |c| (r, c)));
    for ((r, c), &v) in cells.zip(upper) {
        mm[r][c] = v;
        mm[c][r] = v;
    }
    let mass: Vec<f64> = perm
        .iter()
        .flat_map(|&i| perm.iter().map(|&j| mm[i][j]).collect::<Vec<_>>())
        .collect();
    let crba: Vec<f64> = reply["crba"][k]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(floats)
        .collect();
    let bias: Vec<f64> = perm.iter().map(|&i| h[i]).collect();
    let (ea, em, eh) = (
        relative(acc, &floats(&reply["aba"][k])),
        relative(&mass, &crba),
        relative(&bias, &floats(&reply["rnea"][k])),
    );
    assert!(
        ea < 1e-10 && em < 1e-10 && eh < 1e-10,
        "{label}, state {k}: aba {ea:e}, crba {em:e}, rnea {eh:e}"
    );
    (ea, em, eh)
}

/// The robot's leaf links and, for each, the indices of its position and
/// rotation outputs in `model`.
fn leaf_outputs(
    text: &str,
    model: &kanegen_codegen::model::Model,
) -> (Vec<String>, Vec<(usize, usize)>) {
    let leaves: Vec<String> = urdf::read_tree(text)
        .unwrap()
        .leaves
        .iter()
        .map(|l| l.link.clone())
        .collect();
    let output_at = |name: String| model.outputs.iter().position(|o| o.name == name).unwrap();
    let poses = leaves
        .iter()
        .map(|l| {
            let id = identifier(l);
            (
                output_at(format!("{id}_position")),
                output_at(format!("{id}_rotation")),
            )
        })
        .collect();
    (leaves, poses)
}

/// Each leaf's placement at state `k` against Pinocchio's `oMf`
/// (absolute, in metres and in entries of the rotation matrix), asserted
/// below 1e-12: the largest position and rotation differences.
fn leaf_errors(
    tapes: &kanegen_codegen::model::ModelTapes,
    packed: &[f64],
    (leaves, poses): (&[String], &[(usize, usize)]),
    reply: &Value,
    k: usize,
    label: &str,
) -> (f64, f64) {
    let abs = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    let (mut worst_p, mut worst_r) = (0.0f64, 0.0f64);
    for (f, &(pos, rot)) in poses.iter().enumerate() {
        let ep = abs(
            &tapes.outputs[pos].eval(packed),
            &floats(&reply["positions"][k][f]),
        );
        let er = abs(
            &tapes.outputs[rot].eval(packed),
            &floats(&reply["rotations"][k][f]),
        );
        assert!(
            ep < 1e-12 && er < 1e-12,
            "{label} state {k} leaf `{}`: position {ep:e} m, rotation {er:e}",
            leaves[f]
        );
        (worst_p, worst_r) = (worst_p.max(ep), worst_r.max(er));
    }
    (worst_p, worst_r)
}

fn compare(robot: &str, states: usize) {
    let text = run(&["urdf", robot], "");
    let model = urdf::read_named(robot, &text).unwrap();
    let tapes = model.tapes().unwrap();
    let n = model.n_speeds();
    // Pinocchio has no joint damping in aba/rnea: zero ours
    let p: Vec<f64> = model
        .params
        .iter()
        .map(|q| {
            if q.name.starts_with("damping_") {
                0.0
            } else {
                q.default
            }
        })
        .collect();
    // Pinocchio's joint order, mapped onto ours by name
    let names = run(
        &["reference"],
        &json!({"urdf": text, "states": []}).to_string(),
    );
    let names: Value = serde_json::from_str(&names).unwrap();
    let ours: Vec<String> = model.state_names()[..n]
        .iter()
        .map(|s| s.strip_prefix("q_").unwrap().to_string())
        .collect();
    let perm: Vec<usize> = names["names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            let id = identifier(s.as_str().unwrap());
            ours.iter().position(|o| *o == id).expect("same joints")
        })
        .collect();
    assert_eq!(
        perm.len(),
        n,
        "{robot}: Pinocchio has {} joints",
        perm.len()
    );
    let mut rng = kanegen_codegen::sample::Rng(0x5eed ^ n as u64);
    let mut xs = Vec::new();
    let mut request = Vec::new();
    for _ in 0..states {
        let q: Vec<f64> = (0..n).map(|_| rng.uniform(-3.1, 3.1)).collect();
        let v: Vec<f64> = (0..n).map(|_| rng.uniform(-2.0, 2.0)).collect();
        let tau: Vec<f64> = (0..n).map(|_| rng.uniform(-10.0, 10.0)).collect();
        let a: Vec<f64> = (0..n).map(|_| rng.uniform(-5.0, 5.0)).collect();
        let pin = |x: &[f64]| -> Vec<f64> { perm.iter().map(|&i| x[i]).collect() };
        request.push(json!({"q": pin(&q), "v": pin(&v), "tau": pin(&tau), "a": pin(&a)}));
        xs.push((q, v, tau, a));
    }
    let (leaves, poses) = leaf_outputs(&text, &model);
    let reply = run(
        &["reference"],
        &json!({"urdf": text, "states": request, "frames": leaves}).to_string(),
    );
    let reply: Value = serde_json::from_str(&reply).unwrap();
    let bias_at = model.outputs.iter().position(|o| o.name == "bias").unwrap();
    let zero_tau = vec![0.0; n];
    let (mut worst_a, mut worst_m, mut worst_h) = (0.0f64, 0.0f64, 0.0f64);
    let (mut worst_id, mut worst_p, mut worst_r) = (0.0f64, 0.0f64, 0.0f64);
    for (k, (q, v, tau, a)) in xs.iter().enumerate() {
        let x: Vec<f64> = q.iter().chain(v).copied().collect();
        let xd = tapes.xdot(&x, &p, tau).unwrap();
        let d = tapes.dynamics.eval(&tapes.pack(&x, &p, tau).unwrap());
        let h = tapes.outputs[bias_at].eval(&tapes.pack(&x, &p, tau).unwrap());
        // ours in Pinocchio's order
        let acc: Vec<f64> = perm.iter().map(|&i| xd[n + i]).collect();
        let (ea, em, eh) = dynamics_errors(&acc, &d[n..], &h, &perm, &reply, k, robot);
        (worst_a, worst_m, worst_h) = (worst_a.max(ea), worst_m.max(em), worst_h.max(eh));
        // inverse dynamics: tau = M a + h against rnea(q, v, a)
        let tau_id = tapes.inverse_dynamics(&x, &p, &zero_tau, a).unwrap();
        let tau_id: Vec<f64> = perm.iter().map(|&i| tau_id[i]).collect();
        let eid = relative(&tau_id, &floats(&reply["rnea_a"][k]));
        assert!(eid < 1e-10, "{robot} state {k}: rnea(q, v, a) {eid:e}");
        worst_id = worst_id.max(eid);
        // each leaf's placement against oMf: absolute, in metres and in
        // entries of the rotation matrix
        let packed = tapes.pack(&x, &p, tau).unwrap();
        let (ep, er) = leaf_errors(&tapes, &packed, (&leaves, &poses), &reply, k, robot);
        (worst_p, worst_r) = (worst_p.max(ep), worst_r.max(er));
    }
    eprintln!(
        "{robot} ({n} DoF, {states} states): largest relative difference aba {worst_a:.1e}, crba {worst_m:.1e}, rnea {worst_h:.1e}, rnea(q, v, a) {worst_id:.1e}; leaves {leaves:?}: largest absolute difference position {worst_p:.1e} m, rotation {worst_r:.1e}"
    );
}

#[test]
fn panda_against_pinocchio() {
    if !skip() {
        compare("panda", 50);
    }
}

#[test]
fn panda_with_fingers_against_pinocchio() {
    if !skip() {
        compare("panda9", 50);
    }
}

#[test]
fn ur5_against_pinocchio() {
    if !skip() {
        compare("ur5", 50);
    }
}

#[test]
fn spatial_ten_link_chain_against_pinocchio() {
    if !skip() {
        compare("chain10", 50);
    }
}

/// A Pinocchio free-flyer configuration (x, y, z, quaternion x, y, z, w,
/// joints) from ours (x, y, z, e0, e1, e2, e3, joints).
fn pin_q(q: &[f64]) -> Vec<f64> {
    let mut out = q[..3].to_vec();
    out.extend([q[4], q[5], q[6], q[3]]);
    out.extend(&q[7..]);
    out
}

/// `robot` on a floating base (`<joint type="floating">` from a world
/// link to its root link) against Pinocchio's
/// `buildModel(urdf, JointModelFreeFlyer())` of the plain file, at
/// `states` random states: aba, crba, rnea(q, v, 0), rnea(q, v, a) to
/// 1e-10 relative, the leaves' poses in the world to 1e-12 absolute.
fn compare_floating(robot: &str, states: usize) {
    let plain = run(&["urdf", robot], "");
    let text = run(&["urdf", robot, "floating"], "");
    let model = urdf::read_named(robot, &text).unwrap();
    let tapes = model.tapes().unwrap();
    let nv = model.n_speeds();
    let nq = model.n_state() - nv;
    let n = nv - 6;
    assert_eq!(nq, n + 7);
    let p: Vec<f64> = model
        .params
        .iter()
        .map(|q| {
            if q.name.starts_with("damping_") {
                0.0
            } else {
                q.default
            }
        })
        .collect();
    let names = run(
        &["reference"],
        &json!({"urdf": plain, "states": [], "floating": true}).to_string(),
    );
    let names: Value = serde_json::from_str(&names).unwrap();
    let names = names["names"].as_array().unwrap();
    assert_eq!(names[0].as_str(), Some("root_joint"));
    // our joints after the base's 7 coordinates
    let ours: Vec<String> = model.state_names()[7..nq]
        .iter()
        .map(|s| s.strip_prefix("q_").unwrap().to_string())
        .collect();
    let perm: Vec<usize> = names[1..]
        .iter()
        .map(|s| {
            let id = identifier(s.as_str().unwrap());
            ours.iter().position(|o| *o == id).expect("same joints")
        })
        .collect();
    assert_eq!(
        perm.len(),
        n,
        "{robot}: Pinocchio has {} joints",
        perm.len()
    );
    // speeds (and accelerations, forces) in Pinocchio's order: the base's 6
    // then the joints
    let vperm: Vec<usize> = (0..6).chain(perm.iter().map(|&i| 6 + i)).collect();
    let mut rng = kanegen_codegen::sample::Rng(0xf1ee ^ n as u64);
    let mut xs = Vec::new();
    let mut request = Vec::new();
    for _ in 0..states {
        let mut q: Vec<f64> = (0..3).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let e: Vec<f64> = (0..4).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let norm = e.iter().map(|x| x * x).sum::<f64>().sqrt();
        q.extend(e.iter().map(|x| x / norm));
        q.extend((0..n).map(|_| rng.uniform(-3.1, 3.1)));
        let v: Vec<f64> = (0..nv).map(|_| rng.uniform(-2.0, 2.0)).collect();
        let tau: Vec<f64> = (0..n).map(|_| rng.uniform(-10.0, 10.0)).collect();
        let a: Vec<f64> = (0..nv).map(|_| rng.uniform(-5.0, 5.0)).collect();
        let pq = pin_q(&q);
        let pq: Vec<f64> = pq[..7]
            .iter()
            .copied()
            .chain(perm.iter().map(|&i| pq[7 + i]))
            .collect();
        let pv: Vec<f64> = vperm.iter().map(|&i| v[i]).collect();
        let ptau: Vec<f64> = [0.0; 6]
            .into_iter()
            .chain(perm.iter().map(|&i| tau[i]))
            .collect();
        let pa: Vec<f64> = vperm.iter().map(|&i| a[i]).collect();
        request.push(json!({"q": pq, "v": pv, "tau": ptau, "a": pa}));
        xs.push((q, v, tau, a));
    }
    let (leaves, poses) = leaf_outputs(&text, &model);
    let reply = run(
        &["reference"],
        &json!({"urdf": plain, "states": request, "frames": leaves, "floating": true}).to_string(),
    );
    let reply: Value = serde_json::from_str(&reply).unwrap();
    let bias_at = model.outputs.iter().position(|o| o.name == "bias").unwrap();
    let zero_tau = vec![0.0; n];
    let (mut worst_a, mut worst_m, mut worst_h) = (0.0f64, 0.0f64, 0.0f64);
    let (mut worst_id, mut worst_p, mut worst_r) = (0.0f64, 0.0f64, 0.0f64);
    for (k, (q, v, tau, a)) in xs.iter().enumerate() {
        let x: Vec<f64> = q.iter().chain(v).copied().collect();
        let packed = tapes.pack(&x, &p, tau).unwrap();
        let xd = tapes.xdot(&x, &p, tau).unwrap();
        let d = tapes.dynamics.eval(&packed);
        let h = tapes.outputs[bias_at].eval(&packed);
        let acc: Vec<f64> = vperm.iter().map(|&i| xd[nq + i]).collect();
        let label = format!("{robot} floating");
        let (ea, em, eh) = dynamics_errors(&acc, &d[nq..], &h, &vperm, &reply, k, &label);
        (worst_a, worst_m, worst_h) = (worst_a.max(ea), worst_m.max(em), worst_h.max(eh));
        let tau_id = tapes.inverse_dynamics(&x, &p, &zero_tau, a).unwrap();
        let tau_id: Vec<f64> = vperm.iter().map(|&i| tau_id[i]).collect();
        let eid = relative(&tau_id, &floats(&reply["rnea_a"][k]));
        assert!(
            eid < 1e-10,
            "{robot} floating, state {k}: rnea(q, v, a) {eid:e}"
        );
        worst_id = worst_id.max(eid);
        let (ep, er) = leaf_errors(&tapes, &packed, (&leaves, &poses), &reply, k, &label);
        (worst_p, worst_r) = (worst_p.max(ep), worst_r.max(er));
    }
    eprintln!(
        "{robot} on a floating base ({nv} DoF, {states} states): largest relative difference aba {worst_a:.1e}, crba {worst_m:.1e}, rnea {worst_h:.1e}, rnea(q, v, a) {worst_id:.1e}; leaves {leaves:?}: largest absolute difference position {worst_p:.1e} m, rotation {worst_r:.1e}"
    );
}

#[test]
fn floating_panda_against_pinocchio() {
    if !skip() {
        compare_floating("panda", 50);
    }
}

#[test]
fn floating_ur5_against_pinocchio() {
    if !skip() {
        compare_floating("ur5", 50);
    }
}
