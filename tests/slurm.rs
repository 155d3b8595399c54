//! Sweeps on a real Slurm cluster: a single-node cluster started by
//! `deploy/slurm/start.sh` (Debian's slurmctld and slurmd), a sweep
//! submitted as a job array of `--shard`s, the shards concatenated and
//! compared byte for byte with the single-process sweep; a shard cancelled
//! part-way keeps its finished runs and, submitted again with `--resume`,
//! completes to the same bytes.
//!
//! Needs the Slurm packages. `.ci/run` installs them and sets
//! `KANEGEN_SLURM_TEST=1`, which makes this test fail (not skip) without
//! them; elsewhere it is skipped with a note when `slurmctld` is missing.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_kanegen");
const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The cluster, stopped (by its recorded pids) when dropped.
struct Cluster {
    dir: PathBuf,
    conf: String,
}

impl Cluster {
    fn start(dir: &Path) -> Cluster {
        // a port of this test process's own, so two runs do not collide
        let port = 20000 + 2 * (std::process::id() % 5000);
        let o = Command::new(format!("{ROOT}/deploy/slurm/start.sh"))
            .arg(dir)
            .env("SLURM_TEST_PORT", port.to_string())
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "start.sh: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let conf = String::from_utf8(o.stdout).unwrap().trim().to_string();
        Cluster {
            dir: dir.to_path_buf(),
            conf,
        }
    }

    fn cmd(&self, exe: &str) -> Command {
        let mut c = Command::new(exe);
        c.env("SLURM_CONF", &self.conf);
        c
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new(format!("{ROOT}/deploy/slurm/stop.sh"))
            .arg(&self.dir)
            .status();
    }
}

fn available() -> bool {
    let have = Command::new("sh")
        .args([
            "-c",
            "command -v slurmctld && command -v slurmd && command -v sbatch",
        ])
        .output()
        .is_ok_and(|o| o.status.success());
    if !have {
        assert!(
            std::env::var_os("KANEGEN_SLURM_TEST").is_none(),
            "KANEGEN_SLURM_TEST is set but Slurm is not installed"
        );
        eprintln!("slurm test skipped: slurmctld/slurmd/sbatch not installed");
    }
    have
}

fn ok(o: Output, what: &str) -> String {
    assert!(
        o.status.success(),
        "{what}: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Waits until job `id` (all its array tasks) has left the queue (polling
/// squeue: `sbatch --wait` polls at seconds) and returns `scontrol show job`.
fn wait(c: &Cluster, id: &str) -> String {
    let t0 = Instant::now();
    loop {
        let q = ok(
            c.cmd("squeue").args(["-h", "-j", id]).output().unwrap(),
            "squeue",
        );
        if q.trim().is_empty() {
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(300),
            "job {id} still queued: {q}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    ok(
        c.cmd("scontrol")
            .args(["show", "job", id])
            .output()
            .unwrap(),
        "scontrol",
    )
}

/// Submits `script` with `opts` and returns the job id.
fn submit(c: &Cluster, opts: &[String], script: &Path) -> String {
    let id = ok(
        c.cmd("sbatch")
            .arg("--parsable")
            .args(opts)
            .arg(script)
            .output()
            .unwrap(),
        "sbatch",
    );
    id.trim().to_string()
}

/// The sweep: Case 3 for 30 s over a grid, each run some milliseconds.
fn sweep_args(count: usize) -> Vec<String> {
    [
        "sweep",
        "--param",
        "q1=1:2:20",
        "--param",
        &format!("u5=250:320:{count}"),
        "--duration",
        "30",
        "--quiet",
        "--threads",
        "1",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

/// A job script running shard `$SLURM_ARRAY_TASK_ID` of `n` (or `shard`)
/// into `out` (`%a` replaced by the index), with `--resume`.
fn job(dir: &Path, name: &str, args: &[String], shard: &str, out: &str) -> PathBuf {
    let quoted: Vec<String> = args.iter().map(|a| format!("'{a}'")).collect();
    let script = format!(
        "#!/bin/bash\nexec '{BIN}' {} --shard \"{shard}\" --out \"{out}\" --resume\n",
        quoted.join(" ")
    );
    let p = dir.join(name);
    std::fs::write(&p, script).unwrap();
    p
}

#[test]
fn a_sweep_as_a_job_array_equals_the_single_process_sweep() {
    if !available() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("kanegen-slurm-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let c = Cluster::start(&dir.join("cluster"));
    let d = dir.display().to_string();

    // four shards as a job array
    let args = sweep_args(6);
    let whole = dir.join("whole.csv");
    ok(
        Command::new(BIN)
            .args(&args)
            .arg("--out")
            .arg(&whole)
            .output()
            .unwrap(),
        "single-process sweep",
    );
    let script = job(
        &dir,
        "array.sh",
        &args,
        "$SLURM_ARRAY_TASK_ID/4",
        &format!("{d}/shard-$SLURM_ARRAY_TASK_ID.csv"),
    );
    let t0 = Instant::now();
    let opts = [
        "--array=0-3".to_string(),
        "--cpus-per-task=1".into(),
        format!("--output={d}/array-%a.log"),
    ];
    let state = wait(&c, &submit(&c, &opts, &script));
    eprintln!("job array of 4 shards: {:.1} s", t0.elapsed().as_secs_f64());
    assert_eq!(state.matches("JobState=COMPLETED").count(), 4, "{state}");
    let mut joined = Vec::new();
    for i in 0..4 {
        joined.extend(std::fs::read(dir.join(format!("shard-{i}.csv"))).unwrap());
    }
    assert_eq!(
        joined,
        std::fs::read(&whole).unwrap(),
        "shards = whole sweep"
    );

    // a shard cancelled part-way keeps its runs; submitted again it resumes
    let args = sweep_args(30);
    let alone = dir.join("alone.csv");
    ok(
        Command::new(BIN)
            .args(&args)
            .args(["--shard", "1/2", "--out"])
            .arg(&alone)
            .output()
            .unwrap(),
        "single-process shard",
    );
    let out = format!("{d}/long.csv");
    let script = job(&dir, "long.sh", &args, "1/2", &out);
    let opts = [
        "--cpus-per-task=1".to_string(),
        format!("--output={d}/long.log"),
    ];
    let id = submit(&c, &opts, &script);
    let partial = dir.join("long.csv.partial");
    let t0 = Instant::now();
    // wait until some runs are on disk (every finished run is flushed), then
    // cancel: Slurm sends SIGTERM, the sweep keeps its partial file
    while std::fs::metadata(&partial).map_or(0, |m| m.len()) < 1000 {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "the job did not start"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    ok(c.cmd("scancel").arg(&id).output().unwrap(), "scancel");
    // the failure is visible: the job's state, no output file, the kept runs
    let state = wait(&c, &id);
    assert!(state.contains("JobState=CANCELLED"), "{state}");
    assert!(
        !Path::new(&out).exists(),
        "a cancelled shard leaves no --out"
    );
    let kept = std::fs::read(&partial).unwrap();
    let full = std::fs::read(&alone).unwrap();
    assert!(kept.len() < full.len(), "cancelled part-way");
    let whole_lines = kept.iter().rposition(|b| *b == b'\n').map_or(0, |i| i + 1);
    assert_eq!(
        kept[..whole_lines],
        full[..whole_lines],
        "the kept rows are the shard's"
    );
    // submitted again, the shard resumes and completes
    let opts = [
        "--cpus-per-task=1".to_string(),
        format!("--output={d}/long2.log"),
    ];
    let state = wait(&c, &submit(&c, &opts, &script));
    assert!(state.contains("JobState=COMPLETED"), "{state}");
    assert_eq!(
        std::fs::read(&out).unwrap(),
        full,
        "resumed shard = uninterrupted shard"
    );
    assert!(!partial.exists());
    drop(c);
    std::fs::remove_dir_all(&dir).ok();
}

/// `stop.sh` signals a recorded pid only while it is still the daemon
/// `start.sh` started: a pid reused by another process (here a `sleep`
/// recorded as if it were slurmctld and slurmd) is left alone. Needs no
/// Slurm.
#[test]
fn stop_sh_leaves_a_reused_pid_alone() {
    let dir = std::env::temp_dir().join(format!("kanegen-stop-sh-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut other = Command::new("sleep").arg("30").spawn().unwrap();
    let pid = other.id();
    std::fs::write(dir.join("pids"), format!("slurmctld {pid}\nslurmd {pid}\n")).unwrap();
    let o = Command::new(format!("{ROOT}/deploy/slurm/stop.sh"))
        .arg(&dir)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    let alive = other.try_wait().unwrap().is_none();
    let _ = other.kill();
    let _ = other.wait();
    let _ = std::fs::remove_dir_all(&dir);
    assert!(o.status.success(), "stop.sh: {stderr}");
    assert!(alive, "stop.sh killed an unrelated process (pid {pid})");
    assert!(stderr.contains("not signalled"), "{stderr}");
    assert!(!dir.join("pids").exists());
}
