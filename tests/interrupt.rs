//! Interrupted work is kept: a sweep stopped by Ctrl-C (or killed) resumes
//! with `--resume` to the same bytes as an uninterrupted sweep, per shard
//! too; a simulation stopped by Ctrl-C keeps its rows, marked.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_kanegen");

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kanegen-int-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// 120 runs of Case 3 for 30 s: about a second of work on this machine.
const SWEEP: [&str; 9] = [
    "sweep",
    "--param",
    "q1=1:2:12",
    "--param",
    "u5=250:320:10",
    "--duration",
    "30",
    "--quiet",
    "--threads=2",
];

fn run(args: &[&str], out: &Path, extra: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

/// Sends SIGINT once `file` exists and `after` has passed.
fn interrupt(mut child: Child, file: &Path, after: Duration) -> Output {
    let t0 = Instant::now();
    while !file.exists() && t0.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(after);
    let st = Command::new("kill")
        .arg("-INT")
        .arg(child.id().to_string())
        .status()
        .unwrap();
    assert!(st.success());
    child.wait().unwrap();
    child.wait_with_output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn an_interrupted_sweep_resumes_to_the_same_bytes() {
    let d = dir("resume");
    let full = d.join("full.csv");
    assert!(run(&SWEEP, &full, &[]).status.success());
    let whole = std::fs::read(&full).unwrap();
    assert_eq!(whole.iter().filter(|b| **b == b'\n').count(), 121);

    let part = d.join("part.csv");
    let partial = d.join("part.csv.partial");
    let child = Command::new(BIN)
        .args(SWEEP)
        .arg("--out")
        .arg(&part)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let o = interrupt(child, &partial, Duration::from_millis(150));
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert!(stderr(&o).contains("--resume"), "{}", stderr(&o));
    assert!(
        !part.exists(),
        "no complete file before the sweep completes"
    );
    assert!(
        !d.join("part.csv.lock").exists(),
        "the lock is released on Ctrl-C"
    );
    let kept = std::fs::read(&partial).unwrap();
    assert!(kept.len() < whole.len(), "interrupted before the end");
    assert_eq!(
        kept[..],
        whole[..kept.len()],
        "the kept rows are the sweep's"
    );

    // a kill leaves a row cut short: dropped on resume
    let cut = kept.len().saturating_sub(7).max(1);
    std::fs::write(&partial, &kept[..cut]).unwrap();

    // without --resume, finished work is not replaced
    let o = run(&SWEEP, &part, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("add --resume"), "{}", stderr(&o));
    // other options: refused
    let mut other = SWEEP.to_vec();
    other[6] = "20";
    let o = run(&other, &part, &["--resume"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("other options"), "{}", stderr(&o));

    let o = run(&SWEEP, &part, &["--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read(&part).unwrap(), whole);
    assert!(!partial.exists());
    assert!(!d.join("part.csv.partial.args").exists());
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn shards_resume_one_by_one() {
    let d = dir("shards");
    let full = d.join("full.csv");
    assert!(run(&SWEEP, &full, &[]).status.success());
    let mut joined = Vec::new();
    let mut interrupted = 0;
    for i in 0..3 {
        let shard = format!("--shard={i}/3");
        let out = d.join(format!("s{i}.csv"));
        let child = Command::new(BIN)
            .args(SWEEP)
            .arg(&shard)
            .arg("--out")
            .arg(&out)
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let o = interrupt(child, &d.join(format!("s{i}.csv.partial")), Duration::ZERO);
        if o.status.code() == Some(130) {
            interrupted += 1;
            let o = run(&SWEEP, &out, &[&shard, "--resume"]);
            assert!(o.status.success(), "{}", stderr(&o));
        }
        joined.extend(std::fs::read(&out).unwrap());
    }
    // 40 runs of 30 s each are not done the moment the shard starts
    assert!(interrupted > 0);
    assert_eq!(joined, std::fs::read(&full).unwrap());
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn an_interrupted_simulation_keeps_its_rows_marked() {
    let d = dir("sim");
    let out = d.join("long.csv");
    let child = Command::new(BIN)
        .args(["simulate", "--case", "3", "--duration", "100000"])
        .args(["--max-steps", "1000000000", "--out"])
        .arg(&out)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // the rows go to `long.csv.partial` beside --out while it runs
    let tmp = d.join("long.csv.partial");
    let o = interrupt(child, &tmp, Duration::from_millis(300));
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert!(!tmp.exists(), "the partial file became the output");
    assert!(
        !d.join("long.csv.lock").exists(),
        "the lock file is removed"
    );
    let text = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(*lines.last().unwrap(), "# stopped: interrupted");
    assert!(lines.len() > 100, "rows before the interruption are kept");
    for l in &lines[1..lines.len() - 1] {
        assert_eq!(l.split(',').count(), 12, "{l}");
    }
    std::fs::remove_dir_all(&d).unwrap();
}
