//! Model files (Autolev `.al`) wherever a system is named, run as the built
//! binary: `kanegen check`, `xdot` against SymPy's translation of the same
//! file (the reference numbers of `codegen/tests/data/autolev/`), a run
//! from the file's INPUT defaults that conserves energy and balances the
//! motor's work, sweeps, and bad files (exit status 2, line:column, caret).

mod common;

use common::kanegen;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn ok(args: &[&str]) -> String {
    let o = kanegen(args, "");
    assert!(
        o.status.success(),
        "kanegen {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).expect("utf-8")
}

fn model(name: &str) -> String {
    format!("{ROOT}/models/{name}")
}

/// The rows of a CSV (comment lines skipped) as name -> column.
fn columns(text: &str) -> Vec<(String, Vec<f64>)> {
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<String> = lines
        .next()
        .expect("header")
        .split(',')
        .map(str::to_string)
        .collect();
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); header.len()];
    for l in lines {
        for (c, v) in cols.iter_mut().zip(l.split(',')) {
            c.push(v.parse().unwrap_or(f64::NAN));
        }
    }
    header.into_iter().zip(cols).collect()
}

fn col<'a>(cols: &'a [(String, Vec<f64>)], name: &str) -> &'a [f64] {
    &cols
        .iter()
        .find(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("no column {name}"))
        .1
}

#[test]
fn check_reports_what_the_file_declares() {
    let out = ok(&["check", &model("double_pendulum.al"), "--json"]);
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    assert_eq!(v["name"], "double_pendulum");
    assert_eq!(v["state"], serde_json::json!(["q1", "q2", "u1", "u2"]));
    let params: Vec<&str> = v["params"]
        .as_array()
        .unwrap()
        .iter()
        .map(|q| q["name"].as_str().unwrap())
        .collect();
    assert_eq!(params, ["l1", "l2", "m1", "m2", "g"]);
    assert_eq!(v["params"][0]["domain"], "positive", "L1+ is positive");
    assert_eq!(v["inputs"][0]["name"], "t");
    assert_eq!(v["duration"], 10.0);
    assert_eq!(v["output_step"], 0.01);
    assert_eq!(v["rtol"], 1e-10);
    let q1 = v["initial_state"][0].as_f64().unwrap();
    assert!((q1 - 30f64.to_radians()).abs() < 1e-15, "30 DEG: {q1}");
    assert!(v["xdot_ops"].as_u64().unwrap() > 10);
    // emit prints the same module build.rs compiles from the file
    let module = ok(&["emit", "--system", &model("double_pendulum.al")]);
    assert!(module.contains("// model: double_pendulum\n"), "{module}");
    assert!(module.contains("pub struct DoublePendulum;"));
    // the text form says the same
    let text = ok(&["check", &model("double_pendulum.al")]);
    assert!(
        text.contains("states: q1 q2 u1 u2 (2 coordinates)"),
        "{text}"
    );
    assert!(
        text.contains("run defaults: duration 10, output step 0.01, rtol 1e-10, atol 1e-10"),
        "{text}"
    );
}

/// `kanegen xdot --system FILE.al` with the parameters of each reference
/// case equals SymPy's translation of the same file executed
/// (`codegen/tests/data/autolev/reference.json`).
#[test]
fn xdot_of_the_pydy_files_is_sympys() {
    let data = format!("{ROOT}/codegen/tests/data/autolev");
    let reference: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(format!("{data}/reference.json")).unwrap())
            .unwrap();
    let mut worst = 0.0f64;
    for name in ["chaos_pendulum", "double_pendulum", "mass_spring_damper"] {
        let r = &reference[name];
        let file = format!("{data}/{name}.al");
        let info: serde_json::Value =
            serde_json::from_str(&ok(&["check", &file, "--json"])).unwrap();
        let state: Vec<String> = info["state"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s.as_str().unwrap().to_string())
            .collect();
        for case in r["cases"].as_array().unwrap() {
            let mut args = vec!["xdot".to_string(), "--system".into(), file.clone()];
            for group in ["p", "inp"] {
                for (k, v) in case[group].as_object().unwrap() {
                    args.push("--param".into());
                    args.push(format!("{k}={}", v.as_f64().unwrap()));
                }
            }
            let x: Vec<String> = state
                .iter()
                .map(|s| case["x"][s].as_f64().unwrap().to_string())
                .collect();
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            let o = kanegen(&args, &(x.join(" ") + "\n"));
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            let got: Vec<f64> = String::from_utf8(o.stdout)
                .unwrap()
                .split_whitespace()
                .map(|v| v.parse().unwrap())
                .collect();
            for (s, g) in state.iter().zip(&got) {
                let want = case["xdot"][s].as_f64().unwrap();
                worst = worst.max((g - want).abs() / want.abs().max(1e-3));
            }
        }
    }
    eprintln!("largest relative difference from SymPy: {worst:e}");
    assert!(worst < 1e-12, "{worst}");
}

#[test]
fn a_run_takes_the_files_input_and_conserves_energy() {
    let dir = std::env::temp_dir().join(format!("kanegen-model-files-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let free = dir.join("free.csv");
    ok(&[
        "simulate",
        "--system",
        &model("double_pendulum.al"),
        "--out",
        free.to_str().unwrap(),
    ]);
    let cols = columns(&std::fs::read_to_string(&free).unwrap());
    let t = col(&cols, "t");
    // TFINAL = 10 and INTEGSTP = 0.01: 1,001 rows from 0 to 10
    assert_eq!(t.len(), 1001);
    assert_eq!(*t.last().unwrap(), 10.0);
    assert!((col(&cols, "q1")[0] - 30f64.to_radians()).abs() < 1e-15);
    let e = col(&cols, "energy");
    let drift = e.iter().map(|v| (v - e[0]).abs()).fold(0.0, f64::max);
    assert!(drift < 1e-8 * e[0].abs(), "energy drift {drift}");
    // with the motor's constant torque T the energy grows by its work,
    // T (q1 - q1(0))
    let driven = dir.join("driven.csv");
    ok(&[
        "simulate",
        "--system",
        &model("double_pendulum.al"),
        "--param",
        "T=0.5",
        "--out",
        driven.to_str().unwrap(),
    ]);
    let cols = columns(&std::fs::read_to_string(&driven).unwrap());
    let (q1, e) = (col(&cols, "q1"), col(&cols, "energy"));
    let worst = q1
        .iter()
        .zip(e)
        .map(|(q, v)| (v - e[0] - 0.5 * (q - q1[0])).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-8, "work-energy balance off by {worst}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_sweep_starts_from_the_files_initial_state() {
    let out = ok(&[
        "sweep",
        "--system",
        &model("double_pendulum.al"),
        "--param",
        "T=0:1:3",
        "--duration",
        "1",
        "--quiet",
    ]);
    let cols = columns(&out);
    // the axis under the model's own name (Autolev's T is t)
    assert_eq!(col(&cols, "t"), [0.0, 0.5, 1.0]);
    // from q1 = 30 degrees at rest, not from zeros
    assert!(col(&cols, "end_q1").iter().all(|q| q.abs() > 1e-3));
}

#[test]
fn bad_files_name_the_line_and_column() {
    let dir = std::env::temp_dir().join(format!("kanegen-bad-al-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.al");
    std::fs::write(&bad, "NEWTONIAN N\nFRAMES A\nSIMPROT(N, B, 3, Q)\n").unwrap();
    let path = bad.to_str().unwrap();
    for args in [
        vec!["check", path],
        vec!["simulate", "--system", path, "--duration", "1"],
        vec!["xdot", "--system", path],
    ] {
        let o = kanegen(&args, "");
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8(o.stderr).unwrap();
        assert!(
            err.starts_with(&format!("kanegen: error: {path}:3:")),
            "{err}"
        );
        // the line itself and a caret under the place
        assert!(err.contains("SIMPROT(N, B, 3, Q)\n"), "{err}");
        assert!(err.lines().any(|l| l.trim() == "^"), "{err}");
    }
    let o = kanegen(&["simulate", "--system", "no/such/file.al"], "");
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(err.contains("cannot read `no/such/file.al`"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

/// `models/double_pendulum.al` compiled by `build.rs`
/// (`Config::compile_file`) and the same file on the tape give the same
/// xdot to 1e-13 at random states, inputs and parameters.
#[test]
fn the_compiled_model_file_is_the_tape() {
    use kanegen_runtime::System;
    let compiled = kanegen_systems::generated::double_pendulum::DoublePendulum;
    let text = std::fs::read_to_string(model("double_pendulum.al")).unwrap();
    let m = kanegen_codegen::autolev::read_named("double_pendulum", &text).unwrap();
    let tape = kanegen_runtime::TapeSystem::<4>::new(&m.model).unwrap();
    assert_eq!(compiled.info(), tape.info());
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut r = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut worst = 0.0f64;
    for _ in 0..200 {
        let x = [3.0 * r(), 3.0 * r(), 5.0 * r(), 5.0 * r()];
        let p = [1.5 + r(), 1.5 + r(), 1.5 + r(), 1.5 + r(), 9.81 * r()];
        let inp = [2.0 * r()];
        let (a, b) = (compiled.xdot(&x, &p, &inp), tape.xdot(&x, &p, &inp));
        for (u, v) in a.iter().zip(&b) {
            worst = worst.max((u - v).abs() / v.abs().max(1.0));
        }
    }
    assert!(worst < 1e-13, "compiled and tape differ by {worst}");
}

/// `models/bicycle.al`: `kanegen check` names the built-in's state, the
/// signs of its CONSTANTS are domains the command line checks (`ZB-`: the
/// rear frame's mass centre above the ground), and a run from its INPUT
/// (5 m/s, a small lean: self-stable) keeps the front wheel on the ground
/// and the lean small.
#[test]
fn the_bicycle_file_checks_runs_and_keeps_its_signs() {
    let out = ok(&["check", &model("bicycle.al"), "--json"]);
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    assert_eq!(
        v["state"],
        serde_json::json!([
            "x",
            "y",
            "yaw",
            "lean",
            "pitch",
            "steer",
            "rear_spin",
            "front_spin",
            "lean_rate",
            "steer_rate",
            "v"
        ])
    );
    let domain = |name: &str| {
        v["params"]
            .as_array()
            .unwrap()
            .iter()
            .find(|q| q["name"] == name)
            .unwrap_or_else(|| panic!("no parameter {name}"))["domain"]
            .clone()
    };
    assert_eq!(domain("zb"), "negative");
    assert_eq!(domain("mb"), "positive");
    assert_eq!(domain("c"), "any finite number");
    let o = kanegen(
        &[
            "simulate",
            "--system",
            &model("bicycle.al"),
            "--param",
            "zb=0.9",
            "--duration",
            "1",
        ],
        "",
    );
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(
        err.contains("zb = 0.9 is outside its domain (negative)"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
    let out = ok(&[
        "simulate",
        "--system",
        &model("bicycle.al"),
        "--duration",
        "3",
    ]);
    let cols = columns(&out);
    let lean = col(&cols, "lean");
    assert_eq!(lean[0], 0.01);
    assert!(lean.iter().all(|l| l.abs() < 0.02), "lean {lean:?}");
    assert!(
        lean.last().unwrap().abs() < 0.01,
        "the weave decays at 5 m/s"
    );
    let h = col(&cols, "configuration_residual");
    assert!(
        h.iter().all(|h| h.abs() < 1e-8),
        "front contact height {h:?}"
    );
}
