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
        (&["bogus"], "", "unrecognized subcommand"),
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
    // nothing half-written next to the blocked path or in the directory
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(leftovers.len(), 1, "{leftovers:?}");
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
    assert!(rows[0].starts_with("5.0000000000000000e-1,"));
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
        rows[0].contains(",0,,,,,,\""),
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
