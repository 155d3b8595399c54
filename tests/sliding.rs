//! The sliding top end to end: the compiled sliding models (build.rs)
//! against the tape, `simulate --contact coulomb` (CSV columns, energy
//! bookkeeping from the file, a state given sliding), and a Coulomb sweep
//! that is the same bytes with 1 and 2 threads.

use std::process::Command;

fn kanegen(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_kanegen"))
        .args(args)
        .output()
        .expect("kanegen runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The compiled sliding top on each built-in surface and the tape derived
/// at run time agree on ẋ and every output, at random states and inputs.
#[test]
fn compiled_sliding_tops_match_the_tape() {
    let mut seed = 11u64;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for surface in ["bowl", "flat", "paraboloid"] {
        let compiled = kanegen_systems::sliding_top(surface, false).unwrap();
        let tape = kanegen_systems::sliding_top(surface, true).unwrap();
        let info = compiled.info();
        assert_eq!(info, tape.info());
        assert_eq!(info.state, kanegen_codegen::sliding::STATE_NAMES);
        let p = info.defaults();
        for _ in 0..20 {
            let x: [f64; 10] = std::array::from_fn(|i| match i {
                0 | 1 => 1.0 + rnd(),
                2..=4 => 0.6 * rnd(),
                9 => 300.0 * rnd(),
                _ => 20.0 * rnd(),
            });
            let inp = [50.0 * rnd(), 100.0 * rnd(), 100.0 * rnd(), 10.0 * rnd()];
            let (a, b) = (compiled.xdot(&x, &p, &inp), tape.xdot(&x, &p, &inp));
            for k in 0..10 {
                assert!(
                    (a[k] - b[k]).abs() <= 1e-10 * (1.0 + b[k].abs()),
                    "{surface} xdot[{k}]: {} vs {}",
                    a[k],
                    b[k]
                );
            }
            for (o, oi) in info.outputs.iter().enumerate() {
                let mut u = vec![0.0f64; oi.len];
                let mut v = vec![0.0f64; oi.len];
                compiled.output(o, &x, &p, &inp, &mut u);
                tape.output(o, &x, &p, &inp, &mut v);
                for k in 0..oi.len {
                    assert!(
                        (u[k] - v[k]).abs() <= 1e-10 * (1.0 + v[k].abs()),
                        "{surface} {}[{k}]: {} vs {}",
                        oi.name,
                        u[k],
                        v[k]
                    );
                }
            }
        }
    }
}

fn table(csv: &str) -> (Vec<String>, Vec<Vec<f64>>, Vec<String>) {
    let mut lines = csv.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut rows = Vec::new();
    let mut events = Vec::new();
    for l in lines {
        if let Some(e) = l.strip_prefix("# event ") {
            events.push(e.to_string());
        } else if !l.starts_with('#') {
            rows.push(l.split(',').map(|f| f.parse::<f64>().unwrap()).collect());
        }
    }
    (header, rows, events)
}

/// `simulate --contact coulomb` on the powered Case 3: the columns, a slide
/// and a re-stick among the events, the sliding column matching them, and
/// energy = E0 + work_drive − work_friction in the file itself.
#[test]
fn a_coulomb_run_writes_its_modes_forces_and_works() {
    let dir = std::env::temp_dir().join(format!("kanegen-sliding-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("c3.csv");
    let (code, _, err) = kanegen(&[
        "simulate",
        "--case",
        "3",
        "--powered",
        "--contact",
        "coulomb",
        "--duration",
        "19",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("coulomb contact (mu_s 0.3, mu_k 0.25)"),
        "{err}"
    );
    let (h, rows, events) = table(&std::fs::read_to_string(&out).unwrap());
    assert_eq!(
        h.join(","),
        "t,q1,q2,q3,q4,q5,u1,u2,u3,u4,u5,sliding,slip_speed,fn,ff,energy,work_drive,work_friction"
    );
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (ks, kv, ke, kwd, kwf, kfn, kff) = (
        col("sliding"),
        col("slip_speed"),
        col("energy"),
        col("work_drive"),
        col("work_friction"),
        col("fn"),
        col("ff"),
    );
    let slide = events
        .iter()
        .find(|e| e.contains(",slide,"))
        .expect("a slide");
    let stick = events
        .iter()
        .find(|e| e.contains(",stick,"))
        .expect("a stick");
    let t_slide: f64 = slide.split(',').next().unwrap().parse().unwrap();
    let t_stick: f64 = stick.split(',').next().unwrap().parse().unwrap();
    assert!(t_slide > 17.0 && t_stick > t_slide, "{slide} {stick}");
    let e0 = rows[0][ke];
    let emax = rows.iter().map(|r| r[ke].abs()).fold(0.0, f64::max);
    for r in &rows {
        let sliding = r[ks] == 1.0;
        // the row at an event ends the segment before it: at the slide it
        // is rolling's last row, at the stick sliding's
        let inside = r[0] > t_slide && r[0] <= t_stick;
        assert_eq!(sliding, inside, "t = {}", r[0]);
        if sliding {
            assert!(r[kv] > 0.0);
            assert!((r[kff] - 0.25 * r[kfn]).abs() < 1e-9 * r[kfn]);
        } else {
            assert_eq!(r[kv], 0.0);
            // rolling holds up to mu_s (1 + its hysteresis)
            let limit = 0.3 * (1.0 + kanegen_runtime::coulomb::FRICTION_HYSTERESIS);
            assert!(r[kff] <= limit * r[kfn] * (1.0 + 1e-12), "t = {}", r[0]);
        }
        let balance = r[ke] - (e0 + r[kwd] - r[kwf]);
        assert!(balance.abs() < 1e-10 * emax, "t = {}: {balance}", r[0]);
    }
    assert!(rows.last().unwrap()[kwf] > 0.0);
    std::fs::remove_dir_all(&dir).ok();
}

/// A 10-number `--x0` that slips starts sliding; with r2 = 0 (`--param`)
/// the flat-surface ball rolls at 5/7 of its speed.
#[test]
fn a_sliding_start_from_the_command_line() {
    let (code, out, err) = kanegen(&[
        "simulate",
        "--surface",
        "flat",
        "--contact",
        "coulomb",
        "--mu-k",
        "0.2",
        "--param",
        "r1=1",
        "--param",
        "r2=0",
        "--param",
        "I1=1.124",
        "--param",
        "I3=1.124",
        "--fall-limit",
        "180",
        "--x0",
        "0,0,0,0,0,0,10,0,0,0",
        "--duration",
        "0.1",
        "--at",
        "0,0.1",
    ]);
    assert_eq!(code, 0, "{err}");
    let (h, rows, events) = table(&out);
    let u2 = h.iter().position(|c| c == "u2").unwrap();
    let ks = h.iter().position(|c| c == "sliding").unwrap();
    assert_eq!(rows[0][ks], 1.0);
    assert_eq!(rows[1][ks], 0.0);
    assert!((rows[1][u2] - 50.0 / 7.0).abs() < 1e-8, "{}", rows[1][u2]);
    assert_eq!(events.len(), 1, "{events:?}");
    let t: f64 = events[0].split(',').next().unwrap().parse().unwrap();
    assert!((t - 20.0 / (7.0 * 0.2 * 981.0)).abs() < 1e-10, "{t}");
}

/// A Coulomb sweep over both coefficients is the same bytes with 1 and 2
/// threads.
#[test]
fn a_coulomb_sweep_is_deterministic() {
    let args = |threads: &str| {
        kanegen(&[
            "sweep",
            "--powered",
            "--contact",
            "coulomb",
            "--duration",
            "19",
            "--param",
            "mu_s=0.3:0.4:2",
            "--param",
            "mu_k=0.1:0.3:2",
            "--threads",
            threads,
            "--quiet",
        ])
    };
    let (c1, a, e1) = args("1");
    let (c2, b, _) = args("2");
    assert_eq!((c1, c2), (0, 0), "{e1}");
    assert_eq!(a, b);
    let mut lines = a.lines();
    let h = lines.next().unwrap();
    assert!(h.contains("slip_events,first_slip_t,time_sliding,work_friction,detail"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 4);
    // every run slides once near 18 s and dissipates some work
    for r in &rows {
        let f: Vec<&str> = r.split(',').collect();
        assert_eq!(f[2], "ran", "{r}");
        let w: f64 = f[13].parse().unwrap();
        assert!(w > 10.0, "{r}");
    }
}

/// Issue 25.5 from the command line: `--mu-k 0` (frictionless sliding)
/// closes E = E0 + work_drive − work_friction in the file to the
/// integration's level (the slide is not snapped to rolling where the slip
/// has not stopped; before, 0.307 erg went missing), work_friction stays 0,
/// every `stick` line gives its row's slip speed; a start at the bowl's
/// centre names the surface, as the rolling run does, with t and x.
#[test]
fn a_frictionless_coulomb_run_keeps_its_energy_and_the_centre_is_named() {
    let (code, out, err) = kanegen(&[
        "simulate",
        "--case",
        "3",
        "--powered",
        "--contact",
        "coulomb",
        "--mu-k",
        "0",
    ]);
    assert_eq!(code, 0, "{err}");
    let (h, rows, events) = table(&out);
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (t, e, wd, wf, sp) = (
        col("t"),
        col("energy"),
        col("work_drive"),
        col("work_friction"),
        col("slip_speed"),
    );
    let e0 = rows[0][e];
    for r in &rows {
        let balance = r[e] - (e0 + r[wd] - r[wf]);
        assert!(balance.abs() < 1e-10 * e0, "t = {}: {balance}", r[t]);
        assert_eq!(r[wf], 0.0);
    }
    for ev in events.iter().filter(|e| e.contains(",stick,")) {
        let te: f64 = ev.split(',').next().unwrap().parse().unwrap();
        let said: f64 = ev
            .split("slip speed ")
            .nth(1)
            .and_then(|s| s.split(' ').next())
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("{ev}"));
        let row = rows.iter().find(|r| r[t] == te).unwrap();
        assert!((said - row[sp]).abs() <= 1e-3 * row[sp] + 1e-300, "{ev}");
    }
    let (code, _, err) = kanegen(&[
        "simulate",
        "--powered",
        "--contact",
        "coulomb",
        "--x0",
        "0,0,0.05,0,0,0,0,0,0,314",
        "--duration",
        "1",
    ]);
    assert_ne!(code, 0);
    assert!(
        err.contains("not differentiable at (q1, q2) = (0, 0)"),
        "{err}"
    );
    assert!(err.contains("t = 0,") && !err.contains("NaN"), "{err}");
}

/// Issue 25.6: `--system top_sliding` watches no events, and says so: the
/// CSV has a `# note:` line after the header, `kanegen systems` the same
/// statement.
#[test]
fn a_generic_top_sliding_run_says_it_watches_no_events() {
    let (code, out, err) = kanegen(&[
        "simulate",
        "--system",
        "top_sliding",
        "--x0",
        "1.5,0,1.5,0,0,0,0,0,0,0",
        "--duration",
        "0.1",
        "--at",
        "0,0.1",
    ]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert!(lines[0].starts_with("t,q1,"), "{}", lines[0]);
    assert!(
        lines[1].starts_with("# note: --system top_sliding"),
        "{}",
        lines[1]
    );
    assert!(lines[1].contains("no fall") && lines[1].contains("no loss of contact"));
    let (code, out, err) = kanegen(&["systems"]);
    assert_eq!(code, 0, "{err}");
    let entry = out.split("top_sliding:").nth(1).unwrap();
    assert!(entry.contains("watches no events"), "{entry}");
}
