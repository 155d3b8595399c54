//! The 1,000-run sweep against its evaluation floor, in one process: the
//! runs of `kanegen sweep --param q1=0.3..2.8 --param u5=200..340 --samples
//! 1000 --powered --duration 30` (the same plan, configuration and per-run
//! function, `kanegen_paper::sweep::run_one`) on `--threads` threads, each
//! worker taking the next run from a shared counter as `kanegen sweep`
//! does; then the floor = (evaluations of the equations of motion, summed
//! over the runs) x (the compiled `xdot` cost, measured here on the bench's
//! states) / threads, and wall / floor. Also the sum of each run's own time
//! ("busy") and busy / (threads x wall), the threads' balance.
//!
//!     cargo run --release --example sweep_floor -- [--samples 1000] [--threads 2]
//!
//! `docs/sweep-profile.md` has what it printed and the profile.
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use kanegen_paper::sweep::{Plan, parse_axis, run_one};
use kanegen_runtime::simulate::{Powered, SimConfig};
use kanegen_runtime::{TopParams, cases::case};
use kanegen_systems::top::Bowl;

fn arg(name: &str, default: usize) -> usize {
    let a: Vec<String> = std::env::args().collect();
    a.iter()
        .position(|x| x == name)
        .and_then(|i| a.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// User + system CPU seconds of this process so far (`/proc/self/stat`,
/// clock ticks of 10 ms): on a loaded machine a thread's wall time counts
/// the time it waited for a core, its CPU time does not.
fn cpu_seconds() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // the fields after the command's closing parenthesis; utime and stime
    // are fields 14 and 15 of the line, 12 and 13 after it
    let rest = s.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<f64> = rest
        .split_whitespace()
        .map(|x| x.parse().unwrap_or(0.0))
        .collect();
    (f.get(11).copied().unwrap_or(0.0) + f.get(12).copied().unwrap_or(0.0)) / 100.0
}

fn main() {
    let (samples, threads) = (arg("--samples", 1000), arg("--threads", 2));
    let plan = Plan {
        axes: ["q1=0.3..2.8", "u5=200..340"]
            .iter()
            .map(|s| parse_axis(s).expect("an axis"))
            .collect(),
        samples,
        seed: 1,
    };
    let cfg = SimConfig {
        powered: Some(Powered::paper()),
        energy: false,
        ..SimConfig::default()
    };
    let x0 = case(3).expect("case 3").x0;
    let next = AtomicUsize::new(0);
    // (steps, evaluations, busy seconds) of each run, by index
    let done = Mutex::new(vec![(0usize, 0usize, 0.0f64); plan.len()]);
    let (t0, c0) = (Instant::now(), cpu_seconds());
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    if k >= plan.len() {
                        break;
                    }
                    let t = Instant::now();
                    let r = run_one(&Bowl, &plan, k, x0, 30.0, &cfg);
                    let busy = t.elapsed().as_secs_f64();
                    if let Ok(mut d) = done.lock() {
                        d[k] = (r.steps, r.evaluations, busy);
                    }
                }
            });
        }
    });
    let wall = t0.elapsed().as_secs_f64();
    let cpu = cpu_seconds() - c0;
    let d = done.into_inner().unwrap_or_default();
    let steps: usize = d.iter().map(|r| r.0).sum();
    let evals: usize = d.iter().map(|r| r.1).sum();
    let busy: f64 = d.iter().map(|r| r.2).sum();
    let states = kanegen::workload::states();
    let p = TopParams::paper();
    let xdot_ns = (0..200)
        .map(|_| {
            let t = Instant::now();
            std::hint::black_box(kanegen::workload::xdot_compiled(&states, &p));
            t.elapsed().as_secs_f64() * 1e9 / states.len() as f64
        })
        .fold(f64::INFINITY, f64::min);
    let chained_ns = (0..200)
        .map(|_| {
            let t = Instant::now();
            std::hint::black_box(kanegen::workload::xdot_chained(&states, &p));
            t.elapsed().as_secs_f64() * 1e9 / states.len() as f64
        })
        .fold(f64::INFINITY, f64::min);
    let floor = evals as f64 * xdot_ns * 1e-9 / threads as f64;
    let chained = evals as f64 * chained_ns * 1e-9 / threads as f64;
    let longest = d.iter().map(|r| r.2).fold(0.0, f64::max);
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "{} runs on {threads} threads: wall {wall:.3} s, CPU {cpu:.2} s; {steps} steps, {evals} evaluations ({:.2} a step); xdot {xdot_ns:.1} ns; floor {floor:.3} s; wall / floor {:.2}; CPU / (threads x floor) {:.2}; xdot chained {chained_ns:.1} ns, CPU / (threads x chained floor) {:.2}; busy {busy:.3} s, busy / (threads x wall) {:.3}; longest run {longest:.3} s; load average {}",
        plan.len(),
        evals as f64 / steps as f64,
        wall / floor,
        cpu / (threads as f64 * floor),
        cpu / (threads as f64 * chained),
        busy / (threads as f64 * wall),
        load.split_whitespace()
            .take(3)
            .collect::<Vec<_>>()
            .join(" ")
    );
}
