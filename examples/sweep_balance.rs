//! Where the second core's time goes in the `sweep_64` workload (64 powered
//! 10 s runs): the sum of the runs' own times ("busy") on one and on two
//! threads, against the wall time. `busy2 / busy1` above 1 is contention
//! (the other core, or load from elsewhere on the machine); `busy2 / (2 *
//! wall2)` below 1 is a thread standing idle (load imbalance).
//!
//!     cargo run --release --example sweep_balance              # one task per run, as `kanegen sweep`
//!     cargo run --release --example sweep_balance -- --default # rayon's default splitting
use kanegen::workload::{sweep_64_config, sweep_64_start};
use kanegen_runtime::simulate::simulate_into;
use kanegen_systems::top::Bowl;
use rayon::prelude::*;
use std::time::Instant;

/// (wall, busy) seconds of the 64 runs on `threads` threads, at most
/// `max_len` runs to a rayon task.
fn sweep(threads: usize, max_len: usize) -> (f64, f64) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool");
    let cfg = sweep_64_config();
    let t = Instant::now();
    let busy: f64 = pool.install(|| {
        (0..64)
            .into_par_iter()
            .with_max_len(max_len)
            .map(|k| {
                let t = Instant::now();
                let _ = simulate_into(&Bowl, sweep_64_start(k), 10.0, &cfg, &mut |_| {});
                t.elapsed().as_secs_f64()
            })
            .sum()
    });
    (t.elapsed().as_secs_f64(), busy)
}

fn main() {
    let max_len = if std::env::args().any(|a| a == "--default") {
        usize::MAX
    } else {
        1
    };
    for _ in 0..5 {
        let (w1, b1) = sweep(1, max_len);
        let (w2, b2) = sweep(2, max_len);
        println!(
            "1 thread: wall {w1:.3} s | 2 threads: wall {w2:.3} s | speedup {:.2}, per-run slowdown {:.2}, balance {:.2}",
            w1 / w2,
            b2 / b1,
            b2 / (2.0 * w2)
        );
    }
}
