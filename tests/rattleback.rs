//! `kanegen simulate --system rattleback`: Kane and Levinson's rattleback
//! from the command line with its own initial state, energy conserved and
//! the spin reversed in the CSV.

use std::process::Command;

fn kanegen(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_kanegen"))
        .args(args)
        .output()
        .expect("runs kanegen");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Runs `system` for Kane and Levinson's 50 s from its own initial state
/// and checks the CSV: energy conserved, the unit norm kept, the spin
/// reversed and back; returns the CSV's path (in `dir`).
fn spin_reverses(system: &str, dir: &std::path::Path, name: &str) -> std::path::PathBuf {
    let csv = dir.join(name);
    let csv_s = csv.to_str().unwrap();
    let (code, _, err) = kanegen(&[
        "simulate",
        "--system",
        system,
        "--duration",
        "50",
        "--rtol",
        "1e-12",
        "--atol",
        "1e-12",
        "--out",
        csv_s,
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
    };
    let (ct, ce, cs, cr) = (
        col("t"),
        col("energy"),
        col("spin"),
        col("configuration_residual"),
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() > 100);
    let first = &rows[0];
    // Kane and Levinson's start: 0.5 degree tilts, 5 rad/s anticlockwise
    assert_eq!(first[ct], 0.0);
    assert!((first[cs] - 5.0).abs() < 1e-3, "spin at 0: {}", first[cs]);
    assert_eq!(rows.last().unwrap()[ct], 50.0);
    let e0 = first[ce];
    let drift = rows
        .iter()
        .map(|r| ((r[ce] - e0) / e0).abs())
        .fold(0.0, f64::max);
    let residual = rows.iter().map(|r| r[cr].abs()).fold(0.0, f64::max);
    assert!(drift < 1e-9, "energy drift {drift:e}");
    assert!(residual < 1e-9, "norm residual {residual:e}");
    let min_spin = rows.iter().map(|r| r[cs]).fold(f64::INFINITY, f64::min);
    assert!(min_spin < -1.0, "the spin reverses: least {min_spin}");
    // and comes back anticlockwise later
    let back = rows
        .iter()
        .skip_while(|r| r[cs] > -1.0)
        .any(|r| r[cs] > 1.0);
    assert!(back, "the spin reverses again");
    csv
}

#[test]
fn simulate_runs_the_rattleback_and_its_spin_reverses() {
    let dir = std::env::temp_dir().join(format!("kanegen-rattleback-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = spin_reverses("rattleback", &dir, "r.csv");
    let csv_s = csv.to_str().unwrap();
    // a bad parameter: one line, exit status 2
    let (code, _, err) = kanegen(&[
        "simulate",
        "--system",
        "rattleback",
        "--duration",
        "1",
        "--param",
        "a=-0.2",
        "--out",
        csv_s,
    ]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    std::fs::remove_dir_all(&dir).ok();
    // listed among the systems
    let (code, out, err) = kanegen(&["systems"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("rattleback"), "{out}");
}

/// The same rattleback from its model file, `models/rattleback.al`, with
/// the file's own INPUT state: the same checks, and the same motion as the
/// built-in's (the runs differ in round-off only: at rtol = atol = 1e-12
/// both took 26,396 steps and their spins at 50 s differed by 1.3e-6
/// rad/s; checked to 1e-5).
#[test]
fn the_rattleback_model_file_reverses_its_spin_too() {
    let dir = std::env::temp_dir().join(format!("kanegen-rattleback-file-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/models/rattleback.al");
    let last = |csv: &std::path::Path| -> (Vec<String>, Vec<f64>) {
        let text = std::fs::read_to_string(csv).unwrap();
        let mut lines = text.lines().filter(|l| !l.starts_with('#'));
        let header = lines.next().unwrap().split(',').map(String::from).collect();
        let row = lines
            .next_back()
            .unwrap()
            .split(',')
            .map(|v| v.parse().unwrap())
            .collect();
        (header, row)
    };
    let (hf, rf) = last(&spin_reverses(file, &dir, "file.csv"));
    let (hb, rb) = last(&spin_reverses("rattleback", &dir, "builtin.csv"));
    let at = |h: &[String], r: &[f64], name: &str| r[h.iter().position(|c| c == name).unwrap()];
    assert_eq!(at(&hf, &rf, "t"), 50.0);
    let (sf, sb) = (at(&hf, &rf, "spin"), at(&hb, &rb, "spin"));
    assert!(
        (sf - sb).abs() < 1e-5,
        "spin at 50 s: file {sf}, built-in {sb}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// `--system rattleback:paraboloid`: the body with the paraboloid of the
/// ellipsoid's vertex and curvatures, from the command line with the same
/// default start; the same checks (energy, norm, the spin reversed and
/// back).
#[test]
fn the_paraboloid_rattleback_reverses_from_the_command_line() {
    let dir = std::env::temp_dir().join(format!("kanegen-rattleback-par-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    spin_reverses("rattleback:paraboloid", &dir, "p.csv");
    std::fs::remove_dir_all(&dir).ok();
}

/// The CSV's rows as numbers and its header, and its `# event` lines.
fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>, Vec<String>) {
    let text = std::fs::read_to_string(path).unwrap();
    let events = text
        .lines()
        .filter(|l| l.starts_with("# event"))
        .map(String::from)
        .collect();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows, events)
}

/// `kanegen simulate --system SYSTEM` for 3 s every 0.1 s at rtol = atol
/// = 1e-12, with `extra`.
fn simulate_3s(system: &str, extra: &[&str]) -> (i32, String, String) {
    let common = [
        "simulate",
        "--system",
        system,
        "--duration",
        "3",
        "--grid",
        "0.1",
        "--rtol",
        "1e-12",
        "--atol",
        "1e-12",
    ];
    kanegen(&[&common[..], extra].concat())
}

/// The Coulomb run of `system` (`rattleback` or `rattleback:paraboloid`)
/// against its rolling run (μs = μk = 5: no slide, the same rows to 1e-9),
/// and from a start pushed sideways (slides, stops, rolls, E + W_friction =
/// E0 on every row); returns the CSV the pushed run wrote.
fn coulomb_runs(system: &str, dir: &std::path::Path) -> std::path::PathBuf {
    let (roll, coul, push) = (dir.join("r.csv"), dir.join("c.csv"), dir.join("p.csv"));
    let run = |extra: &[&str]| simulate_3s(system, extra);
    let (code, _, err) = run(&["--out", roll.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = run(&[
        "--contact",
        "coulomb",
        "--mu-s",
        "5",
        "--mu-k",
        "5",
        "--out",
        coul.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let (hr, rr, er) = read_csv(&roll);
    let (hc, rc, ec) = read_csv(&coul);
    assert!(er.is_empty() && ec.is_empty(), "{ec:?}");
    assert_eq!(rr.len(), rc.len());
    assert_eq!(rr.len(), 31);
    let col = |h: &[String], name: &str| h.iter().position(|c| c == name).unwrap();
    for name in [
        "t", "e0", "e1", "e2", "e3", "x", "y", "w1", "w2", "w3", "energy", "spin",
    ] {
        let (i, j) = (col(&hr, name), col(&hc, name));
        for (a, b) in rr.iter().zip(&rc) {
            assert!(
                (a[i] - b[j]).abs() < 1e-9 * a[i].abs().max(1.0),
                "{name}: {} vs {}",
                a[i],
                b[j]
            );
        }
    }
    let sl = col(&hc, "sliding");
    assert!(rc.iter().all(|r| r[sl] == 0.0));
    // pushed sideways: 0.05 m/s on n2 added to rolling's vy
    let x0 = "0.9999809615320856,0.004363267749186967,0.004363267749186967,0.000019038467914355635,0,0,-0.0019559443652495075,-0.03692769957252447,0,0,-5";
    let (code, _, err) = run(&[
        "--contact",
        "coulomb",
        "--mu-s",
        "0.3",
        "--mu-k",
        "0.3",
        "--x0",
        x0,
        "--out",
        push.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let (hp, rp, ep) = read_csv(&push);
    assert_eq!(rp[0][col(&hp, "sliding")], 1.0);
    assert!(
        ep[0].contains(",stick,") && ep[0].ends_with("rolls"),
        "{ep:?}"
    );
    let (ie, iw) = (col(&hp, "energy"), col(&hp, "work_friction"));
    let e0 = rp[0][ie];
    for r in &rp {
        assert!(
            (r[ie] + r[iw] - e0).abs() < 1e-9,
            "{} + {} vs {e0}",
            r[ie],
            r[iw]
        );
    }
    assert!(rp.last().unwrap()[iw] > 1e-3);
    let res = col(&hp, "configuration_residual");
    assert!(rp.iter().all(|r| r[res].abs() < 1e-10));
    push
}

/// `simulate --system rattleback --contact coulomb`: with μs above what
/// rolling needs it is the rolling run (same rows to 1e-9, no event); a
/// start with G pushed sideways (11 numbers, vx, vy given) slides, stops
/// and rolls, with E + W_friction = E0 on every row; bad coefficients and
/// the top's other options are one-line errors with status 2.
#[test]
fn simulate_runs_the_rattleback_under_coulomb_friction() {
    let dir = std::env::temp_dir().join(format!("kanegen-rattleback-c-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let push = coulomb_runs("rattleback", &dir);
    let run = |extra: &[&str]| simulate_3s("rattleback", extra);
    // bad input: one line, status 2
    for bad in [
        &["--contact", "coulomb", "--mu-s", "0.2", "--mu-k", "0.3"][..],
        &["--contact", "coulomb", "--mu-s", "-1"],
        &["--contact", "coulomb", "--mu-k", "-0.1"],
        &["--contact", "coulomb", "--surface", "flat"],
        &["--contact", "coulomb", "--x0", "1,0,0"],
        &["--contact", "sliding"],
        &["--mu-s", "0.5"],
    ] {
        let (code, _, err) = run(&[bad, &["--out", push.to_str().unwrap()]].concat());
        assert_eq!(code, 2, "{bad:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{bad:?}: {err}");
    }
    let (_, _, err) = run(&["--mu-k", "0.2", "--out", push.to_str().unwrap()]);
    assert!(err.contains("--mu-k: only with --contact coulomb"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

/// The paraboloid rattleback under Coulomb friction
/// (`rattleback::sliding_model_of(BodySurface::Paraboloid)`): the same
/// checks as the ellipsoid's.
#[test]
fn the_paraboloid_rattleback_rolls_and_slides_under_coulomb_friction() {
    let dir = std::env::temp_dir().join(format!("kanegen-rattleback-pc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    coulomb_runs("rattleback:paraboloid", &dir);
    std::fs::remove_dir_all(&dir).ok();
}
