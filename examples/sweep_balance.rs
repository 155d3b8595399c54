//! Where the second core's time goes in `sweep_64`: per-run times on one
//! and on two threads (their sum shows contention), and the wall times.
use kanegen::builtin::Bowl;
use kanegen_runtime::cases::case;
use kanegen_runtime::simulate::{Powered, SimConfig, simulate_into};
use rayon::prelude::*;
use std::time::Instant;

fn sweep(threads: usize) -> (f64, f64) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let base = case(3).unwrap().x0;
    let cfg = SimConfig {
        powered: Some(Powered::paper()),
        energy: false,
        ..SimConfig::default()
    };
    let t = Instant::now();
    let busy: f64 = pool.install(|| {
        (0..64)
            .into_par_iter()
            .with_max_len(if std::env::args().any(|a| a == "--default") {
                usize::MAX
            } else {
                1
            })
            .map(|k| {
                let mut x = base;
                x[0] = 0.8 + 2.0 * k as f64 / 63.0;
                let t = Instant::now();
                let _ = simulate_into(&Bowl, x, 10.0, &cfg, &mut |_| {});
                t.elapsed().as_secs_f64()
            })
            .sum()
    });
    (t.elapsed().as_secs_f64(), busy)
}

fn main() {
    for _ in 0..5 {
        let (w1, b1) = sweep(1);
        let (w2, b2) = sweep(2);
        let (s1, s2) = (kanegen::workload::spin(1), 0.0);
        let _ = (s1, s2);
        println!(
            "1 thread: wall {w1:.3} busy {b1:.3} | 2 threads: wall {w2:.3} busy {b2:.3} | speedup {:.2}, per-run slowdown {:.2}, balance {:.2}",
            w1 / w2,
            b2 / b1,
            b2 / (2.0 * w2)
        );
    }
}
