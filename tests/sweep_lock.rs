//! One writer per output: a second `sweep` (or `--resume`, or a second
//! fresh sweep) on an `--out` being written is refused with exit status 2
//! and the first one's file is the uninterrupted sweep's bytes; `--resume`
//! on a finished sweep computes nothing; shards concatenate into the whole
//! sweep for any N; a killed `simulate` leaves its rows in `F.partial`, and
//! on a full disk `simulate` keeps what fitted, ending in `# stopped:`.

use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_kanegen");

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kanegen-lock-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// 120 runs of Case 3 for 30 s: about a second of work on two threads.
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

fn spawn(args: &[&str], out: &Path, extra: &[&str]) -> Child {
    Command::new(BIN)
        .args(args)
        .arg("--out")
        .arg(out)
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// A long `simulate` child, killed when dropped (also when a check
/// fails, so no run is left writing gigabytes).
struct Running(Child);

impl Running {
    fn simulate(out: &Path) -> Running {
        Running(
            Command::new(BIN)
                .args(["simulate", "--case", "3", "--duration", "100000"])
                .args(["--max-steps", "1000000000", "--out"])
                .arg(out)
                .stderr(Stdio::null())
                .spawn()
                .unwrap(),
        )
    }

    fn kill(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        self.kill();
    }
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn wait_for(file: &Path) {
    let t0 = Instant::now();
    while !file.exists() {
        assert!(t0.elapsed() < Duration::from_secs(60), "{}", file.display());
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// Names in `d` other than `keep`.
fn others(d: &Path, keep: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !keep.contains(&n.as_str()))
        .collect();
    v.sort();
    v
}

#[test]
fn a_second_writer_is_refused_and_the_first_writes_the_whole_sweep() {
    let d = dir("second");
    let full = d.join("full.csv");
    let o = run(&SWEEP, &full, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let whole = std::fs::read(&full).unwrap();

    let out = d.join("k.csv");
    let mut first = spawn(&SWEEP, &out, &[]);
    wait_for(&d.join("k.csv.partial"));
    // the command: the same sweep with --resume while it runs; and
    // without --resume
    let second = run(&SWEEP, &out, &["--resume"]);
    let fresh = run(&SWEEP, &out, &[]);
    let running = first.try_wait().unwrap().is_none();
    let pid = first.id();
    let first = first.wait_with_output().unwrap();
    assert!(first.status.success(), "{}", stderr(&first));
    assert!(
        running,
        "the first sweep was still running (else nothing was tested)"
    );
    for o in [&second, &fresh] {
        assert_eq!(o.status.code(), Some(2), "{}", stderr(o));
        let e = stderr(o);
        assert_eq!(e.lines().count(), 1, "{e}");
        assert!(
            e.contains("k.csv.partial` is being written by another kanegen process"),
            "{e}"
        );
        assert!(e.contains(&format!("(pid {pid},")), "{e}");
    }
    assert_eq!(
        std::fs::read(&out).unwrap(),
        whole,
        "the first sweep's bytes"
    );
    assert_eq!(others(&d, &["full.csv", "k.csv"]), Vec::<String>::new());
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn two_fresh_sweeps_at_once_write_one_whole_file() {
    let d = dir("fresh");
    let full = d.join("full.csv");
    assert!(run(&SWEEP, &full, &[]).status.success());
    let whole = std::fs::read(&full).unwrap();
    let out = d.join("k.csv");
    let (a, b) = (spawn(&SWEEP, &out, &[]), spawn(&SWEEP, &out, &[]));
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    let mut codes = [a.status.code(), b.status.code()];
    codes.sort();
    // both start within milliseconds of a sweep of about a second: one
    // writes, the other is refused
    assert_eq!(codes, [Some(0), Some(2)], "{}{}", stderr(&a), stderr(&b));
    assert!(
        (stderr(&a) + &stderr(&b)).contains("is being written by another kanegen process"),
        "{}{}",
        stderr(&a),
        stderr(&b)
    );
    assert_eq!(std::fs::read(&out).unwrap(), whole);
    assert_eq!(others(&d, &["full.csv", "k.csv"]), Vec::<String>::new());
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn resume_on_a_finished_sweep_computes_nothing() {
    let d = dir("done");
    let out = d.join("k.csv");
    let o = run(&SWEEP, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = std::fs::read(&out).unwrap();
    let before = std::fs::metadata(&out).unwrap();
    let o = run(&SWEEP, &out, &["--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("is complete"), "{}", stderr(&o));
    let after = std::fs::metadata(&out).unwrap();
    // not rewritten: the same file (a rerun renames a new one onto it)
    assert_eq!(after.ino(), before.ino());
    assert_eq!(after.mtime_nsec(), before.mtime_nsec());
    assert_eq!(std::fs::read(&out).unwrap(), bytes);
    assert_eq!(others(&d, &["k.csv"]), Vec::<String>::new());

    // a shard too (Slurm resubmits finished shards with --resume)
    let s1 = d.join("s1.csv");
    assert!(run(&SWEEP, &s1, &["--shard=1/3"]).status.success());
    let ino = std::fs::metadata(&s1).unwrap().ino();
    let o = run(&SWEEP, &s1, &["--shard=1/3", "--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("is complete"), "{}", stderr(&o));
    assert_eq!(std::fs::metadata(&s1).unwrap().ino(), ino);

    // the finished file of another sweep (other swept values, or one run
    // missing) is not this sweep's: it runs
    let mut other = SWEEP.to_vec();
    other[2] = "q1=1:2:11";
    let o = run(&other, &out, &["--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("not this sweep's finished output"),
        "{}",
        stderr(&o)
    );
    let text = String::from_utf8(bytes.clone()).unwrap();
    let cut: String = text.lines().take(100).map(|l| format!("{l}\n")).collect();
    std::fs::write(&out, &cut).unwrap();
    let o = run(&SWEEP, &out, &["--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("99 of the 120 rows"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&out).unwrap(), bytes);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn shards_concatenate_into_the_whole_sweep_for_any_count() {
    let d = dir("shards");
    // 3 runs of a second each
    let small = ["sweep", "--param", "q1=1:2:3", "--duration", "1", "--quiet"];
    let full = d.join("full.csv");
    assert!(run(&small, &full, &[]).status.success());
    let whole = std::fs::read(&full).unwrap();
    for n in [1usize, 2, 3, 4, 5, 8] {
        let mut joined = Vec::new();
        for i in 0..n {
            let out = d.join(format!("s{i}of{n}.csv"));
            let o = run(&small, &out, &[&format!("--shard={i}/{n}")]);
            assert!(o.status.success(), "{}", stderr(&o));
            let bytes = std::fs::read(&out).unwrap();
            if i > 0 && n > 3 && bytes.is_empty() {
                // a shard without runs: an empty file, not a header
            } else if i > 0 {
                assert!(!bytes.starts_with(b"q1,"), "shard {i}/{n} wrote the header");
            }
            joined.extend(bytes);
        }
        assert_eq!(
            String::from_utf8_lossy(&joined),
            String::from_utf8_lossy(&whole),
            "{n} shards"
        );
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_killed_simulation_leaves_its_rows_in_out_partial() {
    let d = dir("killed");
    let out = d.join("s.csv");
    let partial = d.join("s.csv.partial");
    let mut child = Running::simulate(&out);
    wait_for(&partial);
    let t0 = Instant::now();
    while std::fs::metadata(&partial).unwrap().len() < 200_000 {
        assert!(t0.elapsed() < Duration::from_secs(60));
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill();
    assert!(!out.exists());
    let text = std::fs::read_to_string(&partial).unwrap();
    let rows: Vec<&str> = text.lines().collect();
    assert!(rows[0].starts_with("t,"), "{}", rows[0]);
    assert!(rows.len() > 100, "the rows before the kill are there");
    for l in &rows[1..rows.len() - 1] {
        assert_eq!(l.split(',').count(), 12, "{l}");
    }
    // only the named partial file and the (unlocked) lock file: no hidden
    // temporary file
    assert_eq!(others(&d, &[]), ["s.csv.lock", "s.csv.partial"]);

    // a later run replaces the dead run's partial file and cleans up
    let o = run(&["simulate", "--case", "3", "--duration", "1"], &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(others(&d, &[]), ["s.csv"]);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_second_simulation_on_the_same_out_is_refused() {
    let d = dir("sim2");
    let out = d.join("s.csv");
    let mut child = Running::simulate(&out);
    wait_for(&d.join("s.csv.partial"));
    let o = run(&["simulate", "--case", "3", "--duration", "1"], &out, &[]);
    child.kill();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("s.csv.partial` is being written by another kanegen process"),
        "{}",
        stderr(&o)
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// A 64 KiB tmpfs, unmounted when dropped.
struct Tmpfs(PathBuf);

impl Tmpfs {
    fn mount(d: &Path) -> Option<Tmpfs> {
        let m = d.join("full");
        std::fs::create_dir_all(&m).unwrap();
        let o = Command::new("mount")
            .args(["-t", "tmpfs", "-o", "size=64k", "tmpfs"])
            .arg(&m)
            .output();
        match o {
            Ok(o) if o.status.success() => Some(Tmpfs(m)),
            Ok(o) => {
                eprintln!(
                    "full-disk test skipped: cannot mount a tmpfs: {}",
                    String::from_utf8_lossy(&o.stderr).trim()
                );
                None
            }
            Err(e) => {
                eprintln!("full-disk test skipped: cannot run mount: {e}");
                None
            }
        }
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_keeps_what_fitted_marked() {
    let d = dir("full");
    let Some(fs) = Tmpfs::mount(&d) else {
        std::fs::remove_dir_all(&d).ok();
        return;
    };
    // about 240 KB of rows, more than the 64 KiB that fit
    let out = fs.0.join("s.csv");
    let o = run(&["simulate", "--case", "3", "--duration", "30"], &out, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("No space left on device"), "{e}");
    assert!(
        e.contains("ending in `# stopped: no space left on device`"),
        "{e}"
    );
    let text = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(text.ends_with('\n'));
    assert_eq!(*lines.last().unwrap(), "# stopped: no space left on device");
    assert!(lines[0].starts_with("t,"));
    assert!(lines.len() > 100, "the rows that fitted are kept");
    for l in &lines[1..lines.len() - 1] {
        assert_eq!(l.split(',').count(), 12, "{l}");
    }
    assert_eq!(others(&fs.0, &[]), ["s.csv"], "nothing else left");

    // a sweep keeps its partial file for --resume and says so
    std::fs::remove_file(&out).unwrap();
    let big = [
        "sweep",
        "--param",
        "q1=0.5:2.5:40",
        "--param",
        "u5=150:320:20",
        "--duration",
        "1",
        "--quiet",
    ];
    let k = fs.0.join("k.csv");
    let o = run(&big, &k, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--resume continues it"),
        "{}",
        stderr(&o)
    );
    assert!(fs.0.join("k.csv.partial").exists());
    assert!(!k.exists());
    drop(fs);
    std::fs::remove_dir_all(&d).ok();
}
