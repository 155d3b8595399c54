//! `kanegen eig`, run as the built binary: the bicycle's JSON against the
//! benchmark's Table 2 and critical speeds (Meijaard et al. 2007; the
//! digits and where they come from are in runtime/tests/bicycle.rs), the
//! speed list forms, the plot, and bad input (exit status 2, one line).

use std::process::{Command, Output};

fn kanegen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kanegen"))
        .args(args)
        .output()
        .expect("run kanegen")
}

fn stdout_ok(args: &[&str]) -> String {
    let o = kanegen(args);
    assert!(
        o.status.success(),
        "kanegen {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).expect("utf-8 output")
}

/// Table 2 at v = 5 m/s, sorted by real part then imaginary part.
const AT_5: [(f64, f64); 4] = [
    (-14.07838969279822, 0.0),
    (-0.77534188219585, -4.46486771378823),
    (-0.77534188219585, 4.46486771378823),
    (-0.32286642900409, 0.0),
];

#[test]
fn bicycle_json_is_the_benchmark() {
    benchmark_json("bicycle");
}

/// The bicycle written as a model file (`models/bicycle.al`, its INPUT the
/// Table 1 parameters) gives the same Table 2 and critical speeds as the
/// built-in, to the same tolerances.
#[test]
fn bicycle_model_file_json_is_the_benchmark() {
    benchmark_json(concat!(env!("CARGO_MANIFEST_DIR"), "/models/bicycle.al"));
}

/// `kanegen eig --system SYSTEM --speeds 0:10:201 --json` against Table 2
/// at 5 m/s and the weave and capsize speeds.
fn benchmark_json(system: &str) {
    let out = stdout_ok(&["eig", "--system", system, "--speeds", "0:10:201", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&out).expect("one JSON object");
    let obj = v.as_object().unwrap();
    let mut keys: Vec<&str> = obj.keys().map(|k| k.as_str()).collect();
    keys.sort();
    assert_eq!(
        keys,
        [
            "capsize_speed",
            "eigenvalues",
            "speeds",
            "stable_intervals",
            "weave_speed"
        ]
    );
    let speeds = v["speeds"].as_array().unwrap();
    assert_eq!(speeds.len(), 201);
    assert_eq!(speeds[100].as_f64(), Some(5.0));
    let ev = v["eigenvalues"].as_array().unwrap();
    assert_eq!(ev.len(), 201);
    let at5 = ev[100].as_array().unwrap();
    assert_eq!(at5.len(), 4);
    for (z, (re, im)) in at5.iter().zip(AT_5) {
        let (a, b) = (z[0].as_f64().unwrap(), z[1].as_f64().unwrap());
        assert!(
            (a - re).abs() < 1e-12 && (b - im).abs() < 1e-12,
            "{z} vs {re} {im}"
        );
    }
    // sorted at every speed
    for row in ev {
        let r: Vec<(f64, f64)> = row
            .as_array()
            .unwrap()
            .iter()
            .map(|z| (z[0].as_f64().unwrap(), z[1].as_f64().unwrap()))
            .collect();
        assert!(
            r.windows(2)
                .all(|w| w[0].0 < w[1].0 || (w[0].0 == w[1].0 && w[0].1 <= w[1].1))
        );
    }
    let w = v["weave_speed"].as_f64().unwrap();
    let c = v["capsize_speed"].as_f64().unwrap();
    assert!((w - 4.29238253634111).abs() < 1e-12, "weave {w}");
    assert!((c - 6.02426201538837).abs() < 1e-12, "capsize {c}");
    // self-stable exactly between the weave and the capsize speeds
    let iv = v["stable_intervals"].as_array().unwrap();
    assert_eq!(iv.len(), 1, "{iv:?}");
    let (from, to) = (iv[0][0].as_f64().unwrap(), iv[0][1].as_f64().unwrap());
    assert!((from - w).abs() < 1e-10 && (to - c).abs() < 1e-10, "{iv:?}");
}

/// The critical spins of the paper's top upright on the flat surface after
/// eq. (33) (fixed tip) and eq. (39) (finite tip), in closed form: what
/// `kanegen eig` of the top's generic model must find as the start of its
/// one stable interval of u5.
fn closed_form_critical_spin(p: [f64; 6]) -> f64 {
    let [m, g, r1, r2, i1, i3] = p;
    let i1hat = i1 + m * (r1 + r2).powi(2);
    (4.0 * m * g * r2 * i1hat).sqrt() / (i3 + m * r1 * (r1 + r2))
}

#[test]
fn the_top_is_stable_from_its_critical_spin_on() {
    let table1 = [2.81, 981.0, 0.064, 0.71234, 0.583271, 0.856495];
    for (r1, paper) in [("0.064", 134.25), ("1e-9", 146.67)] {
        let out = stdout_ok(&[
            "eig",
            "--system",
            "top",
            "--surface",
            "flat",
            "--speed-state",
            "u5",
            "--speeds",
            "50:300:26",
            "--param",
            &format!("r1={r1}"),
            "--json",
        ]);
        let v: serde_json::Value = serde_json::from_str(&out).expect("one JSON object");
        let iv = v["stable_intervals"].as_array().unwrap();
        assert_eq!(iv.len(), 1, "r1 = {r1}: {iv:?}");
        let (from, to) = (iv[0][0].as_f64().unwrap(), iv[0][1].as_f64().unwrap());
        let mut p = table1;
        p[2] = r1.parse().unwrap();
        let want = closed_form_critical_spin(p);
        assert!(
            (from - want).abs() < 1e-9 * want,
            "r1 = {r1}: stable from {from}, closed form {want}"
        );
        assert!(
            (from - paper).abs() < 0.005,
            "r1 = {r1}: {from} vs the paper's {paper}"
        );
        assert_eq!(to, 300.0);
    }
}

#[test]
fn comma_lists_text_and_plot() {
    let out = stdout_ok(&["eig", "--speeds", "3,5,7", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["speeds"], serde_json::json!([3.0, 5.0, 7.0]));
    assert!(v["weave_speed"].as_f64().is_some());
    // a list that brackets neither speed
    let out = stdout_ok(&["eig", "--speeds", "0,1", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["weave_speed"].is_null() && v["capsize_speed"].is_null());
    let text = stdout_ok(&["eig", "--speeds", "5,7"]);
    assert!(text.contains("-14.07838969279"), "{text}");
    assert!(text.contains("capsize speed: 6.0242620153"), "{text}");
    // a header names the columns, and each column follows one mode: from
    // one speed to the next (0.25 m/s) no column's eigenvalue moves more
    // than 2 in the complex plane (sorted by real part, a column jumped
    // 7.8 where the weave pair appears: 0.90 at most when followed)
    let text = stdout_ok(&["eig", "--speeds", "0:10:41"]);
    let lines: Vec<&str> = text.lines().collect();
    assert!(
        lines[1].contains("speed") && lines[1].contains("mode 4"),
        "{text}"
    );
    let complex = |z: &str| -> (f64, f64) {
        // `re`, `re+imi` or `re-imi`
        match z[1..].find(['+', '-']).map(|k| k + 1) {
            Some(cut) => (
                z[..cut].parse().unwrap(),
                z[cut..].trim_end_matches('i').parse().unwrap(),
            ),
            None => (z.parse().unwrap(), 0.0),
        }
    };
    let rows: Vec<Vec<(f64, f64)>> = lines[2..]
        .iter()
        .take_while(|l| l.starts_with("  "))
        .map(|l| l.split_whitespace().skip(1).map(complex).collect())
        .collect();
    assert_eq!(rows.len(), 41, "{text}");
    for w in rows.windows(2) {
        assert_eq!(w[0].len(), 4, "{text}");
        for (k, (a, b)) in w[0].iter().zip(&w[1]).enumerate() {
            let d = (b.0 - a.0).hypot(b.1 - a.1);
            assert!(d < 2.0, "mode {} jumps by {d}: {text}", k + 1);
        }
    }
    let dir = std::env::temp_dir().join(format!("kanegen-eig-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("eig.png");
    stdout_ok(&[
        "eig",
        "--speeds",
        "0:10:41",
        "--plot",
        png.to_str().unwrap(),
    ]);
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.starts_with(b"\x89PNG"), "a PNG");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_input_is_one_line_and_status_2() {
    for args in [
        &["eig", "--speeds", "0:10"][..],
        &["eig", "--speeds", "0:10:1"],
        &["eig", "--speeds", "10:0:5"],
        &["eig", "--speeds", "1,nan"],
        &["eig", "--speeds", "2,1"],
        &["eig", "--speeds", ""],
        &["eig", "--system", "top"],
        &["eig", "--system", "unicycle"],
        &["eig", "--speed-state", "lean_rat"],
        &["eig", "--speed-state", "pitch"],
        &["eig", "--param", "w=0.0", "--speeds", "1,2"],
        &["eig", "--param", "nope=1"],
        &["eig", "--plot", "eig.jpg"],
    ] {
        let o = kanegen(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(o.stdout.is_empty(), "{args:?}");
    }
    // a span that overflows is named as such, not "not increasing"
    let o = kanegen(&["eig", "--speeds", "-1e308:1e308:100"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("overflows"), "{err}");
}

/// `simulate --system bicycle` makes the start consistent: the pitch is
/// solved from the others (a note says so) and the configuration residual
/// column stays at round-off; a start with no consistent pitch is an error.
#[test]
fn simulate_solves_the_bicycles_pitch() {
    let x0 = "0,0,0,0.1,0,0.05,0,0,0.3,-0.2,4.6";
    let o = kanegen(&[
        "simulate",
        "--system",
        "bicycle",
        "--x0",
        x0,
        "--duration",
        "2",
        "--grid",
        "0.5",
    ]);
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("note: pitch set to -3.9758827774"), "{err}");
    let out = String::from_utf8(o.stdout).unwrap();
    let mut lines = out.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header
        .iter()
        .position(|h| *h == "configuration_residual")
        .unwrap();
    let mut rows = 0;
    for line in lines {
        let h: f64 = line.split(',').nth(k).unwrap().parse().unwrap();
        assert!(h.abs() < 1e-12, "{line}");
        rows += 1;
    }
    assert_eq!(rows, 5);
    let o = kanegen(&[
        "simulate",
        "--system",
        "bicycle",
        "--x0",
        "0,0,0,1.6,0,1.5,0,0,0,0,1",
        "--duration",
        "1",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("did not converge") && err.lines().count() == 1,
        "{err}"
    );
}

/// `sweep --system bicycle` solves each run's pitch too: its row for lean
/// 0.2 ends where `simulate` from the same start (pitch solved) ends.
#[test]
fn sweep_solves_the_bicycles_pitch_per_run() {
    let out = stdout_ok(&[
        "sweep",
        "--system",
        "bicycle",
        "--x0",
        "0,0,0,0,0,0,0,0,0,0,5",
        "--param",
        "lean=0:0.2:3",
        "--param",
        "steer=0.1",
        "--duration",
        "1",
    ]);
    let last = out.lines().nth(3).unwrap();
    let f: Vec<&str> = last.split(',').collect();
    assert_eq!(f[2], "ran", "{last}");
    let end: Vec<f64> = f[5..16].iter().map(|v| v.parse().unwrap()).collect();
    let sim = stdout_ok(&[
        "simulate",
        "--system",
        "bicycle",
        "--x0",
        "0,0,0,0.2,0,0.1,0,0,0,0,5",
        "--duration",
        "1",
        "--at",
        "1",
    ]);
    let row: Vec<f64> = sim
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .take(12)
        .map(|v| v.parse().unwrap())
        .collect();
    for (a, b) in end.iter().zip(&row[1..]) {
        assert!(
            (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
            "sweep {end:?} vs simulate {row:?}"
        );
    }
    assert!(
        row[5].abs() > 1e-5,
        "the pitch was solved (nonzero): {}",
        row[5]
    );
}
