//! The command line on bad input: exit status 2, one line naming the
//! argument, nothing on standard output, nothing half-written. And
//! determinism: `emit` byte-identical across processes, `sweep` identical
//! with 1 and 2 threads.

use std::io::Write;
use std::process::{Command, Stdio};

fn kanegen(args: &[&str], stdin: &str) -> (i32, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_kanegen"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("kanegen runs");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(stdin.as_bytes())
        .expect("write stdin");
    let out = child.wait_with_output().expect("kanegen finishes");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn tmpdir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("kanegen-cli-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

#[test]
fn bad_input_exits_2_with_one_clear_line() {
    let dir = tmpdir("bad");
    let blocked = dir.join("not-a-dir");
    std::fs::write(&blocked, "x").unwrap();
    let into_file = format!("{}/out.csv", blocked.display());
    let deep_parens = format!("{}x{}", "(".repeat(3000), ")".repeat(3000));
    let deep_minus = "-".repeat(5000) + "x";
    let long_sum = "x + ".repeat(4000) + "x";
    // none of these is written: the errors come before the work
    let ok_csv = dir.join("ok.csv").display().to_string();
    let same_png = dir.join("same.png").display().to_string();
    let dir_s = dir.display().to_string();
    let readonly = dir.join("readonly.csv");
    std::fs::write(&readonly, "keep").unwrap();
    let mut perms = std::fs::metadata(&readonly).unwrap().permissions();
    perms.set_readonly(true);
    std::fs::set_permissions(&readonly, perms).unwrap();
    let readonly_s = readonly.display().to_string();
    let dangling = dir.join("dangling.csv");
    std::os::unix::fs::symlink(dir.join("no-such-target"), &dangling).unwrap();
    let dangling_s = dangling.display().to_string();
    let cases: &[(&[&str], &str, &str)] = &[
        // (args, stdin, expected fragment of the error line)
        (&["xdot", "--surface", "x +"], "", "--surface"),
        (&["xdot", "--surface", "x % y"], "", "unsupported operator"),
        (
            &["xdot", "--surface", "z * x"],
            "",
            "unknown identifier `z`",
        ),
        (
            &["xdot", "--surface", "bowel"],
            "",
            "built-ins: bowl, flat, paraboloid",
        ),
        (&["xdot", "--surface", "1e999 * x"], "", "not a finite"),
        (&["xdot", "--tau", "abc"], "", "--tau"),
        (&["xdot"], "1 2 3\n", "expected 8 numbers"),
        (&["xdot"], "1 2 3 4 5 6 7 x\n", "`x` is not a number"),
        (&["xdot"], "1 2 3 4 5 6 7 NaN\n", "not a finite number"),
        (&["xdot"], "1 2 3 4 5 6 7 inf\n", "not a finite number"),
        (&["xdot"], "0 0 0 0 0 0 0 300\n", "not differentiable"),
        (&["simulate", "--case", "7"], "", "--case"),
        (
            &["simulate", "--x0", "1,2,3", "--duration", "1"],
            "",
            "expected 8 numbers",
        ),
        (
            &["simulate", "--x0", "1,0,0,0,0,0,0,nan", "--duration", "1"],
            "",
            "--x0",
        ),
        (&["simulate", "--x0", "1,0,0,0,0,0,0,300"], "", "--duration"),
        (
            &["simulate", "--case", "3", "--duration", "0"],
            "",
            "--duration",
        ),
        (
            &["simulate", "--case", "3", "--duration", "-1"],
            "",
            "--duration",
        ),
        (&["simulate", "--case", "3", "--rtol", "0"], "", "--rtol"),
        (
            &["simulate", "--case", "3", "--atol", "-1e-9"],
            "",
            "--atol",
        ),
        (
            &["simulate", "--case", "3", "--integrator", "rk4"],
            "",
            "--step",
        ),
        (
            &[
                "simulate",
                "--case",
                "3",
                "--integrator",
                "rk4",
                "--step",
                "0",
            ],
            "",
            "--step",
        ),
        (
            &["simulate", "--case", "3", "--integrator", "euler"],
            "",
            "--integrator",
        ),
        (
            &["simulate", "--case", "3", "--model", "eq41"],
            "",
            "--model",
        ),
        (
            &["simulate", "--case", "3", "--at", "0.5,99"],
            "",
            "outside the run",
        ),
        (
            &["simulate", "--case", "3", "--at", "2,1"],
            "",
            "increasing",
        ),
        (&["simulate", "--case", "3", "--grid", "0"], "", "--grid"),
        (
            &[
                "simulate",
                "--case",
                "3",
                "--duration",
                "1",
                "--out",
                &into_file,
            ],
            "",
            "cannot write",
        ),
        (
            &["simulate", "--x0", "0,0,0,0,0,0,0,300", "--duration", "1"],
            "",
            "not differentiable",
        ),
        (
            &["sweep", "--param", "q9=0:1:3"],
            "",
            "unknown parameter `q9`",
        ),
        (
            &["sweep", "--param", "q1=0:1"],
            "",
            "expected name=start:stop:count",
        ),
        (&["sweep", "--param", "q1=0:1:0"], "", "count"),
        (
            &["sweep", "--param", "q1=1..0", "--samples", "3"],
            "",
            "lo < hi",
        ),
        (&["sweep", "--param", "q1=0..1"], "", "--samples"),
        (
            &["sweep", "--param", "q1=0:1:2", "--threads", "0"],
            "",
            "--threads",
        ),
        (
            &["sweep", "--param", "q1=0:1:2", "--shard", "2/2"],
            "",
            "--shard",
        ),
        (
            &["sweep", "--param", "q1=0:1:2", "--duration", "0"],
            "",
            "--duration",
        ),
        (&["sweep", "--param", "torque=10:90:3"], "", "--powered"),
        (
            &["sweep", "--param", "q1=0:1:2", "--plot", "map.png"],
            "",
            "--plot",
        ),
        (&["emit", "--surface", "x.cbrt()"], "", "unsupported method"),
        (
            &[
                "paper",
                "--extended",
                "0",
                "--out",
                &dir.join("p").display().to_string(),
            ],
            "",
            "--extended",
        ),
        (
            &[
                "paper",
                "--lyapunov",
                "-1",
                "--out",
                &dir.join("p").display().to_string(),
            ],
            "",
            "--lyapunov",
        ),
        // issue 25.9: numbers so large that their squares overflow
        (
            &[
                "simulate",
                "--system",
                "pendulum:3",
                "--x0",
                "0,1e300,0,0,0,0,0,0",
                "--duration",
                "1",
            ],
            "",
            "beyond 1e150 in magnitude",
        ),
        (
            &[
                "simulate",
                "--case",
                "3",
                "--param",
                "r2=1e154",
                "--duration",
                "1",
            ],
            "",
            "beyond 1e150 in magnitude",
        ),
        (
            &["sweep", "--param", "m=1:1e200:3", "--duration", "1"],
            "",
            "beyond 1e150 in magnitude",
        ),
        // a swept coefficient beside its fixed option
        (
            &["sweep", "--param", "mu_s=0.1:0.3:3", "--mu-s", "0.5"],
            "",
            "mu_s is also swept",
        ),
        (
            &[
                "sweep",
                "--powered",
                "--param",
                "torque=60:90:2",
                "--torque",
                "80",
            ],
            "",
            "--torque: torque is also swept",
        ),
        (
            &[
                "sweep",
                "--contact",
                "coulomb",
                "--param",
                "mu_k=0.05:0.2:3",
                "--mu-k",
                "0.1",
            ],
            "",
            "mu_k is also swept",
        ),
        // more rows of 0.01 s than simulate allows: refused before any run
        (
            &[
                "paper",
                "--extended",
                "1e12",
                "--out",
                &dir.join("p").display().to_string(),
            ],
            "",
            "rows of 0.01 s; the limit is",
        ),
        // more than the estimator's 1e8 segments: refused before any run
        (
            &[
                "paper",
                "--lyapunov",
                "1e12",
                "--out",
                &dir.join("p").display().to_string(),
            ],
            "",
            "more than the estimator's",
        ),
        (&["bogus"], "", "unrecognized subcommand"),
        // class 1: input deep or long enough to overflow a recursive parser
        (&["xdot", "--surface", &deep_parens], "", "levels deep"),
        (&["xdot", "--surface", &deep_minus], "", "levels deep"),
        (&["emit", "--surface", &deep_minus], "", "levels deep"),
        (
            &["simulate", "--case", "3", "--surface", &long_sum],
            "",
            "bytes long",
        ),
        (
            &["sweep", "--param", "q1=1:2:2", "--surface", &deep_parens],
            "",
            "levels deep",
        ),
        // class 1/3: counts whose product or size overflows
        (
            &[
                "sweep",
                "--param",
                "q1=0..1",
                "--samples",
                "18446744073709551615",
            ],
            "",
            "--shard i/N",
        ),
        (
            &[
                "sweep",
                "--param",
                "q1=0:1:4294967296",
                "--param",
                "u5=1:2:4294967296",
                "--param",
                "q2=0:1:4294967296",
            ],
            "",
            "overflows",
        ),
        (
            &[
                "sweep",
                "--param",
                "q1=0:1:100000",
                "--param",
                "u5=1:2:100000",
            ],
            "",
            "the limit is 1000000",
        ),
        (
            &["sweep", "--param", "q1=1:2:2", "--threads", "100000"],
            "",
            "--threads",
        ),
        (
            &["sweep", "--param", "q1=1:2:2", "--threads", "-1"],
            "",
            "--threads",
        ),
        (
            &["sweep", "--param", "q1=1:2:2", "--shard", "-1/2"],
            "",
            "--shard",
        ),
        (
            &["simulate", "--case", "3", "--grid", "1e-300"],
            "",
            "the limit is",
        ),
        // class 4: options that cannot apply, values that cannot be right
        (&["sweep", "--param", "mu_s=-0.5:0.5:3"], "", "mu_s"),
        (
            &["sweep", "--param", "mu_s=0..1", "--samples", "2"],
            "",
            "mu_s",
        ),
        (&["sweep", "--param", "nu=-1:1:3", "--powered"], "", "nu"),
        (&["sweep", "--param", "q1=-1e308:1e308:3"], "", "too wide"),
        (
            &["sweep", "--param", "q1=1:2:2", "--mu-s", "-1"],
            "",
            "--mu-s",
        ),
        (
            &["sweep", "--param", "q1=1:2:2", "--seed", "4"],
            "",
            "--samples",
        ),
        (
            &["simulate", "--case", "3", "--torque", "10"],
            "",
            "--powered",
        ),
        (&["simulate", "--case", "3", "--r3", "1"], "", "--powered"),
        (&["simulate", "--case", "3", "--r4", "1"], "", "--powered"),
        (&["simulate", "--case", "3", "--nu", "1"], "", "--powered"),
        (&["simulate", "--case", "3", "--mu-s", "-0.3"], "", "--mu-s"),
        (
            &["simulate", "--case", "3", "--contact", "slippy"],
            "",
            "--contact",
        ),
        (&["simulate", "--case", "3", "--mu-k", "0.2"], "", "--mu-k"),
        (
            &[
                "simulate",
                "--case",
                "3",
                "--contact",
                "coulomb",
                "--mu-k",
                "0.5",
            ],
            "",
            "--mu-k: mu_k = 0.5 is outside its domain (within [0, 0.3])",
        ),
        (
            &[
                "simulate",
                "--case",
                "3",
                "--contact",
                "coulomb",
                "--mu-k",
                "-0.1",
            ],
            "",
            "--mu-k",
        ),
        (
            &[
                "simulate",
                "--case",
                "3",
                "--contact",
                "coulomb",
                "--model",
                "eq40",
            ],
            "",
            "--contact",
        ),
        (
            &[
                "simulate",
                "--case",
                "3",
                "--contact",
                "coulomb",
                "--stop-on-slip",
            ],
            "",
            "--stop-on-slip",
        ),
        (
            &[
                "simulate",
                "--x0",
                "1.5,0,0.05,0,0,0,0,0,0,314",
                "--duration",
                "1",
            ],
            "",
            "need --contact coulomb",
        ),
        (
            &[
                "simulate",
                "--x0",
                "1.5,0,0.05,0,0,0,0,0,314",
                "--duration",
                "1",
                "--contact",
                "coulomb",
            ],
            "",
            "or 10 numbers",
        ),
        (
            &["simulate", "--case", "3", "--param", "I1=-1"],
            "",
            "--param: I1 = -1 is outside its domain (positive)",
        ),
        (
            &[
                "sweep",
                "--param",
                "q1=1:2:2",
                "--contact",
                "coulomb",
                "--mu-k",
                "nan",
            ],
            "",
            "--mu-k",
        ),
        (
            &["sweep", "--param", "mu_k=0.1:0.2:2"],
            "",
            "only with --contact coulomb",
        ),
        (
            &[
                "simulate",
                "--system",
                "pendulum:1",
                "--x0",
                "0,0,0,0",
                "--duration",
                "1",
                "--contact",
                "coulomb",
            ],
            "",
            "--contact",
        ),
        (
            &["simulate", "--case", "3", "--step", "1e-3"],
            "",
            "rk4 only",
        ),
        (
            &[
                "simulate",
                "--case",
                "3",
                "--integrator",
                "dopri5",
                "--step",
                "1e-3",
            ],
            "",
            "rk4 only",
        ),
        (
            &[
                "simulate",
                "--case",
                "3",
                "--integrator",
                "rk4",
                "--step",
                "1e-3",
                "--rtol",
                "1e-6",
            ],
            "",
            "--rtol",
        ),
        (&["simulate", "--case", "3", "--rtol", "1"], "", "--rtol"),
        (
            &[
                "simulate",
                "--case",
                "3",
                "--powered",
                "--r3",
                "1",
                "--r4",
                "1.000000000001",
            ],
            "",
            "hysteresis",
        ),
        (
            &["simulate", "--case", "3", "--rtol", "1e-20"],
            "",
            "--rtol",
        ),
        (&["simulate", "--case", "3", "--atol", "5"], "", "--atol"),
        (
            &["sweep", "--param", "q1=1:2:2", "--rtol", "0.5"],
            "",
            "--rtol",
        ),
        (&["paper", "--step", "1e-3"], "", "rk4 only"),
        (
            &["simulate", "--case", "3", "--at", "-1"],
            "",
            "outside the run",
        ),
        (
            &["simulate", "--x0", "-1,0,0,0,0,0,0", "--duration", "1"],
            "",
            "expected 8",
        ),
        (&["xdot", "--surface", "-x.sin() -"], "", "--surface"),
        // class 5: output paths checked before the work
        (
            &[
                "simulate",
                "--case",
                "3",
                "--out",
                &ok_csv,
                "--plot",
                "/nonexistent/p.png",
            ],
            "",
            "--plot",
        ),
        (
            &[
                "sweep",
                "--param",
                "q1=1:2:2",
                "--out",
                &ok_csv,
                "--plot",
                "/nonexistent/p.png",
            ],
            "",
            "--plot",
        ),
        (
            &[
                "sweep",
                "--param",
                "q1=1:2:2",
                "--out",
                "/nonexistent/s.csv",
            ],
            "",
            "--out",
        ),
        (
            &["simulate", "--case", "3", "--out", "--plot"],
            "",
            "looks like an option",
        ),
        (
            &["simulate", "--case", "3", "--out", "-"],
            "",
            "looks like an option",
        ),
        (
            &["simulate", "--case", "3", "--out", &dir_s],
            "",
            "is a directory",
        ),
        (
            &["simulate", "--case", "3", "--out", &readonly_s],
            "",
            "read-only",
        ),
        (
            &["simulate", "--case", "3", "--out", &dangling_s],
            "",
            "symbolic link",
        ),
        (
            &[
                "simulate", "--case", "3", "--out", &same_png, "--plot", &same_png,
            ],
            "",
            "same file",
        ),
        (&["paper", "--out", &into_file], "", "--out"),
        (&["paper", "--out", "--quiet"], "", "looks like an option"),
    ];
    for (args, stdin, want) in cases {
        let (code, out, err) = kanegen(args, stdin);
        assert_eq!(code, 2, "{args:?}: exit status {code}, stderr: {err}");
        assert!(err.contains(want), "{args:?}: stderr lacks `{want}`: {err}");
        assert!(
            !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
            "{args:?}: {err}"
        );
        assert!(out.is_empty(), "{args:?}: stdout is not empty: {out}");
        {
            let lines = err
                .lines()
                .filter(|l| l.starts_with("kanegen: error"))
                .count();
            assert!(lines >= 1, "{args:?}: no `kanegen: error` line in {err}");
        }
    }
    // nothing half-written next to the blocked path or in the directory,
    // and the read-only file untouched
    let mut leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    leftovers.sort();
    assert_eq!(
        leftovers,
        ["dangling.csv", "not-a-dir", "readonly.csv"],
        "{leftovers:?}"
    );
    assert_eq!(std::fs::read_to_string(&readonly).unwrap(), "keep");
}

/// Issue 25, class 3: a parameter outside the domain its model declares
/// is refused on every path (simulate, sweep, eig, view, xdot) with exit
/// status 2 and one line naming the parameter, its value and its domain;
/// a sweep refuses before the first run (nothing on standard output, no
/// row written).
#[test]
fn parameters_outside_their_domain_exit_2_naming_value_and_domain() {
    let dir = tmpdir("domain");
    let out = dir.join("sweep.csv");
    let out_s = out.display().to_string();
    let csv = dir.join("run.csv");
    std::fs::write(&csv, "t,q0,q1,q2,u0,u1,u2\n0,0,0.1,0,0,0,0\n").unwrap();
    let csv_s = csv.display().to_string();
    let html = dir.join("view.html").display().to_string();
    let cases: &[(&[&str], &str)] = &[
        (
            &[
                "sweep",
                "--param",
                "m=0:1:3",
                "--duration",
                "1",
                "--out",
                &out_s,
            ],
            "--param: m = 0 is outside its domain (positive)",
        ),
        (
            &[
                "sweep",
                "--param",
                "I1=-1..1",
                "--samples",
                "3",
                "--duration",
                "1",
            ],
            "--param: I1 = -1 is outside its domain (positive)",
        ),
        (
            // the first bad end: the grid's start is fine, its stop is not
            &["sweep", "--param", "I3=1:-1:3", "--duration", "1"],
            "--param: I3 = -1 is outside its domain (positive)",
        ),
        (
            &["sweep", "--param", "r1=-0.064", "--duration", "1"],
            "--param: r1 = -0.064 is outside its domain (positive)",
        ),
        (
            &["sweep", "--param", "I1=-1", "--duration", "1"],
            "--param: I1 = -1 is outside its domain (positive)",
        ),
        (
            &[
                "sweep",
                "--param",
                "I1=-1",
                "--contact",
                "coulomb",
                "--duration",
                "1",
            ],
            "--param: I1 = -1 is outside its domain (positive)",
        ),
        (
            &[
                "sweep",
                "--param",
                "mu_k=0:0.5:2",
                "--contact",
                "coulomb",
                "--duration",
                "1",
            ],
            "--param: mu_k = 0.5 is outside its domain (within [0, 0.3])",
        ),
        (
            &[
                "sweep",
                "--system",
                "bicycle",
                "--param",
                "rR=-0.3",
                "--duration",
                "1",
            ],
            "--param: rR = -0.3 is outside its domain (positive)",
        ),
        (
            &[
                "sweep",
                "--system",
                "bicycle",
                "--param",
                "w=-1.02",
                "--duration",
                "1",
            ],
            "--param: w = -1.02 is outside its domain (positive)",
        ),
        (
            &[
                "sweep",
                "--system",
                "bicycle",
                "--param",
                "lambda=0:2:3",
                "--duration",
                "1",
            ],
            "--param: lambda = 2 is outside its domain (within (-1.5707963267948966, 1.5707963267948966))",
        ),
        (
            &[
                "sweep",
                "--system",
                "pendulum:2",
                "--param",
                "m1=0..1",
                "--samples",
                "2",
                "--duration",
                "1",
            ],
            "--param: m1 = 0 is outside its domain (positive)",
        ),
        (
            &[
                "simulate",
                "--system",
                "pendulum:2",
                "--param",
                "l1=-1",
                "--x0",
                "0,0.1,0,0,0,0",
                "--duration",
                "1",
            ],
            "--param: l1 = -1 is outside its domain (positive)",
        ),
        (
            &[
                "eig",
                "--system",
                "pendulum:2",
                "--param",
                "l1=-1",
                "--speed-state",
                "u0",
                "--speeds",
                "0,1",
            ],
            "--param: l1 = -1 is outside its domain (positive)",
        ),
        (
            &[
                "eig",
                "--system",
                "rolling_disk",
                "--param",
                "r=-0.1",
                "--speed-state",
                "u3",
                "--speeds",
                "1,2",
            ],
            "--param: r = -0.1 is outside its domain (positive)",
        ),
        (
            &[
                "simulate",
                "--system",
                "bicycle",
                "--param",
                "mF=0",
                "--x0",
                "0,0,0,0,0,0,0,0,0,0,4",
                "--duration",
                "1",
            ],
            "--param: mF = 0 is outside its domain (positive)",
        ),
        (
            &["simulate", "--case", "3", "--param", "m=0"],
            "--param: m = 0 is outside its domain (positive)",
        ),
        (
            &[
                "simulate",
                "--case",
                "3",
                "--contact",
                "coulomb",
                "--param",
                "I3=-2",
            ],
            "--param: I3 = -2 is outside its domain (positive)",
        ),
        (
            &["simulate", "--case", "3", "--mu-s", "-1"],
            "--mu-s: mu_s = -1 is outside its domain (positive)",
        ),
        (
            &["xdot", "--system", "rolling_disk", "--param", "m=-0.5"],
            "--param: m = -0.5 is outside its domain (positive)",
        ),
        (
            &[
                "view",
                &csv_s,
                "--system",
                "pendulum:2",
                "--param",
                "l2=0",
                "--out",
                &html,
            ],
            "--param: l2 = 0 is outside its domain (positive)",
        ),
    ];
    for (args, want) in cases {
        let (code, stdout, err) = kanegen(args, "");
        assert_eq!(code, 2, "{args:?}: exit status {code}, stderr: {err}");
        assert_eq!(
            err.trim_end(),
            format!("kanegen: error: {want}"),
            "{args:?}: {err}"
        );
        assert!(stdout.is_empty(), "{args:?}: {stdout}");
    }
    assert!(!out.exists(), "a refused sweep wrote {}", out.display());
    // in the domain, at its edge: r2 = 0 (the mass centre at the tip's
    // centre) and g any sign run
    let (code, _, err) = kanegen(
        &[
            "sweep",
            "--param",
            "r2=0:0.7:2",
            "--param",
            "g=-981",
            "--duration",
            "0.01",
        ],
        "",
    );
    assert_eq!(code, 0, "{err}");
}

#[test]
fn xdot_reports_a_bad_line_and_carries_on() {
    let (code, out, err) = kanegen(
        &["xdot", "--surface", "bowl"],
        "1.5 0 0.05 0 0 0 0 314\n0 0 0 0 0 0 0 300\n0.5,1,0,0,0,0,0,314\n",
    );
    assert_eq!(code, 2);
    assert_eq!(out.lines().count(), 2, "{out}");
    assert!(err.contains("line 2"), "{err}");
}

/// A line that is not UTF-8 is an error for that line, named; the lines
/// after it are still read (issue 25.12: it ended all input).
#[test]
fn xdot_names_a_line_that_is_not_utf8_and_reads_on() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_kanegen"))
        .args(["xdot", "--surface", "bowl"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("kanegen runs");
    let input: &[u8] = b"1.5 0 0.05 0 0 0 0 314\n\xff\xfe 0 0\n0.5,1,0,0,0,0,0,314\n";
    child.stdin.take().unwrap().write_all(input).unwrap();
    let o = child.wait_with_output().unwrap();
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(out.lines().count(), 2, "{out}");
    assert!(err.contains("line 2: not valid UTF-8"), "{err}");
}

#[test]
fn xdot_compiled_and_tape_agree() {
    let states = "1.5 0 0.05 0 0 0 0 314\n0.5,1.0,-0.01,0.033,0.2,0.025,-0.011,314\n2.0 -0.7 0.3 -0.2 1.0 1.5 -2.0 150\n";
    let (c1, a, _) = kanegen(&["xdot", "--surface", "bowl"], states);
    let (c2, b, _) = kanegen(&["xdot", "--surface", "bowl", "--tape"], states);
    assert_eq!((c1, c2), (0, 0));
    for (la, lb) in a.lines().zip(b.lines()) {
        for (x, y) in la.split(' ').zip(lb.split(' ')) {
            let (x, y): (f64, f64) = (x.parse().unwrap(), y.parse().unwrap());
            assert!((x - y).abs() <= 1e-13 * x.abs().max(1.0), "{x} vs {y}");
        }
    }
}

#[test]
fn emit_is_byte_identical_across_processes() {
    let first = kanegen(&["emit", "--surface", "bowl"], "");
    assert_eq!(first.0, 0);
    assert!(first.1.starts_with("// @generated"));
    for _ in 0..4 {
        assert_eq!(kanegen(&["emit", "--surface", "bowl"], "").1, first.1);
    }
}

#[test]
fn sweep_csv_is_identical_with_1_and_2_threads_and_shards_concatenate() {
    let base = [
        "sweep",
        "--param",
        "q1=0.5:2.5:3",
        "--param",
        "u5=200..320",
        "--samples",
        "2",
        "--seed",
        "7",
        "--powered",
        "--duration",
        "2",
        "--quiet",
    ];
    let run = |extra: &[&str]| {
        let mut a: Vec<&str> = base.to_vec();
        a.extend_from_slice(extra);
        let (code, out, err) = kanegen(&a, "");
        assert_eq!(code, 0, "{err}");
        out
    };
    let one = run(&["--threads", "1"]);
    let two = run(&["--threads", "2"]);
    assert_eq!(one, two);
    assert_eq!(one.lines().count(), 1 + 6);
    let shards: String = (0..3)
        .map(|i| run(&["--threads", "2", "--shard", &format!("{i}/3")]))
        .collect();
    assert_eq!(shards, one);
}

#[test]
fn simulate_writes_csv_with_events_and_no_nan() {
    let dir = tmpdir("sim");
    let out = dir.join("p1.csv");
    let (code, stdout, err) = kanegen(
        &[
            "simulate",
            "--case",
            "1",
            "--powered",
            "--duration",
            "15",
            "--out",
            &out.display().to_string(),
        ],
        "",
    );
    assert_eq!(code, 0, "{err}");
    assert!(stdout.is_empty());
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("t,q1,q2,q3,q4,q5,u3,u4,u5,fn,ff,energy\n"));
    assert!(text.contains(",fell,"), "powered Case 1 falls within 15 s");
    assert!(!text.to_lowercase().contains("nan"));
    let (code, stdout, _) = kanegen(
        &[
            "simulate",
            "--case",
            "3",
            "--at",
            "0.5,1,2",
            "--duration",
            "2",
        ],
        "",
    );
    assert_eq!(code, 0);
    let rows: Vec<&str> = stdout
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .collect();
    assert_eq!(rows.len(), 3);
    assert!(rows[0].starts_with("0.5,"), "{}", rows[0]);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_failing_run_does_not_stop_the_sweep() {
    // q1 = 0 puts the top on the bowl's cone point: that run fails, the next runs
    let (code, out, err) = kanegen(
        &[
            "sweep",
            "--param",
            "q1=0:1:2",
            "--duration",
            "0.5",
            "--quiet",
        ],
        "",
    );
    assert_eq!(code, 0, "{err}");
    let rows: Vec<&str> = out.lines().skip(1).collect();
    assert_eq!(rows.len(), 2);
    assert!(
        rows[0].contains(",error,") && rows[0].contains("not differentiable"),
        "{}",
        rows[0]
    );
    assert!(
        rows[0].contains(",0,,,,,,0,,\""),
        "no numbers for a run without rows: {}",
        rows[0]
    );
    assert!(rows[1].contains(",ran,"), "{}", rows[1]);
}

/// `--out` onto something that is not a regular file (here a FIFO; the same
/// path as `/dev/null`) writes into it instead of renaming a temporary file
/// over it, which would replace the device or FIFO with a regular file.
#[test]
fn out_onto_a_fifo_writes_into_it_and_keeps_it() {
    use std::io::Read;
    use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
    let dir = tmpdir("fifo");
    let fifo = dir.join("pipe.csv");
    let ok = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if !ok {
        eprintln!("mkfifo is not available: skipped");
        return;
    }
    // the read end, opened without blocking (O_NONBLOCK), so that a broken
    // kanegen that renames over the FIFO makes this test fail, not hang
    const O_NONBLOCK: i32 = 0o4000;
    let mut reader = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(O_NONBLOCK)
        .open(&fifo)
        .unwrap();
    let (code, _, err) = kanegen(
        &[
            "simulate",
            "--case",
            "3",
            "--duration",
            "0.02",
            "--at",
            "0.01,0.02",
            "--out",
            &fifo.display().to_string(),
        ],
        "",
    );
    assert_eq!(code, 0, "{err}");
    let mut text = String::new();
    let _ = reader.read_to_string(&mut text);
    assert!(
        text.starts_with("t,q1,q2"),
        "nothing arrived through the FIFO: {text:?}"
    );
    assert!(
        std::fs::metadata(&fifo).unwrap().file_type().is_fifo(),
        "the FIFO was replaced"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// A reader that closes the pipe early (`kanegen sweep ... | head -1`): the
/// process ends quietly, killed by SIGPIPE as `cat` or `grep` would be (the
/// shell reports 141), with no panic message and no backtrace.
#[test]
fn a_closed_pipe_ends_the_process_quietly() {
    use std::io::{BufRead, BufReader};
    use std::os::unix::process::ExitStatusExt;
    // about 2,000 rows of 200 bytes: more than a pipe buffer holds
    let mut child = Command::new(env!("CARGO_BIN_EXE_kanegen"))
        .args([
            "sweep",
            "--param",
            "q1=0.5:2.5:2000",
            "--duration",
            "0.001",
            "--quiet",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("kanegen runs");
    let mut first = String::new();
    {
        let mut r = BufReader::new(child.stdout.take().expect("stdout"));
        r.read_line(&mut first).expect("one line");
        // r is dropped here: the read end closes, as `head -1` closes it
    }
    let out = child.wait_with_output().expect("kanegen finishes");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(first.starts_with("q1,outcome"), "{first}");
    assert_eq!(
        out.status.signal(),
        Some(13),
        "expected death by SIGPIPE, got {:?}; stderr: {err}",
        out.status
    );
    assert!(
        !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
        "{err}"
    );
}

/// `--out` through a symbolic link writes the file the link points to and
/// keeps the link; an existing file keeps its permissions.
#[test]
fn out_through_a_symlink_writes_its_target_and_keeps_the_link() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tmpdir("link");
    let target = dir.join("target.csv");
    std::fs::write(&target, "old").unwrap();
    std::fs::set_permissions(&target, std::fs::Permissions::from_mode(0o640)).unwrap();
    let link = dir.join("link.csv");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let (code, _, err) = kanegen(
        &[
            "simulate",
            "--case",
            "3",
            "--duration",
            "0.02",
            "--at",
            "0.01,0.02",
            "--out",
            &link.display().to_string(),
        ],
        "",
    );
    assert_eq!(code, 0, "{err}");
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    let text = std::fs::read_to_string(&target).unwrap();
    assert!(text.starts_with("t,q1,q2"), "{text}");
    let mode = std::fs::metadata(&target).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o640);
    std::fs::remove_dir_all(&dir).ok();
}

/// `--param mu_s` in a sweep changes the slip count, and `--stop-on-slip`
/// ends the runs that slip with outcome `slipped`.
#[test]
fn sweep_mu_s_changes_slips_and_stop_on_slip_ends_runs() {
    let run = |extra: &[&str]| {
        let mut a = vec![
            "sweep",
            "--param",
            "mu_s=0.01:0.5:2",
            "--duration",
            "1",
            "--quiet",
        ];
        a.extend_from_slice(extra);
        let (code, out, err) = kanegen(&a, "");
        assert_eq!(code, 0, "{err}");
        out
    };
    let out = run(&[]);
    let mut lines = out.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (slips, outcome) = (col("slip_events"), col("outcome"));
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    let n: Vec<usize> = rows.iter().map(|r| r[slips].parse().unwrap()).collect();
    assert!(n[0] > 0, "mu_s = 0.01 slips at once: {out}");
    assert_eq!(n[1], 0, "mu_s = 0.5 does not slip: {out}");
    let stopped = run(&["--stop-on-slip"]);
    let first: Vec<&str> = stopped.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(first[outcome], "slipped", "{stopped}");
}
